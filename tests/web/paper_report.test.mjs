// Browser test of the offline report: `hapticsim reproduce --figures DIR` writes
// report.html, which must open from file:// in headless Chromium with every request
// that is not file: blocked, and draw the same figures as the Paper view with caption
// values equal to that run's `--json` output, and the scoreboard under both SMNN laws
// equal to `--json` of config/default.json and config/paper-exact.json. The page is copied alone into an empty
// folder first, so that it cannot lean on any other file either.
//
//   node tests/web/paper_report.test.mjs path/to/hapticsim OUTDIR [REPO_ROOT]
//
// A short reproduction (1 s per material, 20 memorization epochs): the comparison is
// with --json of the same run. Screenshots: OUTDIR/paper-report/shot-figN.png.
import { copyFileSync, mkdtempSync, mkdirSync, rmSync, existsSync, readdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { checkPaperPage, checkScoreboards, runHapticsim, EXPECTED_FIGURES } from './paper_common.mjs';

const hapticsim = resolve(process.argv[2] || 'build/cli/hapticsim');
const outRoot = resolve(process.argv[3] || 'build');
const root = resolve(process.argv[4] || '.');
const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
const DURATION = 1, EPOCHS = 20;

let passed = 0, failed = 0;
function check(name, ok, detail = '') {
  if (ok) passed++; else failed++;
  console.log(`${ok ? 'PASS' : 'FAIL'}  ${name}${detail ? ` — ${detail}` : ''}`);
  return ok;
}

let context = null, userDir = null, alone = null;
const watchdog = setTimeout(() => { console.log('FAIL  whole test within 150 s'); console.log('\nweb: 0 passed, 1 failed'); process.exit(1); }, 150_000);

async function main() {
  const { chromium } = await import('playwright-core');
  const dir = join(outRoot, 'paper-report');
  rmSync(dir, { recursive: true, force: true });
  mkdirSync(dir, { recursive: true });
  const json = await runHapticsim(hapticsim, ['reproduce', '--duration', String(DURATION), '--epochs', String(EPOCHS),
    '--figures', dir, '--json', '--quiet']);
  const cli = JSON.parse(json);
  const csvs = Object.keys(EXPECTED_FIGURES).filter((id) => existsSync(join(dir, `${id}.csv`)));
  check('one CSV per figure and report.html written', csvs.length === Object.keys(EXPECTED_FIGURES).length
    && existsSync(join(dir, 'report.html')), readdirSync(dir).join(' '));

  userDir = mkdtempSync(join(tmpdir(), 'haptics-chromium-'));
  context = await chromium.launchPersistentContext(userDir, {
    executablePath: chromiumPath, headless: true, viewport: { width: 1100, height: 900 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--no-first-run',
      '--disable-component-update', '--disable-sync'],
  });
  const blocked = [];
  await context.route((url) => url.protocol !== 'file:', (r) => { blocked.push(r.request().url()); return r.abort(); });
  const page = context.pages()[0] || await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  // Alone in a fresh folder: a reference to any other file (uPlot beside it, node_modules) fails.
  alone = mkdtempSync(join(tmpdir(), 'haptics-report-'));
  copyFileSync(join(dir, 'report.html'), join(alone, 'report.html'));
  const url = pathToFileURL(join(alone, 'report.html')).href;
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForFunction(() => window.__paper && window.__paper.ready === true, null, { timeout: 20_000 });
  check('report.html opens from file:// and draws', true, url);
  const n = await checkPaperPage(page, cli, { check, shotPrefix: join(dir, 'shot-'), duration: DURATION, epochs: EPOCHS });
  console.log(`  ${n} caption values compared`);
  const cliPaper = JSON.parse(await runHapticsim(hapticsim, ['reproduce', '--config', join(root, 'config', 'paper-exact.json'),
    '--duration', String(DURATION), '--epochs', String(EPOCHS), '--json', '--quiet']));
  const s = await checkScoreboards(page, { default: cli, paper: cliPaper }, { check, ranWith: 'default', shot: join(dir, 'shot-scoreboard.png') });
  console.log(`  ${s} scoreboard figures compared`);
  check('no request left the file (all but file: blocked, none attempted)', blocked.length === 0, blocked.slice(0, 3).join(' '));
  check('no console errors', errors.length === 0, errors.slice(0, 3).join(' | '));
}

main().catch((e) => check('test ran', false, e.stack || String(e))).finally(async () => {
  clearTimeout(watchdog);
  try { await context?.close(); } catch { /* gone */ }
  for (const d of [userDir, alone]) if (d) rmSync(d, { recursive: true, force: true });
  console.log(`\nweb: ${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
});
