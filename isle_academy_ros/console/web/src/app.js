// The console page: one app object wiring the connection, the 3D scene, the input devices,
// the HUD, the menu, the mini-map and the click sound.
import { Connection } from './connection.js';
import { Desktop, KEYMAP } from './desktop.js';
import { Hud } from './hud.js';
import { Masters } from './masters.js';
import { Menu } from './menu.js';
import { Minimap } from './minimap.js';
import { Outbox } from './outbox.js';
import { Scene } from './scene.js';
import { Tablet } from './tablet.js';
import { Xr } from './xr.js';

class ConsoleApp {
  constructor() {
    this.clicks = 0;
    this.latest = {};     // topic → last decoded message (for the page's own views)
    this.ready = false;
  }

  async start() {
    const setup = await (await fetch('/console/setup.json')).json();
    const params = new URLSearchParams(location.search);
    const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
    const url = `${scheme}://${location.host}/ws?token=${encodeURIComponent(params.get('token') || '')}`;
    // The page receives on this connection; it publishes through the outbox's worker, whose
    // stream does not wait on the main thread.
    this.outbox = new Outbox(url, { pedalsFromPage: !setup.pedals_from_feet });
    this.connection = new Connection(url, { outbox: this.outbox });
    this.hud = new Hud();
    const shown = () => this.hud.connection(this.connection.state, this.outbox.state);
    this.connection.onState = shown;
    this.outbox.onState = shown;
    const width = Number(params.get('width')) || window.innerWidth;
    const height = Number(params.get('height')) || window.innerHeight;
    this.scene = new Scene(document.getElementById('view'), setup, width, height);
    await this.scene.loadArms('/urdf/');
    this.minimap = new Minimap(document.getElementById('minimap'), setup);
    this.masters = new Masters(this.outbox, !setup.pedals_from_feet);
    this.desktop = new Desktop(this.masters, this.scene.renderer.domElement, (code) => {
      if (code === 'KeyP') this.toggleView();
    });
    this.menu = new Menu(document.getElementById('menu-items'), (name) => this.startScenario(name));
    this.xr = new Xr(this.scene, this.connection, this.masters, document.getElementById('xr-enter'));
    document.getElementById('view-toggle').addEventListener('click', () => this.toggleView());
    document.getElementById('keymap').textContent = KEYMAP + (setup.pedals_from_feet
      ? '\npedals: from the tracked feet (the pedal keys send nothing)' : '');
    this.tablet = new Tablet(this.connection, setup, (state) => {
      if (state.viewer_position_m) this.scene.eyeHeight = state.viewer_position_m[2];
      if (state.pedal_block_m) this.minimap.setBlockOffset(state.pedal_block_m[0], state.pedal_block_m[1]);
    });
    this.#subscribe();
    this.#loadClick();
    this.connection.open();
    this.scene.start();
    this.ready = true;
  }

  #subscribe() {
    const c = this.connection;
    const keep = (topic, fn) => c.on(topic, (m) => { this.latest[topic] = m; if (fn) fn(m); });
    // State (latched topics): the bridge sends the last message again every 2 s, for a page
    // that lost one while it fell behind; a copy of what the page has changes nothing.
    const seen = {};
    const keepState = (topic, fn) => keep(topic, (m) => {
      const text = JSON.stringify(m);
      if (seen[topic] === text) return;
      seen[topic] = text;
      fn(m);
    });
    for (const arm of ['PSM1', 'PSM2', 'ECM']) keep(`/${arm}/measured_js`, (m) => this.scene.setJoints(arm, m));
    for (const arm of ['PSM1', 'PSM2']) keep(`/${arm}/jaw/measured_js`, (m) => this.scene.setJaw(arm, m));
    keep('/PSM1/measured_cp');
    keep('/MTMR/measured_cp');
    keepState('/ECM/scope', (m) => { this.scene.scope = m.data; });
    keepState('/console/teleop/scale', (m) => this.tablet.scale(m.data));
    keepState('/console/tablet/state', (m) => this.tablet.setState(JSON.parse(m.data)));
    for (const foot of ['left', 'right']) {
      keep(`/feet/${foot}/pose`, (m) => this.minimap.setFoot(foot, m.pose.position));
    }
    keepState('/scenario/scene', (m) => {
      const scene = JSON.parse(m.data);
      this.scene.setScene(scene);
      for (const prop of scene.props || []) {
        keep(`/sim/props/${prop.name}/pose`, (p) => this.scene.setPropPose(prop.name, p.pose));
      }
    });
    keepState('/scenario/status', (m) => this.hud.status(JSON.parse(m.data)));
    keepState('/scenario/list', (m) => this.menu.list(JSON.parse(m.data)));
    keep('/score/total', (m) => this.hud.total(m.vector));
    keepState('/score/final', (m) => this.hud.final(m.data));
    keep('/sim/events', (m) => this.scene.onSimEvent(JSON.parse(m.data)));
    keep('/diagnostics', (m) => this.hud.diagnostics(m));
    keep('/console/bridge/refusals');
    for (const master of ['MTMR', 'MTML']) {
      keep(`/${master}/workspace_limited`, (m) => this.hud.warn(`ws:${master}`, m.data ? `${master} at the workspace limit` : ''));
    }
    for (const pair of ['MTMR_PSM1', 'MTML_PSM2']) {
      keep(`/${pair}/current_state`, (m) => this.hud.warn(`state:${pair}`, m.data === 'ENABLED' ? '' : `${pair.split('_')[1]} holding (${m.data.toLowerCase()})`));
    }
    for (const pedal of this.masters.constructor === Masters ? Object.keys(this.masters.pedals) : []) {
      keep(`/footpedals/${pedal}`, (m) => this.minimap.setPedal(pedal, m.buttons[0]));
    }
    keep('/footpedals/click', () => this.#click());
  }

  async #loadClick() {
    try {
      this.audio = new AudioContext();
      const bytes = await (await fetch('/sounds/click.wav')).arrayBuffer();
      this.clickBuffer = await this.audio.decodeAudioData(bytes);
    } catch { this.clickBuffer = null; }
  }

  #click() {
    this.clicks += 1;
    if (!this.audio || !this.clickBuffer) return;
    const source = this.audio.createBufferSource();
    source.buffer = this.clickBuffer;
    source.connect(this.audio.destination);
    source.start();
  }

  startScenario(name) {
    this.connection.publish('/scenario/command', 'std_msgs/msg/String', { data: `start ${name}` });
  }

  toggleView() {
    this.scene.thirdPerson = !this.scene.thirdPerson;
    document.getElementById('view-toggle').textContent = this.scene.thirdPerson ? 'endoscope view (P)' : 'third-person view (P)';
  }
}

window.consoleApp = new ConsoleApp();
window.consoleApp.start();
