// Small pose helpers shared by the input devices: quaternions as [x, y, z, w].
export function quatMultiply(a, b) {
  const [ax, ay, az, aw] = a; const [bx, by, bz, bw] = b;
  return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
    aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz];
}

export function quatNormalize(q) {
  const n = Math.hypot(...q);
  return q.map((v) => v / n);
}

export function axisAngle(axis, angle) {
  const s = Math.sin(angle / 2);
  return [axis[0] * s, axis[1] * s, axis[2] * s, Math.cos(angle / 2)];
}

export function poseMessage(position, orientation) {
  return {
    header: { stamp: { sec: 0, nanosec: 0 }, frame_id: '' },
    pose: {
      position: { x: position[0], y: position[1], z: position[2] },
      orientation: { x: orientation[0], y: orientation[1], z: orientation[2], w: orientation[3] },
    },
  };
}
