/**:  # wildcard, so `--ros-args -p name:=value` overrides win (they are wildcards too)
  ros__parameters:
    physics_rate_hz: 1000.0       # fixed physics step rate
    publish_rate_hz: 100.0        # CRTK state topics and prop poses (simulated time; dVRK's default)
    scene_rate_hz: 10.0           # /sim/scene_markers, /<PSM>/in_view, /sim/counters
    real_time_factor: 1.0         # pace: 1 = wall time, 0 = as fast as possible
    realtime_priority: 10         # SCHED_FIFO for the paced physics thread where Linux allows (0: normal)
    publish_clock: false          # publish /clock from the simulation (use_sim_time elsewhere)
    clock_rate_hz: 100.0          # /clock messages per simulated second (each one wakes every node)
    gui: false                    # PyBullet window (needs a display)
    psm_home_joint_positions: [0.0, 0.0, 0.12, 0.0, 0.0, 0.0]
    grasp_release_force_n: 8.0    # a pull above this on a held object breaks the grasp
    endoscope:
      enabled: false              # on: /endoscope/image_raw + camera_info (CPU TinyRenderer,
                                  # ~30 ms per 320×240 image: ~45 % of a core at 15 Hz;
                                  # off for the 2-core demo, where nothing watches it)
      width: 320
      height: 240
      rate_hz: 15.0
      fov_y_deg: 60.0
      near_m: 0.002
      far_m: 1.0
    # With publish_clock: hold the physics while any of these topics (heard within the
    # last pace_silence_s of wall time) is stamped more than pace_max_lead_s behind it
    # (JointState for *servo_jp / *_js, else PoseStamped), so the whole graph keeps up on
    # simulated time; a topic silent longer (its node gone) no longer holds it.
    pace_topics: ['/PSM1/servo_jp', '/MTMR/measured_cp', '/feet/left/pose']
    pace_max_lead_s: 0.05
    pace_silence_s: 2.0
