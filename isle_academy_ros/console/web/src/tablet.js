// The console tablet: motion scale presets, the head (viewer) height, the pedal block
// position and the floor recalibration. Commands go as one line on
// /console/tablet/command; the tablet shows what the nodes confirmed, from
// /console/tablet/state (docs/interfaces.md), and hands that state on (eye height, block).
const $ = (id) => document.getElementById(id);
export const HEIGHT_STEP_M = 0.01;
export const BLOCK_STEP_M = 0.01;

export class Tablet {
  constructor(connection, setup, onState) {
    this.connection = connection;
    this.onState = onState;
    this.state = { pedals_from_feet: setup.pedals_from_feet, viewer_position_m: null,
      pedal_block_m: null, following: [], last: null };
    for (const button of document.querySelectorAll('[data-scale]')) {
      button.addEventListener('click', () => this.setScale(Number(button.dataset.scale)));
    }
    for (const button of document.querySelectorAll('[data-head]')) {
      button.addEventListener('click', () => this.stepHead(Number(button.dataset.head)));
    }
    for (const button of document.querySelectorAll('[data-block]')) {
      const [x, y] = button.dataset.block.split(',').map(Number);
      button.addEventListener('click', () => this.stepBlock(x, y));
    }
    $('calibrate-floor').addEventListener('click', () => this.send('calibrate_floor'));
    for (const id of ['block', 'calibrate-floor']) $(id).hidden = !setup.pedals_from_feet;
  }

  send(text) {
    this.connection.publish('/console/tablet/command', 'std_msgs/msg/String', { data: text });
  }

  // ik_controller re-anchors at a new scale: nothing jumps.
  setScale(alpha) {
    this.connection.publish('/console/teleop/set_scale', 'std_msgs/msg/Float64', { data: alpha });
  }

  stepHead(steps) {
    const p = this.state.viewer_position_m;
    if (p) this.send(`viewer_height ${(p[2] + steps * HEIGHT_STEP_M).toFixed(3)}`);
  }

  stepBlock(dx, dy) {
    const b = this.state.pedal_block_m;
    if (b) this.send(`pedal_block ${(b[0] + dx * BLOCK_STEP_M).toFixed(3)} ${(b[1] + dy * BLOCK_STEP_M).toFixed(3)}`);
  }

  scale(alpha) { $('scale-now').textContent = `α = ${alpha.toFixed(2)}`; }

  setState(state) {
    this.state = state;
    const p = state.viewer_position_m;
    $('head-now').textContent = p ? `${p[2].toFixed(2)} m` : '–';
    $('head').title = (state.following || []).length
      ? 'hold the clutch to change the head height (the masters move with it)' : '';
    const b = state.pedal_block_m;
    $('block-now').textContent = b ? `${(b[0] * 100).toFixed(0)} / ${(b[1] * 100).toFixed(0)} cm` : '–';
    const last = state.last;
    $('tablet-status').textContent = last ? `${last.ok ? '✓' : '✗'} ${last.command}: ${last.message}` : '';
    $('tablet-status').className = last && !last.ok ? 'refused' : '';
    this.onState(state);
  }
}
