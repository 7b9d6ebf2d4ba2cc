// The dashboard: draws the state the server pushes on /ws and sends commands with the token the
// page was opened with (?token=...). Plain browser JavaScript, no library, nothing fetched.
'use strict';

const token = new URLSearchParams(location.search).get('token') || '';
const selected = new Set();
let state = { vehicles: [], links: [], volume: null };
let socket = null;
let nextRequest = 1;
let drawPending = false;
const pending = new Map(); // request id -> what was asked

const $ = (id) => document.getElementById(id);
const fmt = (v, d = 2) => (v === null || v === undefined ? '-' : Number(v).toFixed(d));
const fmtVec = (v, d = 2) => (v ? v.map((x) => fmt(x, d)).join(' ') : '-');

function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onopen = () => setConnection('connected', 'ok');
  socket.onclose = () => {
    setConnection('disconnected', 'lost');
    setTimeout(connect, 1000);
  };
  socket.onmessage = (e) => {
    const m = JSON.parse(e.data);
    if (m.op === 'state') {
      // Drawn at the next frame, the newest state only: a page busy drawing never falls behind
      // the server, it skips states instead.
      state = m;
      if (!drawPending) {
        drawPending = true;
        requestAnimationFrame(() => {
          drawPending = false;
          render();
        });
      }
    } else if (m.op === 'answer') {
      showAnswer(m);
    } else if (m.op === 'refused') {
      showRefusal(m);
    }
  };
}

function setConnection(text, cls) {
  const c = $('connection');
  c.textContent = text;
  c.dataset.state = text;
  c.className = `badge ${cls}`;
}

function render() {
  $('summary').textContent = `${state.vehicles.length} vehicles`;
  renderTable();
  renderLinks();
  drawMap();
}

function healthText(v) {
  const parts = [];
  if (v.failsafe) parts.push(`failsafe: ${v.failsafe.cause} → ${v.failsafe.action}`);
  if (v.failsafe_present && v.failsafe_present.length) parts.push(`now: ${v.failsafe_present.join(', ')}`);
  if (v.health) parts.push(`health 0x${v.health.toString(16)}`);
  return parts.length ? parts.join('; ') : 'ok';
}

function renderTable() {
  const body = $('vehicles').tBodies[0];
  const rows = state.vehicles.map((v) => {
    const tr = document.createElement('tr');
    tr.dataset.id = v.id;
    tr.dataset.state = v.state;
    tr.dataset.mode = v.mode;
    const cells = [
      `<input type="checkbox" class="pick" ${selected.has(v.id) ? 'checked' : ''}>`,
      v.id, v.mode, v.state, v.link, fmtVec(v.position_m), fmtVec(v.disturbance_m_s2, 3),
      fmt(v.last_seen_s, 1), healthText(v),
    ];
    const classes = ['', 'num', 'mode', 'state', 'link', 'num position', 'num', 'num', 'health'];
    tr.innerHTML = cells.map((c, i) => `<td class="${classes[i]}">${c}</td>`).join('');
    tr.querySelector('.pick').onchange = (e) => {
      if (e.target.checked) selected.add(v.id); else selected.delete(v.id);
    };
    return tr;
  });
  body.replaceChildren(...rows);
}

function renderLinks() {
  const body = $('links').tBodies[0];
  body.replaceChildren(...state.links.map((l) => {
    const tr = document.createElement('tr');
    tr.innerHTML = [l.vehicle, l.frames_good, l.frames_bad_checksum, l.packets_bad,
      fmt(l.bytes_per_s_up, 0), fmt(l.bytes_per_s_down, 0), l.delivery_failures, l.retries,
      fmt(l.latency_estimate_s, 3)].map((c) => `<td class="num">${c}</td>`).join('');
    return tr;
  }));
}

const colours = { LOST: '#e52a2a', CONFLICT: '#d933d9' };

function drawMap() {
  const canvas = $('map');
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  // The view fits the vehicles, their references and trails with a metre around them (the flight
  // volume, usually much larger, is drawn where it falls in view; with no vehicle, the view is it).
  let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
  const grow = (p) => {
    for (let k = 0; k < 2; ++k) {
      lo[k] = Math.min(lo[k], p[k] - 1);
      hi[k] = Math.max(hi[k], p[k] + 1);
    }
  };
  for (const v of state.vehicles) {
    if (v.position_m) grow(v.position_m);
    if (v.reference_m) grow(v.reference_m);
    for (const p of v.trail || []) grow(p);
  }
  if (lo[0] === Infinity) {
    lo = state.volume ? state.volume.min_m.slice(0, 2) : [-2, -2];
    hi = state.volume ? state.volume.max_m.slice(0, 2) : [2, 2];
  }
  const pad = 24;
  const scale = Math.min((canvas.width - 2 * pad) / (hi[0] - lo[0]),
    (canvas.height - 2 * pad) / (hi[1] - lo[1]));
  const px = (p) => [pad + (p[0] - lo[0]) * scale, canvas.height - pad - (p[1] - lo[1]) * scale];
  // A metre grid.
  ctx.strokeStyle = '#20252c';
  ctx.fillStyle = '#5a636e';
  for (let x = Math.ceil(lo[0] - 2); x <= hi[0] + 2; ++x) {
    const [gx] = px([x, 0]);
    ctx.beginPath(); ctx.moveTo(gx, 0); ctx.lineTo(gx, canvas.height); ctx.stroke();
    ctx.fillText(`${x}`, gx + 2, canvas.height - 4);
  }
  for (let y = Math.ceil(lo[1] - 2); y <= hi[1] + 2; ++y) {
    const [, gy] = px([0, y]);
    ctx.beginPath(); ctx.moveTo(0, gy); ctx.lineTo(canvas.width, gy); ctx.stroke();
    ctx.fillText(`${y}`, 2, gy - 2);
  }
  if (state.volume) {
    const a = px(state.volume.min_m), b = px(state.volume.max_m);
    ctx.strokeStyle = '#8a6d1f';
    ctx.setLineDash([6, 4]);
    ctx.strokeRect(a[0], b[1], b[0] - a[0], a[1] - b[1]);
    ctx.setLineDash([]);
  }
  for (const v of state.vehicles) {
    if (!v.position_m) continue;
    const colour = colours[v.state] || (v.airborne ? '#2fbf4f' : '#8c949e');
    if (v.trail && v.trail.length > 1) {
      ctx.strokeStyle = colour;
      ctx.globalAlpha = 0.5;
      ctx.beginPath();
      v.trail.forEach((p, i) => (i ? ctx.lineTo(...px(p)) : ctx.moveTo(...px(p))));
      ctx.stroke();
      ctx.globalAlpha = 1;
    }
    const at = px(v.position_m);
    if (v.reference_m) {
      ctx.strokeStyle = '#f2bf1a';
      ctx.setLineDash([3, 3]);
      ctx.beginPath();
      ctx.moveTo(...at);
      ctx.lineTo(...px(v.reference_m));
      ctx.stroke();
      ctx.setLineDash([]);
    }
    ctx.fillStyle = colour;
    ctx.beginPath();
    ctx.arc(at[0], at[1], 7, 0, 2 * Math.PI);
    ctx.fill();
    ctx.fillStyle = '#e4e7eb';
    ctx.font = '13px system-ui';
    ctx.fillText(`${v.id}  z ${fmt(v.position_m[2], 1)} m`, at[0] + 9, at[1] - 9);
  }
}

function ask(kind) {
  const vehicles = [...selected].sort((a, b) => a - b);
  if (!vehicles.length) {
    showRefusal({ message: 'select at least one vehicle' });
    return;
  }
  $('confirm-text').textContent = `${kind} vehicles ${vehicles.join(', ')}?`;
  const dialog = $('confirm');
  dialog.onclose = () => {
    if (dialog.returnValue !== 'ok') return;
    const request = nextRequest++;
    pending.set(request, { kind, vehicles });
    socket.send(JSON.stringify({ op: 'command', token, request, kind, vehicles }));
  };
  dialog.showModal();
}

function showAnswer(m) {
  const asked = pending.get(m.request);
  pending.delete(m.request);
  for (const o of m.outcomes) {
    const li = document.createElement('li');
    li.className = o.result;
    li.dataset.vehicle = o.vehicle;
    li.dataset.result = o.result;
    li.textContent = `${asked ? asked.kind : 'command'} → vehicle ${o.vehicle}: ${o.result}` +
      (o.reason ? ` (${o.reason})` : '') + (o.mode_after ? `, now ${o.mode_after}` : '');
    $('answers').prepend(li);
  }
}

function showRefusal(m) {
  const li = document.createElement('li');
  li.className = 'refused';
  li.dataset.result = 'refused';
  li.textContent = `refused: ${m.message}`;
  $('answers').prepend(li);
}

$('select-all').onchange = (e) => {
  for (const v of state.vehicles) {
    if (e.target.checked) selected.add(v.id); else selected.delete(v.id);
  }
  renderTable();
};
for (const b of document.querySelectorAll('#commands button')) {
  b.disabled = !token;
  b.onclick = () => ask(b.dataset.kind);
}
if (token) {
  $('access').textContent = 'commands enabled';
  $('access').dataset.access = 'commands';
}
connect();
