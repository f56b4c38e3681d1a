// What the station's browser tests share (tests/station/browser/, docs/station.md): starting
// `fms serve --http` and reading the log-in URL it prints, Debian's chromium under
// puppeteer-core, a second channel to the same host over the authenticated link (docs/link.md:
// frames built here with node's crypto), and the clean-up that leaves nothing running.
import {spawn} from 'node:child_process';
import crypto from 'node:crypto';
import fs from 'node:fs';
import http from 'node:http';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import puppeteer from 'puppeteer-core';

export const CHROMIUM = process.env.FMS_CHROMIUM || '/usr/bin/chromium';

// ---- checks -------------------------------------------------------------------------------
let failures = 0;
let passes = 0;
export function check(ok, what, detail) {
  if (ok) {
    passes++;
    console.log('ok   ' + what);
  } else {
    failures++;
    console.log('FAIL ' + what + (detail === undefined ? '' : ': ' + detail));
  }
  return ok;
}
export function summary() {
  console.log(passes + ' passed, ' + failures + ' failed');
  return failures === 0 && passes > 0;
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Polls `probe` (async, returns a value or a falsy one) until it gives something truthy or
// `timeoutMs` passes; throws naming `what`.
export async function until(what, probe, timeoutMs = 30000, everyMs = 100) {
  const end = Date.now() + timeoutMs;
  let last;
  for (;;) {
    try {
      last = await probe();
    } catch (e) {
      last = undefined;
      if (Date.now() > end) throw new Error(what + ': ' + e.message);
    }
    if (last) return last;
    if (Date.now() > end) throw new Error('timed out after ' + timeoutMs / 1000 + ' s: ' + what);
    await sleep(everyMs);
  }
}

// ---- clean-up: every process started here is ended on every way out ----------------------
const children = new Set();
const cleanups = [];
export function onCleanup(fn) {
  cleanups.push(fn);
}
export async function cleanUp() {
  while (cleanups.length) {
    const fn = cleanups.pop();
    try {
      await fn();
    } catch (e) {
      console.log('clean-up: ' + e.message);
    }
  }
  for (const c of children) {
    if (c.exitCode === null && c.signalCode === null) c.kill('SIGKILL');
  }
}
function killAllNow() {
  for (const c of children) {
    try {
      if (c.exitCode === null && c.signalCode === null) c.kill('SIGKILL');
    } catch (e) { /* gone already */ }
  }
}
process.on('exit', killAllNow);
for (const sig of ['SIGINT', 'SIGTERM', 'SIGHUP']) {
  process.on(sig, () => {
    killAllNow();
    process.exit(1);
  });
}

// Runs `main`, then cleans up whatever happened; exits 0 only when every check passed.
export async function run(main) {
  let ok = false;
  try {
    await main();
    ok = true;
  } catch (e) {
    check(false, 'the test ran to its end', e && e.stack ? e.stack : String(e));
  } finally {
    await cleanUp();
  }
  const passed = summary() && ok;
  process.exit(passed ? 0 : 1);
}

export function tempDir(prefix) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), prefix));
  onCleanup(() => fs.rmSync(dir, {recursive: true, force: true}));
  return dir;
}

// ---- fms serve --http ---------------------------------------------------------------------
// Starts `fms serve --new-key --key DIR/key --http 127.0.0.1:0 ARGS...` and waits for the two
// lines it prints: the link's port and the station's log-in URL.
export async function startServe(fms, args, dir) {
  const key = path.join(dir, 'fms.key');
  const argv = ['serve', '--new-key', '--key', key, '--http', '127.0.0.1:0', ...args];
  const child = spawn(fms, argv, {stdio: ['ignore', 'pipe', 'pipe']});
  children.add(child);
  const serve = {child, key, stdout: '', stderr: '', linkPort: null, url: null};
  onCleanup(() => stopServe(serve));
  child.stdout.on('data', (d) => { serve.stdout += d; });
  child.stderr.on('data', (d) => {
    serve.stderr += d;
    if (process.env.FMS_STATION_TEST_VERBOSE) process.stderr.write('[serve] ' + d);
  });
  await until('fms serve printing its station URL (stdout so far: ' +
              JSON.stringify(serve.stdout) + ')', () => {
    if (child.exitCode !== null) {
      throw new Error('fms serve exited ' + child.exitCode + ': ' + serve.stderr);
    }
    const link = /fms serve: listening on [\d.]+:(\d+)/.exec(serve.stdout);
    const url = /fms serve: station (http:\/\/\S+\/\?token=[0-9a-f]+)/.exec(serve.stdout);
    if (link) serve.linkPort = Number(link[1]);
    if (url) serve.url = url[1];
    return link && url;
  }, 20000);
  const u = new URL(serve.url);
  serve.origin = u.origin;
  serve.host = u.hostname;
  serve.port = Number(u.port);
  serve.token = u.searchParams.get('token');
  console.log('fms serve ' + argv.join(' '));
  console.log('  link port ' + serve.linkPort + ', station ' + serve.origin);
  return serve;
}

export async function stopServe(serve) {
  const c = serve.child;
  if (c.exitCode !== null || c.signalCode !== null) return;
  c.kill('SIGTERM');
  const t = setTimeout(() => c.kill('SIGKILL'), 5000);
  await new Promise((r) => c.once('exit', r));
  clearTimeout(t);
}

// ---- plain HTTP, for what a browser would never send --------------------------------------
export function request(serve, pathname, headers = {}) {
  return new Promise((resolve, reject) => {
    const req = http.request({host: serve.host, port: serve.port, path: pathname, headers,
                              method: 'GET'}, (res) => {
      let body = '';
      res.on('data', (d) => { body += d; });
      res.on('end', () => resolve({status: res.statusCode, headers: res.headers, body}));
    });
    req.on('upgrade', (res, socket) => {
      socket.destroy();
      resolve({status: res.statusCode, headers: res.headers, body: ''});
    });
    req.on('error', reject);
    req.setTimeout(5000, () => req.destroy(new Error('no answer in 5 s')));
    req.end();
  });
}

// A WebSocket upgrade request for /ws with these extra headers: its status (101 accepted).
export function upgrade(serve, headers) {
  return request(serve, '/ws', {
    Connection: 'Upgrade', Upgrade: 'websocket', 'Sec-WebSocket-Version': '13',
    'Sec-WebSocket-Key': crypto.randomBytes(16).toString('base64'), ...headers,
  });
}

// ---- the browser --------------------------------------------------------------------------
// Debian's chromium, headless. If it cannot start, that is the test's failure (no skip).
export async function launchBrowser(viewport = {width: 1400, height: 860}) {
  if (!fs.existsSync(CHROMIUM)) {
    throw new Error('chromium is not installed at ' + CHROMIUM +
                    ' (scripts/install-deps.sh installs Debian\'s chromium)');
  }
  const browser = await puppeteer.launch({
    executablePath: CHROMIUM,
    headless: true,
    // --no-sandbox: CI runs as root, where Chromium's sandbox refuses to start.
    args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--no-default-browser-check'],
    defaultViewport: viewport,
  });
  const proc = browser.process();
  if (proc) children.add(proc);
  onCleanup(() => browser.close());
  return browser;
}

// A page that records its console errors and uncaught exceptions (the test checks there are
// none).
export async function openPage(browser) {
  const page = await browser.newPage();
  page.errors = [];
  page.on('pageerror', (e) => page.errors.push('uncaught: ' + e.message));
  page.on('console', (m) => {
    if (m.type() === 'error') page.errors.push('console: ' + m.text());
  });
  return page;
}

// ---- the link: a second channel to the same host (docs/link.md) ---------------------------
const TYPE_COMMAND = 0x01, TYPE_HELLO = 0x81, TYPE_REPLY = 0x82, TYPE_TELEMETRY = 0x83;

export class LinkClient {
  // Connects and attaches with `role` ("command" or "telemetry").
  static async open(port, keyFile, role = 'telemetry') {
    const c = new LinkClient(fs.readFileSync(keyFile, 'utf8').trim());
    await c.connect(port);
    c.attach = await c.request({op: 'attach', role});
    return c;
  }

  constructor(keyHex) {
    this.key = Buffer.from(keyHex, 'hex');
    this.counter = 0n;
    this.buf = Buffer.alloc(0);
    this.linkId = null;
    this.pending = new Map();
    this.statuses = [];   // {t, vehicles} of every status snapshot, in order (last 3000)
    this.telemetry = [];  // every other telemetry object
    this.closed = false;
  }

  connect(port) {
    return new Promise((resolve, reject) => {
      this.sock = net.connect(port, '127.0.0.1');
      this.sock.on('error', reject);
      this.sock.on('close', () => { this.closed = true; });
      this.sock.on('data', (d) => {
        this.buf = Buffer.concat([this.buf, d]);
        for (;;) {
          if (this.buf.length < 4) break;
          const len = this.buf.readUInt32LE(0);
          if (this.buf.length < 4 + len) break;
          const frame = this.buf.subarray(0, 4 + len);
          this.buf = this.buf.subarray(4 + len);
          this.onFrame(frame, resolve);
        }
      });
      onCleanup(() => this.close());
    });
  }

  onFrame(frame, helloSeen) {
    const body = frame.subarray(0, frame.length - 32);
    const tag = frame.subarray(frame.length - 32);
    const want = crypto.createHmac('sha256', this.key).update(body).digest();
    if (!crypto.timingSafeEqual(tag, want)) throw new Error('link: a frame does not verify');
    const type = frame[5];
    const payload = JSON.parse(frame.subarray(20, frame.length - 32).toString('utf8'));
    if (type === TYPE_HELLO) {
      this.linkId = frame.readUInt32LE(8);
      this.pinger = setInterval(() => this.send({op: 'ping'}), 1000);
      helloSeen();
    } else if (type === TYPE_REPLY) {
      const p = this.pending.get(payload.re);
      if (p) {
        this.pending.delete(payload.re);
        p(payload);
      }
    } else if (type === TYPE_TELEMETRY) {
      if (payload.kind === 'status') {
        this.statuses.push(payload);
        if (this.statuses.length > 3000) this.statuses.shift();
      } else {
        this.telemetry.push(payload);
      }
    }
  }

  send(obj) {
    if (this.closed) return null;
    this.counter += 1n;
    const payload = Buffer.from(JSON.stringify(obj), 'utf8');
    const head = Buffer.alloc(20);
    head.writeUInt32LE(16 + payload.length + 32, 0);
    head[4] = 1;
    head[5] = TYPE_COMMAND;
    head.writeUInt16LE(0, 6);
    head.writeUInt32LE(this.linkId, 8);
    head.writeBigUInt64LE(this.counter, 12);
    const body = Buffer.concat([head, payload]);
    const tag = crypto.createHmac('sha256', this.key).update(body).digest();
    this.sock.write(Buffer.concat([body, tag]));
    return Number(this.counter);
  }

  request(obj, timeoutMs = 10000) {
    return new Promise((resolve, reject) => {
      const re = this.send(obj);
      if (re === null) return reject(new Error('link: closed'));
      const t = setTimeout(() => reject(new Error('link: no reply to ' + JSON.stringify(obj))),
                           timeoutMs);
      this.pending.set(re, (p) => {
        clearTimeout(t);
        resolve(p);
      });
    });
  }

  // The host's position of `vehicle` at simulated time t (the vehicle's own status time),
  // interpolated between the two snapshots around it; null if t is outside what was received.
  positionAt(vehicle, t) {
    let a = null;
    for (const snapshot of this.statuses) {
      const b = snapshot.vehicles.find((v) => v.vehicle === vehicle);
      if (!b) continue;
      if (a && a.t <= t && t <= b.t) {
        const f = b.t === a.t ? 0 : (t - a.t) / (b.t - a.t);
        return a.position.map((x, k) => x + (b.position[k] - x) * f);
      }
      a = b;
    }
    return null;
  }

  latest(vehicle) {
    const last = this.statuses[this.statuses.length - 1];
    return last ? last.vehicles.find((v) => v.vehicle === vehicle) : null;
  }

  // Closes the connection without a release: to the server, a lost link.
  drop() {
    clearInterval(this.pinger);
    if (this.sock) this.sock.destroy();
    this.closed = true;
  }

  close() {
    clearInterval(this.pinger);
    if (this.sock && !this.closed) this.sock.end();
    this.closed = true;
  }
}
