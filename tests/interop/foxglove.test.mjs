// The Foxglove WebSocket protocol and the server's MCAP recordings, checked by the
// official client libraries against the real haptic-server on an ephemeral loopback
// port:
//   1. FoxgloveClient (@foxglove/ws-protocol) connects, sees serverInfo and the
//      advertisements, decodes >= 1000 telemetry messages equal to the own stream's
//      rows of the same steps, publishes a live force and sees f_h follow, gets and sets
//      a parameter (a bad one gets a status error and changes nothing), and sees
//      channels appear and vanish with experiments;
//   2. @mcap/core reads GET /api/v1/experiments/{id}/recording.mcap: the same rows, bit
//      for bit, as recording.csv of the same moment;
//   3. 8 Foxglove and 8 own-stream clients on one experiment: the median 1 s window
//      skips at most 0.1 % of its steps (sim/wall >= 0.999), each client's drops counted
//      separately (one Foxglove client is stalled on purpose);
//   4. a client that sends garbage gets status errors or a close with a reason, and the
//      server and the other clients carry on.
//
//   node tests/interop/foxglove.test.mjs path/to/haptic-server
//
// Every wait is bounded; the server is stopped at the end.
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import test from 'node:test';
import wsProtocol from '@foxglove/ws-protocol';
import WebSocket from 'ws';

const { FoxgloveClient } = wsProtocol;
import { checkRecording } from './mcap_check.mjs';

const serverBin = process.argv[2] || 'build/server/haptic-server';
const TOKEN = 'interop-token';
const dir = mkdtempSync(join(tmpdir(), 'foxglove-'));
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const median = (a) => { const s = [...a].sort((x, y) => x - y); return s[Math.floor(s.length / 2)]; };
const bits = (x) => new BigUint64Array(new Float64Array([x]).buffer)[0];
const decoder = new TextDecoder();

// --- The server --------------------------------------------------------------------
let server, base, host;
async function startServer() {
  server = spawn(serverBin, ['--config', 'config/server.json', '--bind', '127.0.0.1', '--port', '0', '--web-root', 'web',
    '--recording-dir', dir, '--token', TOKEN], { stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '';
  server.stderr.on('data', () => {});
  await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no "listening on" line: ${out}`)), 20_000);
    server.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/listening on (http:\/\/([^\s/]+))\//);
      if (m) { clearTimeout(timer); base = m[1]; host = m[2]; resolve(); }
    });
    server.on('exit', (code) => reject(new Error(`server exited ${code}: ${out}`)));
  });
}
async function api(method, path, body) {
  const res = await fetch(base + path, {
    method, headers: { 'content-type': 'application/json', authorization: `Bearer ${TOKEN}` },
    body: body === undefined ? undefined : JSON.stringify(body), signal: AbortSignal.timeout(10_000),
  });
  const text = await res.text();
  return { status: res.status, body: text && res.headers.get('content-type')?.includes('json') ? JSON.parse(text) : text, res };
}

// --- Clients -----------------------------------------------------------------------
// A FoxgloveClient on the ws package; collects what the server sends.
function foxglove({ token = TOKEN, query = '' } = {}) {
  const url = `ws://${host}/api/v1/foxglove?${token ? `token=${token}&` : ''}${query}`;
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const c = { ws, client, info: null, channels: new Map(), statuses: [], messages: [], times: [], params: [], closed: null, listeners: [] };
  client.on('serverInfo', (i) => { c.info = i; });
  client.on('advertise', (chs) => { for (const ch of chs) c.channels.set(ch.id, ch); });
  client.on('unadvertise', (ids) => { for (const id of ids) c.channels.delete(id); c.unadvertised = (c.unadvertised || []).concat(ids); });
  client.on('status', (s) => c.statuses.push(s));
  client.on('time', (t) => c.times.push(t.timestamp));
  client.on('parameterValues', (p) => c.params.push(p));
  client.on('message', (m) => { c.messages.push({ at: performance.now(), sub: m.subscriptionId, time: m.timestamp, data: m.data }); for (const l of c.listeners) l(m); });
  client.on('close', (e) => { c.closed = e; });
  client.on('error', () => {});
  c.opened = new Promise((resolve, reject) => { ws.on('open', resolve); ws.on('error', reject); });
  c.topic = (topic) => [...c.channels.values()].find((ch) => ch.topic === topic);
  return c;
}
// The own stream: rows of {"type":"telemetry"} frames.
function ownStream(id, subscribe = { type: 'subscribe', sample_hz: 1000, frame_hz: 30 }) {
  const ws = new WebSocket(`ws://${host}/api/v1/experiments/${id}/stream`);
  const s = { ws, rows: [], fields: null, statuses: [] };
  ws.on('open', () => ws.send(JSON.stringify(subscribe)));
  ws.on('message', (d) => {
    const m = JSON.parse(d.toString());
    if (m.type === 'telemetry') { s.fields = m.fields; for (const r of m.rows) s.rows.push(r); }
    if (m.type === 'status') s.statuses.push(m);
  });
  ws.on('error', () => {});
  s.opened = new Promise((resolve) => ws.on('open', resolve));
  return s;
}
async function until(what, predicate, ms = 10_000) {
  const end = Date.now() + ms;
  while (Date.now() < end) { if (await predicate()) return; await sleep(10); }
  assert.fail(`timed out waiting for ${what}`);
}
const fieldsOf = (m) => JSON.parse(decoder.decode(m.data));

test.before(startServer);
test.after(() => { server?.kill('SIGTERM'); rmSync(dir, { recursive: true, force: true }); });

test('1. FoxgloveClient: serverInfo, advertisements, telemetry = own stream, live force, parameters, channels follow experiments', async () => {
  // The own stream at every step (10 kHz), so each Foxglove message's step is in it.
  const own = ownStream('default', { type: 'subscribe', sample_hz: 10000, frame_hz: 30 });
  const fg = foxglove();
  await fg.opened;
  await until('serverInfo and advertisements', () => fg.info && fg.topic('/experiments/default/telemetry'));
  assert.equal(fg.ws.protocol, 'foxglove.websocket.v1');
  for (const cap of ['clientPublish', 'parameters', 'parametersSubscribe', 'time']) assert.ok(fg.info.capabilities.includes(cap), cap);
  const tele = fg.topic('/experiments/default/telemetry');
  assert.equal(tele.encoding, 'json');
  assert.equal(tele.schemaEncoding, 'jsonschema');
  const schema = JSON.parse(tele.schema);
  assert.match(schema.properties.k_nn.description, /\[N\/m\]$/);
  assert.ok(fg.topic('/experiments/default/status'), 'a status channel');

  // Telemetry against the own stream, matched by simulated time.
  await own.opened;
  const sub = fg.client.subscribe(tele.id);
  await until('1000 Foxglove messages', () => fg.messages.filter((m) => m.sub === sub).length >= 1500, 15_000);
  await sleep(200);  // the own stream's last frame of the same steps
  const ownByT = new Map(own.rows.map((r) => [r[0], r]));
  let matched = 0;
  for (const m of fg.messages.filter((x) => x.sub === sub)) {
    const obj = fieldsOf(m);
    assert.deepEqual(Object.keys(obj), own.fields);
    assert.equal(m.time, BigInt(Math.round(obj.t * 1e9)), 'messageData log time = simulated t in ns');
    const row = ownByT.get(obj.t);
    if (!row) continue;
    own.fields.forEach((f, k) => assert.equal(bits(obj[f]), bits(row[k]), `${f} at t=${obj.t}`));
    matched++;
  }
  console.log(`# ${matched} Foxglove messages matched own-stream rows field for field`);
  assert.ok(matched >= 1000, `matched ${matched}`);
  assert.ok(fg.times.length > 0, 'time messages');
  const lastT = fieldsOf(fg.messages.at(-1)).t;
  assert.ok(Math.abs(Number(fg.times.at(-1)) * 1e-9 - lastT) < 0.1, 'time messages on the simulated clock');
  fg.client.unsubscribe(sub);
  own.ws.close();

  // A live-force experiment: publish on /experiments/live/operator, watch f_h.
  const created = await api('POST', '/api/v1/experiments', { id: 'live', config: { operator: { profile: { type: 'live', initial: 0 }, hand: { damping: 0, stiffness: 0 } } } });
  assert.equal(created.status, 201, JSON.stringify(created.body));
  await until('advertisement of the new experiment', () => fg.topic('/experiments/live/telemetry') && fg.topic('/experiments/live/status'));
  const liveSub = fg.client.subscribe(fg.topic('/experiments/live/telemetry').id);
  await until('live telemetry', () => fg.messages.some((m) => m.sub === liveSub));
  const op = fg.client.advertise({ topic: '/experiments/live/operator', encoding: 'json', schemaName: 'haptics.Operator' });
  const latencies = [];
  for (const force of [1.25, 2.5, 3.75, 5, 6.25, 4, 2]) {
    const t0 = performance.now();
    const seen = new Promise((resolve) => {
      const l = (m) => { if (m.subscriptionId === liveSub && fieldsOf(m).f_h === force) { fg.listeners.splice(fg.listeners.indexOf(l), 1); resolve(performance.now()); } };
      fg.listeners.push(l);
    });
    fg.client.sendMessage(op, new TextEncoder().encode(JSON.stringify({ f_h: force })));
    const t1 = await Promise.race([seen, sleep(2000).then(() => Infinity)]);
    latencies.push(t1 - t0);
    await sleep(50);
  }
  console.log(`# live force → f_h: median ${median(latencies).toFixed(1)} ms, max ${Math.max(...latencies).toFixed(1)} ms`);
  assert.ok(Math.max(...latencies) < 50, `f_h followed within 50 ms (${latencies.map((x) => x.toFixed(1)).join(', ')})`);

  // Parameters: get, set, a bad set (status error, nothing changes), an update pushed.
  fg.client.subscribeParameterUpdates(['/experiments/live/environment.surface']);
  fg.client.getParameters(['/experiments/live/environment.name'], 'g1');
  await until('parameterValues g1', () => fg.params.some((p) => p.id === 'g1'));
  assert.deepEqual(fg.params.find((p) => p.id === 'g1').parameters.map((p) => [p.name, p.value]), [['/experiments/live/environment.name', 'gel']]);
  fg.client.setParameters([{ name: '/experiments/live/environment.name', value: 'sponge' }], 's1');
  await until('parameterValues s1', () => fg.params.some((p) => p.id === 's1'));
  assert.equal(fg.params.find((p) => p.id === 's1').parameters[0].value, 'sponge');
  assert.equal((await api('GET', '/api/v1/experiments/live')).body.config.environment.name, 'sponge');
  const before = (await api('GET', '/api/v1/experiments/live')).body.config;
  const errors = fg.statuses.length;
  fg.client.setParameters([{ name: '/experiments/live/environment.surface', value: -7 }], 's2');
  await until('status error for the bad parameter', () => fg.statuses.length > errors);
  const err = fg.statuses.at(-1);
  assert.equal(err.level, 2);
  assert.match(err.message, /\/experiments\/live\/environment\.surface/);
  console.log(`# bad parameter → status: ${err.message}`);
  await until('parameterValues s2', () => fg.params.some((p) => p.id === 's2'));
  assert.deepEqual((await api('GET', '/api/v1/experiments/live')).body.config, before, 'nothing changed');
  const updates = fg.params.length;
  assert.equal((await api('PATCH', '/api/v1/experiments/live', { environment: { type: 'preset', name: 'sponge', surface: 0.002 } })).status, 200);
  await until('a parameter update after a PATCH', () => fg.params.slice(updates).some((p) => p.parameters.some((x) => x.name === '/experiments/live/environment.surface' && x.value === 0.002)));

  // Channels vanish with the experiment.
  const ids = [fg.topic('/experiments/live/telemetry').id, fg.topic('/experiments/live/status').id];
  assert.equal((await api('DELETE', '/api/v1/experiments/live')).status, 204);
  await until('unadvertise', () => ids.every((id) => (fg.unadvertised || []).includes(id)));
  assert.ok(!fg.topic('/experiments/live/telemetry'));
  fg.client.close();
});

test('2. @mcap/core reads the server\'s recording.mcap: the same rows as recording.csv', async () => {
  assert.equal((await api('POST', '/api/v1/experiments', { id: 'rec', config: { environment: { type: 'preset', name: 'steel' } } })).status, 201);
  await sleep(2500);
  assert.equal((await api('POST', '/api/v1/experiments/rec/pause')).status, 200);
  await sleep(300);  // the publisher drains the last records into the recording
  const mcapRes = await fetch(`${base}/api/v1/experiments/rec/recording.mcap`, { signal: AbortSignal.timeout(10_000) });
  assert.equal(mcapRes.status, 200);
  const mcap = Buffer.from(await mcapRes.arrayBuffer());
  const csv = (await api('GET', '/api/v1/experiments/rec/recording.csv')).body;
  const figures = await checkRecording(mcap, csv, {
    topic: '/experiments/rec/telemetry',
    libraryPrefix: 'haptic-server ',
    configCheck: (config) => assert.equal(config.environment.name, 'steel'),
  });
  console.log(`# server recording: ${figures.messages} messages, ${figures.chunks} chunks, ${figures.bytes} bytes`);
  assert.ok(figures.messages >= 2000);
  assert.equal((await fetch(`${base}/api/v1/experiments/nope/recording.mcap`)).status, 404);
  await api('DELETE', '/api/v1/experiments/rec');
});

test('3. 8 Foxglove + 8 own-stream clients: the median second skips <= 0.1 % (sim/wall >= 0.999), drops counted per client', async () => {
  assert.equal((await api('POST', '/api/v1/experiments', { id: 'load' })).status, 201);
  // Client 0 subscribes at every step (10 kHz) and then stops reading: more than the
  // socket buffers hold, so its queue fills and it drops.
  const fgs = Array.from({ length: 8 }, (_, i) => foxglove({ query: i === 0 ? 'sample_hz=10000' : '' }));
  const owns = Array.from({ length: 8 }, () => ownStream('load'));
  await Promise.all(fgs.map((c) => c.opened));
  await Promise.all(owns.map((s) => s.opened));
  await until('advertisements', () => fgs.every((c) => c.topic('/experiments/load/telemetry')));
  const subs = fgs.map((c) => [c.client.subscribe(c.topic('/experiments/load/telemetry').id), c.client.subscribe(c.topic('/experiments/load/status').id)]);
  await sleep(500);
  fgs[0].ws._socket.pause();  // a stalled client: its queue fills, its drops are counted
  // Six one-second windows, each from the loop's own counters (steps and skipped steps
  // counted on the real-time thread, exact, free of request latency). The claim is that
  // the stalled client does not hold the loop: it stays stalled through every window, so
  // a loop it held would skip steps in every one. A shared host can take the CPU away
  // once for tens of milliseconds (seen in CI: two stalls, 517 steps, beyond the catch-up
  // bound, which skips them by design and counts them), so the median window is held to
  // the load bench's budget, 0.1 % of its steps skipped, and every window is printed.
  const stats = async () => (await api('GET', '/api/v1/experiments/load')).body.stats;
  const windows = [];
  let prev = await stats();
  const start = prev;
  for (let i = 0; i < 6; i++) {
    await sleep(1000);
    const next = await stats();
    windows.push({ steps: next.steps - prev.steps, skipped: next.skipped_steps - prev.skipped_steps });
    prev = next;
  }
  const end = prev;
  fgs[0].ws._socket.resume();
  // The stalled client works through its backlog, then a status message reports its drops.
  const status0 = () => fgs[0].messages.filter((m) => m.sub === subs[0][1]).map(fieldsOf).at(-1);
  await until('the stalled client\'s status reports drops', () => status0()?.drops?.messages > 0, 20_000).catch(() => {});
  await sleep(1500);
  const status = (c, sub) => c.messages.filter((m) => m.sub === sub).map(fieldsOf).at(-1);
  const drops = fgs.map((c, i) => status(c, subs[i][1])?.drops?.messages);
  const skippedShare = windows.map((w) => w.skipped / (w.steps + w.skipped)).sort((a, b) => a - b);
  const medianSkipped = (skippedShare[2] + skippedShare[3]) / 2;
  console.log(`# sim/wall over the run ${end.sim_wall_ratio.toFixed(5)}, overruns ${end.overruns - start.overruns}, skipped steps ${end.skipped_steps - start.skipped_steps}; per 1 s window steps ${windows.map((w) => w.steps).join(', ')}, skipped ${windows.map((w) => w.skipped).join(', ')}`);
  console.log(`# messages per Foxglove client: ${fgs.map((c, i) => c.messages.filter((m) => m.sub === subs[i][0]).length).join(', ')}`);
  console.log(`# Foxglove drops per client: ${drops.join(', ')}; own-stream drops: ${owns.map((s) => s.statuses.at(-1)?.drops?.rows).join(', ')}`);
  assert.ok(medianSkipped <= 0.001, `median window skipped ${(100 * medianSkipped).toFixed(3)} % of its steps`);
  for (const w of windows) assert.ok(w.steps + w.skipped > 9000, `a window of ${w.steps} steps (+${w.skipped} skipped): the loop ran`);
  assert.ok(drops[0] > 0, 'the stalled client counts its drops');
  for (let i = 1; i < 8; i++) assert.equal(drops[i], 0, `client ${i} dropped nothing`);
  for (let i = 1; i < 8; i++) assert.ok(fgs[i].messages.filter((m) => m.sub === subs[i][0]).length > 3000, `client ${i} got its telemetry`);
  for (const s of owns) assert.ok(s.rows.length > 3000 && s.statuses.at(-1).drops.rows === 0);
  fgs.forEach((c) => c.client.close());
  owns.forEach((s) => s.ws.close());
  await api('DELETE', '/api/v1/experiments/load');
});

test('4. garbage gets status errors or a close with a reason; the others carry on', async () => {
  const good = foxglove();
  await good.opened;
  await until('advertisement', () => good.topic('/experiments/default/telemetry'));
  const goodSub = good.client.subscribe(good.topic('/experiments/default/telemetry').id);
  const bad = foxglove({ token: '' });
  await bad.opened;
  await until('serverInfo', () => bad.info);
  const sends = [
    '{not json', '[]', '{"op":17}', '{"op":"explode"}', '{"op":"subscribe","subscriptions":[{"id":1,"channelId":99999}]}',
    '{"op":"subscribe","subscriptions":"all"}', '{"op":"setParameters","parameters":[{"name":"/experiments/default/environment.k","value":1}]}',
    Buffer.from([0x09, 1, 2, 3]), Buffer.from([0x01, 0]), Buffer.from([0x01, 7, 0, 0, 0, 0x7b, 0x7d]), Buffer.from([]),
  ];
  for (const m of sends) bad.ws.send(m);
  await until('a status error for each', () => bad.statuses.filter((s) => s.level === 2).length >= sends.length);
  console.log(`# garbage → ${bad.statuses.filter((s) => s.level === 2).length} status errors, e.g. "${bad.statuses[0].message}"`);
  const before = good.messages.length;
  bad.ws.send('x'.repeat(1 << 16));  // beyond the message size limit: closed with a reason
  await until('the oversized message closes the connection', () => bad.closed);
  console.log(`# oversized message → close ${bad.closed.code} "${bad.closed.reason}"`);
  assert.ok(bad.closed.code >= 1000);
  await sleep(500);
  assert.ok(good.messages.length > before + 100, 'the other client carries on');
  assert.equal((await api('GET', '/api/v1/health')).status, 200);
  // No subprotocol: refused.
  const plain = new WebSocket(`ws://${host}/api/v1/foxglove`);
  const refused = await new Promise((resolve) => { plain.on('unexpected-response', (_, res) => resolve(res.statusCode)); plain.on('open', () => resolve(101)); plain.on('error', () => resolve(-1)); });
  assert.equal(refused, 400);
  // A page from another origin: refused like the own stream.
  const foreign = new WebSocket(`ws://${host}/api/v1/foxglove`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], { origin: 'http://evil.example' });
  const refusedOrigin = await new Promise((resolve) => { foreign.on('unexpected-response', (_, res) => resolve(res.statusCode)); foreign.on('open', () => resolve(101)); foreign.on('error', () => resolve(-1)); });
  assert.equal(refusedOrigin, 403);
  good.client.unsubscribe(goodSub);
  good.client.close();
});
