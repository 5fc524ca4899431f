// The two masters the page drives (HRSV: x into the screen, y left, z up; metres) and the
// pedals; streamed to the bridge while the page is open (the arms hold when it stops).
import { poseMessage, quatNormalize } from './frames.js';

export const OPEN_RAD = 1.0472;
export const PEDALS = ['clutch', 'camera', 'cam_minus', 'cam_plus', 'arm_switch', 'coag',
  'bicoag', 'coag_left', 'bicoag_left'];
const HOME = { MTMR: [0.35, -0.1, -0.2], MTML: [0.35, 0.1, -0.2] };

export class Masters {
  constructor(connection, rateHz = 60, pedalsFromPage = true) {
    this.connection = connection;
    // With tracked feet (bringup --console --tracked-feet) pedal_detector presses the
    // pedals: the page's pedal keys and buttons send nothing.
    this.pedalsFromPage = pedalsFromPage;
    this.masters = {};
    for (const name of ['MTMR', 'MTML']) {
      this.masters[name] = { position: [...HOME[name]], orientation: [0, 0, 0, 1], gripper: OPEN_RAD };
    }
    this.pedals = Object.fromEntries(PEDALS.map((p) => [p, 0]));
    this.streaming = true;       // false while a VR session drives the controllers instead
    // A page only watches until its user gives input (a key, the mouse, a gamepad): a
    // watching browser (e.g. during `make demo`) never sends the masters or pedals.
    this.engaged = false;
    this.sent = 0;
    this.gaps = [];       // ms between stream ticks (the bench reads them)
    this.timer = setInterval(() => this.tick(), 1000 / rateHz);
    this.pedalTimer = setInterval(() => this.publishPedals(), 100);
  }

  engage() { this.engaged = true; }

  home(name) { this.masters[name].position = [...HOME[name]]; this.masters[name].orientation = [0, 0, 0, 1]; }

  move(name, delta) {
    const m = this.masters[name];
    m.position = m.position.map((v, i) => v + delta[i]);
  }

  setOrientation(name, q) { this.masters[name].orientation = quatNormalize(q); }

  setGripper(name, rad) { this.masters[name].gripper = rad; }

  setPedal(name, value) {
    if (!this.pedalsFromPage || this.pedals[name] === value) return;
    this.engage();
    this.pedals[name] = value;
    this.publishPedal(name);
  }

  publishPedal(name) {
    this.connection.publish(`/footpedals/${name}`, 'sensor_msgs/msg/Joy',
      { header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' }, axes: [], buttons: [this.pedals[name]] });
  }

  publishPedals() {
    if (this.engaged && this.pedalsFromPage) for (const name of PEDALS) this.publishPedal(name);
  }

  tick() {
    const now = performance.now();
    if (this.lastTick !== undefined) this.gaps.push(now - this.lastTick);
    if (this.gaps.length > 600) this.gaps.shift();
    this.lastTick = now;
    if (!this.streaming || !this.engaged) return;
    for (const [name, m] of Object.entries(this.masters)) {
      this.connection.publish(`/${name}/measured_cp`, 'geometry_msgs/msg/PoseStamped',
        poseMessage(m.position, m.orientation));
      this.connection.publish(`/${name}/gripper/measured_js`, 'sensor_msgs/msg/JointState', {
        header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' },
        name: ['gripper'], position: [m.gripper], velocity: [], effort: [],
      });
    }
    this.sent += 1;
  }

  stop() { clearInterval(this.timer); clearInterval(this.pedalTimer); }
}
