/**:   # ik_controller only (a wildcard, so `--ros-args -p` overrides win)
  ros__parameters:
    rate_hz: 1000.0              # teleop + IK cycle (IK runs only when an input changed)
    realtime_priority: 20        # SCHED_FIFO for the 1-kHz loop thread where Linux allows (0: normal; above arm_sim: teleop first)
    hold_publish_rate_hz: 100.0  # an unchanged command is republished at this rate
    scale: 0.2                   # motion scale α ...
    scale_preset: ""             # ... or a preset: fine (0.1), normal (0.2), quick (0.4)
    input_timeout_s: 0.1         # no valid input for this long: its arm holds
    max_stamp_age_s: 0.5         # an input whose header stamp is older than this is refused
    # per-joint speed bound of the commands: yaw, pitch (rad/s), insertion (m/s), roll, wrist (rad/s)
    max_joint_velocity: [1.5, 1.5, 0.15, 3.0, 3.0, 3.0]
    mtmr_drives: PSM1            # the right master's arm; MTML drives the other (/footpedals/arm_switch swaps)
    scope_angle_deg: 0           # 0 or 30 at start; /footpedals/cam_minus toggles
    camera_gain: 0.5             # camera pedal: endoscope tip motion per hand motion
    workspace_lower_m: [0.15, -0.35, -0.45]   # master workspace (hand restrictions), HRSV
    workspace_upper_m: [0.60, 0.35, 0.10]
