# Energy Switching 1 — touch each target while pressing the energy pedal it asks for:
# monopolar (coag, the right foot's inner front pedal) or bipolar (bicoag, outer front);
# a touch with the other pedal down is a missed target, energy on while touching nothing
# is misapplied energy. Frames and units as in wrist_articulation_1.yaml.
name: energy_switching_1
title: Energy Switching 1
instrument: PSM1
time_limit_s: 240.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - the wrong energy pedal on a target (a missed target)
  - energy on while touching nothing
  - touching the table or the target stands

props:
  - {name: post_a, role: environment, shape: cylinder, radius: 0.004, length: 0.016, pose: {xyz: [-0.02, -0.02, 0.008]}}
  - {name: mono_a, role: target, shape: sphere, radius: 0.006, pose: {xyz: [-0.02, -0.02, 0.022]}, rgba: [0.9, 0.5, 0.1, 1.0], contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  - {name: post_b, role: environment, shape: cylinder, radius: 0.004, length: 0.016, pose: {xyz: [0.02, -0.02, 0.008]}}
  - {name: bi_b, role: target, shape: sphere, radius: 0.006, pose: {xyz: [0.02, -0.02, 0.022]}, rgba: [0.2, 0.4, 0.9, 1.0], contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  - {name: post_c, role: environment, shape: cylinder, radius: 0.004, length: 0.016, pose: {xyz: [0.02, 0.02, 0.008]}}
  - {name: mono_c, role: target, shape: sphere, radius: 0.006, pose: {xyz: [0.02, 0.02, 0.022]}, rgba: [0.9, 0.5, 0.1, 1.0], contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  - {name: post_d, role: environment, shape: cylinder, radius: 0.004, length: 0.016, pose: {xyz: [-0.02, 0.02, 0.008]}}
  - {name: bi_d, role: target, shape: sphere, radius: 0.006, pose: {xyz: [-0.02, 0.02, 0.022]}, rgba: [0.2, 0.4, 0.9, 1.0], contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}

approach: {name: above_first, pose: {xyz: [-0.02, -0.02, 0.045]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  - fixture_pose: {xyz: [0.01, 0.01, 0.0], rpy: [0.0, 0.0, 0.8]}

steps:
  - instruction: Touch the orange target with monopolar energy (coag pedal).
    success: {touch: mono_a}
    energy_pedal: coag
  - instruction: Touch the blue target with bipolar energy (bicoag pedal).
    success: {touch: bi_b}
    energy_pedal: bicoag
  - instruction: Touch the next orange target with monopolar energy (coag pedal).
    success: {touch: mono_c}
    energy_pedal: coag
  - instruction: Touch the last blue target with bipolar energy (bicoag pedal).
    success: {touch: bi_d}
    energy_pedal: bicoag

penalties:
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 40.836 s × 1.5, economy 4.869 m × 1.25, master workspace 0.45 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 62.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 6.1, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.57, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 6.0, points_per_unit: 2.0}
