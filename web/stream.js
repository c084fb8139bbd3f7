// The telemetry WebSocket of one experiment, reconnecting with backoff after the
// server goes away (restart) until `close()` is called.
//
// Format: binary32 by default (server/README.md, "Stream protocol": a header, then
// column-major little-endian values), or binary64 / json. The hello message, first on
// every connection, names the fields of each field-list id.
//
// Callbacks: onTelemetry(fields, block, frame) with `block` a Block (rows of one frame,
// read by value(field index, row)), onStatus(frame), onState(state, info) with state
// one of connecting | open | reconnecting | closed, onMessage(frame) for anything else
// (hello, subscribed, error).

const MAGIC = 0x4c455448;  // "HTEL" read as a little-endian u32
const FIXED_HEADER = 50;   // bytes before the experiment id
const LITTLE_ENDIAN_HOST = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;

// One frame's rows, whatever the format: value(c, i) is field c of row i (NaN for null).
export class Block {
  // values: column-major (binary: a typed array over the message, field c at c * n);
  // or rows: arrays in field order (JSON). tIndex/t0: Float32 frames hold t − t0 in t.
  constructor(n, { values = null, rows = null, tIndex = -1, t0 = 0 } = {}) {
    this.n = n;
    this.values = values;
    this.rows = rows;
    this.tIndex = tIndex;
    this.t0 = t0;
  }

  value(c, i) {
    if (this.rows) {
      const v = this.rows[i][c];
      return v === null || v === undefined ? NaN : v;
    }
    const v = this.values[c * this.n + i];
    return c === this.tIndex ? this.t0 + v : v;
  }
}

// A binary telemetry frame → { experiment, seq, monoNs, fieldList, block }, or an
// error string. `fieldLists` maps a field-list id to its field names (hello).
export function decodeBinaryFrame(buffer, fieldLists) {
  if (buffer.byteLength < FIXED_HEADER) return 'short frame';
  const dv = new DataView(buffer);
  if (dv.getUint32(0, true) !== MAGIC || dv.getUint8(4) !== 1) return 'not a version 1 telemetry frame';
  const valueBytes = dv.getUint8(5), header = dv.getUint16(6, true), listId = dv.getUint32(8, true);
  const n = dv.getUint32(12, true);
  const fields = fieldLists.get(listId);
  if (!fields) return `unknown field list ${listId}`;
  const count = fields.length * n;
  if ((valueBytes !== 4 && valueBytes !== 8) || header % 8 || buffer.byteLength !== header + count * valueBytes) {
    return 'inconsistent sizes';
  }
  const idBytes = dv.getUint16(48, true);
  const experiment = new TextDecoder().decode(new Uint8Array(buffer, FIXED_HEADER, idBytes));
  // Values in place (the header is a multiple of 8); on a big-endian host, byte by byte.
  let values;
  const Typed = valueBytes === 8 ? Float64Array : Float32Array;
  if (LITTLE_ENDIAN_HOST) values = new Typed(buffer, header, count);
  else {
    values = new Typed(count);
    for (let k = 0; k < count; k++) {
      values[k] = valueBytes === 8 ? dv.getFloat64(header + 8 * k, true) : dv.getFloat32(header + 4 * k, true);
    }
  }
  const tIndex = valueBytes === 4 ? fields.indexOf('t') : -1;
  return {
    experiment, fields, fieldList: listId,
    seq: Number(dv.getBigUint64(16, true)),
    monoNs: [dv.getBigInt64(24, true), dv.getBigInt64(32, true)],
    block: new Block(n, { values, tIndex, t0: dv.getFloat64(40, true) }),
  };
}

export class Stream {
  constructor(id, { sampleHz = 1000, frameHz = 30, token = '', format = 'binary32', ...callbacks } = {}) {
    this.id = id;
    this.format = format;
    this.fieldLists = new Map();  // field-list id → field names (from hello)
    this.badFrames = 0;           // binary frames that did not decode
    this.sampleHz = sampleHz;
    this.frameHz = frameHz;
    this.token = token;
    this.cb = callbacks;
    this.ws = null;
    this.closed = false;
    this.retry = 0;
    this.timer = 0;
    this.lastSeq = -1;
    this.missedFrames = 0;  // sequence gaps seen by this page
    this.frames = 0;
    this.rows = 0;
    this.connect();
  }

  url() {
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const q = new URLSearchParams({ format: this.format });
    if (this.token) q.set('token', this.token);
    return `${proto}//${location.host}/api/v1/experiments/${encodeURIComponent(this.id)}/stream?${q}`;
  }

  connect() {
    if (this.closed) return;
    this.cb.onState?.(this.retry ? 'reconnecting' : 'connecting', {});
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch (e) {
      this.scheduleReconnect();
      return;
    }
    this.ws = ws;
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => {
      this.retry = 0;
      this.lastSeq = -1;
      this.subscribe(this.sampleHz, this.frameHz);
      this.cb.onState?.('open', {});
    };
    ws.onmessage = (ev) => {
      if (ev.data instanceof ArrayBuffer) {
        const f = decodeBinaryFrame(ev.data, this.fieldLists);
        if (typeof f === 'string') { this.badFrames++; return; }
        this.telemetry(f.seq, f.fields, f.block, f);
        return;
      }
      let m;
      try { m = JSON.parse(ev.data); } catch { return; }
      if (m.type === 'telemetry') {
        this.telemetry(m.seq, m.fields, new Block(m.rows.length, { rows: m.rows }), m);
      } else if (m.type === 'hello') {
        for (const [id, list] of Object.entries(m.field_lists ?? {})) this.fieldLists.set(Number(id), list.map((f) => f.name));
        this.cb.onMessage?.(m);
      } else if (m.type === 'status') {
        this.cb.onStatus?.(m);
      } else {
        this.cb.onMessage?.(m);
      }
    };
    // An error is always followed by close; reconnect from there.
    ws.onerror = () => {};
    ws.onclose = () => {
      if (this.ws !== ws) return;
      this.ws = null;
      if (this.closed) return;
      this.scheduleReconnect();
    };
  }

  telemetry(seq, fields, block, frame) {
    if (typeof seq === 'number') {
      if (this.lastSeq >= 0 && seq > this.lastSeq + 1) this.missedFrames += seq - this.lastSeq - 1;
      this.lastSeq = seq;
    }
    this.frames++;
    this.rows += block.n;
    this.cb.onTelemetry?.(fields, block, frame);
  }

  scheduleReconnect() {
    const delay = Math.min(5000, 250 * 2 ** this.retry);
    this.retry++;
    this.cb.onState?.('reconnecting', { delay });
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.connect(), delay);
  }

  get open() { return this.ws?.readyState === WebSocket.OPEN; }

  send(obj) {
    if (!this.open) return false;
    this.ws.send(JSON.stringify(obj));
    return true;
  }

  subscribe(sampleHz, frameHz) {
    this.sampleHz = sampleHz;
    this.frameHz = frameHz;
    return this.send({ type: 'subscribe', sample_hz: sampleHz, frame_hz: frameHz });
  }

  operator(fh) { return this.send({ type: 'operator', f_h: fh }); }

  close() {
    this.closed = true;
    clearTimeout(this.timer);
    if (this.ws) {
      const ws = this.ws;
      this.ws = null;
      ws.close();
    }
    this.cb.onState?.('closed', {});
  }
}
