# Camera Targeting 1 — switch to the 30° scope (the scope pedal, left foot), centre the
# view on each marker (within 5°) and touch it. Frames and units as in
# wrist_articulation_1.yaml.
name: camera_targeting_1
title: Camera Targeting 1
instrument: PSM1
time_limit_s: 300.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - touching the table or the marker stands
  - letting the instrument leave the view
scope_deg: 30

props:
  - {name: post, role: environment, shape: cylinder, radius: 0.004, length: 0.030, pose: {xyz: [0.0, 0.0, 0.015]}}
  - {name: marker, role: target, shape: sphere, radius: 0.007, pose: {xyz: [0.0, 0.0, 0.037]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}

approach: {name: above_marker, pose: {xyz: [0.0, 0.0, 0.065]}}

repetitions:
  - fixture_pose: {xyz: [0.03, 0.04, 0.0]}
  - fixture_pose: {xyz: [-0.02, -0.04, 0.0]}

steps:
  - instruction: Switch to the 30° scope with the scope pedal.
    success: {scope_deg: 30}
  - instruction: Hold the camera pedal and move the view until the marker is in the middle.
    success: {centre: marker, within_deg: 5.0}
  - instruction: Touch the marker.
    success: {touch: marker}

penalties:
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 25.174 s × 1.5, economy 3.454 m × 1.25, master workspace 0.376 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 38.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 4.4, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.47, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 1.5, points_per_unit: 2.0}
