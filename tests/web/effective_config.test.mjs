// Browser test: the dashboard shows an experiment's effective configuration (created
// with a partial one), takes its defaults from the server only, and "Apply" sends only
// what was edited, which changes only that on the server.
//
//   node tests/web/effective_config.test.mjs [path/to/haptic-server] [repo root]
//
// Debian's Chromium through playwright-core, the real server on an ephemeral loopback
// port with its generated token. Bounded to 120 s; prints "N passed, N failed".
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { Harness, sleep } from './harness.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(process.argv[3] || join(here, '..', '..'));
const serverBin = resolve(process.argv[2] || join(root, 'build', 'server', 'haptic-server'));
// Every leaf of a JSON value, as "a.b[0]" → value.
const leaves = (v, p = '', out = {}) => {
  if (v && typeof v === 'object') for (const [k, x] of Object.entries(v)) leaves(x, Array.isArray(v) ? `${p}[${k}]` : p ? `${p}.${k}` : k, out);
  else out[p] = v;
  return out;
};
const diff = (a, b) => {
  const la = leaves(a), lb = leaves(b);
  return [...new Set([...Object.keys(la), ...Object.keys(lb)])].filter((k) => la[k] !== lb[k]).sort();
};

const h = await Harness.start({ name: 'effective config', root, server: serverBin, timeoutMs: 120_000 });
const check = (...a) => h.check(...a);
const rest = (...a) => h.rest(...a);
const { base, token } = h;

try {
  // A partial configuration: only a material and one estimator key.
  const created = await rest('POST', '/experiments', {
    id: 'partial', config: { environment: { type: 'kelvin_voigt', k: 9000 }, estimator: { smnn: { neurons: 8 } } },
  });
  check('created with a partial config', created.status === 201, String(created.status));
  const eff = (await rest('GET', '/experiments/partial')).body.config;
  const def = (await rest('GET', '/config/default')).body;
  check('the server stores the complete effective config',
    eff.estimator.smnn.law_dt !== undefined && eff.environment.b !== undefined && eff.plant.mass === def.plant.mass,
    `law_dt ${eff.estimator.smnn.law_dt}, b ${eff.environment.b}, ${Object.keys(leaves(eff)).length} keys`);

  const page = await h.page();
  const patches = [];
  page.on('request', (r) => { if (r.method() === 'PATCH') patches.push(JSON.parse(r.postData())); });
  await page.goto(`${base}/?experiment=partial&token=${token}`, { waitUntil: 'load' });
  await page.waitForSelector('#st-conn[data-state="open"]');
  await page.waitForFunction(() => document.querySelector('#mat-params [data-path="environment.k"]')?.value === '9000');
  check('the token left the address bar, kept by the page',
    !(await page.url()).includes('token=') && await page.evaluate(() => localStorage.getItem('haptics.token')) === token);

  // The forms show the effective config, every value the server's.
  const shown = await page.evaluate(() => Object.fromEntries(['est-neurons', 'est-alpha', 'est-sigma', 'est-lawdt',
    'est-pscale', 'est-poffset', 'est-vscale'].map((id) => [id, document.getElementById(id).value])));
  const s = eff.estimator.smnn;
  const want = { 'est-neurons': s.neurons, 'est-alpha': s.alpha, 'est-sigma': s.sigma, 'est-lawdt': s.law_dt,
    'est-pscale': s.input.position_scale, 'est-poffset': s.input.position_offset, 'est-vscale': s.input.velocity_scale };
  const wrong = Object.keys(want).filter((k) => Number(shown[k]) !== want[k]);
  check('the estimator form shows the effective values', wrong.length === 0,
    `law_dt shown ${shown['est-lawdt']} (effective ${s.law_dt}); neurons ${shown['est-neurons']}; mismatches: ${wrong.join(', ') || 'none'}`);
  const matB = await page.inputValue('#mat-params [data-path="environment.b"]');
  const matS = await page.inputValue('#mat-params [data-path="environment.surface"]');
  check('the material form shows the effective values', Number(matB) === eff.environment.b && Number(matS) === eff.environment.surface,
    `b ${matB}, surface ${matS}`);

  // Defaults of another type come from /materials, not from the page.
  const materials = (await rest('GET', '/materials')).body;
  await page.selectOption('#mat-type', 'hunt_crossley');
  const lam = await page.inputValue('#mat-params [data-path="environment.lambda"]');
  check('another material type shows the server\'s example', Number(lam) === materials.examples.hunt_crossley.lambda,
    `λ ${lam} (server ${materials.examples.hunt_crossley.lambda})`);
  await page.selectOption('#mat-type', 'kelvin_voigt');

  // Apply after editing one estimator key: that key is sent, and only it changes.
  const alpha = s.alpha * 1.5;
  await page.fill('#est-alpha', String(alpha));
  await page.click('#btn-estimator');
  await page.waitForFunction(() => document.getElementById('est-alpha').dataset.initial !== undefined);
  await sleep(500);
  const after1 = (await rest('GET', '/experiments/partial')).body.config;
  check('"Apply" sends only the edited estimator key', JSON.stringify(patches.at(-1)) === JSON.stringify({ estimator: { smnn: { alpha } } }),
    JSON.stringify(patches.at(-1)));
  const d1 = diff(eff, after1);
  check('only that key changed on the server', d1.length === 1 && d1[0] === 'estimator.smnn.alpha', d1.join(', '));

  // The same for the material: k edited, b and surface untouched.
  await page.fill('#mat-params [data-path="environment.k"]', '12000');
  await page.click('#btn-material');
  await sleep(500);
  const after2 = (await rest('GET', '/experiments/partial')).body.config;
  check('"Apply" sends the material\'s type and the edited field', JSON.stringify(patches.at(-1)) ===
    JSON.stringify({ environment: { type: 'kelvin_voigt', k: 12000 } }), JSON.stringify(patches.at(-1)));
  const d2 = diff(after1, after2);
  check('only k changed on the server', d2.length === 1 && d2[0] === 'environment.k', d2.join(', '));

  // Apply on the operator without edits changes nothing.
  await page.click('#btn-operator');
  await sleep(500);
  const after3 = (await rest('GET', '/experiments/partial')).body.config;
  check('an unedited operator form changes nothing', diff(after2, after3).length === 0, JSON.stringify(patches.at(-1)));

  // Switching experiments: the configuration controls stay disabled until they show the
  // new experiment's configuration (its view is held back here), so nothing edited in
  // the meantime can be overwritten or sent for the wrong experiment.
  let release;
  const held = new Promise((r) => { release = r; });
  await page.route((url) => url.pathname === '/api/v1/experiments/default', async (r) => { await held; await r.continue(); });
  await page.selectOption('#exp-select', 'default');
  await sleep(300);
  const whileLoading = await page.evaluate(() => ['mat-type', 'btn-material', 'op-type', 'est-alpha', 'btn-estimator']
    .map((id) => [id, document.getElementById(id).matches(':disabled')]));
  check('while the new experiment\'s view loads, its forms are disabled', whileLoading.every(([, d]) => d),
    whileLoading.map(([id, d]) => `${id} ${d ? 'disabled' : 'ENABLED'}`).join(', '));
  release();
  await page.waitForSelector('#mat-type:enabled');
  const gel = await page.inputValue('#mat-type');
  check('then enabled, showing that experiment\'s material', gel === 'preset:gel', `#mat-type ${gel}`);
  await h.finish();
} catch (e) {
  await h.finish(e);
}
