// The web station's page (issue 28, docs/station.md "The page"): plain JavaScript, no build
// step, no library. It opens the WebSocket /ws of `fms serve --http`, keeps what the server
// says in one state object, and draws it once per animation frame when something changed:
// the top view (north up, metres), the vehicle panels, the plots and the event log. It sends
// the console's command lines, button presses, dropped mission files and pings.
//
// For tests and people at the console: window.station.state is the state (the latest status,
// each vehicle's drawn position, the game as drawn, the link's health, the replies), and
// window.station.send(line) sends a command line as the command box does.
'use strict';

(function () {
  // How much is kept: what the plots show and how long a trail is, both bounded.
  const PLOT_SPAN_S = 180;          // the plots show the last three minutes
  const HISTORY_LEN = 2048;         // samples per vehicle kept for the plots (> 180 s at 10 Hz)
  const TRAIL_LEN = 1500;           // trail points per vehicle (2.5 min at 10 Hz)
  const TRAIL_MIN_STEP_M = 0.05;    // a trail point only when the vehicle has moved this far
  const LOG_LEN = 400;              // event-log lines kept
  const PING_PERIOD_MS = 1000;      // a ping each second (keeps the session's authority alive)
  const RECONNECT_MS = 1500;
  const COLORS = ['#58a6ff', '#f0883e', '#a371f7', '#3fb950', '#ff7b72', '#e3b341', '#39c5cf',
                  '#db61a2', '#8b949e', '#7ee787'];
  const FILE_KINDS = /\.(vcl|vclb|plan|waypoints)$/i;

  const $ = (id) => document.getElementById(id);

  // ---- the state -------------------------------------------------------------------------
  const state = {
    connected: false,
    hello: null,          // the server's hello, as it came
    status: null,         // the latest status message, as it came
    t: null,              // its simulated time
    commander: '',        // who commands ("" nobody)
    you_command: false,   // whether this page does
    link: {age_s: null, rtt_ms: null, server: null, last_status_ms: null},
    vehicles: {},         // name -> {name, color, status, drawn, trail}
    order: [],            // vehicle names in the order the status lists them
    selected: '',         // the vehicle the command box and the buttons act on
    game: null,           // the game as drawn: {grid, cell_m, north0, east0, map_sum, ...}
    events: [],           // every event/authority/failsafe message, last LOG_LEN
    replies: {},          // id -> the reply to a line/load we sent
    sent: [],             // what we sent: {id, type, text/name}, last 100
    frames: 0,            // frames drawn
    status_count: 0,
    view: {north: 0, east: 0, scale: 4, fitted: false},  // map centre (m) and px per metre
  };

  let ws = null;
  let nextId = 1;
  let dirty = {map: true, panels: true, plots: true};
  let pingTimer = null;
  let refusedSaid = false;
  const pings = new Map();  // id -> performance.now() when sent

  // ---- the connection --------------------------------------------------------------------
  function connect() {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    ws = new WebSocket(scheme + '//' + location.host + '/ws');
    ws.onopen = () => {
      state.connected = true;
      refusedSaid = false;
      setConn('connected', 'good');
      ping();
      pingTimer = setInterval(ping, PING_PERIOD_MS);
    };
    let opened = false;
    ws.addEventListener('open', () => { opened = true; });
    ws.onclose = (e) => {
      const was = state.connected;
      state.connected = false;
      clearInterval(pingTimer);
      pingTimer = null;
      setConn('disconnected' + (e.reason ? ': ' + e.reason : ''), 'bad');
      // Said once per loss, not at every retry; a WebSocket refused before it opened is most
      // likely a session the server no longer knows (it restarted, or forgot the log-in).
      if (was) {
        logLine({text: 'station: the connection to fms serve closed (code ' + e.code + ')' +
                 ' -- reconnecting'}, 'refused');
      } else if (!opened && !refusedSaid) {
        refusedSaid = true;
        logLine({text: 'station: fms serve refused the WebSocket -- if it restarted, log in ' +
                 'again with the URL it printed'}, 'refused');
      }
      setTimeout(connect, RECONNECT_MS);
    };
    ws.onmessage = (e) => {
      let m;
      try {
        m = JSON.parse(e.data);
      } catch (err) {
        logLine({text: 'station: a message from the server is not JSON: ' + err.message}, 'refused');
        return;
      }
      receive(m);
    };
  }

  function setConn(text, cls) {
    const c = $('conn');
    c.textContent = text;
    c.className = 'badge ' + cls;
  }

  function sendJson(obj) {
    if (!ws || ws.readyState !== WebSocket.OPEN) {
      showReply({ok: false, error: 'not connected to fms serve'});
      return false;
    }
    ws.send(JSON.stringify(obj));
    return true;
  }

  function ping() {
    const id = nextId++;
    pings.set(id, performance.now());
    if (pings.size > 20) pings.delete(pings.keys().next().value);
    sendJson({type: 'ping', id, t: Date.now()});
  }

  // A console command line, for the selected vehicle: the server parses it with the console's
  // own parser. Returns the message's id.
  function sendLine(text) {
    const line = String(text).trim();
    if (!line) return null;
    const id = nextId++;
    const msg = {type: 'line', id, vehicle: state.selected, text: line};
    remember({id, type: 'line', text: line, vehicle: state.selected});
    if (!sendJson(msg)) return null;
    logLine({text: '> ' + (state.selected ? '[' + state.selected + '] ' : '') + line}, 'reply');
    return id;
  }

  // A dropped mission file for `vehicle`: its text, or a .vclb (or anything not UTF-8) in hex,
  // as the console's load sends them; the server's one loader tells the kind.
  async function sendFile(vehicle, file) {
    if (!FILE_KINDS.test(file.name)) {
      showReply({ok: false, error: file.name + ': not a mission file (.vcl, .vclb, .plan, ' +
                 '.waypoints)'});
      return null;
    }
    const bytes = new Uint8Array(await file.arrayBuffer());
    const id = nextId++;
    const msg = {type: 'load', id, vehicle, name: file.name};
    let text = null;
    if (!/\.vclb$/i.test(file.name)) {
      try {
        text = new TextDecoder('utf-8', {fatal: true}).decode(bytes);
      } catch (err) {
        text = null;
      }
    }
    if (text !== null) {
      msg.text = text;
    } else {
      msg.hex = Array.from(bytes, (b) => b.toString(16).padStart(2, '0')).join('');
    }
    remember({id, type: 'load', name: file.name, vehicle});
    if (!sendJson(msg)) return null;
    logLine({text: '> [' + vehicle + '] load ' + file.name + ' (' + bytes.length + ' bytes)'},
            'reply');
    return id;
  }

  function sentText(id) {
    const e = state.sent.find((x) => x.id === id);
    return e && e.text ? e.text : '';
  }

  function remember(entry) {
    state.sent.push(entry);
    if (state.sent.length > 100) state.sent.shift();
  }

  // ---- what the server says --------------------------------------------------------------
  function receive(m) {
    switch (m.type) {
      case 'hello': return onHello(m);
      case 'status': return onStatus(m);
      case 'event': return onEvent(m);
      case 'reply': return onReply(m);
      case 'pong': return onPong(m);
      case 'error':
        logLine({text: 'station: ' + (m.text || m.error || JSON.stringify(m))}, 'refused');
        return;
      default:
        // A message of a type this page does not know is shown, not dropped silently.
        logLine({text: 'station: unknown message ' + JSON.stringify(m).slice(0, 200)}, 'refused');
    }
  }

  function onHello(m) {
    state.hello = m;
    setAuthority(m.commander || '', !!m.you_command);
    buildCompletions(m);
    dirty.map = true;
  }

  function onPong(m) {
    const sent = pings.get(m.id);
    if (sent !== undefined) {
      pings.delete(m.id);
      state.link.rtt_ms = performance.now() - sent;
    }
  }

  function onStatus(m) {
    state.status = m;
    state.t = m.t;
    state.status_count++;
    state.link.last_status_ms = performance.now();
    if (m.link) state.link.server = m.link;
    if ('commander' in m || 'you_command' in m) setAuthority(m.commander || '', !!m.you_command);
    const names = [];
    const now = performance.now();
    for (const s of m.vehicles || []) {
      const name = s.vehicle || s.name;
      names.push(name);
      let v = state.vehicles[name];
      if (!v) v = state.vehicles[name] = newVehicle(name);
      v.prev = v.status ? {p: v.status.position, h: v.status.heading_deg, t: v.status.t,
                           at: v.at} : null;
      v.status = s;
      v.at = now;
      addTrail(v, s.position);
      addHistory(v, s, m.t);
    }
    for (const name of Object.keys(state.vehicles)) {
      if (!names.includes(name)) delete state.vehicles[name];
    }
    if (names.join('\n') !== state.order.join('\n')) {
      state.order = names;
      rebuildPanels();
    }
    if (!state.selected || !state.vehicles[state.selected]) select(names[0] || '');
    updateGame(m.game || null);
    if (!state.view.fitted && names.length) fit();
    dirty.map = dirty.panels = dirty.plots = true;
  }

  function newVehicle(name) {
    const n = Object.keys(state.vehicles).length;
    return {
      name,
      color: COLORS[n % COLORS.length],
      status: null,
      prev: null,
      at: 0,
      drawn: null,  // {north, east, down, heading_deg, t, x, y}: as drawn in the last frame
      trail: {n: new Float64Array(TRAIL_LEN), e: new Float64Array(TRAIL_LEN), head: 0, len: 0},
      hist: {t: new Float64Array(HISTORY_LEN), alt: new Float64Array(HISTORY_LEN),
             speed: new Float64Array(HISTORY_LEN), err: new Float64Array(HISTORY_LEN),
             head: 0, len: 0},
    };
  }

  function addTrail(v, p) {
    if (!p) return;
    const tr = v.trail;
    if (tr.len) {
      const last = (tr.head - 1 + TRAIL_LEN) % TRAIL_LEN;
      if (Math.hypot(p[0] - tr.n[last], p[1] - tr.e[last]) < TRAIL_MIN_STEP_M) return;
    }
    tr.n[tr.head] = p[0];
    tr.e[tr.head] = p[1];
    tr.head = (tr.head + 1) % TRAIL_LEN;
    tr.len = Math.min(tr.len + 1, TRAIL_LEN);
  }

  function speedOf(s) {
    const v = s.velocity || [0, 0, 0];
    return Math.hypot(v[0], v[1], v[2]);
  }

  function trackingError(s) {
    const e = s.tracking_error_m;
    return typeof e === 'number' ? e : NaN;
  }

  function addHistory(v, s, t) {
    const h = v.hist;
    const time = typeof s.t === 'number' ? s.t : t;
    if (h.len) {
      const last = (h.head - 1 + HISTORY_LEN) % HISTORY_LEN;
      if (time < h.t[last]) h.len = 0;  // the world restarted: begin again
      else if (time === h.t[last]) return;
    }
    h.t[h.head] = time;
    h.alt[h.head] = s.altitude_m;
    h.speed[h.head] = speedOf(s);
    h.err[h.head] = trackingError(s);
    h.head = (h.head + 1) % HISTORY_LEN;
    h.len = Math.min(h.len + 1, HISTORY_LEN);
  }

  const STANDS_OUT = {
    'failsafe': 'failsafe', 'failsafe landing': 'failsafe', 'failsafe failed': 'failsafe',
    'failsafe called off': 'failsafe', 'failsafe landed': 'mission-end',
    'mission complete': 'mission-end', 'failed': 'failsafe', 'timeout': 'failsafe',
    'aborted': 'mission-end',
  };

  // Every object the link broadcasts: events ({kind: "event"}), authority changes and the
  // lost-link failsafe's notices; the telemetry's own fields, with "type": "event" added.
  function onEvent(m) {
    const kind = m.kind || 'event';
    let cls = '';
    if (kind === 'authority') cls = 'authority';
    else if (kind === 'failsafe') cls = 'failsafe';
    else if (kind === 'event') cls = STANDS_OUT[m.event] || '';
    if (kind === 'event' && m.event === 'failsafe') cls = 'failsafe';
    const entry = {kind, event: m.event || '', vehicle: m.vehicle || '', text: m.text ||
                   JSON.stringify(m), cls, t: m.t};
    state.events.push(entry);
    if (state.events.length > LOG_LEN) state.events.shift();
    logLine(entry, cls);
  }

  function onReply(m) {
    state.replies[m.id] = m;
    if (typeof m.you_command === 'boolean') setAuthority(m.you_command ? 'you' : state.commander,
                                                         m.you_command);
    if (m.ok && typeof m.vehicle === 'string' && state.vehicles[m.vehicle] &&
        /^use\b/.test(sentText(m.id))) {
      select(m.vehicle);
    }
    const ids = Object.keys(state.replies);
    if (ids.length > 200) delete state.replies[ids[0]];
    showReply(m);
    const text = replyText(m);
    if (text) logLine({text: text}, m.ok ? 'reply' : 'refused');
  }

  function replyText(m) {
    if (m.ok === false) return m.error || m.text || 'refused';
    return m.text || '';
  }

  function showReply(m) {
    const r = $('reply');
    let text = replyText(m);
    if (m.ok === false && m.diagnostics_text) text += '\n' + m.diagnostics_text;
    r.textContent = text;
    r.className = m.ok === false ? 'error' : 'ok';
  }

  function setAuthority(commander, you) {
    state.commander = commander;
    state.you_command = you;
    const a = $('authority');
    if (you) {
      a.textContent = 'you command';
      a.className = 'badge good';
    } else {
      a.textContent = 'viewer' + (commander ? ' (' + commander + ' commands)' : '');
      a.className = 'badge' + (commander ? ' warn' : '');
    }
    for (const b of document.querySelectorAll('button.cmd')) b.disabled = !you;
    $('btn-take').disabled = you;
    $('btn-release').disabled = !you;
  }

  // ---- the event log ---------------------------------------------------------------------
  function logLine(entry, cls) {
    const log = $('log');
    const li = document.createElement('li');
    if (cls) li.className = cls;
    if (entry.kind) li.dataset.kind = entry.kind;
    if (entry.event) li.dataset.event = entry.event;
    li.textContent = entry.text;
    const atBottom = log.scrollHeight - log.scrollTop - log.clientHeight < 20;
    log.appendChild(li);
    while (log.childElementCount > LOG_LEN) log.removeChild(log.firstElementChild);
    if (atBottom) log.scrollTop = log.scrollHeight;
  }

  // ---- the vehicle panels ----------------------------------------------------------------
  const FIELDS = [['mode', 'mode'], ['line', 'mission'], ['alt', 'altitude'], ['speed', 'speed'],
                  ['wind', 'wind'], ['failsafe', 'failsafe'], ['age', 'last msg'],
                  ['rtt', 'round trip']];

  function rebuildPanels() {
    const box = $('vehicles');
    box.textContent = '';
    const select = $('vehicle-select');
    select.textContent = '';
    for (const name of state.order) {
      const v = state.vehicles[name];
      const p = document.createElement('div');
      p.className = 'vehicle-panel';
      p.id = 'panel-' + name;
      p.dataset.vehicle = name;
      p.style.borderLeftColor = v.color;
      const head = document.createElement('div');
      head.className = 'head';
      head.innerHTML = '<span class="name"></span><span class="state"></span>' +
                       '<span class="fs"></span>';
      head.querySelector('.name').textContent = name;
      p.appendChild(head);
      const dl = document.createElement('dl');
      v.cells = {};
      for (const [key, label] of FIELDS) {
        const dt = document.createElement('dt');
        dt.textContent = label;
        const dd = document.createElement('dd');
        dd.className = 'f-' + key;
        dl.append(dt, dd);
        v.cells[key] = dd;
      }
      p.appendChild(dl);
      const bar = document.createElement('div');
      bar.className = 'progress';
      bar.appendChild(document.createElement('div'));
      p.appendChild(bar);
      v.cells.state = head.querySelector('.state');
      v.cells.fs = head.querySelector('.fs');
      v.cells.bar = bar.firstChild;
      v.panel = p;
      p.addEventListener('click', () => select(name));
      dropTarget(p, () => name);
      box.appendChild(p);
      const o = document.createElement('option');
      o.value = o.textContent = name;
      select.appendChild(o);
    }
    select.value = state.selected;
    markSelected();
  }

  function select(name) {
    state.selected = name;
    $('vehicle-select').value = name;
    markSelected();
    dirty.map = true;
  }

  function markSelected() {
    for (const name of state.order) {
      const v = state.vehicles[name];
      if (v && v.panel) v.panel.classList.toggle('selected', name === state.selected);
    }
  }

  function setText(el, text) {
    if (el.textContent !== text) el.textContent = text;
  }

  function fmt(x, digits) {
    return typeof x === 'number' && isFinite(x) ? x.toFixed(digits) : '-';
  }

  function windText(s) {
    const w = s.wind || s.wind_estimate;
    if (Array.isArray(w)) {
      const speed = Math.hypot(w[0], w[1]);
      const from = (Math.atan2(-w[1], -w[0]) * 180 / Math.PI + 360) % 360;
      return speed.toFixed(1) + ' m/s from ' + from.toFixed(0) + '\u00b0';
    }
    if (typeof s.wind_mps === 'number') return s.wind_mps.toFixed(1) + ' m/s';
    if (w && typeof w === 'object' && typeof w.speed_mps === 'number')
      return w.speed_mps.toFixed(1) + ' m/s';
    return '-';
  }

  function updatePanels() {
    const ageS = state.link.last_status_ms === null ? null :
                 (performance.now() - state.link.last_status_ms) / 1000;
    const age = ageS === null ? '-' : ageS.toFixed(1) + ' s';
    const rtt = state.link.rtt_ms === null ? '-' : state.link.rtt_ms.toFixed(0) + ' ms';
    setText($('link-age'), ageS === null ? '-' : ageS.toFixed(1));
    setText($('link-rtt'), state.link.rtt_ms === null ? '-' : state.link.rtt_ms.toFixed(0));
    setText($('sim-time'), 't ' + fmt(state.t, 1) + ' s');
    for (const name of state.order) {
      const v = state.vehicles[name];
      if (!v || !v.cells || !v.status) continue;
      const s = v.status;
      const c = v.cells;
      setText(c.state, s.state || '');
      setText(c.mode, s.mode || '-');
      setText(c.line, s.command ? s.command + ' ' + (s.label || 'line ' + s.line) + ' ' +
              Math.round((s.progress || 0) * 100) + '%' + (s.queued ? ', ' + s.queued +
              ' queued' : '') : (s.queued ? s.queued + ' queued' : '-'));
      setText(c.alt, fmt(s.altitude_m, 1) + ' m');
      setText(c.speed, fmt(speedOf(s), 1) + ' m/s');
      setText(c.wind, windText(s));
      const fs = s.failsafe && s.failsafe !== 'none' ? s.failsafe : '';
      const fsState = s.failsafe_state;
      setText(c.failsafe, fs ? fs + (fsState && fsState.doing ? ': ' + fsState.doing : '') +
              (fsState && typeof fsState.land_in_s === 'number' ? ', lands in ' +
               fsState.land_in_s.toFixed(0) + ' s' : '') : 'none');
      // The failsafe in red; else, once done, the verdict (green when completed).
      const outcome = s.verdict ? s.verdict.outcome : '';
      setText(c.fs, fs ? 'FAILSAFE ' + fs : outcome);
      c.fs.className = fs ? 'fs' : 'fs verdict' + (outcome === 'completed' ? ' good' : '');
      if (s.verdict && c.fs.title !== s.verdict.text) c.fs.title = s.verdict.text;
      v.panel.classList.toggle('failsafe', !!fs);
      setText(c.age, age);
      setText(c.rtt, rtt);
      const w = Math.round((s.progress || 0) * 100) + '%';
      if (c.bar.style.width !== w) c.bar.style.width = w;
      c.line.title = s.text || '';
    }
  }

  // ---- dropping a mission file on a vehicle ----------------------------------------------
  // `who(event)` names the vehicle under the pointer, or null.
  function dropTarget(el, who) {
    el.addEventListener('dragover', (e) => {
      if (!who(e)) return;
      e.preventDefault();
      e.dataTransfer.dropEffect = 'copy';
      el.classList.add('drop-target');
    });
    el.addEventListener('dragleave', () => el.classList.remove('drop-target'));
    el.addEventListener('drop', (e) => {
      el.classList.remove('drop-target');
      const name = who(e);
      if (!name) return;
      e.preventDefault();
      for (const f of e.dataTransfer.files) sendFile(name, f);
    });
  }

  // ---- the map ---------------------------------------------------------------------------
  const map = $('map');
  const ctx = map.getContext('2d');
  let mapW = 0, mapH = 0, dpr = 1;

  function resize() {
    dpr = window.devicePixelRatio || 1;
    for (const c of [map, $('plot-alt'), $('plot-speed'), $('plot-err')]) {
      const r = c.getBoundingClientRect();
      const w = Math.max(1, Math.round(r.width * dpr)), h = Math.max(1, Math.round(r.height * dpr));
      if (c.width !== w || c.height !== h) {
        c.width = w;
        c.height = h;
      }
    }
    mapW = map.width / dpr;
    mapH = map.height / dpr;
    dirty.map = dirty.plots = true;
  }

  // Metres (north, east) to CSS pixels on the map, north up, and back.
  function toScreen(north, east) {
    const v = state.view;
    return [mapW / 2 + (east - v.east) * v.scale, mapH / 2 - (north - v.north) * v.scale];
  }
  function toWorld(x, y) {
    const v = state.view;
    return [v.north - (y - mapH / 2) / v.scale, v.east + (x - mapW / 2) / v.scale];
  }

  function fence() {
    const h = state.hello;
    return h && h.geofence ? h.geofence : null;
  }

  // The fence as a box {n0, n1, e0, e1} (m), from the hello's keys (or a profile's x/y ones).
  function fenceBox(f) {
    if (!f) return null;
    if ('north_min_m' in f)
      return {n0: f.north_min_m, n1: f.north_max_m, e0: f.east_min_m, e1: f.east_max_m};
    if ('x_min_m' in f) return {n0: f.x_min_m, n1: f.x_max_m, e0: f.y_min_m, e1: f.y_max_m};
    return null;
  }

  // The box that holds the vehicles, their trails and waypoints and the game's grid (the fence
  // only when nothing else is there: it is usually far bigger than the flight).
  function fit() {
    let n0 = Infinity, n1 = -Infinity, e0 = Infinity, e1 = -Infinity;
    const add = (n, e) => {
      if (!isFinite(n) || !isFinite(e)) return;
      n0 = Math.min(n0, n); n1 = Math.max(n1, n);
      e0 = Math.min(e0, e); e1 = Math.max(e1, e);
    };
    for (const name of state.order) {
      const v = state.vehicles[name];
      if (!v.status) continue;
      add(v.status.position[0], v.status.position[1]);
      for (const w of v.status.waypoints || []) add(w[0], w[1]);
      const tr = v.trail;
      for (let i = 0; i < tr.len; i++) add(tr.n[i], tr.e[i]);
    }
    const g = state.game;
    if (g) {
      add(g.north0, g.east0);
      add(g.north0 - g.grid * g.cell_m, g.east0 + g.grid * g.cell_m);
    }
    if (!isFinite(n0)) {
      const box = fenceBox(fence());
      if (box) {
        add(box.n0, box.e0);
        add(box.n1, box.e1);
      }
    }
    if (!isFinite(n0)) return;
    const span = Math.max(n1 - n0, e1 - e0, 40);  // at least 40 m across
    state.view.north = (n0 + n1) / 2;
    state.view.east = (e0 + e1) / 2;
    state.view.scale = Math.max(0.05, Math.min(mapW, mapH) / (span * 1.3));
    state.view.fitted = true;
    dirty.map = true;
  }

  // A "nice" grid step (1, 2 or 5 times a power of ten metres) about 80 px apart.
  function gridStep(scale) {
    const raw = 80 / scale;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
    return 10 * p;
  }

  function drawGrid() {
    const step = gridStep(state.view.scale);
    const [nTop, eLeft] = toWorld(0, 0);
    const [nBottom, eRight] = toWorld(mapW, mapH);
    ctx.lineWidth = 1;
    ctx.strokeStyle = '#1d2731';
    ctx.fillStyle = '#5b6b7b';
    ctx.font = '10px system-ui, sans-serif';
    ctx.beginPath();
    for (let e = Math.ceil(eLeft / step) * step; e <= eRight; e += step) {
      const x = Math.round(toScreen(0, e)[0]) + 0.5;
      ctx.moveTo(x, 0);
      ctx.lineTo(x, mapH);
    }
    for (let n = Math.ceil(nBottom / step) * step; n <= nTop; n += step) {
      const y = Math.round(toScreen(n, 0)[1]) + 0.5;
      ctx.moveTo(0, y);
      ctx.lineTo(mapW, y);
    }
    ctx.stroke();
    // The axes through the origin (home), a little brighter.
    ctx.strokeStyle = '#2f3f4f';
    ctx.beginPath();
    const [ox, oy] = toScreen(0, 0);
    ctx.moveTo(Math.round(ox) + 0.5, 0); ctx.lineTo(Math.round(ox) + 0.5, mapH);
    ctx.moveTo(0, Math.round(oy) + 0.5); ctx.lineTo(mapW, Math.round(oy) + 0.5);
    ctx.stroke();
    for (let e = Math.ceil(eLeft / step) * step; e <= eRight; e += step) {
      ctx.fillText('E ' + label(e), toScreen(0, e)[0] + 2, mapH - 4);
    }
    for (let n = Math.ceil(nBottom / step) * step; n <= nTop; n += step) {
      ctx.fillText('N ' + label(n), 4, toScreen(n, 0)[1] - 2);
    }
    // North arrow.
    ctx.fillStyle = '#8494a5';
    ctx.beginPath();
    ctx.moveTo(mapW - 20, 12); ctx.lineTo(mapW - 26, 28); ctx.lineTo(mapW - 14, 28);
    ctx.closePath();
    ctx.fill();
    ctx.fillText('N', mapW - 24, 40);
    setText($('map-scale'), 'grid ' + label(step) + ' m');
  }

  function label(m) {
    return Math.abs(m) < 1e-9 ? '0' : (Math.abs(m) >= 1 ? m.toFixed(0) : m.toPrecision(2));
  }

  function drawFence() {
    const f = fence();
    if (!f) return;
    ctx.strokeStyle = '#d29922';
    ctx.setLineDash([6, 4]);
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    const box = fenceBox(f);
    if (box) {
      const [x0, y0] = toScreen(box.n1, box.e0);
      const [x1, y1] = toScreen(box.n0, box.e1);
      ctx.rect(x0, y0, x1 - x0, y1 - y0);
    } else if (Array.isArray(f.polygon || f)) {
      const pts = f.polygon || f;
      pts.forEach((p, i) => {
        const [x, y] = toScreen(p[0], p[1]);
        if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
      });
      ctx.closePath();
    }
    ctx.stroke();
    ctx.setLineDash([]);
  }

  // ---- the game --------------------------------------------------------------------------
  // The status's "game" (peg_status' "peg", with the evader map): cells (x east, y south,
  // 1-based; row 1 on the north edge) from the grid's north-west corner.
  function updateGame(g) {
    const box = $('game');
    if (!g || typeof g.grid !== 'number') {
      state.game = null;
      box.hidden = true;
      return;
    }
    const cell = g.cell_m || 1;
    const half = g.grid * cell / 2;
    const nw = Array.isArray(g.north_west_m) ? g.north_west_m : [half, -half];
    const map = Array.isArray(g.map) && g.map.length === g.grid * g.grid ? g.map : null;
    const fresh = !state.game;
    let sum = 0, max = 0;
    if (map) for (const p of map) { sum += p; if (p > max) max = p; }
    state.game = {
      raw: g, grid: g.grid, cell_m: cell,
      north0: nw[0], east0: nw[1],  // the grid's north-west corner
      map, map_sum: sum, map_max: max,
      map_signature: map ? signature(map) : null,
      result: g.result || '', step: g.step || 0, captured: !!g.captured,
      evader_shown: !!(g.captured || g.seen),
      pursuers: (g.pursuers || []).map((p) => ({name: p.name, cell: p.cell, target: p.target})),
      views: Array.isArray(g.views) ? g.views : [],
      draws: (state.game ? state.game.draws : 0),
    };
    if (fresh) fit();  // a game begins: frame its grid with the vehicles
    box.hidden = false;
    box.classList.toggle('captured', !!g.captured);
    const who = g.captured_by ? ' by ' + g.captured_by : '';
    setText($('game-text'), (g.result || '') + ' step ' + (g.step || 0) + '/' +
            (g.max_steps || '-') + who + ', ' + fmt(g.time_flown_s, 1) + ' s flown; evader ' +
            (state.game.evader_shown && g.evader ? 'seen at (' + g.evader.join(',') + ')'
                                                  : 'unseen') +
            (g.message ? '; ' + g.message : ''));
  }

  // A short digest of the map's values, so a test (or a person) can tell it changed.
  function signature(map) {
    let h = 0;
    for (let i = 0; i < map.length; i++) h = (h * 31 + Math.round(map[i] * 1e6)) | 0;
    return h;
  }

  function cellCentre(g, x, y) {
    return [g.north0 - (y - 0.5) * g.cell_m, g.east0 + (x - 0.5) * g.cell_m];
  }

  function drawGame() {
    const g = state.game;
    if (!g) return;
    const px = g.cell_m * state.view.scale;
    const [gx, gy] = toScreen(g.north0, g.east0);
    // The evader map as a heat map: each cell's probability against the largest.
    if (g.map && g.map_max > 0) {
      for (let y = 1; y <= g.grid; y++) {
        for (let x = 1; x <= g.grid; x++) {
          const p = g.map[(y - 1) * g.grid + (x - 1)] / g.map_max;
          if (p < 0.01) continue;
          ctx.fillStyle = 'rgba(248, 81, 73, ' + (0.08 + 0.62 * p).toFixed(3) + ')';
          ctx.fillRect(gx + (x - 1) * px, gy + (y - 1) * px, px, px);
        }
      }
    }
    ctx.strokeStyle = 'rgba(132, 148, 165, 0.45)';
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let i = 0; i <= g.grid; i++) {
      ctx.moveTo(gx + i * px, gy); ctx.lineTo(gx + i * px, gy + g.grid * px);
      ctx.moveTo(gx, gy + i * px); ctx.lineTo(gx + g.grid * px, gy + i * px);
    }
    ctx.stroke();
    // The pursuers' views: per pursuer, the box of cells it saw at the last reading.
    g.views.forEach((b, k) => {
      if (!Array.isArray(b) || b.length !== 2) return;
      const p = g.pursuers[k];
      const v = p ? state.vehicles[p.name] : null;
      ctx.strokeStyle = v ? v.color : COLORS[k % COLORS.length];
      ctx.fillStyle = 'rgba(88, 166, 255, 0.07)';
      ctx.setLineDash([3, 3]);
      const x = gx + (b[0][0] - 1) * px, y = gy + (b[0][1] - 1) * px;
      const w = (b[1][0] - b[0][0] + 1) * px, h = (b[1][1] - b[0][1] + 1) * px;
      ctx.fillRect(x, y, w, h);
      ctx.strokeRect(x + 1, y + 1, w - 2, h - 2);
      ctx.setLineDash([]);
    });
    // The target cells the pursuers fly to.
    for (const p of g.pursuers) {
      if (!p.target) continue;
      const [n, e] = cellCentre(g, p.target[0], p.target[1]);
      const [x, y] = toScreen(n, e);
      const v = state.vehicles[p.name];
      ctx.strokeStyle = v ? v.color : '#8494a5';
      ctx.beginPath();
      ctx.arc(x, y, Math.max(3, px * 0.2), 0, 2 * Math.PI);
      ctx.stroke();
    }
    // The evader, when seen (or caught), and the capture.
    const raw = g.raw;
    if (g.evader_shown && raw.evader) {
      const [n, e] = cellCentre(g, raw.evader[0], raw.evader[1]);
      const [x, y] = toScreen(n, e);
      const r = Math.max(5, px * 0.3);
      ctx.fillStyle = '#ffdf5d';
      ctx.beginPath();
      ctx.moveTo(x, y - r); ctx.lineTo(x + r, y); ctx.lineTo(x, y + r); ctx.lineTo(x - r, y);
      ctx.closePath();
      ctx.fill();
      if (g.captured) {
        ctx.strokeStyle = '#3fb950';
        ctx.lineWidth = 3;
        ctx.beginPath();
        ctx.arc(x, y, r * 2, 0, 2 * Math.PI);
        ctx.stroke();
        ctx.fillStyle = '#3fb950';
        ctx.font = 'bold 13px system-ui, sans-serif';
        ctx.fillText('captured' + (raw.captured_by ? ' by ' + raw.captured_by : ''), x + r * 2 + 4,
                     y);
      }
    }
    g.draws++;
  }

  // ---- the vehicles on the map -----------------------------------------------------------
  // Where a vehicle is drawn: between its last two statuses, so it moves smoothly; one status
  // period behind the latest.
  function drawnPose(v, now) {
    const s = v.status;
    if (!v.prev || !v.prev.p) return {p: s.position, h: s.heading_deg, t: s.t};
    const period = Math.max(1, v.at - v.prev.at);
    const a = Math.min(1, (now - v.at) / period);
    const p = [0, 1, 2].map((i) => v.prev.p[i] + (s.position[i] - v.prev.p[i]) * a);
    let dh = ((s.heading_deg - v.prev.h + 540) % 360) - 180;
    const still = p.every((x, i) => x === s.position[i]) && dh === 0;
    return {p, h: (v.prev.h + dh * a + 360) % 360, t: v.prev.t + (s.t - v.prev.t) * a,
            moving: a < 1 && !still};
  }

  function drawPath(points, color, dash) {
    if (!points || points.length < 1) return;
    ctx.strokeStyle = color;
    ctx.setLineDash(dash || []);
    ctx.beginPath();
    points.forEach((q, i) => {
      const [x, y] = toScreen(q[0], q[1]);
      if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
    });
    ctx.stroke();
    ctx.setLineDash([]);
  }

  function drawVehicles(now) {
    let moving = false;
    for (const name of state.order) {
      const v = state.vehicles[name];
      if (!v.status || !v.status.position) continue;
      // Trail: every point kept, skipping those less than a pixel apart.
      const tr = v.trail;
      ctx.lineWidth = 1.5;
      ctx.strokeStyle = v.color;
      ctx.globalAlpha = 0.55;
      ctx.beginPath();
      let lx = NaN, ly = NaN;
      const {north: vn, east: ve, scale} = state.view;  // toScreen, inlined: 12000 points a frame
      const cx = mapW / 2, cy = mapH / 2;
      for (let k = 0; k < tr.len; k++) {
        const i = (tr.head - tr.len + k + TRAIL_LEN) % TRAIL_LEN;
        const x = cx + (tr.e[i] - ve) * scale, y = cy - (tr.n[i] - vn) * scale;
        if (k === 0) ctx.moveTo(x, y);
        else if (Math.abs(x - lx) + Math.abs(y - ly) >= 1) ctx.lineTo(x, y);
        else continue;
        lx = x; ly = y;
      }
      ctx.stroke();
      ctx.globalAlpha = 1;
      const pose = drawnPose(v, now);
      moving = moving || !!pose.moving;
      const s = v.status;
      // The planned path ahead and the waypoints, whatever the status gives.
      ctx.lineWidth = 1.5;
      if (Array.isArray(s.plan) && s.plan.length) drawPath([pose.p].concat(s.plan), v.color, [4, 3]);
      if (Array.isArray(s.waypoints)) {
        ctx.lineWidth = 1;
        drawPath([pose.p].concat(s.waypoints), 'rgba(216, 222, 230, 0.35)', [2, 4]);
        for (const w of s.waypoints) {
          const [x, y] = toScreen(w[0], w[1]);
          ctx.strokeStyle = v.color;
          ctx.strokeRect(x - 4, y - 4, 8, 8);
        }
      }
      // The vehicle: a triangle along its heading (0 north, clockwise).
      const [x, y] = toScreen(pose.p[0], pose.p[1]);
      const h = pose.h * Math.PI / 180;
      const sel = name === state.selected;
      const r = sel ? 11 : 9;
      ctx.save();
      ctx.translate(x, y);
      ctx.rotate(h);
      ctx.fillStyle = v.color;
      ctx.strokeStyle = s.failsafe && s.failsafe !== 'none' ? '#f85149' : (sel ? '#fff' : '#000');
      ctx.lineWidth = sel || (s.failsafe && s.failsafe !== 'none') ? 2.5 : 1;
      ctx.beginPath();
      ctx.moveTo(0, -r); ctx.lineTo(r * 0.65, r * 0.75); ctx.lineTo(0, r * 0.35);
      ctx.lineTo(-r * 0.65, r * 0.75);
      ctx.closePath();
      ctx.fill();
      ctx.stroke();
      ctx.restore();
      ctx.fillStyle = '#d8dee6';
      ctx.font = '11px system-ui, sans-serif';
      ctx.fillText(name + ' ' + fmt(pose.p[2] === undefined ? NaN : -pose.p[2], 0) + ' m',
                   x + 12, y - 8);
      v.drawn = {north: pose.p[0], east: pose.p[1], down: pose.p[2], heading_deg: pose.h,
                 t: pose.t, x, y};
    }
    return moving;
  }

  // The vehicle whose marker is within 20 px of a point on the map.
  function vehicleAt(x, y) {
    let best = null, bestD = 20;
    for (const name of state.order) {
      const d = state.vehicles[name].drawn;
      if (!d) continue;
      const dist = Math.hypot(d.x - x, d.y - y);
      if (dist < bestD) { best = name; bestD = dist; }
    }
    return best;
  }

  function drawMap(now) {
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, mapW, mapH);
    if ($('follow').checked && state.vehicles[state.selected] &&
        state.vehicles[state.selected].drawn) {
      state.view.north = state.vehicles[state.selected].drawn.north;
      state.view.east = state.vehicles[state.selected].drawn.east;
    }
    drawGrid();
    drawGame();
    drawFence();
    return drawVehicles(now);
  }

  // ---- the plots -------------------------------------------------------------------------
  function drawPlot(canvas, key, now_t) {
    const c = canvas.getContext('2d');
    const w = canvas.width / dpr, h = canvas.height / dpr;
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    c.clearRect(0, 0, w, h);
    if (now_t === null) return;
    const t0 = now_t - PLOT_SPAN_S;
    let lo = Infinity, hi = -Infinity;
    for (const name of state.order) {
      const hist = state.vehicles[name].hist;
      for (let k = 0; k < hist.len; k++) {
        const i = (hist.head - hist.len + k + HISTORY_LEN) % HISTORY_LEN;
        if (hist.t[i] < t0) continue;
        const val = hist[key][i];
        if (!isFinite(val)) continue;
        if (val < lo) lo = val;
        if (val > hi) hi = val;
      }
    }
    const top = 14, bottom = 4;
    c.font = '10px system-ui, sans-serif';
    c.fillStyle = '#5b6b7b';
    if (!isFinite(lo)) {
      c.fillText('no data', w / 2 - 20, h / 2 + 4);
      return;
    }
    if (hi - lo < 1) { hi = lo + 1; }
    c.fillText(hi.toFixed(1), w - 34, top);
    c.fillText(lo.toFixed(1), w - 34, h - bottom);
    const X = (t) => (t - t0) / PLOT_SPAN_S * (w - 40);
    const Y = (val) => top + (hi - val) / (hi - lo) * (h - top - bottom);
    c.lineWidth = 1.25;
    for (const name of state.order) {
      const v = state.vehicles[name];
      const hist = v.hist;
      c.strokeStyle = v.color;
      c.beginPath();
      let pen = false, lx = -1;
      for (let k = 0; k < hist.len; k++) {
        const i = (hist.head - hist.len + k + HISTORY_LEN) % HISTORY_LEN;
        if (hist.t[i] < t0) continue;
        const val = hist[key][i];
        if (!isFinite(val)) { pen = false; continue; }
        const x = X(hist.t[i]);
        if (pen && x - lx < 0.5 && k !== hist.len - 1) continue;  // at most two points a pixel
        if (pen) c.lineTo(x, Y(val)); else c.moveTo(x, Y(val));
        pen = true;
        lx = x;
      }
      c.stroke();
    }
  }

  function drawPlots() {
    const t = state.t;
    drawPlot($('plot-alt'), 'alt', t);
    drawPlot($('plot-speed'), 'speed', t);
    drawPlot($('plot-err'), 'err', t);
  }

  // ---- one frame -------------------------------------------------------------------------
  // Drawn only when something changed (a status arrived, the view moved, a vehicle is still
  // gliding to its latest position); each frame's work is measured on the performance timeline
  // as "station-frame" (the browser tests read it) and kept in state.frame_ms (the last 256).
  state.frame_ms = [];
  let lastAgeRefresh = 0;
  function frame(now) {
    requestAnimationFrame(frame);
    const ageDue = now - lastAgeRefresh > 250;  // the link's age counts up between messages
    if (!dirty.map && !dirty.panels && !dirty.plots && !ageDue) return;
    const t0 = performance.now();
    if (dirty.map) dirty.map = drawMap(now);
    if (dirty.panels || ageDue) {
      updatePanels();
      dirty.panels = false;
      lastAgeRefresh = now;
    }
    if (dirty.plots) {
      drawPlots();
      dirty.plots = false;
    }
    const t1 = performance.now();
    state.frames++;
    state.frame_ms.push(t1 - t0);
    if (state.frame_ms.length > 256) state.frame_ms.shift();
    performance.measure('station-frame', {start: t0, end: t1});
    // The timeline keeps what it is given: bounded, the observer has had them.
    if (state.frames % 1000 === 0) performance.clearMeasures('station-frame');
  }

  // ---- map interaction: wheel zoom about the pointer, drag to pan, drop files ------------
  map.addEventListener('wheel', (e) => {
    e.preventDefault();
    const r = map.getBoundingClientRect();
    const x = e.clientX - r.left, y = e.clientY - r.top;
    const [n, east] = toWorld(x, y);
    const f = Math.exp(-e.deltaY * 0.0015);
    state.view.scale = Math.min(200, Math.max(0.02, state.view.scale * f));
    // Keep the point under the pointer where it is.
    state.view.north = n + (y - mapH / 2) / state.view.scale;
    state.view.east = east - (x - mapW / 2) / state.view.scale;
    state.view.fitted = true;
    dirty.map = true;
  }, {passive: false});

  let drag = null;
  map.addEventListener('pointerdown', (e) => {
    const r = map.getBoundingClientRect();
    const hit = vehicleAt(e.clientX - r.left, e.clientY - r.top);
    if (hit) select(hit);
    drag = {x: e.clientX, y: e.clientY, north: state.view.north, east: state.view.east};
    map.setPointerCapture(e.pointerId);
    map.classList.add('dragging');
  });
  map.addEventListener('pointermove', (e) => {
    const r = map.getBoundingClientRect();
    const [n, east] = toWorld(e.clientX - r.left, e.clientY - r.top);
    setText($('map-cursor'), 'N ' + n.toFixed(1) + ' E ' + east.toFixed(1) + ' m');
    if (!drag) return;
    state.view.east = drag.east - (e.clientX - drag.x) / state.view.scale;
    state.view.north = drag.north + (e.clientY - drag.y) / state.view.scale;
    $('follow').checked = false;
    dirty.map = true;
  });
  const endDrag = () => {
    drag = null;
    map.classList.remove('dragging');
  };
  map.addEventListener('pointerup', endDrag);
  map.addEventListener('pointercancel', endDrag);
  dropTarget(map, (e) => {
    const r = map.getBoundingClientRect();
    return vehicleAt(e.clientX - r.left, e.clientY - r.top);
  });

  // ---- the command box: the console's lines, completed from the hello --------------------
  let commandWords = [];  // the command names
  let vclWords = [];      // VCL keywords (after vcl, insert, replace)
  let argWords = {};      // command -> the words its arguments complete to
  const history = [];
  let historyAt = 0;

  function words(x) {
    if (Array.isArray(x)) return x.map(String);
    if (typeof x === 'string') return x.split(/[|\s]+/).filter(Boolean);
    return [];
  }

  // The hello's completions (docs/station.md): command names, VCL keywords and, per command,
  // one entry per argument position (the last repeats): words, or "VCL", "COMMAND", "FILE".
  function buildCompletions(hello) {
    const comp = hello.completions || {};
    const commands = Array.isArray(hello.commands) ? hello.commands : [];
    commandWords = words(comp.commands);
    if (!commandWords.length)
      commandWords = commands.map((c) => (typeof c === 'string' ? c : c.name)).filter(Boolean);
    vclWords = words(comp.vcl);
    argWords = comp.args && typeof comp.args === 'object' ? comp.args : {};
  }

  // The words the last word of `before` may become.
  function candidates(before) {
    const parts = before.replace(/^\s+/, '').split(/\s+/);
    const word = parts[parts.length - 1];
    const first = parts[0];
    let pool = [];
    if (parts.length === 1) {
      pool = commandWords;
    } else if (first === 'use') {
      pool = state.order;
    } else if (first === 'peg' && parts.length === 2 && !argWords.peg) {
      pool = ['start', 'status', 'wait', 'stop'];
    } else {
      const positions = Array.isArray(argWords[first]) ? argWords[first] : [];
      const entry = positions.length ? positions[Math.min(parts.length - 2, positions.length - 1)]
                                     : null;
      if (entry === 'VCL') pool = vclWords;
      else if (entry === 'COMMAND') pool = commandWords;
      else if (Array.isArray(entry)) pool = words(entry);
    }
    return {word, list: pool.filter((w) => w.startsWith(word) && w !== word).slice(0, 40)};
  }

  const input = $('command-input');
  const list = $('completion-list');
  let active = -1;

  function showCompletions() {
    const before = input.value.slice(0, input.selectionStart);
    const {list: found} = candidates(before);
    list.textContent = '';
    active = -1;
    const {word} = candidates(before);
    if (!found.length || !word) {
      list.hidden = true;
      return;
    }
    for (const w of found) {
      const li = document.createElement('li');
      li.textContent = w;
      li.addEventListener('mousedown', (e) => {
        e.preventDefault();
        complete(w);
      });
      list.appendChild(li);
    }
    list.hidden = false;
  }

  function complete(w) {
    const pos = input.selectionStart;
    const before = input.value.slice(0, pos);
    const {word} = candidates(before);
    const rest = input.value.slice(pos);
    input.value = before.slice(0, before.length - word.length) + w + ' ' + rest.trimStart();
    const at = before.length - word.length + w.length + 1;
    input.setSelectionRange(at, at);
    showCompletions();
  }

  input.addEventListener('input', showCompletions);
  input.addEventListener('blur', () => { list.hidden = true; });
  input.addEventListener('keydown', (e) => {
    const items = list.hidden ? [] : Array.from(list.children);
    if (e.key === 'Tab') {
      e.preventDefault();
      if (!items.length) showCompletions();
      const now = list.hidden ? [] : Array.from(list.children);
      if (now.length === 1) complete(now[0].textContent);
      else if (now.length) complete(now[Math.max(0, active)].textContent);
    } else if (e.key === 'ArrowDown' && items.length) {
      e.preventDefault();
      active = (active + 1) % items.length;
      items.forEach((li, i) => li.classList.toggle('active', i === active));
    } else if (e.key === 'ArrowUp' && items.length) {
      e.preventDefault();
      active = (active - 1 + items.length) % items.length;
      items.forEach((li, i) => li.classList.toggle('active', i === active));
    } else if (e.key === 'Enter' && items.length && active >= 0) {
      e.preventDefault();
      complete(items[active].textContent);
    } else if (e.key === 'ArrowUp' && history.length) {
      e.preventDefault();
      historyAt = Math.max(0, historyAt - 1);
      input.value = history[historyAt];
    } else if (e.key === 'ArrowDown' && history.length) {
      e.preventDefault();
      historyAt = Math.min(history.length, historyAt + 1);
      input.value = history[historyAt] || '';
    } else if (e.key === 'Escape') {
      list.hidden = true;
    }
  });

  $('command-form').addEventListener('submit', (e) => {
    e.preventDefault();
    const line = input.value.trim();
    if (!line) return;
    if (sendLine(line) !== null) {
      if (history[history.length - 1] !== line) history.push(line);
      if (history.length > 200) history.shift();
      historyAt = history.length;
      input.value = '';
      list.hidden = true;
    }
  });

  // ---- buttons ---------------------------------------------------------------------------
  for (const b of document.querySelectorAll('button.cmd')) {
    b.addEventListener('click', () => sendLine(b.dataset.line));
  }
  $('btn-take').addEventListener('click', () => sendLine('take'));
  $('btn-release').addEventListener('click', () => sendLine('release'));
  $('btn-fit').addEventListener('click', fit);
  $('vehicle-select').addEventListener('change', (e) => select(e.target.value));
  window.addEventListener('resize', resize);

  window.station = {state, send: sendLine, sendFile, fit, select, toScreen, toWorld};

  resize();
  setAuthority('', false);
  connect();
  requestAnimationFrame(frame);
})();
