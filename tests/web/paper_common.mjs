// What the two Paper browser tests (paper.test.mjs: the dashboard's Paper view;
// paper_report.test.mjs: the offline report.html) check on a page that drew a
// reproduction with web/paper_figures.js: every figure of the paper drawn with data,
// every caption value equal to `hapticsim reproduce --json` of the same config, and
// the scoreboard under both SMNN laws equal to `reproduce --json` of config/default.json
// and of config/paper-exact.json.
import { spawn } from 'node:child_process';

// The figures the issue lists and their panels (Figs. 5-7 (a)-(c), Fig. 8 (a)-(b), ...).
export const EXPECTED_FIGURES = {
  fig5: 3, fig6: 3, fig7: 3, fig8: 2, fig9a: 1, fig9b: 1, fig10: 1, fig11: 1, fig12: 3, fig13: 1,
};

// Where a caption's value lives in `reproduce --json`, by the caption's key — written
// here from report.cpp's JSON contract, independently of the page's code.
const MATERIAL = { gel: 0, sponge: 1, steel: 2 };
export function expectedValue(report, key) {
  const [name, ...rest] = key.split('.');
  const i = MATERIAL[name];
  if (i === undefined) throw new Error(`caption key ${key}: unknown material`);
  const run = report.materials[i], mem = report.memorization.materials[i];
  if (run.name !== name || mem.name !== name) throw new Error(`reproduce --json: material ${i} is not ${name}`);
  const path = rest.join('.');
  let m;
  if (['max_force_err', 'max_pos_err', 'paper_k'].includes(path)) return run[path];
  if (path === 'convergence_s') return run.training_residual.convergence_s;
  if (path === 'force_rmse') return run.training_residual.rmse;
  if ((m = /^smnn\.(k_err_p90|coverage|wrong_share|k_median)$/.exec(path))) return run.smnn[m[1]];
  if ((m = /^band(\d+)\.smnn\.k_err_p90$/.exec(path))) return run.bands[Number(m[1])].smnn.k_err_p90;
  if ((m = /^memorized\.band(\d+)\.k_curve$/.exec(path))) return mem.curve_bands[Number(m[1])].k_curve;
  if (path === 'memorized.curve_max_rel_err') return mem.curve_max_rel_err;
  if (path === 'imitation_rel') return mem.imitation_rel;
  if (path === 'shift') return mem.shift;
  if (path === 'ramp_p_max') return mem.p_max;
  throw new Error(`caption key ${key}: no such figure in reproduce --json`);
}

//! Runs hapticsim with `args`; resolves with its stdout (rejects on a non-zero exit).
export function runHapticsim(bin, args, timeoutMs = 120_000) {
  return new Promise((resolve, reject) => {
    const p = spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', err = '';
    const t = setTimeout(() => { p.kill('SIGKILL'); reject(new Error(`hapticsim ${args.join(' ')}: timed out`)); }, timeoutMs);
    p.stdout.on('data', (d) => { out += d; });
    p.stderr.on('data', (d) => { err += d; });
    // A binary that cannot start is a failed check, not a crash that leaves the server.
    p.on('error', (e) => { clearTimeout(t); reject(new Error(`hapticsim ${bin}: ${e.message}`)); });
    p.on('exit', (code) => {
      clearTimeout(t);
      if (code === 0) resolve(out); else reject(new Error(`hapticsim ${args.join(' ')} exited ${code}: ${err}`));
    });
  });
}

//! Checks a page where window.__paper.ready: figures, series, captions, the config
//! stated; saves a screenshot of each figure as `${shotPrefix}${id}.png`. `check(name,
//! ok, detail)` records each result; `cli` is the parsed reproduce --json.
export async function checkPaperPage(page, cli, { check, shotPrefix, duration, epochs }) {
  const figs = await page.evaluate(() => ({
    ids: [...document.querySelectorAll('figure.paper-figure')].map((f) => f.id),
    defs: window.PaperFigures.FIGURES.map((f) => f.id),
    counts: window.PaperFigures.seriesCounts(window.__paper.charts),
    canvases: Object.fromEntries([...document.querySelectorAll('figure.paper-figure')]
      .map((f) => [f.id, f.querySelectorAll('.uplot canvas').length])),
  }));
  const want = Object.keys(EXPECTED_FIGURES);
  check('every figure of the paper is on the page', want.every((id) => figs.ids.includes(id)) && figs.ids.length === want.length,
    figs.ids.join(' '));
  for (const id of want) {
    const panels = figs.counts[id] || [];
    const ok = panels.length === EXPECTED_FIGURES[id] && figs.canvases[id] === EXPECTED_FIGURES[id]
      && panels.every((series) => series.length > 0 && series.every((n) => n > 0));
    check(`${id} drawn with data (every series non-empty)`, ok, `points per series per panel ${JSON.stringify(panels)}`);
  }

  const items = await page.evaluate(() => [...document.querySelectorAll('figure.paper-figure li.check')].map((li) => ({
    figure: li.closest('figure').id, key: li.dataset.key, value: li.dataset.value, pass: li.dataset.pass,
    unit: li.dataset.unit, shown: li.querySelector('.measured').textContent,
    formatted: null, mark: li.querySelector('.mark').textContent,
  })));
  const cliChecks = new Map(cli.checks.map((c) => [`${c.figure}/${c.key}`, c]));
  let equal = 0;
  const bad = [];
  for (const it of items) {
    const want = expectedValue(cli, it.key);
    const got = it.value === 'null' ? null : Number(it.value);
    const formatted = await page.evaluate(([v, u]) => window.PaperFigures.formatValue(v, u), [want, it.unit]);
    const c = cliChecks.get(`${it.figure}/${it.key}`);
    const markOk = !c?.op ? it.mark === '·' : it.mark === (c.pass ? '✔' : '✗');
    const passOk = !c?.op || c.pass === (Number.isFinite(want) && (c.op === '<=' ? want <= c.limit : want >= c.limit));
    if (got === want && it.shown === formatted && markOk && passOk) equal++;
    else bad.push(`${it.figure} ${it.key}: page ${it.value} "${it.shown}" ${it.mark}, reproduce --json ${want} "${formatted}"`);
  }
  check('every caption value equals reproduce --json of the same config, with its check mark',
    bad.length === 0 && items.length > 0, `${equal}/${items.length} equal${bad.length ? `; ${bad.slice(0, 4).join('; ')}` : ''}`);
  const perFigure = want.map((id) => items.filter((i) => i.figure === id && (i.mark === '✔' || i.mark === '✗')).length);
  check('every figure caption carries a check against an acceptance figure', perFigure.every((n) => n > 0),
    want.map((id, k) => `${id}:${perFigure[k]}`).join(' '));
  const claims = await page.evaluate(() => [...document.querySelectorAll('figure.paper-figure .claim')].map((c) => c.textContent.length));
  check('every figure caption states the paper\'s claim', claims.length === want.length && claims.every((n) => n > 30), `${claims}`);

  const stated = await page.evaluate(() => ({
    duration: document.querySelector('[data-config="duration"]')?.textContent,
    epochs: document.querySelector('[data-config="epochs"]')?.textContent,
    law: document.querySelector('[data-config="law"]')?.textContent,
    scoreRows: [...document.querySelectorAll('#scoreboard table')].map((t) => t.querySelectorAll('tbody tr').length),
  }));
  check('the page states the config it ran with', stated.duration === String(duration) && stated.epochs === String(epochs)
    && /law/.test(stated.law), JSON.stringify(stated));
  const bands = cli.materials.reduce((n, m) => n + 1 + (m.bands.length > 1 ? m.bands.length : 0), 0);
  check('estimator scoreboard: a row per material and band in each table (SMNN, RLS, Hunt-Crossley)',
    stated.scoreRows.length > 0 && stated.scoreRows.every((n) => n === bands), `${stated.scoreRows} rows, ${bands} expected`);

  for (const id of want) {
    await page.locator(`#${id}`).screenshot({ path: `${shotPrefix}${id}.png` });
  }
  return items.length;
}

// The scoreboard's figures per estimator, as `reproduce --json` names them.
const SCORE_FIGURES = ['k_err_p50', 'k_err_p90', 'coverage', 'wrong_share'];
const pct = (v) => (v === null || !Number.isFinite(v) ? '–' : `${(100 * v).toFixed(1)} %`);
const sec = (v) => (v === null || !Number.isFinite(v) ? '∞' : `${v.toFixed(2)} s`);

//! Checks the scoreboard under both laws (#scoreboard): `clis` = {default, paper}, the
//! parsed `reproduce --json` of each law's configuration. Every cell's number and text
//! must be that law's figure, every figure of both must be on the page (per material,
//! per band, SMNN, RLS, Hunt-Crossley; t_identify_s of SMNN over all contact), the SMNN
//! once per law; `ranWith` is the law the figures below ran with. Screenshot: `shot`.
export async function checkScoreboards(page, clis, { check, ranWith, shot, prefix = '' }) {
  const board = await page.evaluate(() => ({
    cells: [...document.querySelectorAll('#scoreboard td[data-key]')]
      .map((td) => ({ key: td.dataset.key, value: td.dataset.value, shown: td.textContent })),
    heads: [...document.querySelectorAll('#scoreboard th[data-law]')].map((th) => `${th.dataset.law}:${th.textContent}`),
    ran: [...document.querySelectorAll('#scoreboard li[data-law]')].filter((li) => /figures below ran with this law/.test(li.textContent))
      .map((li) => li.dataset.law),
  }));
  const want = new Map();
  for (const [law, cli] of Object.entries(clis)) {
    for (const m of cli.materials) {
      const parts = [['all', m], ...(m.bands.length > 1 ? m.bands.map((b, j) => [String(j), b]) : [])];
      for (const [band, src] of parts) {
        for (const e of ['smnn', 'rls', 'hc']) {
          const figs = [...SCORE_FIGURES, ...(e === 'smnn' && band === 'all' ? ['t_identify_s'] : [])];
          for (const f of figs) want.set(`${law}/${m.name}/${band}/${e}.${f}`, src[e][f] ?? null);
        }
      }
    }
  }
  const seen = new Set(), bad = [];
  for (const c of board.cells) {
    const [laws, material, band, fig] = c.key.split('/');
    const got = c.value === 'null' ? null : Number(c.value);
    for (const law of laws.split('+')) {
      const k = `${law}/${material}/${band}/${fig}`;
      if (!want.has(k)) { bad.push(`${c.key}: no such figure in reproduce --json`); continue; }
      const w = want.get(k), text = fig.endsWith('t_identify_s') ? sec(w) : pct(w);
      if (got !== w || c.shown !== text) bad.push(`${k}: page ${c.value} "${c.shown}", reproduce --json ${w} "${text}"`);
      seen.add(k);
    }
  }
  const missing = [...want.keys()].filter((k) => !seen.has(k));
  check(`${prefix}scoreboard: every figure of both laws equals reproduce --json of config/default.json and config/paper-exact.json`,
    bad.length === 0 && missing.length === 0 && board.cells.length > 0,
    `${seen.size}/${want.size} figures, ${board.cells.length} cells${bad.length ? `; ${bad.slice(0, 3).join('; ')}` : ''}`
    + `${missing.length ? `; missing ${missing.slice(0, 3).join(' ')}` : ''}`);
  const smnnHeads = board.heads.filter((h) => /SMNN/.test(h));
  check(`${prefix}scoreboard: the SMNN under each law in its own columns, side by side`,
    smnnHeads.length === 2 && smnnHeads[0].startsWith('default:') && smnnHeads[1].startsWith('paper:'), board.heads.join(' | '));
  check(`${prefix}scoreboard: says the figures ran with the ${ranWith} law`, board.ran.length === 1 && board.ran[0] === ranWith,
    board.ran.join(' '));
  await page.locator('#scoreboard').screenshot({ path: shot });
  return seen.size;
}
