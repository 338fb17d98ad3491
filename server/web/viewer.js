// pdr viewer: sessions list, a session's trajectory to scale, live growth over the live
// WebSocket, exports. Plain browser JavaScript, no dependencies, served by pdr-server from
// assets built into the binary. The token (read scope is enough) comes from ?token= or the
// form, and is kept in this browser's localStorage only.
'use strict';

const state = { token: '', socket: null, poses: [], session: null, redraw: false, loading: false };

// ---- token and REST -------------------------------------------------------------------------

function initToken() {
  const params = new URLSearchParams(location.search);
  if (params.has('token')) localStorage.setItem('pdr-token', params.get('token'));
  state.token = localStorage.getItem('pdr-token') || '';
  document.getElementById('token').value = state.token;
  document.getElementById('token-form').addEventListener('submit', (event) => {
    event.preventDefault();
    state.token = document.getElementById('token').value.trim();
    localStorage.setItem('pdr-token', state.token);
    route();
  });
}

function showError(text) {
  const box = document.getElementById('error');
  box.textContent = text;
  box.hidden = !text;
}

// Fetches a REST path; throws an Error whose message is the server's {code, message}.
async function api(path, as = 'json') {
  const headers = state.token ? { Authorization: 'Bearer ' + state.token } : {};
  let response;
  try {
    response = await fetch(path, { headers });
  } catch (e) {
    throw new Error('cannot reach the server (' + e.message + ')');
  }
  if (!response.ok) {
    let detail = response.statusText;
    try {
      const body = await response.json();
      detail = body.code + ': ' + body.message;
    } catch (e) { /* not JSON: keep the status text */ }
    const hint = response.status === 401 ? ' (enter a read token above)' : '';
    throw new Error(response.status + ' ' + detail + hint);
  }
  return as === 'json' ? response.json() : response.blob();
}

// ---- formatting -----------------------------------------------------------------------------

function el(tag, attrs = {}, children = []) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'text') node.textContent = v;
    else if (k === 'class') node.className = v;
    else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c);
  return node;
}

function secondsText(seconds) {
  if (!isFinite(seconds)) return '';
  const m = Math.floor(seconds / 60);
  return (m ? m + ' min ' : '') + Math.round(seconds - 60 * m) + ' s';
}

// Wall-clock time the session was open (a replay at 4x is open a quarter of its recording).
function duration(startIso, endIso) {
  return secondsText(((endIso ? Date.parse(endIso) : Date.now()) - Date.parse(startIso)) / 1000);
}

function pathLength(poses) {
  let sum = 0;
  for (let i = 1; i < poses.length; i++) {
    sum += Math.hypot(poses[i].x - poses[i - 1].x, poses[i].y - poses[i - 1].y);
  }
  return sum;
}

// ---- sessions list --------------------------------------------------------------------------

async function showSessions() {
  const app = document.getElementById('app');
  const page = await api('/v1/sessions?limit=100');
  const rows = page.sessions.map((s) => {
    const distance = el('td', { class: 'num', text: '…' });
    // Distance is the drawn path's length (downsampled to 500 points: shape kept).
    api('/v1/sessions/' + encodeURIComponent(s.id) + '/trajectory?format=json&max_points=500')
      .then((t) => { distance.textContent = pathLength(t.poses).toFixed(1) + ' m'; })
      .catch(() => { distance.textContent = '–'; });
    return el('tr', {}, [
      el('td', {}, [el('a', { href: '#/sessions/' + s.id, text: s.id.slice(0, 12) })]),
      el('td', { text: s.device_id }),
      el('td', { text: s.started_at }),
      el('td', { class: 'num', text: duration(s.started_at, s.ended_at) }),
      distance,
      el('td', { class: s.live ? 'status-active' : '', text: s.live ? 'live' : s.status }),
      el('td', { text: s.placement + ' / ' + s.estimator_mode }),
    ]);
  });
  const head = el('tr', {}, ['session', 'device', 'start', 'duration', 'distance', 'status',
                             'estimator'].map((h) => el('th', { text: h })));
  app.replaceChildren(el('h2', { text: 'Sessions' }),
                      rows.length ? el('table', { id: 'sessions' }, [head, ...rows])
                                  : el('p', { text: 'No sessions yet.' }));
}

// ---- drawing --------------------------------------------------------------------------------

const SVG_NS = 'http://www.w3.org/2000/svg';
const PLOT = { width: 760, height: 560, margin: 40 };

function svgEl(tag, attrs = {}) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  return node;
}

// 1, 2 or 5 times a power of ten, about `lines` of them over span_m.
function niceStep(span, lines) {
  const raw = span / lines;
  const decade = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const f of [1, 2, 5]) if (f * decade >= raw) return f * decade;
  return 10 * decade;
}

// Same scale on both axes, data centred, 6 % padding, at least 2 m shown.
function layout(poses) {
  let minX = 0, maxX = 0, minY = 0, maxY = 0;
  poses.forEach((p, i) => {
    if (i === 0 || p.x < minX) minX = p.x;
    if (i === 0 || p.x > maxX) maxX = p.x;
    if (i === 0 || p.y < minY) minY = p.y;
    if (i === 0 || p.y > maxY) maxY = p.y;
  });
  const pad = 0.06 * Math.max(maxX - minX, maxY - minY);
  const spanX = Math.max(maxX - minX + 2 * pad, 2);
  const spanY = Math.max(maxY - minY + 2 * pad, 2);
  const w = PLOT.width - 2 * PLOT.margin, h = PLOT.height - 2 * PLOT.margin;
  const s = Math.min(w / spanX, h / spanY);
  const ox = PLOT.margin + w / 2 - s * (minX + maxX) / 2;
  const oy = PLOT.margin + h / 2 + s * (minY + maxY) / 2;
  return { s, ox, oy, w, h, step: niceStep(Math.max(w, h) / s, 8),
           px: (x) => ox + s * x, py: (y) => oy - s * y };
}

function drawGrid(svg, l) {
  const left = PLOT.margin, top = PLOT.margin, right = left + l.w, bottom = top + l.h;
  const grid = svgEl('g', { class: 'grid', stroke: '#e3e3e3' });
  const labels = svgEl('g', { fill: '#777', 'font-size': 10 });
  for (let x = Math.ceil((left - l.ox) / l.s / l.step) * l.step; l.px(x) <= right; x += l.step) {
    grid.append(svgEl('line', { x1: l.px(x), y1: top, x2: l.px(x), y2: bottom }));
    const t = svgEl('text', { x: l.px(x), y: bottom + 13, 'text-anchor': 'middle' });
    t.textContent = +x.toFixed(6);
    labels.append(t);
  }
  for (let y = Math.ceil((l.oy - bottom) / l.s / l.step) * l.step; l.py(y) >= top; y += l.step) {
    grid.append(svgEl('line', { x1: left, y1: l.py(y), x2: right, y2: l.py(y) }));
    const t = svgEl('text', { x: left - 4, y: l.py(y) + 3, 'text-anchor': 'end' });
    t.textContent = +y.toFixed(6);
    labels.append(t);
  }
  svg.append(grid, labels);
}

function drawScaleBar(svg, l) {
  const length = l.step * l.s;
  const x1 = PLOT.margin + l.w - 12 - length, y = PLOT.margin + l.h - 14;
  svg.append(svgEl('line', { class: 'scale-bar', 'data-length-m': l.step, x1, y1: y,
                             x2: x1 + length, y2: y, stroke: '#000', 'stroke-width': 3 }));
  const t = svgEl('text', { x: x1 + length / 2, y: y - 6, 'text-anchor': 'middle', 'font-size': 12 });
  t.textContent = +l.step.toFixed(6) + ' m';
  svg.append(t);
}

// Anchor heading: azimuth of nav +x clockwise from north, so north is at +heading
// counter-clockwise from +x in the (x right, y up) drawing.
function drawNorth(svg, l, headingDeg) {
  const a = headingDeg * Math.PI / 180, dx = Math.cos(a), dy = -Math.sin(a);
  const cx = PLOT.margin + l.w - 30, cy = PLOT.margin + 34;
  const g = svgEl('g', { class: 'north-arrow', 'data-heading-deg': headingDeg });
  g.append(svgEl('line', { x1: cx - 18 * dx, y1: cy - 18 * dy, x2: cx + 18 * dx, y2: cy + 18 * dy,
                           stroke: '#000', 'stroke-width': 2 }));
  const tx = cx + 18 * dx, ty = cy + 18 * dy;
  g.append(svgEl('polygon', { points: `${tx},${ty} ${tx - 8 * dx - 4 * dy},${ty - 8 * dy + 4 * dx} ` +
                                      `${tx - 8 * dx + 4 * dy},${ty - 8 * dy - 4 * dx}` }));
  const t = svgEl('text', { x: tx + 8 * dx, y: ty + 8 * dy + 4, 'text-anchor': 'middle',
                            'font-weight': 'bold', 'font-size': 12 });
  t.textContent = 'N';
  g.append(t);
  svg.append(g);
}

function drawPath(svg, l, poses) {
  const points = poses.map((p) => l.px(p.x).toFixed(2) + ',' + l.py(p.y).toFixed(2)).join(' ');
  svg.append(svgEl('polyline', { class: 'series', 'data-label': 'trajectory', points, fill: 'none',
                                 stroke: '#1f77b4', 'stroke-width': 1.6 }));
  // Stance points: where the foot (or step) came to rest, the first pose of each stance.
  const stance = svgEl('g', { class: 'stance', fill: '#ff7f0e' });
  poses.forEach((p, i) => {
    if (p.stance && (i === 0 || !poses[i - 1].stance)) {
      stance.append(svgEl('circle', { cx: l.px(p.x), cy: l.py(p.y), r: 2 }));
    }
  });
  svg.append(stance);
  const first = poses[0], last = poses[poses.length - 1];
  svg.append(svgEl('circle', { class: 'start', cx: l.px(first.x), cy: l.py(first.y), r: 5,
                               fill: '#fff', stroke: '#1f77b4', 'stroke-width': 2 }));
  svg.append(svgEl('rect', { class: 'end', x: l.px(last.x) - 5, y: l.py(last.y) - 5, width: 10,
                             height: 10, fill: '#1f77b4' }));
}

function draw() {
  state.redraw = false;
  const svg = document.getElementById('plot');
  if (!svg) return;
  const poses = state.poses;
  const l = layout(poses);
  const panel = svgEl('g', { class: 'panel', 'data-px-per-m': l.s, 'data-origin-px': l.ox + ' ' + l.oy,
                             'data-poses': poses.length });
  panel.append(svgEl('rect', { x: PLOT.margin, y: PLOT.margin, width: l.w, height: l.h,
                               fill: '#fff', stroke: '#999' }));
  drawGrid(panel, l);
  if (poses.length) drawPath(panel, l, poses);
  drawScaleBar(panel, l);
  if (state.session && state.session.anchor) drawNorth(panel, l, state.session.anchor.heading);
  svg.replaceChildren(panel);
  const info = document.getElementById('path-info');
  if (info) {
    // Duration walked, from the poses' device times: it grows with a live session.
    const walked_s = poses.length > 1 ? poses[poses.length - 1].t - poses[0].t : 0;
    info.textContent = poses.length + ' poses over ' + secondsText(walked_s) + ', ' +
                       pathLength(poses).toFixed(1) + ' m drawn';
  }
}

function scheduleDraw() {
  if (state.redraw) return;
  state.redraw = true;
  requestAnimationFrame(draw);
}

// ---- session page ---------------------------------------------------------------------------

function exportLink(id, format, label, enabled) {
  const a = el('a', { href: '#', text: label, 'data-format': format });
  if (!enabled) {
    a.setAttribute('title', 'needs the session\'s geographic anchor');
    a.classList.add('disabled');
  }
  a.addEventListener('click', async (event) => {
    event.preventDefault();
    try {
      const blob = await api('/v1/sessions/' + encodeURIComponent(id) + '/trajectory?format=' + format, 'blob');
      const url = URL.createObjectURL(blob);
      const save = el('a', { href: url, download: id + '.' + (format === 'geojson' ? 'geojson' : format) });
      document.body.append(save);
      save.click();
      save.remove();
      URL.revokeObjectURL(url);
    } catch (e) {
      showError('export ' + format + ': ' + e.message);
    }
  });
  return a;
}

function poseFromArray(a) {
  return { t: a[0] / 1e6, x: a[1], y: a[2], z: a[3], stance: !!a[11] };
}

function openLive(id) {
  const scheme = location.protocol === 'https:' ? 'wss://' : 'ws://';
  const url = scheme + location.host + '/v1/sessions/' + encodeURIComponent(id) + '/live' +
              (state.token ? '?token=' + encodeURIComponent(state.token) : '');
  const socket = new WebSocket(url);
  const badge = { textContent: 'connecting', className: '' };  // the page is not drawn yet
  state.liveBadge = badge;
  const setBadge = (text, cls) => {
    badge.textContent = text;
    badge.className = cls;
    const shown = document.getElementById('live-state');
    if (shown) { shown.textContent = text; shown.className = cls; }
  };
  state.socket = socket;
  socket.onmessage = (event) => {
    let message;
    try { message = JSON.parse(event.data); } catch (e) { return; }
    if (message.type === 'poses') {
      const last = state.poses.length ? state.poses[state.poses.length - 1].t : -Infinity;
      for (const a of message.poses) {
        const p = poseFromArray(a);
        if (p.t > last) state.poses.push(p);  // the stored part may overlap the first message
      }
      if (!state.loading) scheduleDraw();
    } else if (message.type === 'ended') {
      setBadge('ended', 'ended-badge');
    } else if (message.type === 'error') {
      showError('live: ' + message.code + ': ' + message.message);
    }
  };
  socket.onopen = () => setBadge('live', 'live-badge');
  socket.onerror = () => showError('live view: the WebSocket failed (token or session?)');
  socket.onclose = (event) => {
    if (badge.textContent === 'live' && event.code !== 1000) {
      showError('live view closed (code ' + event.code + (event.reason ? ': ' + event.reason : '') + ')');
    }
    if (badge.textContent === 'live') setBadge('closed', 'ended-badge');
  };
}

async function showSession(id) {
  const app = document.getElementById('app');
  const session = await api('/v1/sessions/' + encodeURIComponent(id));
  state.session = session;
  state.poses = [];
  // Subscribe before reading the stored part, so no pose falls between the two.
  state.loading = true;
  if (session.live) openLive(id);
  const trajectory = await api('/v1/sessions/' + encodeURIComponent(id) + '/trajectory?format=json');
  const live = state.poses;
  state.poses = trajectory.poses.map((p) => ({ t: p.t, x: p.x, y: p.y, z: p.z, stance: p.stance }));
  const stored_until = state.poses.length ? state.poses[state.poses.length - 1].t : -Infinity;
  for (const p of live) if (p.t > stored_until) state.poses.push(p);
  state.loading = false;
  const anchored = !!session.anchor;
  app.replaceChildren(
      el('h2', {}, ['Session ' + session.id + ' ', el('span', { id: 'live-state', text: state.liveBadge ? state.liveBadge.textContent : session.status,
                                            class: state.liveBadge ? state.liveBadge.className : '' })]),
      el('div', { class: 'meta' }, [
        el('span', { text: 'device ' + session.device_id }),
        el('span', { text: 'start ' + session.started_at }),
        el('span', { text: 'open ' + duration(session.started_at, session.ended_at) }),
        el('span', { text: session.placement + ' / ' + session.estimator_mode }),
        el('span', { id: 'path-info' }),
      ]),
      el('div', { class: 'exports' }, ['export: ', exportLink(id, 'geojson', 'GeoJSON', anchored),
                                        exportLink(id, 'gpx', 'GPX', anchored),
                                        exportLink(id, 'csv', 'CSV', true)]),
  );
  const svg = svgEl('svg', { id: 'plot', width: PLOT.width, height: PLOT.height,
                             viewBox: `0 0 ${PLOT.width} ${PLOT.height}` });
  app.append(svg, el('p', { class: 'meta', text: 'Seen from above, metres, navigation frame ' +
                                                 '(x right, y up). Circle: start, square: end, ' +
                                                 'orange dots: stance points.' }));
  draw();
}

// ---- routing --------------------------------------------------------------------------------

async function route() {
  if (state.socket) { state.socket.close(); state.socket = null; }
  state.liveBadge = null;
  showError('');
  const match = location.hash.match(/^#\/sessions\/([^/?]+)/);
  try {
    if (match) await showSession(decodeURIComponent(match[1]));
    else await showSessions();
  } catch (e) {
    document.getElementById('app').replaceChildren(el('p', { text: 'Nothing to show.' }));
    showError(e.message);
  }
}

initToken();
window.addEventListener('hashchange', route);
route();
