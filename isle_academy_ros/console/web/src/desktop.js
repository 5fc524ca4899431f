// Keyboard, mouse and gamepad → the masters and pedals. The key map is shown on screen.
import { axisAngle, quatMultiply } from './frames.js';
import { OPEN_RAD } from './masters.js';

export const STEP_M = 0.005;            // one arrow / PageUp press
const DRAG_M_PER_PX = 0.0004;
const WHEEL_M_PER_UNIT = 0.00005;
const TURN_RAD = 0.05;
const PEDAL_KEYS = {
  KeyF: 'clutch', KeyV: 'camera', KeyB: 'cam_minus', KeyN: 'cam_plus', KeyT: 'arm_switch',
  Digit1: 'coag', Digit2: 'bicoag', Digit3: 'coag_left', Digit4: 'bicoag_left',
};
const MOVE_KEYS = {   // HRSV: x into the screen, y left, z up
  ArrowLeft: [0, 1, 0], ArrowRight: [0, -1, 0], ArrowUp: [0, 0, 1], ArrowDown: [0, 0, -1],
  PageUp: [1, 0, 0], PageDown: [-1, 0, 0],
};
const TURN_KEYS = {   // wrist: roll about x, pitch about y, yaw about z (HRSV)
  KeyQ: [[1, 0, 0], 1], KeyE: [[1, 0, 0], -1], KeyW: [[0, 1, 0], 1], KeyS: [[0, 1, 0], -1],
  KeyA: [[0, 0, 1], 1], KeyD: [[0, 0, 1], -1],
};

export const KEYMAP = `mouse drag   move the master in the view plane   wheel  depth
arrows       move up/down/left/right 5 mm      PgUp/PgDn  depth
Q/E W/S A/D  wrist roll, pitch, yaw            Space  close the grip (hold)
Tab          switch hand (right/left)          H  home the hand
F clutch   V camera   B 30° scope (cam-)   N cam+   T arm switch
1 coag   2 bicoag   3 coag left   4 bicoag left    P third-person view
gamepad      sticks = right/left master, triggers = grips, A clutch, B camera`;

export class Desktop {
  constructor(masters, target, onKey = () => {}) {
    this.masters = masters;
    this.hand = 'MTMR';
    this.onKey = onKey;
    this.dragging = null;
    window.addEventListener('keydown', (e) => this.#key(e, true));
    window.addEventListener('keyup', (e) => this.#key(e, false));
    target.addEventListener('pointerdown', (e) => { this.dragging = [e.clientX, e.clientY]; });
    window.addEventListener('pointerup', () => { this.dragging = null; });
    window.addEventListener('pointermove', (e) => this.#drag(e));
    target.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.masters.engage();
      this.masters.move(this.hand, [-e.deltaY * WHEEL_M_PER_UNIT, 0, 0]);
    }, { passive: false });
    this.gamepadTimer = setInterval(() => this.#pollGamepads(), 1000 / 60);
  }

  #drag(e) {
    if (!this.dragging) return;
    this.masters.engage();
    const [x0, y0] = this.dragging;
    this.dragging = [e.clientX, e.clientY];
    this.masters.move(this.hand, [0, -(e.clientX - x0) * DRAG_M_PER_PX, -(e.clientY - y0) * DRAG_M_PER_PX]);
  }

  #key(e, down) {
    if (e.target && e.target.tagName === 'INPUT') return;
    const pedal = PEDAL_KEYS[e.code];
    if (pedal) {
      e.preventDefault();
      if (!e.repeat) this.masters.setPedal(pedal, down ? 1 : 0);
      return;
    }
    if (down && (MOVE_KEYS[e.code] || TURN_KEYS[e.code] || ['Space', 'Tab', 'KeyH'].includes(e.code))) {
      this.masters.engage();
    }
    if (!down) {
      if (e.code === 'Space') this.masters.setGripper(this.hand, OPEN_RAD);
      return;
    }
    if (MOVE_KEYS[e.code]) {
      e.preventDefault();
      this.masters.move(this.hand, MOVE_KEYS[e.code].map((v) => v * STEP_M));
    } else if (TURN_KEYS[e.code]) {
      const [axis, sign] = TURN_KEYS[e.code];
      const m = this.masters.masters[this.hand];
      this.masters.setOrientation(this.hand, quatMultiply(axisAngle(axis, sign * TURN_RAD), m.orientation));
    } else if (e.code === 'Space') {
      e.preventDefault();
      this.masters.setGripper(this.hand, 0);
    } else if (e.code === 'Tab') {
      e.preventDefault();
      this.hand = this.hand === 'MTMR' ? 'MTML' : 'MTMR';
    } else if (e.code === 'KeyH') {
      this.masters.home(this.hand);
    }
    this.onKey(e.code);
  }

  #pollGamepads() {
    const pads = navigator.getGamepads ? navigator.getGamepads() : [];
    const pad = [...pads].find((p) => p && p.connected);
    if (!pad) return;
    const dead = (v) => (Math.abs(v) < 0.15 ? 0 : v);
    const speed = 0.1 / 60;   // m per poll at full deflection
    const [lx, ly, rx, ry] = pad.axes.map(dead);
    if ([lx, ly, rx, ry].some((v) => v !== 0) || pad.buttons.some((b) => b.pressed)) this.masters.engage();
    if (!this.masters.engaged) return;
    this.masters.move('MTMR', [0, -rx * speed, -ry * speed]);
    this.masters.move('MTML', [0, -lx * speed, -ly * speed]);
    const trigger = (i) => (pad.buttons[i] ? pad.buttons[i].value : 0);
    this.masters.setGripper('MTML', OPEN_RAD * (1 - trigger(6)));
    this.masters.setGripper('MTMR', OPEN_RAD * (1 - trigger(7)));
    this.masters.setPedal('clutch', pad.buttons[0] && pad.buttons[0].pressed ? 1 : 0);
    this.masters.setPedal('camera', pad.buttons[1] && pad.buttons[1].pressed ? 1 : 0);
  }
}
