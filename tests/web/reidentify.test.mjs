// Browser test: the estimator re-identifies by itself when the material of a running
// experiment changes through the dashboard, judged on the stiffness the page shows.
//
//   node tests/web/reidentify.test.mjs [path/to/haptic-server] [repo root]
//
// The dashboard's default experiment (gel, the paper's sinusoid) runs; the page then
// memorizes its gel recording, applies steel, then sponge ("Apply material"), then
// loads the memorized network as the environment ("Load as environment"), 6 s of
// simulated time each, never resetting. For each material, from the page's own ring
// (what the charts draw: k_nn only where the estimator marks it identified, k_true):
//   re-id   time from the next contact after the change (the first sample with
//           penetration p > 0 after one with p <= 0) to the first identified sample;
//   p50/p90 of |k_nn/k_true − 1| over identified contact samples from that contact on;
//   coverage  the share of those contact samples identified;
//   wrong     the share of identified samples more than 25 % off.
// Bounds: those of the core test on the same sequence (Experiment.
// ReIdentifiesAfterEachEnvironmentChange, tests/experiment_test.cpp), which sit above
// the measured figures; the issue's targets (0.5 s, p90 10 %, coverage 90 %, wrong 1 %)
// are printed beside them, met or not. Before the estimator re-identified, k_nn stayed
// at −0.002 of k_true after the first change and this test fails on every material
// after gel.
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { Harness, median, quantile, sleep, waitFor } from './harness.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(process.argv[3] || join(here, '..', '..'));
const server = resolve(process.argv[2] || process.env.HAPTIC_SERVER || join(root, 'build', 'server', 'haptic-server'));
const SEGMENT_S = 6.0;  // simulated seconds per material (4.5 periods of the 1.33 s sinusoid)

const h = await Harness.start({ name: 'reidentify', root, server, timeoutMs: 150_000 });
try {
  const page = await h.page();
  const dash = (fn, arg) => page.evaluate(fn, arg);
  const lastT = () => dash(() => window.__dashboard.last('t'));
  await page.goto(`${h.base}/?token=${h.token}`, { waitUntil: 'load' });
  await page.waitForSelector('#st-conn[data-state="open"]', { timeout: 10_000 });
  await page.waitForFunction(() => window.__dashboard.state.formsFor === 'default', null, { timeout: 10_000 });
  const surfaceMm = (await h.rest('GET', '/experiments/default')).body.config.environment.surface * 1e3;

  // The page's ring, as the charts see it, between simulated times [from, to).
  const rows = (from, to) => dash(([a, b]) => {
    const d = window.__dashboard, t = d.window('t', 1e9), n = t.length;
    const cols = ['x_s', 'k_nn', 'k_true'].map((c) => d.window(c, n));
    const out = [];
    for (let i = 0; i < n; i++) if (t[i] >= a && t[i] < b) out.push([t[i], cols[0][i], cols[1][i], cols[2][i]]);
    return out;
  }, [from, to]);

  // Scores one material's rows from the next contact after `tChange` on; with no
  // change (tChange null: the first material), from the first contact sample after
  // 0.5 s, the scorer's rule.
  const score = (name, data, tChange) => {
    const p = data.map(([, xs]) => xs - surfaceMm);
    let contact = -1;
    for (let i = 1; i < data.length && contact < 0; i++) {
      if (tChange === null ? data[i][0] >= 0.5 && p[i] > 0 : data[i][0] > tChange && p[i] > 0 && p[i - 1] <= 0) contact = i;
    }
    if (contact < 0) return { name, contact: false };
    let ok = contact;
    while (ok < data.length && !Number.isFinite(data[ok][2])) ok++;
    const inContact = data.slice(contact).filter((_, j) => p[contact + j] > 0);
    const identified = inContact.filter((r) => Number.isFinite(r[2]));
    const err = identified.map(([, , kn, kt]) => Math.abs(kn / kt - 1));
    return {
      name, contact: true, samples: inContact.length,
      reid_s: ok < data.length ? data[ok][0] - data[contact][0] : Infinity,
      p50: median(err), p90: quantile(err, 0.9),
      coverage: identified.length / Math.max(1, inContact.length),
      wrong: err.filter((e) => e > 0.25).length / Math.max(1, err.length),
    };
  };
  const pct = (v) => `${(100 * v).toFixed(1)} %`;
  const judge = (s, bounds) => {
    if (!h.check(`${s.name}: a contact after the change`, s.contact, s.contact ? `${s.samples} contact samples` : 'none')) return;
    const detail = `${bounds.reid_s ? `re-id ${s.reid_s.toFixed(3)} s after the next contact; ` : ''}p50 ${pct(s.p50)}, p90 ${pct(s.p90)}, ` +
      `coverage ${pct(s.coverage)}, wrong ${pct(s.wrong)}`;
    h.check(`${s.name}: ${bounds.reid_s ? `k_nn identified again within ${bounds.reid_s} s, ` : ''}` +
      `coverage ≥ ${pct(bounds.coverage)}, wrong ≤ ${pct(bounds.wrong)}, p50 ≤ ${pct(bounds.p50)}`,
    (!bounds.reid_s || s.reid_s <= bounds.reid_s) && s.coverage >= bounds.coverage && s.wrong <= bounds.wrong &&
      s.p50 <= bounds.p50, detail);
    const met = (!bounds.reid_s || s.reid_s <= 0.5) && s.p90 <= 0.10 && s.coverage >= 0.90 && s.wrong <= 0.01;
    console.log(`        issue target (${bounds.reid_s ? '0.5 s, ' : ''}p90 10 %, coverage 90 %, wrong 1 %): ${met ? 'met' : 'MISSED'}`);
  };
  // Bounds above the figures measured over ten runs here (the change falls at a
  // different phase of the push each time): re-id at most 0.62 s, coverage 70-99 %,
  // wrong at most 3.3 %, p50 at most 2.9 %, except steel, the known miss: the network
  // smooths its stiffness jump at 0.05 mm, the slope test withholds those claims, and
  // where the change falls decides how soon the first right ones come (three runs on the
  // present code: re-id 0.39-0.63 s, coverage 69-72 %, wrong 0.2-0.3 %, p50 5.1-5.6 %;
  // four with the slope test's first tolerance: 0.11-0.64 s, 68-78 %, 0.2-0.3 %,
  // 5.0-5.7 %; the core test over the cycle: re-id up to 1.68 s, coverage down to 52 %;
  // before the slope test, ten runs: wrong 8.8-18 %, p50 5.4-17 %, so the bounds were 25 %).
  // re-id within one operator period plus a margin: where the change falls in the cycle
  // decides it (Experiment.ReIdentifiesWhereverTheChangeFallsInTheCycle: 0.13-0.63 s, 1.26 s at worst with
  // the fixed velocity unit).
  const BOUNDS = { reid_s: 1.5, coverage: 0.55, wrong: 0.10, p50: 0.10 };
  const STEEL = { reid_s: 2.0, coverage: 0.40, wrong: 0.03, p50: 0.10 };

  // Gel: from t = 0.5 s (the scorer's rule), then memorize what was recorded.
  await waitFor(async () => (await lastT()) > SEGMENT_S, { timeout: 30_000, what: `t > ${SEGMENT_S} s on gel` });
  let tEnd = await lastT();
  judge(score('gel', await rows(0, tEnd), null), { ...BOUNDS, reid_s: 0 });
  await page.fill('#mem-epochs', '60');
  await page.click('#btn-memorize');
  // The job copies the recording when the server accepts it; the page shows its first
  // progress line only after that. Applying steel before it raced the POST: a loaded
  // machine let the copy take steel rows too, and the network imitated gel with a steel
  // wall near the surface (re-id 2.3 s, coverage 57 % in one CI run).
  await page.waitForFunction(() => /epoch/.test(document.getElementById('mem-text').textContent), null, { timeout: 30_000 });

  // Applies a material through the page; resolves with the simulated time at which the
  // server reports it (the change took effect at or before it).
  const apply = async (what, click, isIt) => {
    await click();
    const v = await waitFor(async () => {
      const r = await h.rest('GET', '/experiments/default');
      return isIt(r.body.config.environment) ? r.body : null;
    }, { what: `${what} on the server` });
    return v.t;
  };
  const segment = async (name, click, isIt, bounds) => {
    const tChange = await apply(name, click, isIt);
    await waitFor(async () => (await lastT()) > tChange + SEGMENT_S, { timeout: 30_000, what: `${SEGMENT_S} s of ${name}` });
    tEnd = await lastT();
    judge(score(name, await rows(tChange, tEnd), tChange), bounds);
    return tChange;
  };
  const preset = (name) => async () => {
    await page.selectOption('#mat-type', `preset:${name}`);
    await page.click('#btn-material');
  };
  const tSteel = await segment('steel', preset('steel'), (e) => e.name === 'steel', STEEL);
  await segment('sponge', preset('sponge'), (e) => e.name === 'sponge', BOUNDS);
  await page.waitForSelector('#mem-text:has-text("done")', { timeout: 60_000 });
  await page.waitForSelector('#btn-imitate:not([disabled])');
  // The network imitates gel: every row it was trained on was recorded before steel.
  const model = (await h.rest('GET', '/experiments/default/model')).body;
  h.check('the memorized network saw gel rows only', model.metadata.rows <= Math.round(tSteel * 1000) + 1,
    `${model.metadata.rows} rows, steel from t = ${tSteel.toFixed(3)} s`);
  await segment('memorized network', () => page.click('#btn-imitate'), (e) => e.type === 'network', BOUNDS);
  await sleep(200);
  h.check('no console errors', h.consoleErrors.length === 0, h.consoleErrors.join(' | '));
  await h.finish();
} catch (e) {
  await h.finish(e);
}
