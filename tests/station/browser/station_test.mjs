// CTest's station_browser (docs/station.md): the web station of `fms serve --http` in Debian's
// headless chromium. It starts the server itself with missions/demo.vcl, reads the log-in URL
// it prints and:
//   - checks the doors: a wrong token (403), no cookie (401), a foreign Origin (403) and no
//     cookie on the WebSocket (401) are refused, the page's own origin is upgraded (101);
//   - logs in, watches the demo fly to the landing on the map: the page's drawn positions
//     (window.station.state) against the host's own status, read over the authenticated link
//     (a second channel, lib.mjs LinkClient), and the vehicle's colour on the canvas there;
//   - takes command, pauses and resumes with the buttons (the host's status says so);
//   - sends dynamic VCL from the command box (completed with Tab from the hello's list);
//   - drops a mission file on the vehicle's panel and a broken one on its map marker;
//   - sees the lost-link failsafe in the event log: a link console takes command and its
//     connection is cut; the page takes command back and resumes;
//   - plays a short game (peg start) and sees the heat map change;
//   - saves a screenshot, BUILD/station-screenshot.png.
// If chromium cannot start the test fails. Everything it started is ended on every way out.
//
// node station_test.mjs FMS_BINARY MISSIONS_DIR BUILD_DIR
import fs from 'node:fs';
import path from 'node:path';
import {check, launchBrowser, LinkClient, openPage, request, run, sleep, startServe, tempDir,
        until, upgrade} from './lib.mjs';

const [fms, missions, buildDir] = process.argv.slice(2);
if (!fms || !missions || !buildDir) {
  console.log('usage: node station_test.mjs FMS_BINARY MISSIONS_DIR BUILD_DIR');
  process.exit(2);
}
const VEHICLE = 'demo';
const SCREENSHOT = path.join(buildDir, 'station-screenshot.png');

run(async () => {
  const dir = tempDir('fms-station-');
  const serve = await startServe(fms, ['--mission', path.join(missions, 'demo.vcl'),
                                       '--speed', '2'], dir);
  const link = await LinkClient.open(serve.linkPort, serve.key, 'telemetry');
  check(link.attach.ok === true, 'a telemetry console attaches over the link',
        JSON.stringify(link.attach));

  // ---- the doors ----------------------------------------------------------------------
  const wrong = await request(serve, '/?token=' + '0'.repeat(64));
  check(wrong.status === 403, 'a wrong token is refused with 403', wrong.status);
  const noCookie = await request(serve, '/');
  check(noCookie.status === 401, 'the page without a session cookie is refused with 401',
        noCookie.status);
  const noCookieJs = await request(serve, '/station.js');
  check(noCookieJs.status === 401, 'station.js without a session cookie is refused with 401',
        noCookieJs.status);
  const login = await request(serve, '/?token=' + serve.token);
  const setCookie = String(login.headers['set-cookie'] || '');
  check(login.status === 303 && /fms_session=[0-9a-f]+/.test(setCookie) &&
        /HttpOnly/i.test(setCookie) && /SameSite=Strict/i.test(setCookie),
        'the right token logs in: 303 and an HttpOnly, SameSite=Strict session cookie',
        login.status + ' ' + setCookie);
  const cookie = (/fms_session=[0-9a-f]+/.exec(setCookie) || [''])[0];
  const foreign = await upgrade(serve, {Cookie: cookie, Origin: 'http://evil.example'});
  check(foreign.status === 403, 'the WebSocket from a foreign Origin is refused with 403',
        foreign.status);
  const noOrigin = await upgrade(serve, {Cookie: cookie});
  check(noOrigin.status === 403, 'the WebSocket without an Origin is refused with 403',
        noOrigin.status);
  const wsNoCookie = await upgrade(serve, {Origin: serve.origin});
  check(wsNoCookie.status === 401, 'the WebSocket without a session cookie is refused with 401',
        wsNoCookie.status);
  const wsBadCookie = await upgrade(serve, {Origin: serve.origin,
                                            Cookie: 'fms_session=' + '0'.repeat(32)});
  check(wsBadCookie.status === 401, 'the WebSocket with an unknown session is refused with 401',
        wsBadCookie.status);
  const wsGood = await upgrade(serve, {Cookie: cookie, Origin: serve.origin});
  check(wsGood.status === 101, 'the WebSocket with the cookie from the page\'s own origin is ' +
        'upgraded (101)', wsGood.status);

  // ---- the page -----------------------------------------------------------------------
  const browser = await launchBrowser();
  check(true, 'chromium started headless (' + await browser.version() + ')');
  const page = await openPage(browser);
  const landed = await page.goto(serve.url, {waitUntil: 'load'});
  check(landed.ok() && new URL(page.url()).pathname === '/' &&
        !new URL(page.url()).search, 'the log-in URL lands on the page at / (no token left in it)',
        page.url());
  const st = (fn, ...args) => page.evaluate(fn, ...args);
  await until('the page connects and shows the vehicle', () => st((v) => {
    const s = window.station && window.station.state;
    return s && s.connected && s.hello && s.vehicles[v] && s.vehicles[v].drawn;
  }, VEHICLE));
  const hello = await st(() => window.station.state.hello);
  check(hello.you_command === false, 'a new session is a viewer', JSON.stringify(hello.you_command));
  check(Array.isArray(hello.commands) && hello.commands.some((c) => c.name === 'insert'),
        'the hello carries the command table');
  check(await page.$('#panel-' + VEHICLE) !== null, 'the vehicle has its panel #panel-' + VEHICLE);

  // The drawn position against the host's, and the vehicle's colour on the canvas there.
  let worst = 0, compared = 0, pixelMisses = 0;
  const compare = async () => {
    const d = await st((v) => {
      const x = window.station.state.vehicles[v];
      if (!x || !x.drawn) return null;
      const c = document.getElementById('map');
      const r = window.devicePixelRatio || 1;
      const px = c.getContext('2d').getImageData(Math.round(x.drawn.x * r),
                                                 Math.round(x.drawn.y * r), 1, 1).data;
      return {drawn: x.drawn, color: x.color, px: Array.from(px)};
    }, VEHICLE);
    if (!d) return;
    const host = link.positionAt(VEHICLE, d.drawn.t);
    if (!host) return;
    const err = Math.hypot(host[0] - d.drawn.north, host[1] - d.drawn.east,
                           host[2] - d.drawn.down);
    worst = Math.max(worst, err);
    compared++;
    const want = [1, 3, 5].map((i) => parseInt(d.color.slice(i, i + 2), 16));
    if (want.some((w, i) => Math.abs(w - d.px[i]) > 40)) pixelMisses++;
  };
  const watcher = setInterval(() => { compare().catch(() => {}); }, 400);

  const status = (v) => st((name) => {
    const x = window.station.state.vehicles[name];
    return x && x.status;
  }, v);
  const lastReply = () => st(() => {
    const s = window.station.state;
    const id = s.sent.length ? s.sent[s.sent.length - 1].id : null;
    return id === null ? null : s.replies[id] || null;
  });
  const logHas = (cls, re) => st((c, src) => Array.from(document.querySelectorAll('#log li.' + c))
    .some((li) => new RegExp(src).test(li.textContent)), cls, re.source);

  // ---- command authority and the buttons ----------------------------------------------
  check(await st(() => document.getElementById('btn-pause').disabled),
        'a viewer\'s pause button is disabled');
  await page.click('#btn-take');
  await until('the page commands after take', () => st(() => window.station.state.you_command));
  check(await logHas('authority', /took command authority|took/),
        'the authority change stands out in the log');
  await until('the demo flying its mission', async () => (await status(VEHICLE)).state ===
              'running', 30000);
  await page.click('#btn-pause');
  await until('the page shows the vehicle paused', async () =>
    (await status(VEHICLE)).state === 'paused', 10000);
  await until('the host says paused too (over the link)', () =>
    link.latest(VEHICLE) && link.latest(VEHICLE).state === 'paused', 5000);
  await sleep(1500);
  const held = link.latest(VEHICLE);
  const heldSpeed = Math.hypot(...held.velocity);
  check(heldSpeed < 1.0, 'paused, the vehicle holds (speed ' + heldSpeed.toFixed(2) + ' m/s)');
  await page.click('#btn-resume');
  await until('the vehicle resumed', async () => (await status(VEHICLE)).state === 'running',
              10000);
  check(link.latest(VEHICLE).state === 'running', 'the host says running after resume');

  // ---- dynamic VCL from the command box, completed from the hello's words ------------
  const queuedBefore = (await status(VEHICLE)).queued;
  await page.click('#command-input');
  await page.type('#command-input', 'inse');
  await page.keyboard.press('Tab');
  const completed = await st(() => document.getElementById('command-input').value);
  check(completed === 'insert ', 'Tab completes "inse" to "insert "', JSON.stringify(completed));
  await page.type('#command-input', 'Fly');
  await page.keyboard.press('Tab');
  const completedVcl = await st(() => document.getElementById('command-input').value);
  check(completedVcl === 'insert FlyTo ', 'Tab completes a VCL keyword after insert',
        JSON.stringify(completedVcl));
  await page.type('#command-input', '(8, 8, -10) abs vel 3 mps');
  await page.keyboard.press('Enter');
  const inserted = await until('the reply to insert', lastReply, 10000);
  check(inserted.ok === true && /inserted/.test(inserted.text),
        'dynamic VCL from the command box is flown next', JSON.stringify(inserted.text));
  const queuedAfter = (await status(VEHICLE)).queued;
  check(queuedAfter === queuedBefore + 1 || (await status(VEHICLE)).command === 'FlyTo',
        'the host queued it (queued ' + queuedBefore + ' -> ' + queuedAfter + ')');
  check(await st(() => document.getElementById('reply').textContent.includes('inserted')),
        'the reply is shown under the command box');
  await page.type('#command-input', 'vcl FlyTo (1, 1) abs');
  await page.keyboard.press('Enter');
  const bad = await until('the reply to a bad vcl line', async () => {
    const r = await lastReply();
    return r && r.id !== inserted.id ? r : null;
  }, 10000);
  check(bad.ok === false && /<vcl>:1:/.test(bad.text || bad.error),
        'VCL that does not compile is refused with its diagnostic', JSON.stringify(bad));

  // ---- a file dropped on the panel, and one on the map marker ------------------------
  const drop = (selector, name, text, onMarker) => st((sel, n, body, marker, v) => {
    const el = document.querySelector(sel);
    const dt = new DataTransfer();
    dt.items.add(new File([body], n, {type: 'text/plain'}));
    const r = el.getBoundingClientRect();
    let x = r.left + 10, y = r.top + 10;
    if (marker) {
      const d = window.station.state.vehicles[v].drawn;
      x = r.left + d.x;
      y = r.top + d.y;
    }
    for (const type of ['dragover', 'drop']) {
      el.dispatchEvent(new DragEvent(type, {dataTransfer: dt, bubbles: true, cancelable: true,
                                            clientX: x, clientY: y}));
    }
  }, selector, name, text, !!onMarker, VEHICLE);
  const replyAfter = (id) => until('a reply after ' + id, async () => {
    const r = await lastReply();
    return r && r.id !== id ? r : null;
  }, 10000);
  await drop('#panel-' + VEHICLE, 'hop.vcl', 'TakeoffTo (0, 0, -3) abs\nLand\n');
  const loaded = await replyAfter(bad.id);
  check(loaded.ok === true && /loaded hop\.vcl/.test(loaded.text),
        'a .vcl dropped on the panel is loaded through the loader', JSON.stringify(loaded.text));
  await drop('#map', 'broken.vcl', 'TakeoffTo (0, 0) abs\n', true);
  const broken = await replyAfter(loaded.id);
  check(broken.ok === false && /broken\.vcl:1:/.test(broken.text || broken.error),
        'a broken .vcl dropped on the map marker is refused by the loader',
        JSON.stringify(broken.text || broken.error));

  // ---- the lost-link failsafe ---------------------------------------------------------
  const console2 = await LinkClient.open(serve.linkPort, serve.key, 'command');
  check(console2.attach.commander === false, 'a link console asking for command while the ' +
        'page commands is told who does', JSON.stringify(console2.attach));
  const took = await console2.request({op: 'take'});
  check(took.ok && took.commander === true, 'the link console takes command', JSON.stringify(took));
  await until('the page is a viewer again', async () => !(await st(() =>
    window.station.state.you_command)), 5000);
  console2.drop();  // the commanding console's connection is cut
  await until('the failsafe in the event log', () => logHas('failsafe', /lost_link/), 10000);
  check(true, 'the lost-link failsafe stands out in the event log');
  await until('the panel shows the failsafe', () => st((v) =>
    document.getElementById('panel-' + v).classList.contains('failsafe'), VEHICLE), 5000);
  check((await status(VEHICLE)).failsafe === 'lost_link', 'the vehicle is in lost_link');
  await page.click('#btn-take');
  await until('the page commands again', () => st(() => window.station.state.you_command), 5000);
  await until('the failsafe called off in the log', () => logHas('failsafe', /called off/), 5000);
  check(true, 'taking command calls the failsafe off');
  await page.click('#btn-resume');
  await until('the vehicle flies on', async () => (await status(VEHICLE)).state === 'running',
              10000);

  // ---- to the landing ---------------------------------------------------------------
  await until('the demo lands', async () => {
    const s = await status(VEHICLE);
    return s.state === 'idle' && s.altitude_m < 0.3;
  }, 150000, 250);
  await until('the mission end in the log', () => logHas('mission-end', /mission complete/), 5000);
  check(true, 'the mission end stands out in the event log');
  await sleep(500);
  await compare();
  clearInterval(watcher);
  const end = link.latest(VEHICLE);
  const drawnEnd = await st((v) => window.station.state.vehicles[v].drawn, VEHICLE);
  const endErr = Math.hypot(end.position[0] - drawnEnd.north, end.position[1] - drawnEnd.east);
  check(endErr < 0.2, 'landed, the page draws the vehicle where the host has it (' +
        endErr.toFixed(3) + ' m)');
  check(compared >= 20 && worst < 0.5, 'in flight, the drawn positions follow the host\'s ' +
        '(worst ' + worst.toFixed(3) + ' m over ' + compared + ' samples)');
  check(pixelMisses <= compared / 10, 'the vehicle\'s colour is on the canvas where it is drawn (' +
        pixelMisses + ' misses of ' + compared + ')');
  const trail = await st((v) => window.station.state.vehicles[v].trail.len, VEHICLE);
  check(trail > 50, 'the trail holds the path flown (' + trail + ' points)');

  // ---- a short game -------------------------------------------------------------------
  await page.click('#command-input');
  await page.type('#command-input', 'peg start --grid 10 --cell 4 --view 1 --capture 1 ' +
                   '--max-steps 6 --seed 6');
  await page.keyboard.press('Enter');
  const started = await replyAfter(broken.id);
  check(started.ok === true, 'peg start from the command box', JSON.stringify(started));
  const signatures = new Set();
  await until('the heat map changes during the game', async () => {
    const g = await st(() => window.station.state.game);
    if (g && g.map_signature !== null) signatures.add(g.map_signature);
    return signatures.size >= 3;
  }, 120000, 200);
  const game = await st(() => window.station.state.game);
  check(game.grid === 10 && game.map && Math.abs(game.map_sum - 1) < 1e-6,
        'the heat map is the evader map (' + game.grid + 'x' + game.grid + ', sums to ' +
        game.map_sum + ')');
  check(signatures.size >= 3, 'the heat map changed with the readings (' + signatures.size +
        ' maps)');
  check(game.draws > 0 && !(await st(() => document.getElementById('game').hidden)),
        'the game is drawn and its box shown');
  const over = await until('the game over', async () => {
    const g = await st(() => window.station.state.game);
    return g && !['taking off', 'playing'].includes(g.result) ? g : null;
  }, 120000, 250);
  check(['captured', 'capped'].includes(over.result), 'the game is played to its end (' +
        over.result + ' at step ' + over.step + ')');
  await sleep(300);
  fs.mkdirSync(buildDir, {recursive: true});
  await page.screenshot({path: SCREENSHOT});
  check(fs.statSync(SCREENSHOT).size > 10000, 'screenshot saved: ' + SCREENSHOT);
  const g = await st(() => window.station.state.game);
  if (g && ['taking off', 'playing'].includes(g.result)) {
    await page.type('#command-input', 'peg stop');
    await page.keyboard.press('Enter');
  }
  check(page.errors.length === 0, 'no error on the page\'s console', page.errors.join('\n'));
});
