// CTest's station_frame_time (issue 28, "Speed"): with 8 vehicles flying and the status at
// 10 Hz, the page's frame time at the 95th percentile must be under 16 ms.
//
// `fms serve --http` flies eight missions written here (each a few laps of a 15 m box, 40 m
// apart); chromium opens the page; once every vehicle is in the air the page's own
// "station-frame" entries are read from the browser's performance timeline (a
// PerformanceObserver: each entry is the work of one drawn frame: map, trails, panels, plots)
// for MEASURE_S seconds. Printed besides: the frames and statuses a second, the main thread's
// busy time per frame from the DevTools protocol (Performance.getMetrics' TaskDuration: script,
// style, layout, paint together) and the long animation frames (over 50 ms) the browser saw.
//
// node frame_time.mjs FMS_BINARY [MEASURE_S]
import fs from 'node:fs';
import path from 'node:path';
import {check, launchBrowser, openPage, run, sleep, startServe, tempDir, until} from './lib.mjs';

const [fms, measureArg] = process.argv.slice(2);
if (!fms) {
  console.log('usage: node frame_time.mjs FMS_BINARY [MEASURE_S]');
  process.exit(2);
}
const MEASURE_S = Number(measureArg || 20);
const VEHICLES = 8;
const LIMIT_MS = 16;

function mission(n0, e0) {
  const corner = (dn, de, how = 'passby') =>
    `FlyTo (${n0 + dn}, ${e0 + de}, -10) abs vel 4 mps ${how}\n`;
  let text = `# frame_time.mjs: laps of a 15 m box from (${n0}, ${e0})\n`;
  text += `TakeoffTo (${n0}, ${e0}, -10) abs\n`;
  for (let lap = 0; lap < 6; lap++) {
    text += corner(15, 0) + corner(15, 15) + corner(0, 15) +
            corner(0, 0, lap === 5 ? 'stopover' : 'passby');
  }
  return text + 'Land\n';
}

function percentile(sorted, p) {
  if (!sorted.length) return NaN;
  return sorted[Math.min(sorted.length - 1, Math.ceil(p / 100 * sorted.length) - 1)];
}

run(async () => {
  const dir = tempDir('fms-station-frames-');
  const args = [];
  for (let i = 0; i < VEHICLES; i++) {
    const file = path.join(dir, 'v' + (i + 1) + '.vcl');
    fs.writeFileSync(file, mission(40 * (i % 4), 40 * Math.floor(i / 4)));
    args.push('--mission', file);
  }
  const serve = await startServe(fms, args, dir);
  const browser = await launchBrowser({width: 1400, height: 860});
  const page = await openPage(browser);
  await page.goto(serve.url, {waitUntil: 'load'});
  const st = (fn, ...a) => page.evaluate(fn, ...a);
  await until(VEHICLES + ' vehicles in the air on the page', () => st((n) => {
    const s = window.station && window.station.state;
    if (!s || s.order.length !== n) return false;
    return s.order.every((v) => s.vehicles[v].status && s.vehicles[v].status.altitude_m > 3);
  }, VEHICLES), 120000, 250);
  await sleep(1000);

  const cdp = await page.createCDPSession();
  await cdp.send('Performance.enable');
  const metrics = async () => Object.fromEntries(
    (await cdp.send('Performance.getMetrics')).metrics.map((m) => [m.name, m.value]));
  const before = await metrics();
  const result = await st((seconds) => new Promise((resolve) => {
    const frames = [];
    const long = [];
    const s = window.station.state;
    const statuses0 = s.status_count;
    let rafs = 0;
    const count = () => { rafs++; if (!done) requestAnimationFrame(count); };
    let done = false;
    requestAnimationFrame(count);
    const obs = new PerformanceObserver((list) => {
      for (const e of list.getEntries()) if (e.name === 'station-frame') frames.push(e.duration);
    });
    obs.observe({type: 'measure'});
    let loaf = null;
    try {
      loaf = new PerformanceObserver((list) => {
        for (const e of list.getEntries()) long.push(e.duration);
      });
      loaf.observe({type: 'long-animation-frame'});
    } catch (e) {
      loaf = null;
    }
    setTimeout(() => {
      done = true;
      obs.disconnect();
      if (loaf) loaf.disconnect();
      const moving = s.order.filter((v) => {
        const st = s.vehicles[v].status;
        return st && Math.hypot(...st.velocity) > 0.5;
      }).length;
      resolve({frames, long, rafs, statuses: s.status_count - statuses0, moving,
               loafSupported: loaf !== null, vehicles: s.order.length});
    }, seconds * 1000);
  }), MEASURE_S);
  const after = await metrics();

  const sorted = result.frames.slice().sort((a, b) => a - b);
  const p50 = percentile(sorted, 50), p95 = percentile(sorted, 95), max = sorted[sorted.length - 1];
  const taskMsPerFrame = (after.TaskDuration - before.TaskDuration) * 1000 /
                         Math.max(1, result.rafs);
  console.log(`frame time (station-frame, performance timeline) over ${MEASURE_S} s: ` +
              `${result.frames.length} drawn frames, p50 ${p50.toFixed(2)} ms, ` +
              `p95 ${p95.toFixed(2)} ms, max ${max.toFixed(2)} ms`);
  console.log(`  ${(result.rafs / MEASURE_S).toFixed(1)} animation frames/s, ` +
              `${(result.statuses / MEASURE_S).toFixed(1)} statuses/s, ${result.vehicles} ` +
              `vehicles (${result.moving} moving at the end)`);
  console.log(`  main thread busy ${taskMsPerFrame.toFixed(2)} ms per animation frame ` +
              `(DevTools TaskDuration: script, style, layout, paint); long animation frames ` +
              `(> 50 ms): ${result.loafSupported ? result.long.length : 'not supported'}`);
  check(result.vehicles === VEHICLES, VEHICLES + ' vehicles on the page', result.vehicles);
  check(result.statuses / MEASURE_S >= 8, 'the status arrives at 10 Hz (' +
        (result.statuses / MEASURE_S).toFixed(1) + '/s)');
  check(result.frames.length >= MEASURE_S * 10, 'frames were drawn (' + result.frames.length + ')');
  check(p95 < LIMIT_MS, `frame time p95 ${p95.toFixed(2)} ms < ${LIMIT_MS} ms`);
  check(page.errors.length === 0, 'no error on the page\'s console', page.errors.join('\n'));
});
