// MAVLink 2 message signing of fms serve (docs/mavlink.md, "Signing") checked by node-mavlink, a
// MAVLink implementation written elsewhere: its MavLinkPacketSignature makes the key from the
// key file's text as a ground station's passphrase (SHA-256), signs what this ground station
// sends and verifies what fms sends.
//
// 1. `--mavlink-signing require`: every frame from fms is signed, verifies under the key, and
//    its timestamps (per stream) increase and are near the clock; a signed command is obeyed
//    (COMMAND_ACK, itself signed); an unsigned one, one signed with another key, one with an
//    altered signature, the replay of the obeyed one and one a few minutes old are not; fms
//    counts them (its log at the end: unsigned 1, bad signature 2, replayed 2).
// 2. `--mavlink-signing sign`: fms still signs; an unsigned command is obeyed too, a badly
//    signed one is not.
// 3. `--mavlink-signing off`: fms sends unsigned frames; a signed command is refused (it cannot
//    be checked).
// 4. Over TCP (fms listening, each connection its own parser): `require` as in 1, briefly.
//
// node tests/mavlink/signing_test.mjs FMS_BINARY
// Exit status 0: every check passed; 1: one failed (it says which); 2: usage.
import { spawn } from 'node:child_process';
import dgram from 'node:dgram';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, MavLinkPacketSignature,
  minimal, common,
} from 'node-mavlink';

const [fmsBinary] = process.argv.slice(2);
if (!fmsBinary) {
  console.error('usage: node signing_test.mjs FMS_BINARY');
  process.exit(2);
}

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const GCS_SYSID = 255, GCS_COMPID = 190, GCS_LINK = 3;
const MAV_CMD_USER_1 = 31010;  // no meaning to fms: answered, UNSUPPORTED, and changes nothing
const TEN_US_PER_MS = 100;
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fms-signing-'));
const keyFile = path.join(dir, 'fms.key');
let fms = null, socket = null, stderr = '';

function finish(code, message) {
  if (message) (code === 0 ? console.log : console.error)(message);
  if (fms) fms.kill('SIGKILL');
  if (socket) socket.close();
  fs.rmSync(dir, { recursive: true, force: true });
  process.exit(code);
}
process.on('uncaughtException', (e) => finish(1, `signing_test: ${e.stack || e}`));

function check(ok, what) {
  if (!ok) throw new Error(what);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const nowTimestamp = () => (Date.now() - MavLinkProtocolV2.SIGNATURE_START_TIME) * TEN_US_PER_MS;

// One fms serve with the MAVLink door in `mode`, and this ground station's view of it: over UDP
// (fms sends to the station's port), or over TCP (fms listens, the station connects).
async function start(mode, key, transport = 'udp') {
  if (transport === 'udp') {
    socket = dgram.createSocket('udp4');
    await new Promise((resolve) => socket.bind(0, '127.0.0.1', resolve));
  }
  const station = {
    vehicle: null, frames: [], acks: [], waiters: [], seq: 0,
    splitter: new MavLinkPacketSplitter(),
  };
  station.splitter.pipe(new MavLinkPacketParser()).on('data', (packet) => {
    const clazz = REGISTRY[packet.header.msgid];
    if (!clazz) return;
    const data = packet.protocol.data(packet.payload, clazz);
    station.frames.push({ name: clazz.MSG_NAME, packet, data });
    if (clazz.MSG_NAME === 'COMMAND_ACK') station.acks.push({ data, packet });
    for (const w of [...station.waiters]) {
      if (w.test(clazz.MSG_NAME, data, packet)) {
        station.waiters.splice(station.waiters.indexOf(w), 1);
        w.resolve({ data, packet });
      }
    }
  });
  const address = transport === 'udp' ? `udp:127.0.0.1:${socket.address().port}` : 'tcp:127.0.0.1:0';
  const args = ['serve', '--key', keyFile, '--mavlink', address, '--mavlink-signing', mode];
  if (!fs.existsSync(keyFile)) args.splice(1, 0, '--new-key');
  stderr = '';
  fms = spawn(fmsBinary, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  fms.stderr.on('data', (d) => { stderr += d; process.stderr.write(d); });
  let stdout = '';
  const listening = new Promise((resolve) => fms.stdout.on('data', (d) => {
    stdout += d;
    process.stdout.write(d);
    const m = /fms serve: mavlink \S+ \(local port (\d+)\)/.exec(stdout);
    if (m) resolve(+m[1]);
  }));
  if (transport === 'udp') {
    socket.on('message', (msg, rinfo) => {
      station.vehicle = { address: rinfo.address, port: rinfo.port };
      station.splitter.write(msg);
    });
    station.send = (bytes) => socket.send(bytes, station.vehicle.port, station.vehicle.address);
  } else {
    const port = await listening;
    socket = net.createConnection({ host: '127.0.0.1', port });
    socket.close = () => socket.destroy();
    socket.on('data', (d) => station.splitter.write(d));
    station.send = (bytes) => socket.write(bytes);
  }
  station.exited = new Promise((resolve) => fms.on('exit', (code, signal) => resolve({ code, signal })));
  station.waitFor = (what, seconds, test) => new Promise((resolve, reject) => {
    const w = { test, resolve };
    station.waiters.push(w);
    setTimeout(() => {
      const i = station.waiters.indexOf(w);
      if (i >= 0) {
        station.waiters.splice(i, 1);
        reject(new Error(`${mode}: no ${what} within ${seconds} s`));
      }
    }, seconds * 1000);
  });
  await station.waitFor('HEARTBEAT', 20, (n) => n === 'HEARTBEAT');
  return station;
}

// A COMMAND_LONG MAV_CMD_USER_1 for system 1, as bytes: unsigned, or signed with `key`.
function command(station, { key = null, linkId = GCS_LINK, timestampMs = Date.now(), param1 = 0 } = {}) {
  const m = new common.CommandLong();
  m.targetSystem = 1;
  m.targetComponent = 1;
  m.command = MAV_CMD_USER_1;
  m.confirmation = 0;
  m._param1 = param1;
  const protocol = key
    ? new MavLinkProtocolV2(GCS_SYSID, GCS_COMPID, MavLinkProtocolV2.IFLAG_SIGNED)
    : new MavLinkProtocolV2(GCS_SYSID, GCS_COMPID);
  const buffer = protocol.serialize(m, station.seq++ & 0xff);
  return key ? protocol.sign(buffer, linkId, key, timestampMs) : buffer;
}

// Sends the bytes; true when fms answers them with a COMMAND_ACK within `ms`.
async function answered(station, bytes, ms = 1500) {
  const before = station.acks.length;
  station.send(bytes);
  await sleep(ms);
  return station.acks.length > before;
}

// Stops fms; returns what it counted, from the line it logs when it stops (docs/mavlink.md,
// "Signing").
async function stop(station) {
  fms.kill('SIGTERM');
  const { code, signal } = await station.exited;
  check(code === 0, `fms serve did not stop cleanly on SIGTERM (${code ?? signal})`);
  fms = null;
  socket.close();
  socket = null;
  const line = stderr.split('\n').find((l) => l.includes('fms serve: mavlink: '));
  const m = line &&
    /refused: unsigned (\d+), bad signature (\d+), replayed (\d+), signed with signing off (\d+)/.exec(line);
  check(m, `fms serve logged no counters line when it stopped:\n${stderr}`);
  return { unsigned: +m[1], bad: +m[2], replayed: +m[3], signedOff: +m[4] };
}

async function required(key) {
  const st = await start('require', key);
  // Every frame from fms is signed and verifies under the key; per stream, timestamps increase.
  await sleep(2500);
  check(st.frames.length >= 3, `only ${st.frames.length} frames in 2.5 s`);
  const last = new Map();
  for (const { name, packet } of st.frames) {
    check(packet.signature, `${name} from fms is not signed`);
    check(packet.header.incompatibilityFlags & MavLinkProtocolV2.IFLAG_SIGNED, `${name}: flag 0x01 not set`);
    check(packet.signature.matches(key), `${name}: node-mavlink does not verify its signature`);
    const stream = `${packet.header.sysid}/${packet.header.compid}/${packet.signature.linkId}`;
    const t = packet.signature.timestamp;
    check(!last.has(stream) || t > last.get(stream), `${name}: timestamp ${t} not after ${last.get(stream)}`);
    last.set(stream, t);
    check(Math.abs(t - nowTimestamp()) < 10 * 1000 * TEN_US_PER_MS,
          `${name}: timestamp ${t} is not within 10 s of the clock (${nowTimestamp()})`);
  }
  console.log(`signing_test: require: ${st.frames.length} frames from fms, all signed and verified by node-mavlink`);

  // A signed command is obeyed; the answer is signed too.
  const good = command(st, { key });
  check(await answered(st, good), 'a correctly signed command got no COMMAND_ACK');
  const ack = st.acks[st.acks.length - 1];
  check(ack.data.command === MAV_CMD_USER_1 && ack.data.targetSystem === GCS_SYSID, 'the COMMAND_ACK is not ours');
  check(ack.packet.signature && ack.packet.signature.matches(key), 'the COMMAND_ACK is not signed with the key');
  console.log(`signing_test: require: signed command answered (result ${ack.data.result}), the answer signed`);

  // Refused: unsigned, another key, an altered signature, the replay, a stale new stream.
  check(!(await answered(st, command(st))), 'an unsigned command was answered');
  const other = MavLinkPacketSignature.key('not the key');
  check(!(await answered(st, command(st, { key: other }))), 'a command signed with another key was answered');
  const altered = Buffer.from(command(st, { key }));
  altered[altered.length - 1] ^= 0x5a;
  check(!(await answered(st, altered)), 'a command with an altered signature was answered');
  check(!(await answered(st, good)), 'the replay of an obeyed command was answered');
  const stale = command(st, { key, linkId: GCS_LINK + 1, timestampMs: Date.now() - 3 * 60 * 1000 });
  check(!(await answered(st, stale)), 'a command signed three minutes ago was answered');
  // And a good one still goes through after them.
  check(await answered(st, command(st, { key })), 'a signed command after the refusals got no COMMAND_ACK');
  const counts = await stop(st);
  check(counts.unsigned === 1 && counts.bad === 2 && counts.replayed === 2,
        `fms counted ${JSON.stringify(counts)}, not unsigned 1, bad signature 2, replayed 2`);
  check(/refused COMMAND_LONG from system 255 component 190: unsigned while signing is required/.test(stderr),
        'fms did not log the unsigned command it refused');
  check(/bad signature/.test(stderr) && /replayed/.test(stderr) && /too old/.test(stderr),
        'fms did not log the badly signed, replayed and stale commands');
  console.log(`signing_test: require: refused and counted ${JSON.stringify(counts)}`);
}

async function signOnly(key) {
  const st = await start('sign', key);
  check(await answered(st, command(st)), 'sign: an unsigned command got no COMMAND_ACK');
  check(await answered(st, command(st, { key })), 'sign: a signed command got no COMMAND_ACK');
  check(!(await answered(st, command(st, { key: MavLinkPacketSignature.key('other') }))),
        'sign: a command signed with another key was answered');
  check(st.frames.every(({ packet }) => packet.signature && packet.signature.matches(key)),
        'sign: a frame from fms is not signed with the key');
  const counts = await stop(st);
  check(counts.unsigned === 0 && counts.bad === 1, `sign: fms counted ${JSON.stringify(counts)}`);
  console.log(`signing_test: sign: unsigned and signed commands answered, a foreign signature refused`);
}

async function off(key) {
  const st = await start('off', key);
  check(await answered(st, command(st)), 'off: an unsigned command got no COMMAND_ACK');
  check(!(await answered(st, command(st, { key }))), 'off: a signed command was answered');
  check(st.frames.every(({ packet }) => !packet.signature), 'off: fms sent a signed frame');
  const counts = await stop(st);
  check(counts.signedOff === 1, `off: fms counted ${JSON.stringify(counts)}, not one signed frame refused`);
  console.log('signing_test: off: unsigned frames both ways, a signed command refused');
}

// Over TCP (each connection its own parser, one signing state): signed both ways, unsigned refused.
async function overTcp(key) {
  const st = await start('require', key, 'tcp');
  await sleep(1500);
  check(st.frames.length > 0 && st.frames.every(({ packet }) => packet.signature && packet.signature.matches(key)),
        'tcp: a frame from fms is not signed with the key');
  check(await answered(st, command(st, { key })), 'tcp: a signed command got no COMMAND_ACK');
  check(!(await answered(st, command(st))), 'tcp: an unsigned command was answered');
  const counts = await stop(st);
  check(counts.unsigned === 1 && counts.bad === 0 && counts.replayed === 0,
        `tcp: fms counted ${JSON.stringify(counts)}, not unsigned 1`);
  console.log(`signing_test: tcp require: ${st.frames.length} signed frames, a signed command answered, an unsigned one refused`);
}

async function main() {
  // The first run writes the key file; a ground station's passphrase is the file's text.
  await stop(await start('require', null));
  const key = MavLinkPacketSignature.key(fs.readFileSync(keyFile, 'utf8').trim());
  await required(key);
  await signOnly(key);
  await off(key);
  await overTcp(key);
  finish(0, 'signing_test: passed');
}

main().catch((e) => finish(1, `signing_test: FAILED: ${e.message}`));
