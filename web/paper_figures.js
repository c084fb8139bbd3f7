// The paper's figures (Figs. 5-13), shared by the dashboard's Paper view (paper.html)
// and the offline report that `hapticsim reproduce --figures DIR` writes (report.html,
// which inlines this file): what each figure shows (title, the paper's claim, which
// table columns on which panel) and how it is drawn with uPlot from a reproduction
// result, {config, duration, epochs, report, tables} (core/include/haptics/paper_figures.h).
// Measured values and their checks come from result.report.checks, computed by the
// core (report.cpp, paper_figures.cpp): this file only shows them.
//
// A classic script, not a module, so that a file:// page can inline it: it defines
// globalThis.PaperFigures.
(function (global) {
  'use strict';

  const C = { blue: '#2458c6', orange: '#d9730d', green: '#1b7f3b', red: '#b3261e', purple: '#7b3fb5', grey: '#9aa1ad' };
  const MM = 1e3, KN = 1e-3;  // display scales: m → mm, N/m → kN/m
  const line = (col, label, stroke, scale = 1, extra = {}) => ({ col, label, stroke, scale, ...extra });
  const dots = (col, label, stroke, scale = 1, size = 3) => ({ col, label, stroke, scale, points: size });

  const forcePosition = (caseName) => [
    { title: `(a) operator force, ${caseName}`, x: { col: 't', label: 't [s]' }, y: 'f_h [N]',
      series: [line('f_h', 'f_h operator [N]', C.purple)] },
    { title: '(b) master and slave positions', x: { col: 't', label: 't [s]' }, y: 'x [mm]',
      series: [line('x_m', 'x_m master [mm]', C.blue, MM), line('x_s', 'x_s slave [mm]', C.orange, MM, { dash: [6, 4] })] },
    { title: '(c) master and slave reaction forces (RFOB)', x: { col: 't', label: 't [s]' }, y: 'F [N]',
      series: [line('fhat_m', 'F̂m master [N]', C.blue), line('fhat_s', 'F̂s slave [N]', C.orange)] },
  ];
  const stiffness = (name) => [{
    title: `${name}: stiffness against penetration`, x: { col: 'p', label: 'penetration p [mm]', scale: MM }, y: 'k [kN/m]',
    series: [
      dots('k_true_online', 'k_true at the online sample [kN/m]', C.grey, KN, 2),
      dots('k_online', 'online k_nn, identified [kN/m]', C.blue, KN, 3),
      line('k_memorized', 'memorized ∂NNF/∂x at ẋ = 0 [kN/m]', C.red, KN, { width: 2 }),
      line('k_true', 'true k at ẋ = 0 [kN/m]', C.green, KN, { dash: [6, 4] }),
    ],
  }];

  const FIGURES = [
    { id: 'fig5', title: 'Fig. 5 — Force-position control of the haptic mechanism, silicone gel',
      claim: 'Bilateral control of position and force is accomplished: the slave follows the master and the operator feels the reaction force.',
      panels: forcePosition('gel') },
    { id: 'fig6', title: 'Fig. 6 — Force-position control of the haptic mechanism, sponge',
      claim: 'Bilateral control of position and force is accomplished for the sponge.',
      panels: forcePosition('sponge') },
    { id: 'fig7', title: 'Fig. 7 — Force-position control of the haptic mechanism, steel',
      claim: 'For steel, although it is a very stiff material, stability is highly preserved during contact: vivid force sensation.',
      panels: forcePosition('steel') },
    { id: 'fig8', title: 'Fig. 8 — Neural network reaction force online estimation error S, (a) silicone gel, (b) sponge',
      claim: 'The errors are close to zero after a very short time: the network predicts the environment reaction force.',
      panels: [
        { title: '(a) silicone gel', x: { col: 't', label: 't [s]' }, y: 'S [N]', series: [line('s_gel', 'S = NNF − F̂s [N]', C.blue)] },
        { title: '(b) sponge', x: { col: 't', label: 't [s]' }, y: 'S [N]', series: [line('s_sponge', 'S = NNF − F̂s [N]', C.orange)] },
      ] },
    { id: 'fig9a', title: 'Fig. 9(a) — Steel reaction force online estimation error S',
      claim: 'The error for steel, too, is close to zero after a very short time.',
      panels: [{ title: 'steel', x: { col: 't', label: 't [s]' }, y: 'S [N]', series: [line('s_steel', 'S = NNF − F̂s [N]', C.red)] }] },
    { id: 'fig9b', title: 'Fig. 9(b) — Steel: memorized and online stiffness',
      claim: 'Steel is estimated as 62000 N/m; after an ignorable penetration of 0.5×10⁻⁴ m its stiffness suddenly increases to 12×10⁴ N/m.',
      panels: stiffness('steel') },
    { id: 'fig10', title: 'Fig. 10 — Silicone gel: stiffness-based evaluation of the memorized relation',
      claim: 'The gel is estimated as 6000 N/m; being viscous, its stiffness does not increase sharply at contact.',
      panels: stiffness('gel') },
    { id: 'fig11', title: 'Fig. 11 — Sponge: stiffness-based evaluation of the memorized relation',
      claim: 'The sponge is estimated as 8000 N/m and its stiffness increases in proportion to penetration.',
      panels: stiffness('sponge') },
    { id: 'fig12', title: 'Fig. 12 — Force-position control of silicone gel with a unidirectional increasing force input',
      claim: 'A linear force input gives unrepeating, unidirectional data to memorize; the memorized network then imitates the gel.',
      panels: forcePosition('gel, ramp 5 N/s to 13 N') },
    { id: 'fig13', title: 'Fig. 13 — Computer-assisted memorization of silicone gel and sponge in one network',
      claim: 'One network represents both environments once the sponge\'s positions are shifted to prevent conflict.',
      panels: [{
        title: 'gel at x = p, sponge at x = p + shift', x: { col: 'x', label: 'network position x above the surface [mm]', scale: MM },
        y: 'k [kN/m]',
        series: [
          line('k_true_gel', 'gel, true [kN/m]', C.green, KN, { dash: [6, 4] }),
          line('k_memorized_gel', 'gel, memorized [kN/m]', C.blue, KN, { width: 2 }),
          line('k_true_sponge', 'sponge, true [kN/m]', C.purple, KN, { dash: [6, 4] }),
          line('k_memorized_sponge', 'sponge, memorized [kN/m]', C.orange, KN, { width: 2 }),
        ],
      }] },
  ];

  // --- Numbers ----------------------------------------------------------------------
  function formatValue(v, unit) {
    if (v === null || v === undefined || !Number.isFinite(v)) return '–';
    switch (unit) {
      case '1': return `${(100 * v).toFixed(2)} %`;
      case 'm': return Math.abs(v) < 1e-3 ? `${(v * 1e6).toFixed(2)} µm` : `${(v * 1e3).toFixed(3)} mm`;
      case 'N/m': return `${v.toFixed(0)} N/m`;
      case 's': return `${v.toFixed(4)} s`;
      case 'N': return `${v.toFixed(4)} N`;
      default: return String(v);
    }
  }
  const esc = (s) => String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));

  // --- Tables -----------------------------------------------------------------------
  function column(table, name) {
    const i = table.columns.indexOf(name);
    if (i < 0) throw new Error(`figure table has no column "${name}" (it has ${table.columns.join(', ')})`);
    return table.data[i];
  }
  //! The CSV of one figure's table: header of column names, empty cells where a series has no value.
  function tableCsv(table) {
    const rows = [table.columns.join(',')];
    const n = table.data.length ? table.data[0].length : 0;
    for (let r = 0; r < n; r++) rows.push(table.data.map((c) => (c[r] === null ? '' : String(c[r]))).join(','));
    return `${rows.join('\n')}\n`;
  }

  // --- Charts -----------------------------------------------------------------------
  function panelData(panel, table) {
    const xs = column(table, panel.x.col).map((v) => v * (panel.x.scale || 1));
    const ys = panel.series.map((s) => column(table, s.col).map((v) => (v === null ? null : v * s.scale)));
    return [xs, ...ys];
  }
  function panelOptions(panel, width, uPlot) {
    const series = [{ label: panel.x.label }];
    for (const s of panel.series) {
      const o = { label: s.label, stroke: s.stroke, width: s.width || 1.25, spanGaps: true };
      if (s.dash) o.dash = s.dash;
      if (s.points) {
        o.paths = () => null;
        o.points = { show: true, size: s.points, stroke: s.stroke, fill: s.stroke, width: 0 };
      } else {
        o.points = { show: false };
      }
      series.push(o);
    }
    const axis = (label) => ({ label, labelSize: 18, size: 60, stroke: '#3b4252', grid: { stroke: '#eceef2' }, ticks: { stroke: '#d6dae1' } });
    return {
      title: panel.title, width, height: 230, series,
      scales: { x: { time: false } },
      axes: [axis(panel.x.label), axis(panel.y)],
      legend: { live: false },
      cursor: { drag: { x: true, y: false } },
      pxAlign: 0,
    };
  }

  // One figure's panels drawn into one canvas (stacked), for the PNG download.
  function figureCanvas(charts, title) {
    const canvases = charts.map((u) => u.root.querySelector('canvas'));
    const w = Math.max(...canvases.map((c) => c.width));
    const head = 36;
    const out = document.createElement('canvas');
    out.width = w;
    out.height = head + canvases.reduce((a, c) => a + c.height + 8, 0);
    const g = out.getContext('2d');
    g.fillStyle = '#fff';
    g.fillRect(0, 0, out.width, out.height);
    g.fillStyle = '#1f2430';
    g.font = `${Math.round(16 * (window.devicePixelRatio || 1))}px sans-serif`;
    g.fillText(title, 8, 24);
    let y = head;
    for (const c of canvases) { g.drawImage(c, 0, y); y += c.height + 8; }
    return out;
  }
  function download(name, blob) {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = name;
    document.body.appendChild(a);
    a.click();
    setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
  }

  // --- The page ---------------------------------------------------------------------
  function lawOf(config) {
    const smnn = config?.estimator?.smnn || {};
    const paper = smnn.metric === 'euclidean' && smnn.law_dt === 1e-4;
    const name = smnn.metric === 'information' ? 'the default identifying law (information metric)'
      : paper ? "the paper's exact law (Euclidean (7), law_dt = T)" : `a custom law (metric ${smnn.metric})`;
    return `${name}: n = ${smnn.neurons}, α = ${smnn.alpha}, σ = ${smnn.sigma}, law_dt = ${smnn.law_dt} s`;
  }
  function configSection(result) {
    const c = result.config || {};
    const p = c.operator?.profile || {};
    return `<section class="paper-config" id="paper-config" aria-labelledby="h-config">
      <h2 id="h-config">Configuration this ran with</h2>
      <ul>
        <li>duration <b data-config="duration">${esc(result.duration)}</b> s per material (gel, sponge, steel), seed <b data-config="seed">${esc(c.seed)}</b></li>
        <li>SMNN law: <b data-config="law">${esc(lawOf(c))}</b></li>
        <li>operator profile: <b>${esc(JSON.stringify(p))}</b>; memorization: ${esc(result.report?.memorization?.neurons)} neurons,
          <b data-config="epochs">${esc(result.epochs)}</b> epochs (the reproduction's default is 2000)</li>
      </ul>
      <details><summary>Full configuration (JSON)</summary><pre>${esc(JSON.stringify(c, null, 2))}</pre></details>
    </section>`;
  }
  // The estimator scoreboard. With result.laws (LawScoreboards, report.h) it sets the
  // SMNN under the default law beside the SMNN under the paper's exact law, in one table;
  // an estimator whose figures are the same under both (the baselines: they only watch
  // the loop) goes to a second table, once. Without result.laws: the run's own
  // materials. Every cell carries its number (data-value) and what it is (data-key
  // "laws/material/band/estimator.figure": laws "default+paper" for a shared cell, band
  // "all" or the band's index).
  const LAWS = [['default', 'default law'], ['paper', "paper's exact law"]];
  const ESTIMATORS = [['smnn', 'SMNN'], ['rls', 'RLS (Kelvin-Voigt)'], ['hc', 'Hunt-Crossley']];
  const figuresOf = (e) => ['k_err_p50', 'k_err_p90', 'coverage', 'wrong_share', ...(e === 'smnn' ? ['t_identify_s'] : [])];
  const SUB = { k_err_p50: 'p50', k_err_p90: 'p90', coverage: 'coverage', wrong_share: 'wrong', t_identify_s: 't_id' };

  // One table: a row per material and band, the column groups [{e, title, laws}] in order.
  function scoreTable(groups, laws) {
    const pct = (v) => (v === null || !Number.isFinite(v) ? '–' : `${(100 * v).toFixed(1)} %`);
    const sec = (v) => (v === null || !Number.isFinite(v) ? '∞' : `${v.toFixed(2)} s`);
    const materialsOf = Object.fromEntries(laws.map((l) => [l.id, l.materials]));
    let rows = '';
    laws[0].materials.forEach((m, i) => {
      const parts = [{ name: m.name, band: 'all', label: 'all', k_true: m.k_true, of: (mm) => mm }];
      if (m.bands.length > 1) {
        m.bands.forEach((b, j) => parts.push({ name: '', band: String(j), k_true: b.k_true, of: (mm) => mm.bands[j],
          label: `${(b.p_lo * 1e3).toFixed(3)}-${(b.p_hi * 1e3).toFixed(3)} mm` }));
      }
      for (const p of parts) {
        rows += `<tr><th scope="row">${esc(p.name)}</th><td>${esc(p.label)}</td><td>${Number.isFinite(p.k_true) ? p.k_true.toFixed(0) : '–'}</td>`;
        for (const g of groups) {
          const score = p.of(materialsOf[g.laws[0]][i])[g.e];
          for (const f of figuresOf(g.e)) {
            if (f === 't_identify_s' && p.band !== 'all') { rows += '<td></td>'; continue; }
            const v = score[f] ?? null;
            rows += `<td data-key="${esc(g.laws.join('+'))}/${esc(m.name)}/${p.band}/${g.e}.${f}" data-value="${v === null ? 'null' : esc(String(v))}">`
              + `${f === 't_identify_s' ? sec(v) : pct(v)}</td>`;
          }
        }
        rows += '</tr>';
      }
    });
    const head = groups.map((g) => `<th colspan="${figuresOf(g.e).length}" scope="colgroup"${g.law ? ` data-law="${g.law}"` : ''}>${esc(g.title)}</th>`).join('');
    const sub = groups.map((g) => figuresOf(g.e).map((f) => `<th>${SUB[f]}</th>`).join('')).join('');
    return `<div class="table-scroll"><table><thead><tr><th rowspan="2">material</th><th rowspan="2">band</th><th rowspan="2">k_true [N/m]</th>
      ${head}</tr><tr>${sub}</tr></thead><tbody>${rows}</tbody></table></div>`;
  }

  function scoreboard(result) {
    const own = result.config?.estimator?.smnn;
    if (!result.laws) {
      return `<section class="paper-scoreboard" id="scoreboard" aria-labelledby="h-score"><h2 id="h-score">Estimator scoreboard</h2>
        ${scoreTable(ESTIMATORS.map(([e, title]) => ({ e, title, laws: ['run'] })), [{ id: 'run', materials: result.report.materials }])}</section>`;
    }
    const laws = LAWS.map(([id, name]) => ({ id, name, ...result.laws[id] }));
    const key = (l, e) => JSON.stringify(l.materials.map((m) => [m[e], m.bands.map((b) => b[e])]));
    const perLaw = [], shared = [];
    for (const [e, title] of ESTIMATORS) {
      if (laws.every((l) => key(l, e) === key(laws[0], e))) shared.push({ e, title, laws: laws.map((l) => l.id) });
      else for (const l of laws) perLaw.push({ e, title: `${title}, ${l.name}`, laws: [l.id], law: l.id });
    }
    const ran = laws.find((l) => JSON.stringify(l.smnn) === JSON.stringify(own));
    const list = laws.map((l) => `<li data-law="${l.id}"><b>${esc(l.name)}</b>: ${esc(lawOf({ estimator: { smnn: l.smnn } }))}${
      l === ran ? ' — <i>the figures below ran with this law</i>' : ''}</li>`).join('');
    return `<section class="paper-scoreboard" id="scoreboard" aria-labelledby="h-score">
      <h2 id="h-score">Estimator scoreboard: the default law beside the paper's exact law</h2>
      <p>Pointwise over contact (p &gt; 0, t ≥ 0.5 s): |k/k_true − 1| of each estimator's published stiffness on the samples it marks
        identified (score.h). Both laws run ${esc(result.duration)} s per material from this configuration, its SMNN law replaced by each in turn.</p>
      <ul class="laws">${list}</ul>${ran ? '' : '<p>The figures below ran with another law (see the configuration).</p>'}
      ${perLaw.length ? scoreTable(perLaw, laws) : ''}
      ${shared.length ? `<h3>${esc(shared.map((g) => g.title).join(' and '))}: the same under either law</h3>${scoreTable(shared, laws)}` : ''}
    </section>`;
  }

  function caption(fig, checks) {
    const items = checks.map((c) => {
      const mark = c.op ? (c.pass ? '<span class="mark pass" aria-label="pass">✔</span>' : '<span class="mark fail" aria-label="fail">✗</span>')
        : '<span class="mark info" aria-label="measured">·</span>';
      const target = c.op ? ` <span class="target">(target ${c.op === '<=' ? '≤' : '≥'} ${esc(formatValue(c.limit, c.unit))})</span>` : '';
      return `<li class="check" data-key="${esc(c.key)}" data-unit="${esc(c.unit)}" data-value="${c.value === null ? 'null' : esc(String(c.value))}"
        data-pass="${c.op ? String(c.pass) : ''}" title="${esc(c.basis)}">${mark} ${esc(c.label)}:
        <b class="measured">${esc(formatValue(c.value, c.unit))}</b>${target}</li>`;
    }).join('');
    return `<figcaption><p class="claim"><span class="claim-label">Paper:</span> ${esc(fig.claim)}</p><ul class="checks">${items}</ul></figcaption>`;
  }

  //! Draws the whole result into `root`: the configuration, the scoreboard and every
  //! figure with its caption and downloads. Returns {charts: {figureId: [uPlot, ...]}}.
  function render(root, result, uPlot, options = {}) {
    const checks = result.report.checks || [];
    root.innerHTML = configSection(result) + scoreboard(result) +
      FIGURES.map((f) => `<figure class="paper-figure" id="${f.id}" data-figure="${f.id}" aria-labelledby="${f.id}-title">
        <h2 id="${f.id}-title">${esc(f.title)}</h2>
        <div class="panels"></div>
        ${caption(f, checks.filter((c) => c.figure === f.id))}
        <div class="downloads">
          <button type="button" class="dl-png" data-figure="${f.id}">Download PNG</button>
          <button type="button" class="dl-csv" data-figure="${f.id}">Download CSV</button>
        </div>
      </figure>`).join('');
    const width = Math.max(420, Math.min(options.width || 900, root.clientWidth - 24 || 900));
    const charts = {};
    for (const f of FIGURES) {
      const table = result.tables[f.id];
      const el = root.querySelector(`#${f.id} .panels`);
      if (!table) { el.textContent = `no data for ${f.id} in this result`; continue; }
      charts[f.id] = f.panels.map((p) => new uPlot(panelOptions(p, width, uPlot), panelData(p, table), el));
      root.querySelector(`#${f.id} .dl-png`).addEventListener('click', () => {
        figureCanvas(charts[f.id], f.title).toBlob((b) => download(`${f.id}.png`, b), 'image/png');
      });
      root.querySelector(`#${f.id} .dl-csv`).addEventListener('click', () => {
        download(`${f.id}.csv`, new Blob([tableCsv(table)], { type: 'text/csv' }));
      });
    }
    return { charts };
  }

  //! For tests: per figure, per panel, the number of finite points of each series.
  function seriesCounts(charts) {
    const out = {};
    for (const [id, list] of Object.entries(charts)) {
      out[id] = list.map((u) => u.data.slice(1).map((ys) => ys.filter((v) => v !== null && Number.isFinite(v)).length));
    }
    return out;
  }

  global.PaperFigures = { FIGURES, render, tableCsv, formatValue, seriesCounts, lawOf };
})(globalThis);
