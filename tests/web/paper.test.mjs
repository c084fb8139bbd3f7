// Browser test of the dashboard's Paper view (web/paper.html): the real haptic-server
// on an ephemeral loopback port, Debian's Chromium driven by playwright-core. The page
// runs the reproduction as a server job (short: 1 s per material, 20 memorization
// epochs), waits for it, and must draw every figure of the paper with data; each
// caption's value must equal `hapticsim reproduce --json` of the same configuration,
// which this test runs itself, and the scoreboard must set the default law beside the
// paper's exact law, each equal to `reproduce --json` of config/default.json and
// config/paper-exact.json. Also: the job's progress, a bad input named, PNG and
// CSV downloads, cancel, the link from the dashboard, no request off the server. Screenshots: OUTDIR/paper-view/figN.png.
//
//   node tests/web/paper.test.mjs path/to/haptic-server path/to/hapticsim REPO_ROOT OUTDIR
import { mkdirSync, rmSync, readFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { isDeepStrictEqual } from 'node:util';
import { Harness, sleep } from './harness.mjs';
import { checkPaperPage, checkScoreboards, runHapticsim } from './paper_common.mjs';

const serverBin = resolve(process.argv[2] || 'build/server/haptic-server');
const hapticsim = resolve(process.argv[3] || 'build/cli/hapticsim');
const root = resolve(process.argv[4] || '.');
const outDir = join(resolve(process.argv[5] || 'build'), 'paper-view');
const DURATION = 1, EPOCHS = 20;

const h = await Harness.start({ name: 'paper', root, server: serverBin, timeoutMs: 170_000 });
const check = (name, ok, detail) => h.check(name, ok, detail);
const rest = (method, path, body) => h.rest(method, path, body);

async function main() {
  rmSync(outDir, { recursive: true, force: true });
  mkdirSync(outDir, { recursive: true });
  const base = h.base, token = h.token;

  // The REST contract: bad inputs named, nothing queued; the duration capped.
  for (const [body, field] of [[{ duration: 600 }, 'duration'], [{ epochs: 0 }, 'epochs'], [{ epochs: 2001 }, 'epochs'], [{ duration: 'x' }, 'duration'],
    [{ config: { seed: -1 } }, 'config.seed'], [{ config: { estimator: { smnn: { alpha: 'fast' } } } }, 'config.estimator.smnn.alpha'],
    [{ nope: 1 }, 'nope']]) {
    const r = await rest('POST', '/reproductions', body);
    check(`POST /reproductions ${JSON.stringify(body)} → 422 naming ${field}`, r.status === 422 && r.body.field === field,
      `${r.status} field=${r.body.field} ${r.body.detail}`);
  }

  // Cancel: a job cancelled at once ends cancelled at its next stage, with no result.
  const sub = await rest('POST', '/reproductions', { duration: 1, epochs: 1000 });
  const del = await rest('DELETE', `/jobs/${sub.body.id}`);
  let end = del.body;
  for (let i = 0; i < 100 && !['cancelled', 'done', 'failed'].includes(end.state); i++) {
    await sleep(100);
    end = (await rest('GET', `/jobs/${sub.body.id}`)).body;
  }
  const noResult = await rest('GET', `/jobs/${sub.body.id}/result`);
  check('a cancelled reproduction ends cancelled, without a result', sub.status === 202 && end.state === 'cancelled'
    && noResult.status >= 400, `${sub.status} → ${end.state} (stage ${end.stage}); result ${noResult.status}`);

  const page = await h.page({ viewport: { width: 1100, height: 900 } });

  // From the dashboard's nav link to the Paper view.
  await page.goto(`${base}/?token=${token}`, { waitUntil: 'load' });
  await page.click('#nav-paper');
  await page.waitForURL(/paper\.html/);
  check('the dashboard links to the Paper view', true, page.url());

  // The page's "paper's exact law" is config/paper-exact.json.
  const law = await page.evaluate(() => window.__paper.paperLaw);
  const file = JSON.parse(readFileSync(join(root, 'config', 'paper-exact.json'), 'utf8'));
  check('the page\'s paper law equals config/paper-exact.json', isDeepStrictEqual(law, file));

  // A bad duration typed into the form: the server's message next to the field.
  await page.fill('#duration', '99');
  await page.click('#btn-run');
  await page.waitForFunction(() => document.getElementById('err-duration').textContent.length > 0);
  check('a bad duration is named next to its field', true, await page.textContent('#err-duration'));

  // The run through the form, followed to the end.
  await page.fill('#duration', String(DURATION));
  await page.fill('#epochs', String(EPOCHS));
  const states = new Set();
  await page.click('#btn-run');
  const t0 = Date.now();
  while (Date.now() - t0 < 90_000) {
    states.add(await page.getAttribute('#job-state', 'data-state'));
    if (await page.evaluate(() => window.__paper.ready)) break;
    await sleep(100);
  }
  const job = await page.evaluate(() => window.__paper.job);
  check('the job ran and the page drew its result', await page.evaluate(() => window.__paper.ready),
    `job ${job} in ${((Date.now() - t0) / 1000).toFixed(1)} s, states seen ${[...states].join(' → ')}`);
  const view = await rest('GET', `/jobs/${job}`);
  check('the job reports done with progress 1 and a result link', view.body.state === 'done' && view.body.progress === 1
    && view.body.result === `/api/v1/jobs/${job}/result`, JSON.stringify(view.body));
  check('the page is linkable: its URL names the job', page.url().includes(`job=${job}`), page.url());

  const cli = JSON.parse(await runHapticsim(hapticsim, ['reproduce', '--duration', String(DURATION), '--epochs', String(EPOCHS),
    '--json', '--quiet']));
  const cliPaper = JSON.parse(await runHapticsim(hapticsim, ['reproduce', '--config', join(root, 'config', 'paper-exact.json'),
    '--duration', String(DURATION), '--epochs', String(EPOCHS), '--json', '--quiet']));
  const n = await checkPaperPage(page, cli, { check, shotPrefix: `${outDir}/`, duration: DURATION, epochs: EPOCHS });
  console.log(`  ${n} caption values compared with hapticsim reproduce --duration ${DURATION} --epochs ${EPOCHS} --json`);
  // Both laws' scoreboards on this one page, from one job.
  const s = await checkScoreboards(page, { default: cli, paper: cliPaper }, { check, ranWith: 'default', shot: `${outDir}/scoreboard.png` });
  console.log(`  ${s} scoreboard figures compared with reproduce --json and reproduce --config config/paper-exact.json --json`);

  // Downloads: the PNG of a figure is a PNG; its CSV is the figure's table.
  const [png] = await Promise.all([page.waitForEvent('download'), page.click('#fig10 .dl-png')]);
  const pngBytes = readFileSync(await png.path());
  check('Fig. 10 downloads as PNG', png.suggestedFilename() === 'fig10.png' && pngBytes.subarray(1, 4).toString() === 'PNG'
    && pngBytes.length > 5000, `${png.suggestedFilename()} ${pngBytes.length} bytes`);
  const [csv] = await Promise.all([page.waitForEvent('download'), page.click('#fig5 .dl-csv')]);
  const lines = readFileSync(await csv.path(), 'utf8').trim().split('\n');
  const result = await rest('GET', `/jobs/${job}/result`);
  check('Fig. 5 downloads its data as CSV (the job\'s table)', csv.suggestedFilename() === 'fig5.csv'
    && lines[0] === 't,f_h,x_m,x_s,fhat_m,fhat_s' && lines.length - 1 === result.body.tables.fig5.data[0].length
    && Number(lines[1].split(',')[1]) === result.body.tables.fig5.data[1][0], `${lines.length - 1} rows, header ${lines[0]}`);

  // Reloading the linked URL shows the same job's figures again.
  await page.reload({ waitUntil: 'load' });
  await page.waitForFunction(() => window.__paper.ready === true, null, { timeout: 20_000 });
  check('the linked URL redraws the job', (await page.locator('figure.paper-figure .uplot').count()) === 19);
  check('the form shows what the job ran with', await page.inputValue('#duration') === String(DURATION)
    && await page.inputValue('#epochs') === String(EPOCHS) && await page.inputValue('#law') === 'default');
  // The paper's exact law through the same page: the page says which law ran.
  await page.selectOption('#law', 'paper');
  await page.click('#btn-run');
  await page.waitForFunction((prev) => window.__paper.ready && window.__paper.job !== prev, job, { timeout: 60_000 })
    .catch(async (e) => {
      throw new Error(`${e.message}; page: ${await page.textContent('#job-state')} / ${await page.textContent('#err-config')}`
        + ` / ${await page.textContent('#err-duration')}`);
    });
  const lawShown = await page.textContent('[data-config="law"]');
  const smnn = await page.evaluate(() => window.__paper.result.config.estimator.smnn);
  check('a run with the paper\'s exact law states it', /paper's exact law/.test(lawShown) && smnn.metric === 'euclidean'
    && smnn.law_dt === 1e-4, lawShown);
  const m = await checkPaperPage(page, cliPaper, { check: (name, ok, d) => check(`paper's law: ${name}`, ok, d),
    shotPrefix: `${outDir}/paper-law-`, duration: DURATION, epochs: EPOCHS });
  console.log(`  ${m} caption values compared with hapticsim reproduce --config config/paper-exact.json`);
  await checkScoreboards(page, { default: cli, paper: cliPaper },
    { check, ranWith: 'paper', prefix: 'paper\'s law: ', shot: `${outDir}/paper-law-scoreboard.png` });

  // The one expected: the browser logs the 422 of the bad duration above.
  const unexpected = h.consoleErrors.filter((e) => !/status of 422/.test(e));
  check('no console errors (but the bad input\'s 422)', unexpected.length === 0, unexpected.slice(0, 3).join(' | '));
}

main().then(() => h.finish(), (e) => h.finish(e));
