// The two masters the page drives (HRSV: x into the screen, y left, z up; metres) and the
// pedals. The input devices change them here, on the main thread; the outbox's worker
// streams them to the bridge while the page is open (the arms hold when it stops).
import { quatNormalize } from './frames.js';

export const OPEN_RAD = 1.0472;
export const PEDALS = ['clutch', 'camera', 'cam_minus', 'cam_plus', 'arm_switch', 'coag',
  'bicoag', 'coag_left', 'bicoag_left'];
const HOME = { MTMR: [0.35, -0.1, -0.2], MTML: [0.35, 0.1, -0.2] };

export class Masters {
  constructor(outbox, pedalsFromPage = true) {
    this.outbox = outbox;
    // With tracked feet (bringup --console --tracked-feet) pedal_detector presses the
    // pedals: the page's pedal keys and buttons send nothing.
    this.pedalsFromPage = pedalsFromPage;
    this.masters = {};
    for (const name of ['MTMR', 'MTML']) {
      this.masters[name] = { position: [...HOME[name]], orientation: [0, 0, 0, 1], gripper: OPEN_RAD };
    }
    this.pedals = Object.fromEntries(PEDALS.map((p) => [p, 0]));
    this.flags = { streaming: true, engaged: false };
    this.#changed();
  }

  get sent() { return this.outbox.sent; }     // stream ticks published
  get gaps() { return this.outbox.gaps; }     // ms between stream ticks

  // false while a VR session drives the controllers instead
  get streaming() { return this.flags.streaming; }
  set streaming(on) { this.flags.streaming = on; this.#changed(); }

  // A page only watches until its user gives input (a key, the mouse, a gamepad): a
  // watching browser (e.g. during `make demo`) never sends the masters or pedals.
  get engaged() { return this.flags.engaged; }

  engage() {
    if (this.flags.engaged) return;
    this.flags.engaged = true;
    this.#changed();
  }

  home(name) {
    this.masters[name].position = [...HOME[name]];
    this.masters[name].orientation = [0, 0, 0, 1];
    this.#changed();
  }

  move(name, delta) {
    const m = this.masters[name];
    m.position = m.position.map((v, i) => v + delta[i]);
    this.#changed();
  }

  setOrientation(name, q) { this.masters[name].orientation = quatNormalize(q); this.#changed(); }

  setGripper(name, rad) { this.masters[name].gripper = rad; this.#changed(); }

  setPedal(name, value) {
    if (!this.pedalsFromPage || this.pedals[name] === value) return;
    this.flags.engaged = true;
    this.pedals[name] = value;
    this.#changed();
    this.outbox.pedal(name, value);
  }

  #changed() { this.outbox.masters({ masters: this.masters, pedals: this.pedals, ...this.flags }); }
}
