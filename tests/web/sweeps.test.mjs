// Browser test of the sweeps page (web/sweeps.html): the real haptic-server on an
// ephemeral loopback port, Debian's Chromium driven by playwright-core. A grid typed
// into the page runs as a job; the table and the chart show the job's result (checked
// value by value against GET /jobs/{id}/result); bad grids are refused next to their
// field; a running sweep is cancelled from the page; ?job=ID opens a result again.
//
//   node tests/web/sweeps.test.mjs [path/to/haptic-server] [repo root]
//
// Screenshots go to artifacts/web/sweeps-*.png. Prints each check and a closing
// "N passed, N failed" line; exits non-zero on any failure.
import { mkdirSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { Harness, waitFor } from './harness.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(process.argv[3] || join(here, '..', '..'));
const serverBin = resolve(process.argv[2] || process.env.HAPTIC_SERVER || join(root, 'build', 'server', 'haptic-server'));
const artifacts = join(root, 'artifacts', 'web');

const h = await Harness.start({ name: 'web_sweeps', root, server: serverBin, timeoutMs: 120_000 });
const check = (...a) => h.check(...a);
const rest = (...a) => h.rest(...a);

async function main() {
  mkdirSync(artifacts, { recursive: true });
  const { base, token } = h;
  const page = await h.page();
  // The refusals answer 4xx, which Chromium reports as failed resource loads: expected.
  const consoleErrors = () => h.consoleErrors.filter((m) => !m.includes('Failed to load resource'));
  const shot = (name) => page.screenshot({ path: join(artifacts, name), fullPage: true, timeout: 30_000 });
  const text = (sel) => page.locator(sel).textContent();

  // --- The page, reached from the dashboard's link -----------------------------------
  await page.goto(`${base}/?token=${token}`, { waitUntil: 'load' });
  await page.click('nav a[href="sweeps.html"]');
  await page.waitForURL(/sweeps\.html/);
  check('the dashboard links the sweeps page', true);
  const unlabeled = await page.evaluate(() => [...document.querySelectorAll('input, select, textarea, button')]
    .filter((el) => !(el.labels?.length || el.getAttribute('aria-label') || el.textContent.trim()))
    .map((el) => el.id || el.outerHTML.slice(0, 60)));
  check('every control is labelled', unlabeled.length === 0, unlabeled.join(', '));

  // --- Bad grids: refused next to the field, no job made ---------------------------------
  const refuse = async (name, grid, duration, slot, words) => {
    await page.fill('#sw-grid', grid);
    await page.fill('#sw-duration', duration);
    await page.click('#sw-run');
    const msg = await waitFor(async () => (await text(slot)) || null, { what: `${name}: an error in ${slot}` });
    const invalid = await page.getAttribute(slot.replace('#err-', '#'), 'aria-invalid');
    check(`bad input refused: ${name}`, msg.includes(words) && invalid === 'true', msg);
  };
  await refuse('malformed list (in the page)', 'seed=[1,2', '1', '#err-sw-grid', 'malformed JSON list');
  await refuse('empty range (server)', 'seed=5..1', '1', '#err-sw-grid', 'is empty');
  await refuse('unknown path (server)', 'estimator.smnn.alfa=[1,2]', '1', '#err-sw-grid', 'estimator.smnn.alfa: unknown key');
  await refuse('out of range value (server)', 'estimator.smnn.alpha=[1,-3]', '1', '#err-sw-grid', 'grid point 1');
  await refuse('duration out of range (server)', 'seed=1..2', '61', '#err-sw-duration', 'out of range');
  await refuse('grid over the cap (server)', 'seed=1..401', '1', '#err-sw-grid', '400');
  check('no job was made by the refusals', (await rest('GET', '/jobs/job-1')).status === 404);

  // --- A sweep: progress, then the table and the chart of its result -----------------------
  await page.fill('#sw-grid', 'estimator.smnn.alpha=[1,2.8,5]\nseed=1..3');
  await page.fill('#sw-duration', '0.8');
  await page.click('#sw-run');
  const job = await waitFor(() => page.evaluate(() => { const j = window.__sweeps.job(); return j?.state === 'done' && window.__sweeps.chart() ? j : null; }),
    { timeout: 60_000, what: 'the sweep done and drawn' });
  check('the sweep runs as a job to done', job.done === 9 && (await page.getAttribute('#sw-progress', 'value')) === '1',
    `${job.id}: ${await text('#sw-count')}`);
  const result = (await rest('GET', `/jobs/${job.id}/result`)).body;
  const cells = await page.evaluate(() => [...document.querySelectorAll('#sw-table tbody tr')].map((tr) => [...tr.children].map((td) => td.textContent)));
  const header = await page.evaluate(() => [...document.querySelectorAll('#sw-table thead th')].map((th) => th.textContent));
  // Four significant digits, as the page shows them.
  const fmt = (v) => (v == null ? '–' : Number.isInteger(v) ? String(v) : String(Number(v.toPrecision(4))));
  const figureNames = Object.keys(result.rows[0].figures);
  let mismatches = 0;
  result.rows.forEach((row, i) => {
    const want = [String(row.point), fmt(row.params['estimator.smnn.alpha']), fmt(row.params.seed), ...figureNames.map((f) => fmt(row.figures[f]))];
    if (JSON.stringify(want) !== JSON.stringify(cells[i])) mismatches++;
  });
  check('the table holds every row of the result, in grid order', cells.length === 9 && mismatches === 0
    && header.slice(0, 3).join() === 'point,estimator.smnn.alpha,seed', `${cells.length} rows × ${header.length} columns, ${mismatches} rows differ`);

  // Chart: smnn.k_err_p50 against alpha by default, one series per seed.
  const expectSeries = (figure, param, other, xs, others) => others.map((o) => xs.map((x) => {
    const r = result.rows.find((row) => row.params[param] === x && row.params[other] === o);
    const y = r.figures[figure];
    return typeof y === 'number' && Number.isFinite(y) ? y : null;
  }));
  let drawn = await page.evaluate(() => window.__sweeps.chart());
  let want = expectSeries('smnn.k_err_p50', 'estimator.smnn.alpha', 'seed', [1, 2.8, 5], [1, 2, 3]);
  check('chart: smnn.k_err_p50 against alpha, a line per seed', JSON.stringify(drawn.data[0]) === '[1,2.8,5]'
    && JSON.stringify(drawn.data.slice(1)) === JSON.stringify(want) && drawn.series.slice(1).join() === 'seed=1,seed=2,seed=3',
    `${drawn.series.slice(1).join(', ')}; y ${JSON.stringify(drawn.data.slice(1))}`);
  await page.selectOption('#sw-figure', 'rls.k_err_p90');
  await page.selectOption('#sw-param', 'seed');
  drawn = await page.evaluate(() => window.__sweeps.chart());
  want = expectSeries('rls.k_err_p90', 'seed', 'estimator.smnn.alpha', [1, 2, 3], [1, 2.8, 5]);
  const points = want.flat().filter((y) => y != null).length;
  check('chart: the chosen figure against the chosen parameter', JSON.stringify(drawn.data[0]) === '[1,2,3]'
    && JSON.stringify(drawn.data.slice(1)) === JSON.stringify(want) && points === 9
    && drawn.series.slice(1).join() === 'estimator.smnn.alpha=1,estimator.smnn.alpha=2.8,estimator.smnn.alpha=5'
    && (await text('#sw-caption')).startsWith('rls.k_err_p90 against seed'), `${points} points; ${drawn.series.slice(1).join(', ')}`);
  const chosenColumn = await page.evaluate(() => document.querySelector('#sw-table thead th.chosen')?.textContent);
  check('the table marks the chosen figure', chosenColumn === 'rls.k_err_p90', chosenColumn);
  await shot('sweeps-result.png');

  // --- Linkable: ?job=ID opens the result again ---------------------------------------------
  check('the address names the job', new URL(page.url()).searchParams.get('job') === job.id, page.url());
  await page.reload({ waitUntil: 'load' });
  const again = await waitFor(() => page.evaluate(() => window.__sweeps.chart()?.data?.length), { what: 'the result after a reload' });
  check('?job=ID shows the result again', again === 4 && (await page.locator('#sw-table tbody tr').count()) === 9);

  // --- Cancel a running sweep from the page --------------------------------------------------
  await page.fill('#sw-grid', 'seed=1..400');
  await page.fill('#sw-duration', '6');
  await page.click('#sw-run');
  await waitFor(() => page.evaluate(() => (window.__sweeps.job()?.done ?? 0) >= 1), { timeout: 30_000, what: 'a point done' });
  await page.click('#sw-cancel');
  const cancelled = await waitFor(async () => {
    const j = await page.evaluate(() => window.__sweeps.job());
    return j.state === 'cancelled' ? j : null;
  }, { timeout: 30_000, what: 'the sweep cancelled' });
  const view = (await rest('GET', `/jobs/${cancelled.id}`)).body;
  check('Cancel stops the sweep (DELETE)', view.state === 'cancelled' && view.done < 400
    && (await page.isDisabled('#sw-cancel')) && (await text('#sw-state')).includes('cancelled'), `after ${view.done} of 400 points`);
  await shot('sweeps-cancelled.png');
  check('no console errors', consoleErrors().length === 0, consoleErrors().join(' | '));
}

try {
  await main();
  await h.finish();
} catch (e) {
  await h.finish(e);
}
