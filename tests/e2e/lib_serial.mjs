// The fake WebSerial of the Device page's tests and benchmarks
// (`device_serial.mjs`, `bench.mjs`): a `navigator.serial` injected into
// the page (Playwright addInitScript) whose ports' readable and writable
// streams are bridged (exposeFunction `__sitlRead` / `__sitlWrite`) to
// `quadlab sitl --stdio` children running natively, so that the page's
// real WebSerial code drives the same vehicle program as the board would.
import { spawn } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { existsSync } from 'node:fs';
import path from 'node:path';

export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');

/** The `quadlab` CLI (QUADLAB_BIN, else target/release/quadlab); exits if there is none. */
export function quadlabBin(who) {
  const bin = process.env.QUADLAB_BIN ?? path.join(root, 'target/release/quadlab');
  if (!existsSync(bin)) {
    console.error(`${who}: no ${bin}; build it with: cargo build --release -p quadlab-cli (or set QUADLAB_BIN)`);
    process.exit(2);
  }
  return bin;
}

/** One `quadlab sitl --stdio` child: the "board" behind one fake port. */
export class Sitl {
  /** `bin`: the quadlab binary; `args`: more `quadlab sitl` options. */
  constructor(bin, args = []) {
    this.child = spawn(bin, ['sitl', '--stdio', ...args], { cwd: root, stdio: ['pipe', 'pipe', 'pipe'] });
    this.chunks = [];
    this.waiters = [];
    this.ended = null; // 'error' | 'end' once unplugged
    this.stderr = '';
    this.bytesIn = 0; // bytes the page wrote
    this.child.stdout.on('data', (b) => { this.chunks.push(b); this.wake(); });
    this.child.stdout.on('end', () => { this.ended ??= 'end'; this.wake(); });
    this.child.stderr.on('data', (b) => { this.stderr += b; });
    this.child.stdin.on('error', () => {}); // EPIPE once it is gone
  }
  wake() { for (const w of this.waiters.splice(0)) w(); }
  /** The bytes read since the last call, or { end } once unplugged. */
  async read() {
    while (this.chunks.length === 0 && !this.ended) await new Promise((r) => this.waiters.push(r));
    if (this.ended) return { end: this.ended };
    return Array.from(Buffer.concat(this.chunks.splice(0)));
  }
  write(bytes) {
    if (this.ended) return;
    this.bytesIn += bytes.length;
    this.child.stdin.write(Buffer.from(bytes));
  }
  unplug(how) {
    this.ended = how;
    this.child.kill('SIGTERM');
    this.wake();
  }
}

/** The fake WebSerial, injected before the app loads. Faithful where the
 * page could get it wrong: close() refuses locked streams, open() refuses
 * an open port, a lost port has no readable, requestPort honours filters. */
export function fakeSerial() {
  const log = { requests: [], opens: [], closes: 0, getWriter: 0, getReader: 0, writes: 0, writesAfterUnplug: 0 };
  const mode = { request: 'ok', busy: false };
  const ports = [];
  const lost = () => new DOMException('The device has been lost.', 'NetworkError');
  const serial = new EventTarget();
  const fire = (type, port) => {
    const e = new Event(type);
    Object.defineProperty(e, 'target', { value: port }); // as if bubbled from the port
    serial.dispatchEvent(e);
  };
  class FakePort extends EventTarget {
    constructor(id, ids) {
      super();
      this.id = id;
      this.ids = ids;
      this.state = 'closed';
      this.gone = false;
      this.rs = null;
      this.ctrl = null;
      this.ws = null;
    }
    getInfo() { return { usbVendorId: this.ids[0], usbProductId: this.ids[1] }; }
    get readable() {
      if (this.state !== 'opened' || this.gone) return null;
      if (!this.rs) this.rs = this.makeReadable();
      return this.rs;
    }
    get writable() {
      if (this.state !== 'opened' || this.gone) return null;
      if (!this.ws) this.ws = this.makeWritable();
      return this.ws;
    }
    makeReadable() {
      const port = this;
      const rs = new ReadableStream({
        start(c) { port.ctrl = c; },
        async pull(c) {
          const r = await window.__sitlRead(port.id);
          if (port.rs !== rs) return; // replaced or closed meanwhile
          if (Array.isArray(r)) c.enqueue(new Uint8Array(r));
          else if (r.end === 'end') { port.gone = true; c.close(); }
          else { port.lose(); }
        },
        cancel() { if (port.rs === rs) port.rs = null; },
      });
      const getReader = rs.getReader.bind(rs);
      rs.getReader = (...a) => { log.getReader++; return getReader(...a); };
      return rs;
    }
    makeWritable() {
      const port = this;
      const ws = new WritableStream({
        async write(chunk) {
          if (port.gone) throw lost();
          await window.__sitlWrite(port.id, Array.from(chunk));
        },
      });
      // Count the page's writes, and those it makes once the port is gone.
      const getWriter = ws.getWriter.bind(ws);
      ws.getWriter = () => {
        log.getWriter++;
        const w = getWriter();
        const write = w.write.bind(w);
        w.write = (chunk) => {
          if (port.gone) log.writesAfterUnplug++;
          else log.writes++;
          return write(chunk);
        };
        return w;
      };
      return ws;
    }
    async open(options) {
      if (this.gone) throw lost();
      if (this.state !== 'closed') throw new DOMException('The port is already open.', 'InvalidStateError');
      if (mode.busy) throw new DOMException('Failed to open serial port.', 'NetworkError');
      if (!options || !Number.isInteger(options.baudRate) || options.baudRate <= 0) throw new TypeError('baudRate is required');
      log.opens.push({ id: this.id, baudRate: options.baudRate });
      this.state = 'opened';
    }
    async close() {
      if (this.state !== 'opened') throw new DOMException('The port is already closed.', 'InvalidStateError');
      if (this.rs?.locked || this.ws?.locked) throw new TypeError('Cannot cancel a locked stream');
      this.state = 'closed';
      this.rs = null;
      this.ws = null;
      log.closes++;
    }
    /** Unplugged: reads fail with NetworkError, the port has no streams. */
    lose() {
      if (this.gone && !this.rs) return;
      this.gone = true;
      const c = this.ctrl;
      this.rs = null;
      try { c?.error(lost()); } catch { /* already closed */ }
    }
  }
  serial.requestPort = async (options = {}) => {
    log.requests.push(JSON.parse(JSON.stringify(options)));
    if (mode.request !== 'ok') throw new DOMException('No port selected by the user.', mode.request);
    const match = (p) => !options.filters || options.filters.some((f) =>
      f.usbVendorId === p.ids[0] && (f.usbProductId === undefined || f.usbProductId === p.ids[1]));
    const port = ports.find((p) => !p.gone && match(p));
    if (!port) throw new DOMException('No port selected by the user.', 'NotFoundError');
    return port;
  };
  serial.getPorts = async () => ports.filter((p) => !p.gone);
  Object.defineProperty(Navigator.prototype, 'serial', { configurable: true, get: () => serial });
  window.__fakeSerial = {
    log,
    mode,
    plug(id, ids = [0x0483, 0x5740]) {
      const p = new FakePort(id, ids);
      ports.push(p);
      fire('connect', p);
    },
    /** Unplug: the stream errors (or ends), optionally the disconnect event. */
    unplug(id, { end = false, event = true } = {}) {
      const p = ports.find((q) => q.id === id);
      if (end) { p.gone = true; const c = p.ctrl; p.rs = null; try { c?.close(); } catch { /* closed */ } }
      else p.lose();
      if (event) fire('disconnect', p);
    },
    /** A recoverable read error: the stream errors, the port makes a new one. */
    injectError(id, name) {
      const p = ports.find((q) => q.id === id);
      const c = p.ctrl;
      p.rs = null;
      c.error(new DOMException('injected', name));
    },
    /** A disconnect event for a port the page does not hold. */
    disconnectOther() { fire('disconnect', new FakePort('other', [0x10c4, 0xea60])); },
  };
}
