// The sweeps page: a grid typed as `hapticsim sweep --grid` lines is sent to POST
// /api/v1/sweeps; the job's progress is polled, it can be cancelled (DELETE), and its
// result is shown as a table (every row: parameters and figures) and a chart of a
// chosen figure against a chosen parameter. `?job=ID` opens a job's result (the page
// puts it in the address bar, so a sweep can be linked). No stream, no live charts.
import uPlot from './vendor/uPlot.esm.js';
import { ApiError, del, get, post, setToken } from './api.js';
import { safeRange } from './charts.js';

const $ = (id) => document.getElementById(id);
const COLOURS = ['#2458c6', '#d9730d', '#1b7f3b', '#b3261e', '#7b3fb5', '#0f7c80', '#6b7280', '#a16207',
  '#be185d', '#4d7c0f', '#1e40af', '#92400e'];
const MAX_SERIES = 12;
const state = { job: null, result: null, chart: null, poll: 0 };

// The token: ?token= (the URL the server prints) or the one the dashboard stored.
{
  const url = new URL(location.href);
  const t = url.searchParams.get('token');
  if (t) {
    localStorage.setItem('haptics.token', t);
    url.searchParams.delete('token');
    history.replaceState(null, '', url);
  }
  setToken(localStorage.getItem('haptics.token') || '');
}

// --- The form -----------------------------------------------------------------

const errorSlots = { grid: 'err-sw-grid', config: 'err-sw-config', duration: 'err-sw-duration' };
const inputs = { grid: 'sw-grid', config: 'sw-config', duration: 'sw-duration' };
function clearErrors() {
  for (const [k, id] of Object.entries(errorSlots)) {
    $(id).textContent = '';
    $(inputs[k]).removeAttribute('aria-invalid');
  }
  $('err-sw').textContent = '';
}
function showError(slot, message) {
  $(errorSlots[slot]).textContent = message;
  $(inputs[slot]).setAttribute('aria-invalid', 'true');
}
class FormError extends Error {
  constructor(slot, message) { super(message); this.slot = slot; }
}

// "path=[1,2]" or "path=1..10" per line → the body's grid.
export function parseGrid(text) {
  const grid = [];
  text.split('\n').forEach((raw, i) => {
    const line = raw.trim();
    if (!line) return;
    const eq = line.indexOf('=');
    if (eq <= 0) throw new FormError('grid', `line ${i + 1}: expected PATH=VALUES`);
    const path = line.slice(0, eq).trim(), values = line.slice(eq + 1).trim();
    const range = values.match(/^(-?\d+)\.\.(-?\d+)$/);
    if (range) {
      grid.push({ path, range: [Number(range[1]), Number(range[2])] });
    } else if (values.startsWith('[')) {
      let list;
      try { list = JSON.parse(values); } catch { throw new FormError('grid', `line ${i + 1} (${path}): malformed JSON list`); }
      if (!Array.isArray(list)) throw new FormError('grid', `line ${i + 1} (${path}): expected a JSON list`);
      grid.push({ path, values: list });
    } else {
      throw new FormError('grid', `line ${i + 1} (${path}): "${values}" is neither a JSON list nor a range a..b`);
    }
  });
  if (!grid.length) throw new FormError('grid', 'give at least one PATH=VALUES line');
  return grid;
}

function readBody() {
  const body = { grid: parseGrid($('sw-grid').value) };
  const configText = $('sw-config').value.trim();
  try { body.config = configText ? JSON.parse(configText) : {}; } catch { throw new FormError('config', 'malformed JSON'); }
  const d = $('sw-duration').value.trim();
  body.duration = d !== '' && Number.isFinite(Number(d)) ? Number(d) : d;  // as typed: the server decides
  return body;
}

// The server's field: duration and config.* to their inputs, the rest (grid[i], a
// configuration path of a grid point) to the grid.
function slotOf(field) {
  if (field === 'duration') return 'duration';
  if (field === 'config' || field.startsWith('config.')) return 'config';
  return 'grid';
}

$('sw-run').addEventListener('click', async () => {
  clearErrors();
  let body;
  try { body = readBody(); } catch (e) { showError(e.slot, e.message); return; }
  try {
    const job = await post('/sweeps', body);
    openJob(job);
  } catch (e) {
    if (e instanceof ApiError && e.status === 422) showError(slotOf(e.field), e.message);
    else $('err-sw').textContent = e.message;
  }
});

$('sw-cancel').addEventListener('click', async () => {
  if (!state.job) return;
  try { showJob(await del(`/jobs/${encodeURIComponent(state.job.id)}`)); } catch (e) { $('err-sw').textContent = e.message; }
});

// --- The job --------------------------------------------------------------------

function showJob(job) {
  state.job = job;
  const pill = $('sw-state');
  pill.textContent = `${job.id}: ${job.state}`;
  pill.dataset.state = { running: 'running', queued: 'connecting', done: 'open', failed: 'error', cancelled: 'closed' }[job.state] || '';
  $('sw-count').textContent = job.points != null ? `${job.done} / ${job.points} points` : '';
  $('sw-progress').value = job.progress ?? 0;
  const active = job.state === 'queued' || job.state === 'running';
  $('sw-cancel').disabled = !active;
  $('sw-run').disabled = active;
  if (job.error) $('err-sw').textContent = job.error;
}

function openJob(job) {
  clearTimeout(state.poll);
  const url = new URL(location.href);
  url.searchParams.set('job', job.id);
  history.replaceState(null, '', url);
  showJob(job);
  poll();
}

async function poll() {
  let job;
  try {
    job = await get(`/jobs/${encodeURIComponent(state.job.id)}`);
  } catch (e) {
    $('err-sw').textContent = e.message;
    return;
  }
  showJob(job);
  if (job.state === 'queued' || job.state === 'running') {
    state.poll = setTimeout(poll, 250);
  } else if (job.state === 'done' && job.result) {
    try { showResult(await get(`/jobs/${encodeURIComponent(job.id)}/result`)); } catch (e) { $('err-sw').textContent = e.message; }
  }
}

// --- The result -----------------------------------------------------------------

const fmt = (v) => {
  if (v == null) return '–';
  if (typeof v === 'number') return Number.isInteger(v) ? String(v) : String(Number(v.toPrecision(4)));
  return typeof v === 'string' ? v : JSON.stringify(v);
};

function showResult(result) {
  state.result = result;
  const paths = result.sweep.grid.map((a) => a.path);
  const figures = result.rows.length ? Object.keys(result.rows[0].figures) : [];
  const fill = (select, names, preferred) => {
    const keep = names.includes(select.value) ? select.value : (names.includes(preferred) ? preferred : names[0]);
    select.replaceChildren(...names.map((n) => new Option(n, n)));
    select.value = keep ?? '';
    select.disabled = names.length === 0;
  };
  fill($('sw-figure'), figures, 'smnn.k_err_p50');
  fill($('sw-param'), paths, paths[0]);
  drawTable();
  drawChart();
}

function drawTable() {
  const { result } = state;
  const paths = result.sweep.grid.map((a) => a.path);
  const figures = result.rows.length ? Object.keys(result.rows[0].figures) : [];
  const chosen = $('sw-figure').value;
  const table = $('sw-table');
  const head = document.createElement('tr');
  const th = (text, cls) => { const c = document.createElement('th'); c.scope = 'col'; c.textContent = text; if (cls) c.className = cls; return c; };
  head.append(th('point'), ...paths.map((p) => th(p, 'param')), ...figures.map((f) => th(f, f === chosen ? 'chosen' : '')));
  const thead = document.createElement('thead');
  thead.append(head);
  const tbody = document.createElement('tbody');
  for (const row of result.rows) {
    const tr = document.createElement('tr');
    const td = (v, cls) => { const c = document.createElement('td'); c.textContent = fmt(v); if (cls) c.className = cls; return c; };
    tr.append(td(row.point), ...paths.map((p) => td(row.params[p], 'param')),
      ...figures.map((f) => td(row.figures[f], f === chosen ? 'chosen' : '')));
    tr.dataset.point = row.point;
    tbody.append(tr);
  }
  table.replaceChildren(table.querySelector('caption'), thead, tbody);
}

// A parameter's value as typed: 2.8, gel, {"type":"kelvin_voigt",…}.
const label = (v) => (typeof v === 'string' ? v : JSON.stringify(v));

// The chosen figure against the chosen parameter: x is the parameter's value when
// every value is a number, else its position in the grid's list (named on the axis);
// one series per combination of the other parameters.
export function chartData(result, figure, param) {
  const axis = result.sweep.grid.find((a) => a.path === param);
  const numeric = axis.values.every((v) => typeof v === 'number');
  const xOf = (v) => (numeric ? v : axis.values.findIndex((w) => JSON.stringify(w) === JSON.stringify(v)));
  const xs = [...new Set(axis.values.map(xOf))].sort((a, b) => a - b);
  const others = result.sweep.grid.filter((a) => a.path !== param).map((a) => a.path);
  const groups = new Map();
  for (const row of result.rows) {
    const key = others.map((p) => `${p}=${label(row.params[p])}`).join(', ') || param;
    if (!groups.has(key)) {
      if (groups.size >= MAX_SERIES) continue;
      groups.set(key, new Array(xs.length).fill(null));
    }
    const y = row.figures[figure];
    groups.get(key)[xs.indexOf(xOf(row.params[param]))] = typeof y === 'number' && Number.isFinite(y) ? y : null;
  }
  return { xs, labels: numeric ? null : axis.values.map(label), series: [...groups.entries()] };
}

function drawChart() {
  const figure = $('sw-figure').value, param = $('sw-param').value;
  state.chart?.destroy();
  state.chart = null;
  if (!state.result || !figure || !param) return;
  const { xs, labels, series } = chartData(state.result, figure, param);
  $('sw-caption').textContent = `${figure} against ${param} (${state.result.rows.length} points)`;
  const el = $('sw-chart');
  const opts = {
    width: Math.max(320, el.clientWidth), height: 360,
    scales: { x: { time: false, range: safeRange }, y: { range: safeRange } },
    axes: [
      { label: param, labelSize: 18, ...(labels ? { values: (u, ticks) => ticks.map((t) => labels[t] ?? '') , incrs: [1] } : {}) },
      { label: figure, labelSize: 18, size: 64 },
    ],
    series: [{ label: param }, ...series.map(([label], i) => ({
      label, stroke: COLOURS[i % COLOURS.length], width: 2, spanGaps: true,
      points: { show: true, size: 7 },
    }))],
  };
  state.chart = new uPlot(opts, [xs, ...series.map(([, ys]) => ys)], el);
}

$('sw-figure').addEventListener('change', () => { drawTable(); drawChart(); });
$('sw-param').addEventListener('change', drawChart);

// For the browser test: what the page drew.
window.__sweeps = {
  job: () => state.job,
  result: () => state.result,
  chart: () => (state.chart ? { series: state.chart.series.map((s) => s.label), data: state.chart.data } : null),
};

// ?job=ID: show that job (and its result).
{
  const id = new URL(location.href).searchParams.get('job');
  if (id) get(`/jobs/${encodeURIComponent(id)}`).then(openJob, (e) => { $('err-sw').textContent = e.message; });
}
