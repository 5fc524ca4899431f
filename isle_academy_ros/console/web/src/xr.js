// WebXR (immersive-vr): each controller's grip pose and trigger → /vr/<hand>_controller/
// pose|joy (master_input turns them into the masters); a tracked hand's wrist pose and
// pinch (thumb tip to index tip) stand in for a controller. A hand or controller that is
// not tracked this frame publishes nothing, so its arm holds (stale input), never jumps.

// WebXR reference space (y up, −z forward, x right) → vr_world (x forward, y left, z up).
function toVrWorld(p, q) {
  return [[-p.z, -p.x, p.y], [-q.z, -q.x, q.y, q.w]];
}
const PINCH_CLOSED_M = 0.015;
const PINCH_OPEN_M = 0.08;

export class Xr {
  constructor(scene, connection, masters, button) {
    this.scene = scene;
    this.renderer = scene.renderer;
    this.connection = connection;
    this.masters = masters;
    this.button = button;
    this.session = null;
    this.published = { left: 0, right: 0 };
    this.lastTrigger = { left: null, right: null };
    if (navigator.xr) {
      navigator.xr.isSessionSupported('immersive-vr').then((ok) => { button.hidden = !ok; });
    }
    button.addEventListener('click', () => this.enter());
  }

  async enter() {
    const session = await navigator.xr.requestSession('immersive-vr',
      { optionalFeatures: ['local-floor', 'hand-tracking'] });
    this.renderer.xr.setReferenceSpaceType('local-floor');
    await this.renderer.xr.setSession(session);
    this.session = session;
    this.masters.streaming = false;
    session.addEventListener('end', () => {
      this.session = null;
      this.scene.onXrFrame = null;
      this.masters.streaming = true;
    });
    this.scene.onXrFrame = (frame) => this.#frame(frame, this.renderer.xr.getReferenceSpace());
  }

  #frame(frame, space) {
    for (const source of frame.session.inputSources) {
      const hand = source.handedness;
      if (hand !== 'left' && hand !== 'right') continue;
      let pose = null;
      let trigger = null;
      if (source.hand) {
        const wrist = frame.getJointPose(source.hand.get('wrist'), space);
        const thumb = frame.getJointPose(source.hand.get('thumb-tip'), space);
        const index = frame.getJointPose(source.hand.get('index-finger-tip'), space);
        if (!wrist || !thumb || !index) continue;   // lost or self-occluded: hold
        const a = thumb.transform.position; const b = index.transform.position;
        const d = Math.hypot(a.x - b.x, a.y - b.y, a.z - b.z);
        trigger = Math.min(1, Math.max(0, (PINCH_OPEN_M - d) / (PINCH_OPEN_M - PINCH_CLOSED_M)));
        pose = wrist.transform;
      } else if (source.gripSpace) {
        const grip = frame.getPose(source.gripSpace, space);
        if (!grip) continue;
        pose = grip.transform;
        trigger = source.gamepad && source.gamepad.buttons[0] ? source.gamepad.buttons[0].value : 0;
      }
      if (!pose) continue;
      const [p, q] = toVrWorld(pose.position, pose.orientation);
      this.connection.publish(`/vr/${hand}_controller/pose`, 'geometry_msgs/msg/PoseStamped', {
        header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' },
        pose: { position: { x: p[0], y: p[1], z: p[2] }, orientation: { x: q[0], y: q[1], z: q[2], w: q[3] } },
      });
      this.connection.publish(`/vr/${hand}_controller/joy`, 'sensor_msgs/msg/Joy', {
        header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' }, axes: [trigger], buttons: [],
      });
      this.published[hand] += 1;
      this.lastTrigger[hand] = trigger;
      if (!source.hand && source.gamepad) {   // A/X button as the clutch
        const b = source.gamepad.buttons[4];
        if (hand === 'left' && b) this.masters.setPedal('clutch', b.pressed ? 1 : 0);
      }
    }
  }
}
