// fms serve --mavlink driven by node-mavlink, a MAVLink 2 implementation written elsewhere
// (npm; its message classes and CRC_EXTRA tables are generated from the MAVLink project's XML by
// its own authors). This script is the ground station: it listens on UDP, starts
// `fms serve --mavlink udp:127.0.0.1:PORT` with one vehicle on the ground, and checks what
// QGroundControl would rely on: the HEARTBEAT (helicopter, system 1, autopilot component), an
// unsupported command answered UNSUPPORTED, a mission item the loader refuses answered with its
// MAV_MISSION_RESULT and a STATUSTEXT naming the item, a mission uploaded through the mission
// protocol (one item request left unanswered, so the vehicle must ask again), downloaded back
// and compared, started with MISSION_START and flown to its landing at the uploaded latitude and
// longitude (MISSION_CURRENT and MISSION_ITEM_REACHED on the way), then a second mission whose
// flight NAV_LAND ends where the vehicle is. Then `fms serve --mavlink tcp:127.0.0.1:0` flying
// MISSION: the printed port, a HEARTBEAT, climbing positions and a mission count over TCP.
//
// node tests/mavlink/peer_test.mjs FMS_BINARY MISSION.vcl
// Exit status 0: every check passed; 1: one failed (it says which); 2: usage.
import { spawn } from 'node:child_process';
import dgram from 'node:dgram';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, minimal, common,
} from 'node-mavlink';

const [fmsBinary, mission] = process.argv.slice(2);
if (!fmsBinary || !mission) {
  console.error('usage: node peer_test.mjs FMS_BINARY MISSION.vcl');
  process.exit(2);
}

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const GCS_SYSID = 255, GCS_COMPID = 190;
const MAV_CMD_NAV_WAYPOINT = 16, MAV_CMD_NAV_LAND = 21, MAV_CMD_NAV_TAKEOFF = 22;
const MAV_CMD_DO_SET_MODE = 176, MAV_CMD_MISSION_START = 300;
const MAV_FRAME_LOCAL_NED = 1, MAV_FRAME_GLOBAL_RELATIVE_ALT = 3;
const MAV_RESULT_ACCEPTED = 0, MAV_RESULT_UNSUPPORTED = 3;
const MAV_MISSION_ACCEPTED = 0, MAV_MISSION_UNSUPPORTED_FRAME = 2;
const MAV_LANDED_STATE_ON_GROUND = 1, MAV_LANDED_STATE_IN_AIR = 2, MAV_LANDED_STATE_LANDING = 4;
const MISSION_STATE_ACTIVE = 3;

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fms-mavlink-'));
const children = [];
let socket = null, tcp = null;
let seq = 0;
const protocol = new MavLinkProtocolV2(GCS_SYSID, GCS_COMPID);
const waiters = [];
const seen = { heartbeats: 0, positions: [], texts: [], reached: [], current: [] };
let splitter = null;
let send = null;  // sends one serialized frame to the vehicle

function finish(code, message) {
  if (message) (code === 0 ? console.log : console.error)(message);
  for (const c of children) {
    c.stopping = true;
    c.kill('SIGTERM');
  }
  if (socket) socket.close();
  if (tcp) tcp.destroy();
  fs.rmSync(dir, { recursive: true, force: true });
  process.exit(code);
}
process.on('uncaughtException', (e) => finish(1, `peer_test: ${e.stack || e}`));

// Resolves with the first message for which test(name, data, packet) is true, or rejects after
// `seconds` naming what was awaited.
function waitFor(what, seconds, test) {
  return new Promise((resolve, reject) => {
    const w = { test, resolve };
    waiters.push(w);
    setTimeout(() => {
      const i = waiters.indexOf(w);
      if (i >= 0) {
        waiters.splice(i, 1);
        reject(new Error(`no ${what} within ${seconds} s; texts: ${JSON.stringify(seen.texts)}`));
      }
    }, seconds * 1000);
  });
}

function reader() {
  const s = new MavLinkPacketSplitter();
  s.pipe(new MavLinkPacketParser()).on('data', (packet) => {
    const clazz = REGISTRY[packet.header.msgid];
    if (!clazz) return;
    const data = packet.protocol.data(packet.payload, clazz);
    const name = clazz.MSG_NAME;
    if (name === 'HEARTBEAT') seen.heartbeats++;
    if (name === 'GLOBAL_POSITION_INT') seen.positions.push(data);
    if (name === 'STATUSTEXT') {
      // The chunks of a long text (one id, chunk_seq 1, 2, ...) are joined.
      if (data.id && data.chunkSeq > 0 && seen.texts.length) seen.texts[seen.texts.length - 1] += data.text;
      else seen.texts.push(data.text);
    }
    if (name === 'MISSION_ITEM_REACHED') seen.reached.push(data.seq);
    if (name === 'MISSION_CURRENT') seen.current.push(data);
    for (const w of [...waiters]) {
      if (w.test(name, data, packet)) {
        waiters.splice(waiters.indexOf(w), 1);
        w.resolve({ data, packet });
      }
    }
  });
  return s;
}

function sendMessage(m) {
  send(protocol.serialize(m, seq++ & 0xff));
}

// A ground station says it is there once a second (a commander that falls silent for 3 s is
// lost, and the lost-link failsafe follows).
function heartbeats() {
  return setInterval(() => {
    if (!send) return;
    const m = new minimal.Heartbeat();
    m.type = 6;  // MAV_TYPE_GCS
    m.autopilot = 8;  // MAV_AUTOPILOT_INVALID
    m.baseMode = 0;
    m.customMode = 0;
    m.systemStatus = 4;
    m.mavlinkVersion = 3;
    try { sendMessage(m); } catch { /* not connected yet */ }
  }, 1000);
}

function address(m) {
  m.targetSystem = 1;
  m.targetComponent = 1;
  return m;
}

function sendCommandLong(command, params = []) {
  const m = address(new common.CommandLong());
  m.command = command;
  m.confirmation = 0;
  [m._param1, m._param2, m._param3, m._param4, m._param5, m._param6, m._param7] =
    [0, 1, 2, 3, 4, 5, 6].map((k) => params[k] ?? 0);
  sendMessage(m);
}

async function command(name, id, params = []) {
  sendCommandLong(id, params);
  const { data } = await waitFor(`COMMAND_ACK for ${name}`, 10,
    (n, d) => n === 'COMMAND_ACK' && d.command === id);
  if (data.targetSystem !== GCS_SYSID)
    throw new Error(`the COMMAND_ACK targets system ${data.targetSystem}, not ${GCS_SYSID}`);
  return data;
}

function item(cmd, lat, lon, alt, frame = MAV_FRAME_GLOBAL_RELATIVE_ALT) {
  return { command: cmd, frame, lat, lon, alt };
}

// The mission protocol's upload as a ground station drives it: MISSION_COUNT, then each
// MISSION_ITEM_INT as it is requested; `skip` names an item whose first request goes
// unanswered (the vehicle must request it again after its time-out). Resolves with the ACK.
async function upload(items, skip = -1) {
  const count = address(new common.MissionCount());
  count.count = items.length;
  count.missionType = 0;
  const requests = [];
  const ack = waitFor('MISSION_ACK for the upload', 20, (n) => n === 'MISSION_ACK');
  const answer = (n, d) => {
    if (n !== 'MISSION_REQUEST_INT') return false;
    requests.push(d.seq);
    if (d.seq === skip && requests.filter((s) => s === skip).length === 1) return false;
    const it = items[d.seq];
    const m = address(new common.MissionItemInt());
    m.seq = d.seq;
    m.frame = it.frame;
    m.command = it.command;
    m.current = 0;
    m.autocontinue = 1;
    m.param1 = 0; m.param2 = 0; m.param3 = 0; m.param4 = 0;
    m.x = Math.round(it.lat * 1e7);
    m.y = Math.round(it.lon * 1e7);
    m.z = it.alt;
    m.missionType = 0;
    sendMessage(m);
    return false;
  };
  const listener = { test: answer, resolve: () => {} };
  waiters.push(listener);
  sendMessage(count);
  try {
    const { data } = await ack;
    return { ack: data, requests };
  } finally {
    waiters.splice(waiters.indexOf(listener), 1);
  }
}

async function download() {
  sendMessage(address(new common.MissionRequestList()));
  const { data: c } = await waitFor('MISSION_COUNT', 10, (n) => n === 'MISSION_COUNT');
  const out = [];
  for (let k = 0; k < c.count; k++) {
    const r = address(new common.MissionRequestInt());
    r.seq = k;
    r.missionType = 0;
    sendMessage(r);
    const { data } = await waitFor(`MISSION_ITEM_INT ${k}`, 10,
      (n, d) => n === 'MISSION_ITEM_INT' && d.seq === k);
    out.push(data);
  }
  const done = address(new common.MissionAck());
  done.type = MAV_MISSION_ACCEPTED;
  sendMessage(done);
  return out;
}

function metres(a, b) {  // between two {lat, lon} (degrees)
  const dn = (b.lat - a.lat) * 111200;
  const de = (b.lon - a.lon) * 111200 * Math.cos(a.lat * Math.PI / 180);
  return Math.hypot(dn, de);
}

startFms.count = 0;
function startFms(args) {
  const key = path.join(dir, `fms${++startFms.count}.key`);
  const child = spawn(fmsBinary, ['serve', '--new-key', '--key', key, ...args],
                      { stdio: ['ignore', 'pipe', 'inherit'] });
  children.push(child);
  child.on('exit', (code, signal) => {
    if (!child.stopping) finish(1, `peer_test: fms serve exited early (${code ?? signal})`);
  });
  let out = '';
  child.stdout.on('data', (b) => { out += b; process.stdout.write(b); });
  child.printed = (re, seconds) => new Promise((resolve, reject) => {
    const t0 = Date.now();
    const poll = () => {
      const m = out.match(re);
      if (m) return resolve(m);
      if (Date.now() - t0 > seconds * 1000) return reject(new Error(`fms serve printed no ${re}`));
      setTimeout(poll, 50);
    };
    poll();
  });
  return child;
}

async function udpFlights() {
  socket = dgram.createSocket('udp4');
  splitter = reader();
  let vehicle = null;  // where the vehicle's frames come from: {address, port}
  socket.on('message', (msg, rinfo) => {
    vehicle = { address: rinfo.address, port: rinfo.port };
    splitter.write(msg);
  });
  send = (buffer) => { if (vehicle) socket.send(buffer, vehicle.port, vehicle.address); };
  await new Promise((resolve) => socket.bind(0, '127.0.0.1', resolve));
  const port = socket.address().port;
  startFms(['--speed', '4', '--mavlink', `udp:127.0.0.1:${port}`]);

  // 1. A helicopter, system 1, component autopilot.
  const { data: hb, packet } = await waitFor('HEARTBEAT', 20, (n) => n === 'HEARTBEAT');
  if (hb.type !== 4) throw new Error(`HEARTBEAT type ${hb.type}, not 4 (MAV_TYPE_HELICOPTER)`);
  if (packet.header.sysid !== 1 || packet.header.compid !== 1)
    throw new Error(`HEARTBEAT from ${packet.header.sysid}/${packet.header.compid}, not 1/1`);
  if (packet.header.magic !== 0xfd) throw new Error('the HEARTBEAT is not a MAVLink 2 frame');
  console.log(`peer_test: HEARTBEAT type ${hb.type} from system ${packet.header.sysid}`);

  // 2. An unsupported command is answered, not ignored.
  const unsupported = await command('DO_SET_MODE', MAV_CMD_DO_SET_MODE, [1, 0]);
  if (unsupported.result !== MAV_RESULT_UNSUPPORTED)
    throw new Error(`DO_SET_MODE answered ${unsupported.result}, not 3 (UNSUPPORTED)`);

  // Where the vehicle stands (home, on the ground).
  const { data: p0 } = await waitFor('GLOBAL_POSITION_INT', 10, (n) => n === 'GLOBAL_POSITION_INT');
  const home = { lat: p0.lat * 1e-7, lon: p0.lon * 1e-7 };
  const north = (m) => m / 111200;
  const east = (m) => m / (111200 * Math.cos(home.lat * Math.PI / 180));

  // 3. An item the loader refuses: its result, and a STATUSTEXT naming item 1 and why.
  const texts = seen.texts.length;
  const bad = await upload([item(MAV_CMD_NAV_TAKEOFF, home.lat, home.lon, 10),
                            item(MAV_CMD_NAV_WAYPOINT, 30, 20, -10, MAV_FRAME_LOCAL_NED)]);
  if (bad.ack.type !== MAV_MISSION_UNSUPPORTED_FRAME)
    throw new Error(`a LOCAL_NED item answered ${bad.ack.type}, not 2 (UNSUPPORTED_FRAME)`);
  await waitFor('the refusal STATUSTEXT', 5, () => seen.texts.slice(texts).some((t) => /item 1/.test(t)));
  console.log(`peer_test: refused upload: ${seen.texts.slice(texts).join(' | ')}`);

  // 4. The mission, uploaded; item 1's first request goes unanswered.
  const landAt = { lat: home.lat + north(30), lon: home.lon + east(20) };
  const items = [item(MAV_CMD_NAV_TAKEOFF, home.lat, home.lon, 10),
                 item(MAV_CMD_NAV_WAYPOINT, landAt.lat, landAt.lon, 10),
                 item(MAV_CMD_NAV_LAND, landAt.lat, landAt.lon, 0)];
  const t0 = Date.now();
  const up = await upload(items, 1);
  if (up.ack.type !== MAV_MISSION_ACCEPTED)
    throw new Error(`the upload answered ${up.ack.type}, not 0 (ACCEPTED); texts: ${seen.texts}`);
  if (JSON.stringify(up.requests) !== JSON.stringify([0, 1, 1, 2]))
    throw new Error(`items requested ${up.requests}, not 0,1,1,2 (item 1 again after its time-out)`);
  console.log(`peer_test: uploaded ${items.length} items in ${Date.now() - t0} ms, requests ${up.requests}`);

  // 5. Downloaded back: the same commands at the same places (the export may add a
  // DO_CHANGE_SPEED for the cruise speed).
  const down = (await download()).filter((d) => d.command !== 178);
  if (down.length !== items.length)
    throw new Error(`downloaded ${down.length} flight items, uploaded ${items.length}`);
  down.forEach((d, k) => {
    const want = items[k];
    if (d.command !== want.command) throw new Error(`item ${k}: command ${d.command}, not ${want.command}`);
    const off = metres(want, { lat: d.x * 1e-7, lon: d.y * 1e-7 });
    if (off > 0.05 || Math.abs(d.z - want.alt) > 0.01)
      throw new Error(`item ${k}: downloaded ${off.toFixed(3)} m and ${d.z - want.alt} m off`);
  });
  console.log(`peer_test: downloaded and compared ${down.length} items`);

  // 6. MISSION_START flies it: up, item by item, down at the landing place.
  const start = await command('MISSION_START', MAV_CMD_MISSION_START);
  if (start.result !== MAV_RESULT_ACCEPTED)
    throw new Error(`MISSION_START answered ${start.result}; texts: ${seen.texts}`);
  await waitFor('MISSION_CURRENT active', 10,
    (n, d) => n === 'MISSION_CURRENT' && d.missionState === MISSION_STATE_ACTIVE && d.total === 3);
  await waitFor('a climb above 5 m', 60, (n, d) => n === 'GLOBAL_POSITION_INT' && d.relativeAlt > 5000);
  await waitFor('EXTENDED_SYS_STATE in the air', 20,
    (n, d) => n === 'EXTENDED_SYS_STATE' && d.landedState === MAV_LANDED_STATE_IN_AIR);
  await waitFor('EXTENDED_SYS_STATE on the ground', 120,
    (n, d) => n === 'EXTENDED_SYS_STATE' && d.landedState === MAV_LANDED_STATE_ON_GROUND);
  const { data: landed } = await waitFor('GLOBAL_POSITION_INT on the ground', 5,
    (n) => n === 'GLOBAL_POSITION_INT');
  const miss = metres(landAt, { lat: landed.lat * 1e-7, lon: landed.lon * 1e-7 });
  if (landed.relativeAlt > 300) throw new Error(`on the ground at ${landed.relativeAlt} mm`);
  if (miss > 2) throw new Error(`landed ${miss.toFixed(2)} m from the uploaded landing place`);
  await waitFor('MISSION_ITEM_REACHED 2', 10, () => seen.reached.includes(2));
  if (JSON.stringify([...new Set(seen.reached)]) !== '[0,1,2]')
    throw new Error(`items reached ${seen.reached}, not 0, 1, 2`);
  console.log(`peer_test: landed ${miss.toFixed(2)} m from the uploaded landing place; ` +
              `reached ${seen.reached}`);

  // 7. A second mission from where it stands; NAV_LAND mid-flight lands it where it is.
  const from = { lat: landed.lat * 1e-7, lon: landed.lon * 1e-7 };
  const second = await upload([item(MAV_CMD_NAV_TAKEOFF, 0, 0, 8),  // "here"
                               item(MAV_CMD_NAV_WAYPOINT, from.lat + north(60), from.lon, 8),
                               item(MAV_CMD_NAV_LAND, from.lat + north(60), from.lon, 0)]);
  if (second.ack.type !== MAV_MISSION_ACCEPTED)
    throw new Error(`the second upload answered ${second.ack.type}; texts: ${seen.texts}`);
  if ((await command('MISSION_START', MAV_CMD_MISSION_START)).result !== MAV_RESULT_ACCEPTED)
    throw new Error(`the second MISSION_START was refused; texts: ${seen.texts}`);
  const moved = await waitFor('horizontal motion of 8 m', 90, (n, d) => n === 'GLOBAL_POSITION_INT' &&
    d.relativeAlt > 5000 && metres(from, { lat: d.lat * 1e-7, lon: d.lon * 1e-7 }) > 8);
  const at = { lat: moved.data.lat * 1e-7, lon: moved.data.lon * 1e-7 };
  const land = await command('NAV_LAND', MAV_CMD_NAV_LAND);
  if (land.result !== MAV_RESULT_ACCEPTED)
    throw new Error(`NAV_LAND answered ${land.result}, not 0 (ACCEPTED); texts: ${seen.texts}`);
  await waitFor('EXTENDED_SYS_STATE landing', 20,
    (n, d) => n === 'EXTENDED_SYS_STATE' && d.landedState === MAV_LANDED_STATE_LANDING);
  await waitFor('EXTENDED_SYS_STATE on the ground', 90,
    (n, d) => n === 'EXTENDED_SYS_STATE' && d.landedState === MAV_LANDED_STATE_ON_GROUND);
  const { data: down2 } = await waitFor('GLOBAL_POSITION_INT on the ground', 5,
    (n) => n === 'GLOBAL_POSITION_INT');
  const drift = metres(at, { lat: down2.lat * 1e-7, lon: down2.lon * 1e-7 });
  const short = metres({ lat: from.lat + north(60), lon: from.lon }, { lat: down2.lat * 1e-7, lon: down2.lon * 1e-7 });
  if (down2.relativeAlt > 300) throw new Error(`on the ground at ${down2.relativeAlt} mm above home`);
  // It lands where it is: within the metres it flies while the command travels and it stops.
  if (drift > 15) throw new Error(`landed ${drift.toFixed(1)} m from where NAV_LAND was sent`);
  if (short < 10) throw new Error(`landed ${short.toFixed(1)} m from the mission's end: NAV_LAND did nothing`);
  console.log(`peer_test: NAV_LAND landed ${drift.toFixed(1)} m from where it was sent, ` +
              `${short.toFixed(1)} m short of the mission's landing; texts: ${JSON.stringify(seen.texts)}`);
  // Every frame fms sent checked against node-mavlink's own CRC_EXTRA tables.
  if (splitter.invalidPackages !== 0 || splitter.unknownPackagesCount !== 0)
    throw new Error(`node-mavlink refused ${splitter.invalidPackages} frames (bad CRC) and did ` +
                    `not know ${splitter.unknownPackagesCount}`);
  console.log(`peer_test: udp passed (${splitter.validPackages} frames checked, ` +
              `${seen.heartbeats} heartbeats, ${seen.positions.length} positions)`);
}

async function tcpTransport() {
  const udp = children.shift();  // the UDP server's part is done
  udp.stopping = true;
  udp.kill('SIGTERM');
  const child = startFms(['--mission', mission, '--speed', '2', '--mavlink', 'tcp:127.0.0.1:0']);
  const [, port] = await child.printed(/mavlink tcp:127\.0\.0\.1:0 \(local port (\d+)\)/, 20);
  splitter = reader();
  tcp = net.connect(Number(port), '127.0.0.1');
  await new Promise((resolve, reject) => { tcp.on('connect', resolve); tcp.on('error', reject); });
  tcp.on('data', (b) => splitter.write(b));
  send = (buffer) => tcp.write(buffer);
  const { packet } = await waitFor('HEARTBEAT over TCP', 20, (n) => n === 'HEARTBEAT');
  if (packet.header.sysid !== 1) throw new Error(`TCP HEARTBEAT from system ${packet.header.sysid}`);
  await waitFor('a climb above 3 m over TCP', 60,
    (n, d) => n === 'GLOBAL_POSITION_INT' && d.relativeAlt > 3000);
  sendMessage(address(new common.MissionRequestList()));
  const { data: c } = await waitFor('MISSION_COUNT over TCP', 10, (n) => n === 'MISSION_COUNT');
  if (splitter.invalidPackages !== 0) throw new Error('node-mavlink refused frames over TCP');
  console.log(`peer_test: tcp port ${port}: HEARTBEAT, climbing, MISSION_COUNT ${c.count} ` +
              `(${splitter.validPackages} frames checked)`);
}

async function main() {
  heartbeats();
  await udpFlights();
  await tcpTransport();
  finish(0, 'peer_test: passed');
}

main().catch((e) => finish(1, `peer_test: FAILED: ${e.message}`));
