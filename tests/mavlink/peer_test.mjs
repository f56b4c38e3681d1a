// fms serve --mavlink driven by node-mavlink, a MAVLink 2 implementation written elsewhere
// (npm; its message classes and CRC_EXTRA tables are generated from the MAVLink project's XML by
// its own authors). This script is the ground station: it listens on UDP, starts
// `fms serve --mavlink udp:127.0.0.1:PORT` flying a mission, and checks what QGroundControl would
// rely on: the HEARTBEAT (helicopter, system 1, autopilot component), positions that move, an
// unsupported command answered UNSUPPORTED, NAV_LAND sent mid-flight answered ACCEPTED, and the
// vehicle landing where it was.
//
// node tests/mavlink/peer_test.mjs FMS_BINARY MISSION.vcl
// Exit status 0: every check passed; 1: one failed (it says which); 2: usage.
import { spawn } from 'node:child_process';
import dgram from 'node:dgram';
import fs from 'node:fs';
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
const MAV_CMD_NAV_LAND = 21, MAV_CMD_DO_SET_MODE = 176;
const MAV_RESULT_ACCEPTED = 0, MAV_RESULT_UNSUPPORTED = 3;
const MAV_LANDED_STATE_ON_GROUND = 1, MAV_LANDED_STATE_LANDING = 4;

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fms-mavlink-'));
const keyFile = path.join(dir, 'fms.key');
const socket = dgram.createSocket('udp4');
let fms = null;
let vehicle = null;  // where the vehicle's frames come from: {address, port}
let seq = 0;
const protocol = new MavLinkProtocolV2(GCS_SYSID, GCS_COMPID);
const waiters = [];
const seen = { heartbeats: 0, positions: [], acks: [], texts: [], landed: [] };

function finish(code, message) {
  if (message) (code === 0 ? console.log : console.error)(message);
  if (fms) fms.kill('SIGTERM');
  socket.close();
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
        reject(new Error(`no ${what} within ${seconds} s`));
      }
    }, seconds * 1000);
  });
}

const splitter = new MavLinkPacketSplitter();
const reader = splitter.pipe(new MavLinkPacketParser());
reader.on('data', (packet) => {
  const clazz = REGISTRY[packet.header.msgid];
  if (!clazz) return;
  const data = packet.protocol.data(packet.payload, clazz);
  const name = clazz.MSG_NAME;
  if (name === 'HEARTBEAT') seen.heartbeats++;
  if (name === 'GLOBAL_POSITION_INT') seen.positions.push(data);
  if (name === 'COMMAND_ACK') seen.acks.push(data);
  if (name === 'STATUSTEXT') seen.texts.push(data.text);
  if (name === 'EXTENDED_SYS_STATE') seen.landed.push(data.landedState);
  for (const w of [...waiters]) {
    if (w.test(name, data, packet)) {
      waiters.splice(waiters.indexOf(w), 1);
      w.resolve({ data, packet });
    }
  }
});
socket.on('message', (msg, rinfo) => {
  vehicle = { address: rinfo.address, port: rinfo.port };
  splitter.write(msg);
});

function sendCommandLong(command, params = []) {
  const m = new common.CommandLong();
  m.targetSystem = 1;
  m.targetComponent = 1;
  m.command = command;
  m.confirmation = 0;
  [m._param1, m._param2, m._param3, m._param4, m._param5, m._param6, m._param7] =
    [0, 1, 2, 3, 4, 5, 6].map((k) => params[k] ?? 0);
  const buffer = protocol.serialize(m, seq++ & 0xff);
  socket.send(buffer, vehicle.port, vehicle.address);
}

async function main() {
  await new Promise((resolve) => socket.bind(0, '127.0.0.1', resolve));
  const port = socket.address().port;
  fms = spawn(fmsBinary, ['serve', '--new-key', '--key', keyFile, '--mission', mission,
                          '--speed', '2', '--mavlink', `udp:127.0.0.1:${port}`],
              { stdio: ['ignore', 'inherit', 'inherit'] });
  fms.on('exit', (code, signal) => {
    if (signal !== 'SIGTERM') finish(1, `peer_test: fms serve exited early (${code ?? signal})`);
  });

  // 1. A helicopter, system 1, component autopilot.
  const { data: hb, packet } = await waitFor('HEARTBEAT', 20, (n) => n === 'HEARTBEAT');
  if (hb.type !== 4) throw new Error(`HEARTBEAT type ${hb.type}, not 4 (MAV_TYPE_HELICOPTER)`);
  if (packet.header.sysid !== 1 || packet.header.compid !== 1)
    throw new Error(`HEARTBEAT from ${packet.header.sysid}/${packet.header.compid}, not 1/1`);
  if (packet.header.magic !== 0xfd)
    throw new Error('the HEARTBEAT is not a MAVLink 2 frame');
  console.log(`peer_test: HEARTBEAT type ${hb.type} from system ${packet.header.sysid}`);

  // 2. An unsupported command is answered, not ignored.
  sendCommandLong(MAV_CMD_DO_SET_MODE, [1, 0]);
  const { data: unsupported } = await waitFor('COMMAND_ACK for DO_SET_MODE', 10,
    (n, d) => n === 'COMMAND_ACK' && d.command === MAV_CMD_DO_SET_MODE);
  if (unsupported.result !== MAV_RESULT_UNSUPPORTED)
    throw new Error(`DO_SET_MODE answered ${unsupported.result}, not 3 (UNSUPPORTED)`);

  // 3. The position moves: it climbs above 5 m.
  const first = await waitFor('GLOBAL_POSITION_INT', 10, (n) => n === 'GLOBAL_POSITION_INT');
  const up = await waitFor('a climb above 5 m', 90,
    (n, d) => n === 'GLOBAL_POSITION_INT' && d.relativeAlt > 5000);
  console.log(`peer_test: climbed from ${first.data.relativeAlt} mm to ${up.data.relativeAlt} mm`);
  const moved = await waitFor('horizontal motion of 3 m', 90, (n, d) => {
    if (n !== 'GLOBAL_POSITION_INT') return false;
    const dn = (d.lat - first.data.lat) * 1e-7 * 111200;
    const de = (d.lon - first.data.lon) * 1e-7 * 111200 * Math.cos(d.lat * 1e-7 * Math.PI / 180);
    return Math.hypot(dn, de) > 3;
  });
  const at = moved.data;
  console.log(`peer_test: moved to ${at.lat * 1e-7}, ${at.lon * 1e-7} at ${at.relativeAlt} mm`);

  // 4. NAV_LAND mid-flight: accepted, then landing, then on the ground near where it was.
  sendCommandLong(MAV_CMD_NAV_LAND);
  const { data: ack } = await waitFor('COMMAND_ACK for NAV_LAND', 10,
    (n, d) => n === 'COMMAND_ACK' && d.command === MAV_CMD_NAV_LAND);
  if (ack.result !== MAV_RESULT_ACCEPTED)
    throw new Error(`NAV_LAND answered ${ack.result}, not 0 (ACCEPTED); texts: ${seen.texts}`);
  if (ack.targetSystem !== GCS_SYSID)
    throw new Error(`the COMMAND_ACK targets system ${ack.targetSystem}, not ${GCS_SYSID}`);
  console.log('peer_test: NAV_LAND accepted');
  await waitFor('EXTENDED_SYS_STATE landing', 20,
    (n, d) => n === 'EXTENDED_SYS_STATE' && d.landedState === MAV_LANDED_STATE_LANDING);
  await waitFor('EXTENDED_SYS_STATE on the ground', 90,
    (n, d) => n === 'EXTENDED_SYS_STATE' && d.landedState === MAV_LANDED_STATE_ON_GROUND);
  const down = await waitFor('GLOBAL_POSITION_INT on the ground', 5,
    (n) => n === 'GLOBAL_POSITION_INT');
  const d = down.data;
  const drift = Math.hypot((d.lat - at.lat) * 1e-7 * 111200,
    (d.lon - at.lon) * 1e-7 * 111200 * Math.cos(d.lat * 1e-7 * Math.PI / 180));
  if (d.relativeAlt > 300) throw new Error(`on the ground at ${d.relativeAlt} mm above home`);
  // It lands where it is: within the metres it flies while the command travels and it stops.
  if (drift > 15) throw new Error(`landed ${drift.toFixed(1)} m from where NAV_LAND was sent`);
  const { data: idle } = await waitFor('HEARTBEAT after landing', 5, (n) => n === 'HEARTBEAT');
  console.log(`peer_test: landed ${drift.toFixed(1)} m from where NAV_LAND was sent, ` +
              `${d.relativeAlt} mm above home; heartbeat base_mode ${idle.baseMode}; ` +
              `texts: ${JSON.stringify(seen.texts)}`);
  // Every frame fms sent checked against node-mavlink's own CRC_EXTRA tables.
  if (splitter.invalidPackages !== 0 || splitter.unknownPackagesCount !== 0)
    throw new Error(`node-mavlink refused ${splitter.invalidPackages} frames (bad CRC) and did ` +
                    `not know ${splitter.unknownPackagesCount}`);
  finish(0, `peer_test: passed (${splitter.validPackages} frames checked, ${seen.heartbeats} heartbeats, ` +
            `${seen.positions.length} positions)`);
}

main().catch((e) => finish(1, `peer_test: FAILED: ${e.message}`));
