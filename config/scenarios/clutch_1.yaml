# Clutch — touch three targets set wider apart than the hand can reach at the motion
# scale; press the clutch (left foot) to bring the hand back before each of the later
# ones. Frames and units as in wrist_articulation_1.yaml.
name: clutch_1
title: Clutch
instrument: PSM1
time_limit_s: 240.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - touching the table or the target stands
  - stretching your hand far from its home (clutch instead)

props:
  - {name: post_1, role: environment, shape: cylinder, radius: 0.004, length: 0.020, pose: {xyz: [0.0, -0.045, 0.010]}}
  - {name: target_1, role: target, shape: sphere, radius: 0.006, pose: {xyz: [0.0, -0.045, 0.026]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  - {name: post_2, role: environment, shape: cylinder, radius: 0.004, length: 0.020, pose: {xyz: [0.0, 0.0, 0.010]}}
  - {name: target_2, role: target, shape: sphere, radius: 0.006, pose: {xyz: [0.0, 0.0, 0.026]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  - {name: post_3, role: environment, shape: cylinder, radius: 0.004, length: 0.020, pose: {xyz: [0.0, 0.045, 0.010]}}
  - {name: target_3, role: target, shape: sphere, radius: 0.006, pose: {xyz: [0.0, 0.045, 0.026]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}

approach: {name: above_first, pose: {xyz: [0.0, -0.045, 0.050]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  - fixture_pose: {xyz: [0.02, 0.0, 0.0], rpy: [0.0, 0.0, 0.5]}

steps:
  - instruction: Touch the first target.
    success: {touch: target_1}
  - instruction: Clutch to bring your hand back, then touch the middle target.
    success: {touch: target_2}
    clutch_required: true
  - instruction: Clutch again, then touch the last target.
    success: {touch: target_3}
    clutch_required: true

penalties:
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 34.107 s × 1.5, economy 4.088 m × 1.25, master workspace 0.392 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 52.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 5.2, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.49, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 1.5, points_per_unit: 2.0}
