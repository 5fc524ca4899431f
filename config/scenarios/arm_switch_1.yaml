# Arm Switch — take the left instrument with the right hand: press the arm-switch pedal
# (left foot, back row, outer) so the right master drives PSM2 and the left one PSM1, then
# touch three targets on the left with PSM2, the last with the left instrument's monopolar
# energy (`coag_left`, right foot, back row inner). Only PSM2's touches count, and the
# first only once the arm switch was pressed. Frames and units as in
# wrist_articulation_1.yaml.
name: arm_switch_1
title: Arm Switch
instrument: PSM2
time_limit_s: 180.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - touching the table or the target stands
  - stretching your hand far from its home (clutch instead)
  - pressing an energy pedal other than the one asked for, or with nothing touched

props:
  - {name: post_1, role: environment, shape: cylinder, radius: 0.004, length: 0.020, pose: {xyz: [0.0, 0.015, 0.010]}}
  - {name: target_1, role: target, shape: sphere, radius: 0.006, pose: {xyz: [0.0, 0.015, 0.026]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  - {name: post_2, role: environment, shape: cylinder, radius: 0.004, length: 0.020, pose: {xyz: [0.025, 0.035, 0.010]}}
  - {name: target_2, role: target, shape: sphere, radius: 0.006, pose: {xyz: [0.025, 0.035, 0.026]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  - {name: post_3, role: environment, shape: cylinder, radius: 0.004, length: 0.020, pose: {xyz: [-0.02, 0.045, 0.010]}}
  - {name: target_3, role: target, shape: sphere, radius: 0.006, pose: {xyz: [-0.02, 0.045, 0.026]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}

approach: {name: above_first, pose: {xyz: [0.0, 0.015, 0.050]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}

steps:
  - instruction: Press the arm-switch pedal so your right hand drives the left instrument, then touch the first target with it.
    success: {touch: target_1}
    arm_switch_required: true
  - instruction: Touch the target at the front with the left instrument.
    success: {touch: target_2}
  - instruction: Touch the last target, at the back, with the left instrument's monopolar energy (coag_left).
    success: {touch: target_3}
    energy_pedal: coag_left

penalties:
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 13.982 s × 1.5, economy 1.731 m × 1.25, master workspace 0.303 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 21.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 2.2, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.38, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 0.0, points_per_unit: 2.0}
