arm_sim:
  ros__parameters:
    physics_rate_hz: 1000.0       # fixed physics step rate
    publish_rate_hz: 100.0        # CRTK state topics
    gui: false                    # PyBullet window (needs a display)
    psm_home_joint_positions: [0.0, 0.0, 0.12, 0.0, 0.0, 0.0]
