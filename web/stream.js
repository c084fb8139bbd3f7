// The telemetry WebSocket of one experiment, reconnecting with backoff after the
// server goes away (restart) until `close()` is called.
//
// Callbacks: onTelemetry(fields, rows, frame), onStatus(frame), onState(state, info)
// with state one of connecting | open | reconnecting | closed, onMessage(frame) for
// anything else (subscribed, error).

export class Stream {
  constructor(id, { sampleHz = 1000, frameHz = 30, token = '', ...callbacks } = {}) {
    this.id = id;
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
    const q = this.token ? `?token=${encodeURIComponent(this.token)}` : '';
    return `${proto}//${location.host}/api/v1/experiments/${encodeURIComponent(this.id)}/stream${q}`;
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
    ws.onopen = () => {
      this.retry = 0;
      this.lastSeq = -1;
      this.subscribe(this.sampleHz, this.frameHz);
      this.cb.onState?.('open', {});
    };
    ws.onmessage = (ev) => {
      let m;
      try { m = JSON.parse(ev.data); } catch { return; }
      if (m.type === 'telemetry') {
        if (typeof m.seq === 'number') {
          if (this.lastSeq >= 0 && m.seq > this.lastSeq + 1) this.missedFrames += m.seq - this.lastSeq - 1;
          this.lastSeq = m.seq;
        }
        this.frames++;
        this.rows += m.rows.length;
        this.cb.onTelemetry?.(m.fields, m.rows, m);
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
