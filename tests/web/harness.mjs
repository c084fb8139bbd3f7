// What the dashboard's browser tests share: the real haptic-server on an ephemeral
// loopback port with its generated token, Debian's Chromium through playwright-core
// (never a downloaded browser) with every request off the server refused, a REST
// client, checks that print as they go, and a watchdog that bounds the whole test.
//
//   const h = await Harness.start({ name: 'reidentify', timeoutMs: 150_000, server, root });
//   const page = await h.page();
//   h.check('name', ok, 'detail');
//   await h.finish();   // prints "name: N passed, N failed", exits non-zero on a failure
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
export const median = (a) => { const s = [...a].sort((x, y) => x - y); return s.length ? s[Math.floor(s.length / 2)] : NaN; };
//! The q-quantile (nearest rank) of a, NaN when empty.
export const quantile = (a, q) => {
  const s = [...a].sort((x, y) => x - y);
  return s.length ? s[Math.min(s.length - 1, Math.max(0, Math.ceil(q * s.length) - 1))] : NaN;
};

//! Polls fn until it returns something truthy; throws after `timeout` ms naming `what`.
export async function waitFor(fn, { timeout = 10_000, interval = 100, what = 'condition' } = {}) {
  const t0 = Date.now();
  while (Date.now() - t0 < timeout) {
    const v = await fn();
    if (v) return v;
    await sleep(interval);
  }
  throw new Error(`timed out after ${timeout} ms waiting for ${what}`);
}

export const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-quic', '--no-first-run', '--disable-component-update', '--disable-sync'];

export class Harness {
  //! Starts the server (`--no-realtime`: no SCHED_FIFO or mlock needed, still paced in
  //! real time) and arms the watchdog. `serverArgs` are appended to the command line.
  static async start({ name, root, server, timeoutMs, serverArgs = [] }) {
    const h = new Harness(name, root, timeoutMs);
    if (!existsSync(server)) throw new Error(`no server binary at ${server} (build haptic-server first)`);
    if (!existsSync(join(root, 'web', 'vendor', 'uPlot.esm.js'))) {
      throw new Error('web/vendor/uPlot.esm.js is missing: run scripts/install-deps.sh (npm ci)');
    }
    h.serverBin = server;
    h.serverArgs = serverArgs;
    h.recDir = mkdtempSync(join(tmpdir(), `haptics-${name}-rec-`));
    await h.startServer(0);
    return h;
  }

  //! (Re)starts the server on `port` (0: an ephemeral one); sets `base` and `token` from
  //! the "listening on" and dashboard lines it prints (the token as Jupyter prints it).
  startServer(port) {
    return new Promise((resolve, reject) => {
      const args = ['--config', join(this.root, 'config', 'server.json'), '--bind', '127.0.0.1', '--port', String(port),
        '--web-root', join(this.root, 'web'), '--recording-dir', this.recDir, '--no-realtime', ...this.serverArgs];
      const p = spawn(this.serverBin, args, { cwd: this.root, stdio: ['ignore', 'pipe', 'pipe'] });
      this.server = p;
      let out = '', err = '';
      const t = setTimeout(() => reject(new Error(`server did not print its URL in 20 s\n${out}\n${err}`)), 20_000);
      p.stdout.on('data', (d) => {
        out += d;
        const m = out.match(/listening on (http:\/\/[^\s/]+)\//), k = out.match(/dashboard: \S+\?token=([0-9a-f]+)\n/);
        if (m && k) { clearTimeout(t); this.base = m[1]; this.token = k[1]; resolve(this.base); }
      });
      p.stderr.on('data', (d) => { err += d; if (err.length > 20000) err = err.slice(-10000); });
      p.on('exit', (code) => { clearTimeout(t); reject(new Error(`server exited with ${code}\n${err}`)); });
    });
  }

  //! Stops the server: SIGTERM, SIGKILL after 5 s.
  stopServer() {
    return new Promise((resolve) => {
      const p = this.server;
      if (!p || p.exitCode !== null) return resolve();
      const t = setTimeout(() => p.kill('SIGKILL'), 5000);
      p.once('exit', () => { clearTimeout(t); resolve(); });
      p.kill('SIGTERM');
    });
  }

  constructor(name, root, timeoutMs) {
    this.name = name;
    this.root = root;
    this.passed = 0;
    this.failed = 0;
    this.t0 = Date.now();
    this.onFinish = [];  //!< callbacks run by finish() before it closes the browser
    this.watchdog = setTimeout(async () => {
      this.check('whole test within time', false, `still running after ${timeoutMs / 1000} s`);
      await this.finish();
    }, timeoutMs);
  }

  check(name, ok, detail = '') {
    if (ok) this.passed++; else this.failed++;
    const at = ((Date.now() - this.t0) / 1000).toFixed(1).padStart(5);
    console.log(`${ok ? 'PASS' : 'FAIL'} ${at}s  ${name}${detail ? ` — ${detail}` : ''}`);
    return ok;
  }

  //! REST call with the token; JSON bodies parsed.
  async rest(method, path, body) {
    const r = await fetch(`${this.base}/api/v1${path}`, {
      method,
      headers: { Authorization: `Bearer ${this.token}`, ...(body ? { 'Content-Type': 'application/json' } : {}) },
      body: body ? JSON.stringify(body) : undefined,
    });
    const type = r.headers.get('content-type') || '';
    return { status: r.status, body: type.includes('json') ? await r.json() : await r.text() };
  }

  //! A headless Chromium page that may reach this server only; console errors collected
  //! in `this.consoleErrors`.
  async page({ viewport = { width: 1400, height: 1000 } } = {}) {
    const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
    if (!existsSync(chromiumPath)) throw new Error(`no Chromium at ${chromiumPath}: run scripts/install-deps.sh`);
    let chromium;
    try { ({ chromium } = await import('playwright-core')); } catch (e) {
      throw new Error(`playwright-core is not installed (run scripts/install-deps.sh): ${e.message}`);
    }
    this.userDir = mkdtempSync(join(tmpdir(), `haptics-${this.name}-chromium-`));
    this.context = await chromium.launchPersistentContext(this.userDir, {
      executablePath: chromiumPath, headless: true, args: CHROMIUM_ARGS, viewport, acceptDownloads: true,
    });
    const port = new URL(this.base).port;
    await this.context.route((url) => !url.href.startsWith(this.base) && !url.href.startsWith(`ws://127.0.0.1:${port}`),
      (r) => r.abort());
    const page = this.context.pages()[0] || await this.context.newPage();
    page.setDefaultTimeout(10_000);
    this.consoleErrors = [];
    page.on('console', (m) => { if (m.type() === 'error') this.consoleErrors.push(m.text()); });
    page.on('pageerror', (e) => this.consoleErrors.push(`pageerror: ${e.stack || e.message}`));
    return page;
  }

  //! Runs the onFinish callbacks, closes the browser and the server, removes the
  //! temporary directories, prints the tally and exits (1 when any check failed).
  async finish(error) {
    clearTimeout(this.watchdog);
    if (error) this.check('test ran to the end', false, error.stack || String(error));
    for (const f of this.onFinish) {
      try { await f(); } catch (e) { console.log(`(at finish: ${e.message})`); }
    }
    try { await this.context?.close(); } catch { /* already gone */ }
    if (this.server && this.server.exitCode === null) this.server.kill('SIGKILL');
    for (const d of [this.userDir, this.recDir]) if (d) rmSync(d, { recursive: true, force: true });
    console.log(`\n${this.name}: ${this.passed} passed, ${this.failed} failed`);
    process.exit(this.failed ? 1 : 0);
  }
}
