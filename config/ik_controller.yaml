ik_controller:
  ros__parameters:
    rate_hz: 200.0               # teleop + IK cycle
    scale: 0.2                   # motion scale α (fine 0.1, normal 0.2, quick 0.4)
    master_timeout_s: 0.25       # a master silent this long makes its arm hold
    # per-joint speed bound of the commands: yaw, pitch (rad/s), insertion (m/s), roll, wrist (rad/s)
    max_joint_velocity: [1.5, 1.5, 0.15, 3.0, 3.0, 3.0]
