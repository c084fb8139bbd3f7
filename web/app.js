// The dashboard: controls bound to haptic-server's REST API, five live charts fed by
// the experiment's WebSocket stream, and a status line.
//
// Data path: WebSocket frame → ring buffers (ring.js) → once per animation frame,
// setData on each chart (charts.js). Nothing is drawn per message.
import { get, post, patch, del, setToken, ApiError } from './api.js';
import { Columns } from './ring.js';
import { Charts, COLUMNS } from './charts.js';
import { Stream } from './stream.js';
import {
  buildMaterialEditor, readMaterial, materialKind, buildProfileEditor, readOperator, currentProfileOf,
  drawPreview, parseValue, showError, clearErrors, setDefaults, editedValue, showValue,
} from './forms.js';

const $ = (id) => document.getElementById(id);
const SAMPLE_HZ = 1000;   // rows per simulated second
const FRAME_HZ = 30;      // frames per wall second

const state = {
  id: new URLSearchParams(location.search).get('experiment') || localStorage.getItem('haptics.experiment') || 'default',
  experiments: [],
  view: null,        // GET /experiments/{id}
  stream: null,
  lastT: -1,
  status: null,
  conn: 'connecting',
  job: null,
  liveForce: 0,
  holding: false,
};

// Ring capacity: the widest window (20 s) at SAMPLE_HZ, with margin.
const ring = new Columns(COLUMNS, 24 * SAMPLE_HZ);
const charts = new Charts(ring, { windowS: Number($('window').value) });

// Measurements, read by the browser test (tests/web/dashboard.test.mjs) and shown in
// the status line: animation-frame intervals and the time each frame spends in
// setData + drawing.
const perf = { intervals: [], work: [], lastFrame: 0, frames: 0, telemetryFrames: 0, rows: 0, maxKeep: 900 };
const median = (a) => {
  if (!a.length) return NaN;
  const s = [...a].sort((x, y) => x - y);
  return s[Math.floor(s.length / 2)];
};
window.__dashboard = {
  ring, charts, state, perf,
  stats() {
    return {
      frames: perf.frames,
      medianFrameIntervalMs: median(perf.intervals),
      medianFrameWorkMs: median(perf.work),
      p95FrameWorkMs: (() => { const s = [...perf.work].sort((a, b) => a - b); return s[Math.floor(s.length * 0.95)] ?? NaN; })(),
      setDataCalls: charts.setDataCalls,
      telemetryFrames: perf.telemetryFrames,
      rows: perf.rows,
      points: { ...charts.points },
      conn: state.conn,
      experiment: state.id,
    };
  },
  resetPerf() { perf.intervals.length = 0; perf.work.length = 0; },
  last(col) { return ring.last(col); },
  window(col, n) { const v = ring.view(col); return Array.from(v.slice(Math.max(0, v.length - n))); },
};

// --- Rendering: one setData per chart per animation frame ------------------------

function onFrame(now) {
  if (perf.lastFrame) {
    perf.intervals.push(now - perf.lastFrame);
    if (perf.intervals.length > perf.maxKeep) perf.intervals.shift();
  }
  perf.lastFrame = now;
  const t0 = performance.now();
  const before = charts.setDataCalls;
  charts.frame(now);
  if (charts.setDataCalls !== before) {
    // uPlot commits its redraw in a microtask queued by setData; this one runs after it.
    queueMicrotask(() => {
      perf.work.push(performance.now() - t0);
      if (perf.work.length > perf.maxKeep) perf.work.shift();
    });
  }
  perf.frames++;
  requestAnimationFrame(onFrame);
}
requestAnimationFrame(onFrame);

// --- Status line -------------------------------------------------------------

function setPill(el, text, st) {
  el.textContent = text;
  el.dataset.state = st;
}

function renderStatus() {
  const s = state.status;
  const conn = state.conn;
  setPill($('st-conn'), conn === 'open' ? 'connected' : conn === 'reconnecting' ? 'reconnecting…' : conn, conn);
  if (s) {
    setPill($('st-state'), `${state.id}: ${s.state}`, s.state);
    $('st-t').textContent = `t = ${Number(s.t).toFixed(2)} s`;
    const r = s.stats?.recent_sim_wall_ratio;
    $('st-ratio').textContent = `sim/wall ${Number.isFinite(r) ? r.toFixed(3) : '–'} (×${s.speed}${s.fast ? ', fast' : ''})`;
    $('st-overruns').textContent = `overruns ${s.stats?.overruns ?? '–'}`;
  } else {
    setPill($('st-state'), `${state.id}: –`, 'unknown');
  }
  const srv = s?.drops?.frames ?? 0;
  const missed = state.stream?.missedFrames ?? 0;
  $('st-drops').textContent = `dropped ${srv} frames (server) · ${missed} missed`;
}
setInterval(() => {
  const m = median(perf.work), i = median(perf.intervals);
  $('st-render').textContent = Number.isFinite(m) ? `frame ${m.toFixed(1)} ms work, ${i.toFixed(1)} ms interval` : 'frame –';
}, 1000);

// --- Stream ------------------------------------------------------------------

function openStream() {
  state.stream?.close();
  ring.clear();
  charts.clear();
  state.lastT = -1;
  state.status = null;
  state.stream = new Stream(state.id, {
    sampleHz: SAMPLE_HZ, frameHz: FRAME_HZ, token: $('token').value,
    onState(st) {
      state.conn = st;
      // After a server restart the list may have changed; while reconnecting, the
      // experiment may be gone for good (then refreshList switches to another one).
      if (st === 'open') {
        refreshAll();
        if (state.liveTouched && !$('live-box').disabled) sendLive();
      }
      else if (st === 'reconnecting') refreshList().catch(() => {});
      renderStatus();
    },
    onTelemetry(fields, block) {
      if (!block.n) return;
      const ti = fields.indexOf('t');
      const t0 = block.value(ti, 0);
      if (t0 < state.lastT) ring.clear();  // a reset: a new run begins at t = 0
      state.lastT = block.value(ti, block.n - 1);
      ring.push(fields, block);
      perf.telemetryFrames++;
      perf.rows += block.n;
    },
    onStatus(s) {
      state.status = s;
      renderStatus();
    },
    onMessage(m) {
      if (m.type === 'error') {
        const err = new ApiError(m.status, m);
        showError($('live-box'), err, $('err-op'));
      }
    },
  });
}

// --- Experiments ---------------------------------------------------------------

async function refreshList() {
  const { experiments } = await get('/experiments');
  state.experiments = experiments;
  const sel = $('exp-select');
  const keep = state.id;
  sel.replaceChildren(...experiments.map((e) => new Option(`${e.id} (${e.state})`, e.id)));
  if (!experiments.some((e) => e.id === keep) && experiments.length) {
    switchTo(experiments[0].id);
    return;
  }
  sel.value = keep;
}

async function refreshView() {
  state.view = await get(`/experiments/${encodeURIComponent(state.id)}`);
  const v = state.view;
  const r = v.recording;
  $('rec-info').textContent = `Recording: ${r.rows} rows at ${r.sample_hz} Hz (max ${r.max_rows})${r.full ? ' — full' : ''}${r.enabled ? '' : ' — off'}`;
  $('btn-csv').href = `/api/v1/experiments/${encodeURIComponent(state.id)}/recording.csv`;
  $('btn-csv').download = `recording-${state.id}.csv`;
  $('btn-imitate').disabled = !v.model;
  if (!state.status) state.status = { state: v.state, t: v.t, speed: v.speed, fast: v.fast, stats: v.stats, drops: v.drops };
  renderStatus();
  return v;
}

function fillForms(v) {
  const cfg = v.config || {};
  $('speed').value = v.speed;
  $('fast').checked = !!v.fast;
  // material
  const kind = materialKind(cfg.environment);
  $('mat-type').value = kind;
  buildMaterialEditor($('mat-params'), kind, cfg.environment, modelIds());
  // operator
  const type = cfg.operator?.profile?.type || 'sinusoid';
  $('op-type').value = type;
  buildProfileEditor($('op-params'), type, cfg.operator);
  $('live-box').disabled = type !== 'live';
  updatePreview();
  fillEstimator(cfg.estimator);
  for (const s of document.querySelectorAll('.card')) clearErrors(s);
}

// The estimator form: the effective configuration's values (the server fills in every
// key), each input remembering what it showed.
const EST_FIELDS = [
  ['est-neurons', 'neurons'], ['est-alpha', 'alpha'], ['est-sigma', 'sigma'], ['est-lawdt', 'law_dt'],
];
const EST_INPUT_FIELDS = [
  ['est-pscale', 'position_scale'], ['est-poffset', 'position_offset'], ['est-vscale', 'velocity_scale'], ['est-bias', 'bias'],
];
function fillEstimator(est) {
  const smnn = est?.smnn || {};
  for (const [id, key] of EST_FIELDS) showValue($(id), smnn[key]);
  for (const [id, key] of EST_INPUT_FIELDS) showValue($(id), smnn.input?.[key]);
}

const modelIds = () => state.experiments.filter((e) => e.model).map((e) => e.id);

// The material, operator and estimator controls are disabled until they show the
// selected experiment's configuration: an edit made while another experiment's values
// were still on screen would be overwritten when the new ones arrive (or, worse, sent).
function setFormsReady(ready) {
  for (const f of document.querySelectorAll('fieldset[data-forms]')) f.disabled = !ready;
}

async function refreshAll() {
  try {
    await refreshList();
    const v = await refreshView();
    if (!state.formsFor || state.formsFor !== state.id) {
      state.formsFor = state.id;
      fillForms(v);
    }
    setFormsReady(state.formsFor === state.id);
  } catch (e) {
    $('err-exp').textContent = e.message;
  }
}

function switchTo(id) {
  state.id = id;
  localStorage.setItem('haptics.experiment', id);
  state.formsFor = null;
  setFormsReady(false);
  state.job = null;
  charts.setCurve(null);
  $('mem-progress').value = 0;
  $('mem-text').textContent = '–';
  openStream();
  refreshAll();
}

// Runs a REST action, shows its error next to its field (or in the section), and
// returns the result or undefined.
async function act(section, formErr, fn) {
  clearErrors(section);
  try {
    const r = await fn();
    return r ?? true;
  } catch (e) {
    if (e instanceof ApiError) showError(section, e, formErr);
    else formErr.textContent = String(e);
    return undefined;
  }
}

const expCard = $('h-exp').closest('.card');
const base = () => `/experiments/${encodeURIComponent(state.id)}`;

for (const [btn, what] of [['btn-start', 'start'], ['btn-pause', 'pause'], ['btn-reset', 'reset']]) {
  $(btn).addEventListener('click', async () => {
    const r = await act(expCard, $('err-exp'), () => post(`${base()}/${what}`));
    if (r) {
      if (what === 'reset') { ring.clear(); state.lastT = -1; }
      state.status = { ...(state.status || {}), state: r.state, t: r.t };
      renderStatus();
      refreshList().catch(() => {});
    }
  });
}

async function applySpeed() {
  const r = await act(expCard, $('err-exp'), () => patch(base(), { speed: parseValue($('speed').value), fast: $('fast').checked }));
  if (r) refreshView().catch(() => {});
}
$('btn-speed').addEventListener('click', applySpeed);
$('speed').addEventListener('keydown', (e) => { if (e.key === 'Enter') applySpeed(); });
$('fast').addEventListener('change', applySpeed);
$('window').addEventListener('change', () => charts.setWindow(Number($('window').value)));
$('exp-select').addEventListener('change', () => switchTo($('exp-select').value));

$('btn-create').addEventListener('click', async () => {
  const id = $('new-id').value.trim();
  const body = id ? { id } : {};
  const r = await act(expCard, $('err-exp'), () => post('/experiments', body));
  if (r) {
    $('new-id').value = '';
    await refreshList().catch(() => {});
    switchTo(r.id);
  }
});

$('btn-delete').addEventListener('click', async () => {
  const btn = $('btn-delete');
  if (btn.dataset.confirm !== '1') {  // two clicks, no modal dialog
    btn.dataset.confirm = '1';
    btn.textContent = `Really delete “${state.id}”? Click again`;
    setTimeout(() => { btn.dataset.confirm = ''; btn.textContent = 'Delete this experiment'; }, 4000);
    return;
  }
  btn.dataset.confirm = '';
  btn.textContent = 'Delete this experiment';
  const gone = state.id;
  const r = await act(expCard, $('err-exp'), () => del(base()));
  if (r) {
    state.stream?.close();
    const { experiments } = await get('/experiments');
    state.experiments = experiments;
    const next = experiments.find((e) => e.id !== gone);
    if (next) switchTo(next.id);
    else { state.id = ''; refreshList(); }
  }
});

// The token: from the URL the server printed (?token=…, as Jupyter does), kept in
// localStorage and taken out of the address bar.
{
  const url = new URL(location.href);
  const t = url.searchParams.get('token');
  if (t) {
    localStorage.setItem('haptics.token', t);
    url.searchParams.delete('token');
    history.replaceState(null, '', url);
  }
}
$('token').value = localStorage.getItem('haptics.token') || '';
setToken($('token').value);
$('token').addEventListener('change', () => {
  localStorage.setItem('haptics.token', $('token').value);
  setToken($('token').value);
  openStream();
});

// --- Material ------------------------------------------------------------------

const matCard = $('h-mat').closest('.card');
$('mat-type').addEventListener('change', () => {
  buildMaterialEditor($('mat-params'), $('mat-type').value, state.view?.config?.environment, modelIds());
  clearErrors(matCard);
});
$('btn-material').addEventListener('click', async () => {
  const env = readMaterial($('mat-params'), $('mat-type').value);
  const r = await act(matCard, $('err-mat'), () => patch(base(), { environment: env }));
  if (r) {
    state.view = r;
    buildMaterialEditor($('mat-params'), materialKind(r.config.environment), r.config.environment, modelIds());
  }
});

// --- Operator ------------------------------------------------------------------

const opCard = $('h-op').closest('.card');
function currentProfile() { return currentProfileOf($('op-params'), $('op-type').value); }
function updatePreview() {
  drawPreview($('op-preview'), currentProfile(), state.liveForce);
}
$('op-type').addEventListener('change', () => {
  buildProfileEditor($('op-params'), $('op-type').value, state.view?.config?.operator);
  clearErrors(opCard);
  updatePreview();
});
$('op-params').addEventListener('input', updatePreview);
$('btn-operator').addEventListener('click', async () => {
  const op = readOperator($('op-params'), $('op-type').value);
  const r = await act(opCard, $('err-op'), () => patch(base(), { operator: op }));
  if (r) {
    state.view = r;
    buildProfileEditor($('op-params'), r.config.operator.profile.type, r.config.operator);
    $('live-box').disabled = op.profile.type !== 'live';
    if (op.profile.type === 'live') {
      state.liveForce = r.config.operator.profile.initial;
      $('live-force').value = state.liveForce;
      $('live-force-out').value = state.liveForce.toFixed(1);
    }
  }
});

// Live force: the slider sets the force continuously; the hold button applies the
// hold force while pressed (pointer, touch or Space/Enter) and then returns to the
// slider's. The server keeps the last value, so a message goes out on each change
// (and again after a reconnect), and only from a tab whose user touched the control:
// a second tab watching the same experiment does not overwrite the force.
function sendLive() {
  state.liveTouched = true;
  const box = $('live-box');
  const f = state.holding ? parseValue($('hold-force').value) : state.liveForce;
  if (typeof f !== 'number') {
    showError(box, new ApiError(422, { detail: `“${$('hold-force').value}” is not a number of newtons`, field: 'f_h' }), $('err-op'));
    return;
  }
  state.stream?.operator(f);
}
$('live-force').addEventListener('input', () => {
  state.liveForce = Number($('live-force').value);
  $('live-force-out').value = state.liveForce.toFixed(1);
  sendLive();
  updatePreview();
});
function hold(on) {
  if (state.holding === on) return;
  state.holding = on;
  $('btn-hold').setAttribute('aria-pressed', String(on));
  $('btn-hold').textContent = on ? 'Pressing…' : 'Press and hold';
  clearErrors($('live-box'));
  sendLive();
}
const holdBtn = $('btn-hold');
holdBtn.setAttribute('aria-pressed', 'false');
holdBtn.addEventListener('pointerdown', (e) => { holdBtn.setPointerCapture?.(e.pointerId); hold(true); });
for (const ev of ['pointerup', 'pointercancel', 'lostpointercapture']) holdBtn.addEventListener(ev, () => hold(false));
holdBtn.addEventListener('keydown', (e) => {
  if ((e.key === ' ' || e.key === 'Enter') && !e.repeat) { e.preventDefault(); hold(true); }
});
holdBtn.addEventListener('keyup', (e) => { if (e.key === ' ' || e.key === 'Enter') { e.preventDefault(); hold(false); } });
holdBtn.addEventListener('blur', () => hold(false));
holdBtn.addEventListener('contextmenu', (e) => e.preventDefault());

// --- Estimator -------------------------------------------------------------------

const estCard = $('h-est').closest('.card');
$('btn-estimator').addEventListener('click', async () => {
  // Only what was edited: the server merges it into the effective configuration.
  const smnn = {}, input = {};
  for (const [id, key] of EST_FIELDS) { const v = editedValue($(id)); if (v !== undefined) smnn[key] = v; }
  for (const [id, key] of EST_INPUT_FIELDS) { const v = editedValue($(id)); if (v !== undefined) input[key] = v; }
  if (Object.keys(input).length) smnn.input = input;
  if (!Object.keys(smnn).length) { $('err-est').textContent = 'nothing edited'; return; }
  const r = await act(estCard, $('err-est'), () => patch(base(), { estimator: { smnn } }));
  if (r) { state.view = r; fillEstimator(r.config.estimator); ring.clear(); state.lastT = -1; }
});

// --- Record and memorize -----------------------------------------------------------

const memCard = $('h-rec').closest('.card');
$('btn-memorize').addEventListener('click', async () => {
  const epochs = parseValue($('mem-epochs').value);
  const job = await act(memCard, $('err-mem'), () => post(`${base()}/memorize`, { epochs }));
  if (!job || job === true) return;
  state.job = job.id;
  $('btn-memorize').disabled = true;
  const forId = state.id;
  try {
    for (;;) {
      const j = await get(`/jobs/${encodeURIComponent(job.id)}`);
      $('mem-progress').value = j.progress;
      $('mem-text').textContent = `${j.state}: epoch ${j.epoch}/${j.epochs}, rms ${Number(j.rms_error).toPrecision(3)} N`;
      if (j.state === 'done') break;
      if (j.state === 'failed' || j.state === 'cancelled') throw new Error(j.error || `job ${j.state}`);
      await new Promise((r) => setTimeout(r, 150));
    }
    if (state.id !== forId) return;
    await loadCurve();
    $('btn-imitate').disabled = false;
    refreshList().catch(() => {});
  } catch (e) {
    $('err-mem').textContent = e.message;
  } finally {
    $('btn-memorize').disabled = false;
  }
});

// The memorized curve over the positions visited in contact (the ring's window), or
// the server's default 0–3 mm.
async function loadCurve() {
  const xs = ring.view('x_s'), kt = ring.view('k_true');
  let lo = Infinity, hi = -Infinity;
  for (let i = 0; i < xs.length; i++) {
    if (kt[i] > 0 && Number.isFinite(xs[i])) { lo = Math.min(lo, xs[i]); hi = Math.max(hi, xs[i]); }
  }
  let q = '';
  if (hi > lo) {
    const pad = 0.1 * (hi - lo);
    q = `?from=${((lo - pad) * 1e-3).toPrecision(6)}&to=${((hi + pad) * 1e-3).toPrecision(6)}&points=61`;
  }
  const c = await get(`${base()}/stiffness-curve${q}`);
  charts.setCurve({ x: c.points.map((p) => p.x * 1e3), k: c.points.map((p) => p.stiffness * 1e-3) });
}

$('btn-imitate').addEventListener('click', async () => {
  const env = { type: 'network', model: state.id, surface: state.view.config.environment.surface };
  const r = await act(memCard, $('err-mem'), () => patch(base(), { environment: env }));
  if (r) {
    state.view = r;
    $('mat-type').value = 'network';
    buildMaterialEditor($('mat-params'), 'network', env, modelIds().concat(modelIds().includes(state.id) ? [] : [state.id]));
  }
});

// Keeps the recording line, the list and the status fresh without a stream.
setInterval(() => { if (state.id) refreshView().catch(() => {}); }, 2000);

// Defaults come from the server only: its complete examples of every material and profile.
Promise.all([get('/materials'), get('/profiles')])
  .then(([materials, profiles]) => setDefaults(materials, profiles))
  .catch((e) => { $('err-exp').textContent = `defaults: ${e.message}`; })
  .finally(() => { openStream(); refreshAll(); });
// Re-draw the preview when the panel width changes.
new ResizeObserver(updatePreview).observe($('op-preview'));
