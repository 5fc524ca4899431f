// The page's outbox, off the main thread: a worker with the page's one publishing
// connection to the bridge. It streams the masters at the stream rate, sends the pedals
// (each change at once, all of them every 500 ms) and whatever else the page publishes, in
// the order the page posted them. A main thread busy drawing (a software renderer can hold
// it 50 ms and more a frame) delays a change, never the stream: the arms do not hold for
// want of a sample the page has.
import { poseMessage } from './frames.js';
import { Connection } from './connection.js';

// Every message here costs the bridge a Python call under the GIL. At 60 Hz (4 messages a
// tick) with the pedals at 10 Hz, 330 messages a second, the bridge beside the console
// graph on this 2-core machine passed a third fewer ticks than the page sent, with gaps
// up to 0.34 s, and once fell so far behind that a pedal press reached the graph a minute
// late. At 30 Hz with the pedals on change and twice a second (about 140 a second) every
// tick arrived, none more than 86 ms after the one before.
const PEDAL_PERIOD_MS = 500;
// Bytes the socket may hold unsent before a stream tick is skipped (latest wins): a stale
// pose queued is worth less than none.
const MAX_BUFFERED_BYTES = 4096;
const REPORT_PERIOD_MS = 100;
const MAX_PENDING = 64;     // one-off messages kept until the connection is ready

class Stream {
  constructor({ url, rateHz, pedalsFromPage }) {
    this.connection = new Connection(url, { subscribe: false });
    this.pedalsFromPage = pedalsFromPage;
    this.masters = {};
    this.pedals = {};
    this.engaged = false;
    this.streaming = true;
    this.sent = 0;
    this.gaps = [];           // ms between ticks since the last report
    this.lastTick = undefined;
    this.pending = [];
    this.connection.onState = (state) => {
      if (state === 'ready') for (const m of this.pending.splice(0)) this.publish(m);
      postMessage({ type: 'state', state });
    };
    this.connection.open();
    setInterval(() => this.tick(), 1000 / rateHz);
    setInterval(() => this.publishPedals(), PEDAL_PERIOD_MS);
    setInterval(() => this.report(), REPORT_PERIOD_MS);
  }

  update({ masters, pedals, engaged, streaming }) {
    this.masters = masters;
    this.pedals = pedals;
    this.engaged = engaged;
    this.streaming = streaming;
  }

  // A one-off message (a scenario command, a tablet request): kept while the connection
  // opens, so a click made before it is ready is not lost.
  publish({ topic, schemaName, text }) {
    if (this.connection.publishText(topic, schemaName, text)) return;
    if (this.connection.state === 'closed') return;
    this.pending.push({ topic, schemaName, text });
    if (this.pending.length > MAX_PENDING) this.pending.shift();
  }

  pedal(name, value) {
    this.pedals[name] = value;
    this.publishPedal(name);
  }

  publishPedal(name) {
    this.connection.publish(`/footpedals/${name}`, 'sensor_msgs/msg/Joy',
      { header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' }, axes: [], buttons: [this.pedals[name]] });
  }

  publishPedals() {
    if (this.engaged && this.pedalsFromPage) for (const name of Object.keys(this.pedals)) this.publishPedal(name);
  }

  tick() {
    const now = performance.now();
    if (this.lastTick !== undefined) this.gaps.push(now - this.lastTick);
    this.lastTick = now;
    if (!this.streaming || !this.engaged) return;
    if (this.connection.backlog() > MAX_BUFFERED_BYTES) return;
    let published = false;
    for (const [name, m] of Object.entries(this.masters)) {
      published = this.connection.publish(`/${name}/measured_cp`, 'geometry_msgs/msg/PoseStamped',
        poseMessage(m.position, m.orientation)) || published;
      this.connection.publish(`/${name}/gripper/measured_js`, 'sensor_msgs/msg/JointState', {
        header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' },
        name: ['gripper'], position: [m.gripper], velocity: [], effort: [],
      });
    }
    if (published) this.sent += 1;
  }

  report() {
    postMessage({ type: 'stats', sent: this.sent, gaps: this.gaps });
    this.gaps = [];
  }
}

let stream = null;
onmessage = ({ data }) => {
  if (data.type === 'open') stream = new Stream(data);
  else if (data.type === 'masters') stream.update(data);
  else if (data.type === 'pedal') stream.pedal(data.name, data.value);
  else if (data.type === 'publish') stream.publish(data);
};
