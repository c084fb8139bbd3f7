// Fixed-capacity ring buffers of telemetry columns, kept for rendering.
//
// Each column is a Float64Array of twice the capacity: every value is written at i
// and at i + capacity, so the newest `length` values are always one contiguous
// subarray and a chart gets its data without copying. Non-finite values (the server
// sends null) are stored as NaN; `view()` turns those into null (uPlot's gaps) only
// when the window holds one.

export class Columns {
  // specs: [{name, get(row, index)}] where index maps a server field name to its
  // position in the row; `get` may scale or combine fields.
  constructor(specs, capacity) {
    this.specs = specs;
    const names = specs.map((s) => s.name);
    this.names = names;
    this.fieldsKey = '';
    this.index = {};
    this.capacity = capacity;
    this.cols = new Map(names.map((n) => [n, new Float64Array(2 * capacity)]));
    this.lastNaN = new Map(names.map((n) => [n, -1]));  // absolute index of the last NaN
    this.head = 0;    // absolute count of values written
    this.version = 0; // bumps on every push or clear
  }

  clear() {
    this.head = 0;
    for (const n of this.names) this.lastNaN.set(n, -1);
    this.version++;
  }

  get length() { return Math.min(this.head, this.capacity); }

  // block: one frame's rows (stream.js Block: value(field index, row)) in `fields`
  // order (the server's field list). Each row is copied into one reused array, which
  // the specs' `get(row, index)` read; nothing is allocated per row.
  push(fields, block) {
    const cap = this.capacity;
    const key = fields.join(',');
    if (key !== this.fieldsKey) {
      this.fieldsKey = key;
      this.index = Object.fromEntries(fields.map((f, i) => [f, i]));
      this.row = new Float64Array(fields.length);
    }
    const ix = this.index, row = this.row, nf = fields.length;
    const cols = this.names.map((n) => this.cols.get(n));
    const gets = this.specs.map((s) => s.get);
    for (let r = 0; r < block.n; r++) {
      for (let c = 0; c < nf; c++) row[c] = block.value(c, r);
      const i = this.head % cap;
      for (let c = 0; c < cols.length; c++) {
        let v = gets[c](row, ix);
        if (v === null || v === undefined || !Number.isFinite(v)) {
          v = NaN;
          this.lastNaN.set(this.names[c], this.head);
        }
        cols[c][i] = v;
        cols[c][i + cap] = v;
      }
      this.head++;
    }
    this.version++;
  }

  // The newest values of `name` whose index >= absolute index `from` (default: all kept).
  view(name, from = 0) {
    const len = this.length;
    const start = Math.max(this.head - len, from);
    const s = start % this.capacity;
    const sub = this.cols.get(name).subarray(s, s + (this.head - start));
    if (this.lastNaN.get(name) < start) return sub;
    return Array.from(sub, (v) => (Number.isNaN(v) ? null : v));
  }

  // Absolute index of the first kept value with t >= tmin (binary search on column t).
  indexAtOrAfter(name, tmin) {
    const len = this.length;
    let lo = this.head - len, hi = this.head;
    const col = this.cols.get(name), cap = this.capacity;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (col[mid % cap] < tmin) lo = mid + 1; else hi = mid;
    }
    return lo;
  }

  last(name) {
    if (this.head === 0) return NaN;
    return this.cols.get(name)[(this.head - 1) % this.capacity];
  }
}
