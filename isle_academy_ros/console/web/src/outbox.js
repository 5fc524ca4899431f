// The main thread's side of the outbox worker (outbox_worker.js), which holds the page's
// one publishing connection: everything the page publishes goes through it, in order.
const MAX_GAPS = 600;
// The masters' stream rate (Hz): what the bridge keeps up with beside the pedals (why: outbox_worker.js).
const STREAM_RATE_HZ = 30;

export class Outbox {
  constructor(url, { rateHz = STREAM_RATE_HZ, pedalsFromPage = true } = {}) {
    this.state = 'connecting';   // the worker's connection: connecting, ready, closed, failed
    this.sent = 0;               // master stream ticks published
    this.gaps = [];              // ms between stream ticks (the bench reads them)
    this.onState = () => {};
    this.worker = new Worker(new URL('./outbox_worker.js', import.meta.url));
    this.worker.onmessage = ({ data }) => this.#report(data);
    this.worker.onerror = () => { this.state = 'failed'; this.onState(this.state); };
    this.worker.postMessage({ type: 'open', url, rateHz, pedalsFromPage });
  }

  // Publish ``text`` (JSON in the shape of the ROS message) on ``topic``: at once when the
  // worker's connection is ready, else when it is; false once it has closed.
  publishText(topic, schemaName, text) {
    if (this.state === 'closed' || this.state === 'failed') return false;
    this.worker.postMessage({ type: 'publish', topic, schemaName, text });
    return true;
  }

  // What to stream: {masters, pedals, engaged, streaming} (masters.js).
  masters(state) { this.worker.postMessage({ type: 'masters', ...state }); }

  // A pedal's change, sent at once (and with the others every 500 ms).
  pedal(name, value) { this.worker.postMessage({ type: 'pedal', name, value }); }

  #report(data) {
    if (data.type === 'state') { this.state = data.state; this.onState(this.state); return; }
    this.sent = data.sent;
    this.gaps.push(...data.gaps);
    if (this.gaps.length > MAX_GAPS) this.gaps.splice(0, this.gaps.length - MAX_GAPS);
  }

  close() { this.worker.terminate(); }
}
