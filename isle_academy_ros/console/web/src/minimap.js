// The pedal mini-map drawn as pedal_detector draws it (docs/interfaces.md): seen from
// above, the back row at the top, the trainee's left on the left, 300 px/m with a 0.10 m
// margin; pedals light grey, black while pressed (the state the graph publishes on
// /footpedals/<name>); feet as rings while their sole points (/feet/<foot>/pose, console
// frame) are current; the pedals drawn where pedal_detector's block offset puts them.
const PX_PER_M = 300;
const MARGIN_M = 0.10;
const FOOT_STALE_MS = 500;

export class Minimap {
  constructor(canvas, setup) {
    this.canvas = canvas;
    this.context = canvas.getContext('2d');
    this.pedals = setup.pedals;
    const [depth, width] = setup.block_m;
    this.depth = depth;
    this.width = width;
    canvas.width = Math.round((width + 2 * MARGIN_M) * PX_PER_M);
    canvas.height = Math.round((depth + 2 * MARGIN_M) * PX_PER_M);
    this.pressed = {};
    this.feet = {};       // foot → {x, y, z, t}
    this.offset = [0, 0];  // the pedal block offset (console x, y; m)
    this.draw();
    this.timer = setInterval(() => { if (Object.keys(this.feet).length) this.draw(); }, 250);
  }

  // console (x forward, y left) → pixel (u right, v down)
  pixel(x, y) {
    return [(this.width / 2 + MARGIN_M - y) * PX_PER_M, (this.depth + MARGIN_M - x) * PX_PER_M];
  }

  centre(name) {
    const pedal = this.pedals.find((p) => p.name === name);
    return pedal ? this.pixel(pedal.centre_m[0] + this.offset[0],
      pedal.centre_m[1] + this.offset[1]).map(Math.round) : null;
  }

  setPedal(name, value) { this.pressed[name] = value === 1; this.draw(); }

  setFoot(foot, position) {
    this.feet[foot] = { x: position.x, y: position.y, z: position.z, t: performance.now() };
    this.draw();
  }

  setBlockOffset(x, y) { this.offset = [x, y]; this.draw(); }

  draw() {
    const c = this.context;
    c.fillStyle = 'rgb(255,255,255)';
    c.fillRect(0, 0, this.canvas.width, this.canvas.height);
    const [dx, dy] = this.offset;
    for (const p of this.pedals) {
      const [u, v] = this.pixel(p.centre_m[0] + dx + p.size_m[0] / 2, p.centre_m[1] + dy + p.size_m[1] / 2);
      c.fillStyle = this.pressed[p.name] ? 'rgb(0,0,0)' : 'rgb(205,205,205)';
      c.fillRect(u, v, p.size_m[1] * PX_PER_M, p.size_m[0] * PX_PER_M);
    }
    const now = performance.now();
    for (const [foot, pose] of Object.entries(this.feet)) {
      if (now - pose.t > FOOT_STALE_MS) continue;
      const [u, v] = this.pixel(pose.x, pose.y);
      c.strokeStyle = foot === 'left' ? 'rgb(40,140,255)' : 'rgb(255,150,30)';
      c.lineWidth = 3;
      c.beginPath();
      c.arc(u, v, 0.02 * (1 + Math.max(0, pose.z) / 0.10) * PX_PER_M, 0, 2 * Math.PI);
      c.stroke();
    }
  }
}
