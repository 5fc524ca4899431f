# trainee: the emulated person. Hand homes in HRSV (m); skill in SI units.
trainee:
  ros__parameters:
    rate_hz: 90.0                     # VR device rate
    right_hand_home_m: [0.35, -0.12, -0.25]
    left_hand_home_m: [0.35, 0.12, -0.25]
    layout_file: ""                   # empty: the package's config/pedals.yaml
    # skill.level sets speed, tremor, overshoot, path inefficiency, hesitation, pressing
    # force, clutch habit and pedal mistakes between novice (0) and expert (1); practice
    # raises it: level after k-1 earlier runs = 1 - (1 - level) * exp(-learning_rate (k-1)).
    skill:
      level: 1.0
      approach_gain_per_s: 3.0
      approach_tolerance_m: 0.003
      grasp_tolerance_m: 0.0006
      recentre_speed_m_s: 0.3
      perceived_scale: 0.2
      foot_speed_m_s: 0.6
      tracker_noise_m: 0.0004
      seed: 7
    practice:
      run: 1                          # 1 = the first run of this scenario
      learning_rate: 0.35
    # trait_level.<trait> (each trait of input/skill.py TRAITS, default -1: from skill.level)
    # gives one trait its own level, as `cohort --learning feedback` passes what a trainee's
    # earlier runs taught it.
    # Feet on demand, both "" (none) by default and deliberately not set here: a value in
    # this file under `trainee:` would win over a `-p` given together with console.yaml
    # (rcl ranks node-named entries above the `/**` ones that `-p` creates).
    # Times in s since the trainee started.
    #   feet.pedal_script  "<pedal> <start_s> <hold_s>; ..."  press a pedal of config/pedals.yaml
    #                      with its foot, open loop, e.g. -p 'feet.pedal_script:=clutch 1.0 3.0'
    #   faults.episodes    "<foot> <kind> <start_s> <duration_s>; ..."  tracker faults, kind:
    #                      dropout (no messages), frozen (same pose repeated bit-identical),
    #                      no_position (valid rotation, position 0,0,0), wrong_id (published
    #                      as <tracker_id>_wrong_id), e.g. -p 'faults.episodes:=left frozen 2 1.5'
