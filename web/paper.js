// The Paper view: runs the reproduction as a server job (POST /api/v1/reproductions),
// follows its progress, and draws the figures from its result with the definitions
// shared with the offline report (paper_figures.js). Linkable: paper.html?job=ID shows
// a finished job again; ?duration=&epochs=&law= fill the form; &run=1 starts it.
import uPlot from './vendor/uPlot.esm.js';
import { get, post, del, setToken, ApiError } from './api.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
// The token as the dashboard keeps it (app.js): from ?token=… once, then localStorage.
if (params.get('token')) {
  localStorage.setItem('haptics.token', params.get('token'));
  const url = new URL(location.href);
  url.searchParams.delete('token');
  history.replaceState(null, '', url);
}
setToken(localStorage.getItem('haptics.token') || '');

// The paper's exact law (config/paper-exact.json), sent as the job's "config".
const PAPER_LAW = {
  estimator: {
    smnn: {
      neurons: 12, alpha: 2.8, sigma: 0.015, init_weight: 1, law_dt: 0.0001, weight_bound: 0, metric: 'euclidean',
      hidden_rate: 1, hidden_slope: false, learn: 'always',
      input: {
        position_offset: 0, position_scale: 1, velocity_scale: 1, bias: false, origin_force: 0, scale_force: 0,
        match_observer: false,
      },
    },
  },
};

window.__paper = { ready: false, job: null, charts: null, paperLaw: PAPER_LAW };
let current = null;

function setState(state, text, progress) {
  $('job-state').dataset.state = state;
  $('job-state').textContent = text;
  if (progress !== undefined) $('job-progress').value = progress;
  $('btn-cancel').disabled = !(state === 'queued' || state === 'running');
  $('btn-run').disabled = state === 'queued' || state === 'running';
}
function showError(e) {
  for (const el of document.querySelectorAll('.field-error')) el.textContent = '';
  const field = e instanceof ApiError ? e.field.split('.')[0] : '';
  const target = document.querySelector(`[data-error-for="${field}"]`) || $('err-config');
  target.textContent = e.message;
}

async function follow(id) {
  current = id;
  window.__paper.job = id;
  for (;;) {
    const v = await get(`/jobs/${encodeURIComponent(id)}`);
    if (current !== id) return;
    setState(v.state, `${v.state}${v.stage ? ` (${v.stage})` : ''}: ${(100 * v.progress).toFixed(0)} %`, v.progress);
    if (v.state === 'done') break;
    if (v.state === 'failed' || v.state === 'cancelled') {
      if (v.error) $('err-config').textContent = v.error;
      return;
    }
    await new Promise((r) => setTimeout(r, 500));
  }
  const result = await get(`/jobs/${encodeURIComponent(id)}/result`);
  const url = new URL(location.href);
  url.searchParams.set('job', id);
  url.searchParams.delete('run');
  history.replaceState(null, '', url);
  // The form shows what this result ran with, so that Run repeats it.
  $('duration').value = String(result.duration);
  $('epochs').value = String(result.epochs);
  $('law').value = result.config?.estimator?.smnn?.metric === 'euclidean' ? 'paper' : 'default';
  const { charts } = window.PaperFigures.render($('paper-root'), result, uPlot);
  Object.assign(window.__paper, { ready: true, result, charts });
}

async function run() {
  for (const el of document.querySelectorAll('.field-error')) el.textContent = '';
  window.__paper.ready = false;
  const body = {};
  const duration = $('duration').value.trim(), epochs = $('epochs').value.trim();
  // Sent as typed (numbers when they parse): the server names what is wrong.
  if (duration) body.duration = Number.isFinite(Number(duration)) ? Number(duration) : duration;
  if (epochs) body.epochs = Number.isFinite(Number(epochs)) ? Number(epochs) : epochs;
  if ($('law').value === 'paper') body.config = PAPER_LAW;
  try {
    const v = await post('/reproductions', body);
    setState(v.state, v.state, 0);
    await follow(v.id);
  } catch (e) {
    setState('idle', 'not started', 0);
    showError(e);
  }
}

$('run-form').addEventListener('submit', (ev) => { ev.preventDefault(); run(); });
$('btn-cancel').addEventListener('click', async () => {
  if (current) await del(`/jobs/${encodeURIComponent(current)}`).catch(showError);
});
for (const k of ['duration', 'epochs', 'law']) if (params.get(k)) $(k).value = params.get(k);
if (params.get('job')) follow(params.get('job')).catch(showError);
else if (params.get('run') === '1') run();
