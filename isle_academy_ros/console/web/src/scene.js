// The patient side in three.js: PSM1, PSM2 and the ECM from the project's URDFs, driven by
// measured_js; the props of /scenario/scene, moved by /sim/props/<name>/pose. The view is
// the endoscope's (a camera at the ECM tip, through the scope in use), or a third-person
// view for instructors.
import * as THREE from 'three';
import URDFLoader from 'urdf-loader';
import { loadMeshGeometry, meshUrl } from './prop_meshes.js';

const ROLE_COLOURS = {
  glass: [0.6, 0.8, 1.0, 0.35], target: [0.1, 0.8, 0.2, 1], environment: [0.55, 0.45, 0.35, 1],
  movable: [0.9, 0.6, 0.1, 1], ring: [0.9, 0.2, 0.6, 1], tower: [0.5, 0.5, 0.6, 1],
};

function matrixFromRowMajor(values) {
  const m = new THREE.Matrix4();
  m.set(...values);
  return m;
}

export class Scene {
  constructor(container, setup, width, height) {
    this.renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    this.renderer.setSize(width, height);
    this.renderer.xr.enabled = true;
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0.05, 0.05, 0.07);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(-0.3, 0.2, 1.0);
    this.scene.add(sun);
    const table = new THREE.Mesh(new THREE.BoxGeometry(0.5, 0.4, 0.01),
      new THREE.MeshLambertMaterial({ color: 0x3a5a40 }));
    table.position.set(0, 0, -0.005);
    this.scene.add(table);
    this.arms = {};
    this.setup = setup;
    this.props = new Map();
    this.propGroup = new THREE.Group();
    this.scene.add(this.propGroup);
    this.scope = '0deg';
    this.thirdPerson = false;
    this.endoscope = new THREE.PerspectiveCamera(60, width / height, 0.002, 2.0);
    this.overview = new THREE.PerspectiveCamera(50, width / height, 0.01, 5.0);
    this.overview.up.set(0, 0, 1);
    this.overview.position.set(-0.45, -0.05, 0.4);
    this.overview.lookAt(0, 0, 0.03);
    // The endoscope camera rides a rig placed so that the viewer's eyes (HRSV, eyeHeight
    // above the WebXR local-floor origin: master_input's viewer_position_m, set on the
    // tablet) are at the ECM tip: on the desktop the camera sits at that point, in a
    // headset three puts the tracked head there.
    this.eyeHeight = setup.viewer_position_m[2];
    this.rig = new THREE.Group();
    this.scene.add(this.rig);
    this.rig.add(this.endoscope);
    this.endoscope.position.set(0, this.eyeHeight, 0);
    this.onXrFrame = null;
    this.frames = 0;
    this.frameTimes = [];
    this.frameLog = [];        // [start, cost]: cost = ms to the first task after it
    this.renderTimes = [];
  }

  async loadArms(baseUrl) {
    const loader = new URDFLoader();
    const fetchText = async (name) => (await fetch(`${baseUrl}${name}`)).text();
    const [psm, ecm] = await Promise.all([fetchText('psm.urdf'), fetchText('ecm.urdf')]);
    for (const [name, text] of [['PSM1', psm], ['PSM2', psm], ['ECM', ecm]]) {
      const robot = loader.parse(text);
      const mount = new THREE.Group();
      mount.matrixAutoUpdate = false;
      mount.matrix.copy(matrixFromRowMajor(this.setup.bases[name]));
      mount.add(robot);
      this.scene.add(mount);
      this.arms[name] = robot;
    }
    const ecmJoints = ['outer_yaw', 'outer_pitch', 'insertion', 'outer_roll'];
    ecmJoints.forEach((j, i) => this.arms.ECM.setJointValue(j, this.setup.ecm_joint_positions[i]));
  }

  setJoints(arm, message) {
    const robot = this.arms[arm];
    if (!robot) return;
    message.name.forEach((name, i) => robot.setJointValue(name, message.position[i]));
  }

  setJaw(arm, message) {
    const robot = this.arms[arm];
    if (!robot || !message.position.length) return;
    robot.setJointValue('jaw_1_joint', message.position[0] / 2);
    robot.setJointValue('jaw_2_joint', message.position[0] / 2);
  }

  setScene(scene) {
    for (const object of this.props.values()) this.propGroup.remove(object);
    this.props.clear();
    for (const prop of scene.props || []) {
      const object = this.#propObject(prop);
      if (!object) continue;
      object.position.set(...prop.position_m);
      object.quaternion.set(...prop.orientation_xyzw);
      object.name = prop.name;
      this.props.set(prop.name, object);
      this.propGroup.add(object);
    }
  }

  #propObject(prop) {
    let geometry;
    switch (prop.shape) {
      case 'box': geometry = new THREE.BoxGeometry(...prop.size_m); break;
      case 'sphere': geometry = new THREE.SphereGeometry(prop.radius_m, 20, 12); break;
      case 'cylinder':
        geometry = new THREE.CylinderGeometry(prop.radius_m, prop.radius_m, prop.length_m, 20);
        geometry.rotateX(Math.PI / 2);   // three's cylinders stand on y; ours on z
        break;
      case 'ring':
        geometry = new THREE.TorusGeometry(prop.radius_m, (prop.thickness_m || 0.003) / 2, 8, 24);
        break;
      case 'wire': {
        const points = (prop.points_m || []).map((p) => new THREE.Vector3(...p));
        if (points.length < 2) return null;
        geometry = new THREE.TubeGeometry(new THREE.CatmullRomCurve3(points), 64,
          (prop.thickness_m || 0.003) / 2, 6);
        break;
      }
      default: {   // a mesh prop until its file has loaded: its size when given, else a marker
        const size = prop.size_m || [0.01, 0.01, 0.01];
        geometry = new THREE.BoxGeometry(...size);
      }
    }
    const rgba = prop.rgba || ROLE_COLOURS[prop.role] || [0.8, 0.8, 0.8, 1];
    const material = new THREE.MeshLambertMaterial({
      color: new THREE.Color(rgba[0], rgba[1], rgba[2]), transparent: rgba[3] < 1, opacity: rgba[3],
    });
    const object = new THREE.Mesh(geometry, material);
    if (prop.shape === 'mesh') this.#loadMesh(object, prop);
    return object;
  }

  // A mesh prop is drawn as its box until its OBJ file has loaded (and stays one if the
  // file cannot be had); then as the file's triangles times the prop's per-axis scale.
  async #loadMesh(object, prop) {
    const url = meshUrl(prop.mesh_path);
    object.userData.mesh = url ? 'loading' : 'unavailable';
    if (!url) return;
    try {
      const geometry = await loadMeshGeometry(url);
      object.geometry.dispose();
      object.geometry = geometry;
      object.scale.set(...(prop.scale || [1, 1, 1]));
      object.userData.mesh = 'loaded';
    } catch (error) {
      object.userData.mesh = 'failed';
      console.warn(`prop ${prop.name}: mesh ${url} not loaded (${error}); drawn as a box`);
    }
  }

  setPropPose(name, pose) {
    const object = this.props.get(name);
    if (!object) return;
    object.position.set(pose.position.x, pose.position.y, pose.position.z);
    object.quaternion.set(pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w);
  }

  onSimEvent(event) {
    if (event.type === 'glass_broken' && this.props.has(event.body)) {
      this.propGroup.remove(this.props.get(event.body));
      this.props.delete(event.body);
    }
  }

  // The endoscope camera: the ECM tip's optical frame (z along the view, y image-down),
  // turned to three's camera axes (looking down −z, y up).
  #placeEndoscope() {
    const ecm = this.arms.ECM;
    if (!ecm) return;
    const tip = ecm.links[this.scope === '30deg' ? 'tip_30deg' : 'tip_0deg'] || ecm.links.tool_tip;
    tip.updateWorldMatrix(true, false);
    const optical = tip.matrixWorld.clone().multiply(new THREE.Matrix4().makeRotationX(Math.PI))
      .multiply(new THREE.Matrix4().makeTranslation(0, -this.eyeHeight, 0));
    if (!this.renderer.xr.isPresenting) this.endoscope.position.set(0, this.eyeHeight, 0);
    optical.decompose(this.rig.position, this.rig.quaternion, new THREE.Vector3());
  }

  camera() { return this.thirdPerson ? this.overview : this.endoscope; }

  // Renders on each animation frame, but on a slow (software) renderer leaves the main
  // thread free most of the time, so the input devices keep streaming (a stalled stream
  // makes the arms hold). A frame costs more than the render call: with SwiftShader most
  // of it is spent after the callback returns (the commit waits for the GPU process), so
  // its cost is measured up to the first task that runs after it; after a frame that cost
  // d ms the next waits until d / dutyFraction has passed. In a headset every frame renders.
  start(dutyFraction = 0.25) {
    let last = performance.now();
    let nextAllowed = 0;
    const afterFrame = new MessageChannel();
    afterFrame.port1.onmessage = ({ data: begin }) => {
      const cost = performance.now() - begin;
      this.frameLog.push([begin, cost]);
      if (this.frameLog.length > 120) this.frameLog.shift();
      nextAllowed = begin + cost / dutyFraction;
    };
    this.renderer.setAnimationLoop((time, frame) => {
      if (frame && this.onXrFrame) this.onXrFrame(frame);
      const begin = performance.now();
      const presenting = this.renderer.xr.isPresenting;
      if (!presenting && begin < nextAllowed) return;
      this.frameTimes.push(begin - last);
      if (this.frameTimes.length > 120) this.frameTimes.shift();
      last = begin;
      this.#placeEndoscope();
      this.renderer.render(this.scene, presenting ? this.endoscope : this.camera());
      this.renderTimes.push(performance.now() - begin);
      if (this.renderTimes.length > 120) this.renderTimes.shift();
      if (!presenting) {
        nextAllowed = Infinity;      // until this frame's cost is known
        afterFrame.port2.postMessage(begin);
      }
      this.frames += 1;
    });
  }
}
