// Parameter editors for materials and operator profiles, built from small tables of
// fields with units. Every input carries data-path, the JSON path the server names in
// its problem+json `field`, so a rejected value is reported next to its input.
//
// Values are sent as typed: a number when the text is one, else the raw text, so the
// server (not this page) decides what is valid and says why.

export const SURFACE = 0.001;  // [m], the server's default contact surface

const ENV_FIELDS = {
  preset: [{ key: 'surface', label: 'Surface position', unit: 'm', def: SURFACE }],
  kelvin_voigt: [
    { key: 'k', label: 'Stiffness k', unit: 'N/m', def: 6000 },
    { key: 'b', label: 'Damping b', unit: 'N·s/m', def: 0 },
    { key: 'surface', label: 'Surface position', unit: 'm', def: SURFACE },
  ],
  hunt_crossley: [
    { key: 'k', label: 'Stiffness k', unit: 'N/mⁿ', def: 6000 },
    { key: 'lambda', label: 'Damping λ', unit: 'N·s/mⁿ⁺¹', def: 30000 },
    { key: 'n', label: 'Exponent n (≥ 1)', unit: '–', def: 1 },
    { key: 'surface', label: 'Surface position', unit: 'm', def: SURFACE },
  ],
  piecewise: [
    { key: 'points', label: 'Stiffness table: penetration p [m], k [N/m], one pair per line', table: true, def: [[0, 2000], [0.001, 10000]] },
    { key: 'damping', label: 'Damping', unit: 'N·s/m', def: 20 },
    { key: 'surface', label: 'Surface position', unit: 'm', def: SURFACE },
  ],
  network: [
    { key: 'model', label: 'Memorized model (experiment id)', select: 'models' },
    { key: 'shift', label: 'Position shift', unit: 'm', def: 0 },
    { key: 'surface', label: 'Surface position', unit: 'm', def: SURFACE },
  ],
};

const PROFILE_FIELDS = {
  sinusoid: [
    { key: 'amplitude', label: 'Amplitude A', unit: 'N', def: 6.5 },
    { key: 'omega', label: 'Angular frequency ω', unit: 'rad/s', def: 4.725 },
    { key: 'phase', label: 'Phase φ', unit: 'rad', def: -Math.PI / 2 },
    { key: 'offset', label: 'Offset', unit: 'N', def: 6.5 },
  ],
  ramp: [
    { key: 'rate', label: 'Rate', unit: 'N/s', def: 5 },
    { key: 'max', label: 'Maximum', unit: 'N', def: 13 },
  ],
  step: [
    { key: 'level', label: 'Level', unit: 'N', def: 5 },
    { key: 'at', label: 'At time', unit: 's', def: 0.1 },
  ],
  chirp: [
    { key: 'amplitude', label: 'Amplitude', unit: 'N', def: 3 },
    { key: 'offset', label: 'Offset', unit: 'N', def: 5 },
    { key: 'f0', label: 'Start frequency f0', unit: 'Hz', def: 0.5 },
    { key: 'f1', label: 'End frequency f1', unit: 'Hz', def: 5 },
    { key: 'duration', label: 'Sweep duration', unit: 's', def: 10 },
  ],
  table: [{ key: 'points', label: 'Force table: t [s], F [N], one pair per line', table: true, def: [[0, 0], [1, 5], [3, 10]] }],
  live: [{ key: 'initial', label: 'Initial force', unit: 'N', def: 0 }],
};

const HAND_FIELDS = [
  { key: 'damping', label: 'Hand damping', unit: 'N·s/m', def: 10 },
  { key: 'stiffness', label: 'Hand stiffness', unit: 'N/m', def: 0 },
];

export function parseValue(text) {
  const t = String(text).trim();
  if (t !== '' && /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(t)) {
    const v = Number(t);
    if (Number.isFinite(v)) return v;
  }
  return t;  // not a number: let the server say so, naming the field
}

function parseTable(text) {
  return String(text).split(/\n+/).map((l) => l.trim()).filter(Boolean)
    .map((l) => l.split(/[\s,;]+/).filter(Boolean).map(parseValue));
}
const formatTable = (pts) => (Array.isArray(pts) ? pts.map((p) => p.join(', ')).join('\n') : '');

let uid = 0;
function fieldRow(container, path, f, value) {
  const id = `f-${path.replace(/[^a-z0-9]+/gi, '-')}-${++uid}`;
  const row = document.createElement('div');
  row.className = 'row';
  const label = document.createElement('label');
  label.htmlFor = id;
  label.textContent = f.unit ? `${f.label} [${f.unit}]` : f.label;
  let input;
  if (f.table) {
    input = document.createElement('textarea');
    input.rows = 3;
    input.value = formatTable(value ?? f.def);
  } else if (f.select) {
    input = document.createElement('select');
    input.dataset.options = f.select;
  } else if (f.choices) {
    input = document.createElement('select');
    for (const c of f.choices) input.add(new Option(c, c));
    input.value = value ?? f.def;
  } else {
    input = document.createElement('input');
    input.type = 'text';
    input.inputMode = 'decimal';
    input.value = String(value ?? f.def);
  }
  input.id = id;
  input.dataset.path = `${path}.${f.key}`;
  input.dataset.key = f.key;
  if (f.table) input.dataset.table = '1';
  const err = document.createElement('span');
  err.className = 'field-error';
  err.id = `${id}-err`;
  err.dataset.errorFor = input.dataset.path;
  err.setAttribute('aria-live', 'polite');
  input.setAttribute('aria-describedby', err.id);
  row.append(label, input, err);
  container.append(row);
  return input;
}

function readFields(container, path) {
  const out = {};
  for (const el of container.querySelectorAll(`[data-path^="${path}."]`)) {
    const rest = el.dataset.path.slice(path.length + 1);
    if (rest.includes('.')) continue;  // a nested editor's field
    if (el.dataset.table) out[el.dataset.key] = parseTable(el.value);
    else if (el.tagName === 'SELECT') out[el.dataset.key] = el.value;
    else out[el.dataset.key] = parseValue(el.value);
  }
  return out;
}

// --- Materials -------------------------------------------------------------

export function materialKind(env) {
  if (!env) return 'preset:gel';
  if (env.type === 'preset') return `preset:${env.name ?? 'gel'}`;
  return env.type;
}

export function buildMaterialEditor(container, kind, env, models = []) {
  container.replaceChildren();
  const same = env && materialKind(env) === kind;
  const v = (k) => (same ? env[k] : undefined);
  if (kind === 'layered') {
    const layers = same && Array.isArray(env.layers) ? env.layers : [
      { surface: 0.001, environment: { type: 'preset', name: 'gel' } },
      { surface: 0.0015, environment: { type: 'preset', name: 'steel' } },
    ];
    for (let i = 0; i < 2; i++) {
      const h = document.createElement('h3');
      h.textContent = `Layer ${i + 1}`;
      container.append(h);
      const base = `environment.layers[${i}]`;
      fieldRow(container, base, { key: 'surface', label: 'Surface position', unit: 'm', def: 0.001 + i * 0.0005 }, layers[i]?.surface);
      fieldRow(container, `${base}.environment`, { key: 'name', label: 'Material', choices: ['gel', 'sponge', 'steel'], def: 'gel' },
        layers[i]?.environment?.name);
    }
    return;
  }
  const type = kind.startsWith('preset:') ? 'preset' : kind;
  for (const f of ENV_FIELDS[type]) fieldRow(container, 'environment', f, v(f.key));
  for (const sel of container.querySelectorAll('select[data-options="models"]')) {
    for (const m of models) sel.add(new Option(m, m));
    if (!models.length) sel.add(new Option('(no memorized model yet)', ''));
    if (same && env.model && typeof env.model === 'string') sel.value = env.model;
  }
}

export function readMaterial(container, kind) {
  if (kind.startsWith('preset:')) return { type: 'preset', name: kind.slice(7), ...readFields(container, 'environment') };
  if (kind === 'layered') {
    const layers = [0, 1].map((i) => {
      const base = `environment.layers[${i}]`;
      return { ...readFields(container, base), environment: { type: 'preset', ...readFields(container, `${base}.environment`) } };
    });
    return { type: 'layered', layers };
  }
  return { type: kind, ...readFields(container, 'environment') };
}

// --- Operator --------------------------------------------------------------

export function buildProfileEditor(container, type, op) {
  container.replaceChildren();
  const profile = op?.profile?.type === type ? op.profile : {};
  for (const f of PROFILE_FIELDS[type]) fieldRow(container, 'operator.profile', f, profile[f.key]);
  for (const f of HAND_FIELDS) fieldRow(container, 'operator.hand', f, op?.hand?.[f.key]);
}

export function readOperator(container, type) {
  return { profile: { type, ...readFields(container, 'operator.profile') }, hand: readFields(container, 'operator.hand') };
}

// The profile's force [N] at t [s], as the server computes it (core/src/operator.cpp);
// NaN when a parameter is not a number.
export function profileForce(p, t, live = 0) {
  const n = (k) => (typeof p[k] === 'number' ? p[k] : NaN);
  switch (p.type) {
    case 'sinusoid': return n('amplitude') * Math.sin(n('omega') * t + n('phase')) + n('offset');
    case 'ramp': return Math.min(n('rate') * t, n('max'));
    case 'step': return t >= n('at') ? n('level') : 0;
    case 'chirp': {
      const d = n('duration'), tau = Math.min(t, d);
      let cycles = n('f0') * tau + ((n('f1') - n('f0')) * tau * tau) / (2 * d);
      if (t > d) cycles += n('f1') * (t - d);
      return n('offset') + n('amplitude') * Math.sin(2 * Math.PI * cycles);
    }
    case 'table': {
      const pts = (p.points || []).filter((q) => typeof q[0] === 'number' && typeof q[1] === 'number');
      if (!pts.length) return NaN;
      if (t <= pts[0][0]) return pts[0][1];
      for (let i = 1; i < pts.length; i++) {
        if (t <= pts[i][0]) {
          const [t0, f0] = pts[i - 1], [t1, f1] = pts[i];
          return t1 > t0 ? f0 + ((f1 - f0) * (t - t0)) / (t1 - t0) : f1;
        }
      }
      return pts[pts.length - 1][1];
    }
    case 'live': return live;
    default: return NaN;
  }
}

export function drawPreview(canvas, profile, live = 0, seconds = 5) {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth || 300, h = canvas.clientHeight || 70;
  if (canvas.width !== Math.round(w * dpr)) { canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr); }
  const g = canvas.getContext('2d');
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  const N = 200, ys = [];
  for (let i = 0; i <= N; i++) ys.push(profileForce(profile, (seconds * i) / N, live));
  const finite = ys.filter(Number.isFinite);
  g.font = '10px system-ui, sans-serif';
  g.fillStyle = '#5b6474';
  if (!finite.length) { g.fillText('preview: a parameter is not a number', 6, h / 2); return; }
  let lo = Math.min(0, ...finite), hi = Math.max(...finite);
  if (hi - lo < 1e-9) hi = lo + 1;
  const L = 34, R = 4, T = 6, B = 14;
  const X = (i) => L + ((w - L - R) * i) / N, Y = (v) => T + (h - T - B) * (1 - (v - lo) / (hi - lo));
  g.strokeStyle = '#d6dae1';
  g.beginPath(); g.moveTo(L, Y(0)); g.lineTo(w - R, Y(0)); g.stroke();
  g.fillText(`${hi.toFixed(1)} N`, 2, T + 8);
  g.fillText(`${lo.toFixed(1)} N`, 2, h - B);
  g.fillText(`0–${seconds} s`, w - 40, h - 2);
  g.strokeStyle = '#2458c6';
  g.lineWidth = 1.5;
  g.beginPath();
  ys.forEach((v, i) => { if (Number.isFinite(v)) (i ? g.lineTo(X(i), Y(v)) : g.moveTo(X(i), Y(v))); });
  g.stroke();
}

// --- Errors next to fields ----------------------------------------------------

export function clearErrors(scope) {
  for (const el of scope.querySelectorAll('[aria-invalid="true"]')) el.removeAttribute('aria-invalid');
  for (const el of scope.querySelectorAll('.field-error')) el.textContent = '';
  for (const el of scope.querySelectorAll('.form-error')) el.textContent = '';
}

// Shows an ApiError next to the input whose data-path the server named (or the
// nearest enclosing one: "environment.points[1][0]" lands on the points table);
// otherwise in the section's form-level message. Returns the element marked.
export function showError(scope, err, formEl) {
  clearErrors(scope);
  const field = err.field || '';
  const detail = err.message || 'request failed';
  let best = null, bestLen = -1;
  for (const el of scope.querySelectorAll('[data-path]')) {
    const p = el.dataset.path;
    if (field === p || (field.startsWith(p) && /^[.[]/.test(field.slice(p.length)))) {
      if (p.length > bestLen) { best = el; bestLen = p.length; }
    }
  }
  if (best) {
    best.setAttribute('aria-invalid', 'true');
    const slot = scope.querySelector(`.field-error[data-error-for="${CSS.escape(best.dataset.path)}"]`) ||
      best.parentElement.querySelector('.field-error');
    const short = detail.startsWith(`${field}: `) ? detail.slice(field.length + 2) : detail;
    if (slot) slot.textContent = field === best.dataset.path ? short : `${field}: ${short}`;
    else if (formEl) formEl.textContent = detail;
    return best;
  }
  if (formEl) formEl.textContent = field ? `${detail}` : detail;
  return formEl;
}
