# Wrist Articulation 2 — a deeper glass cube, placed and tilted a different way each
# repetition (up to 0.5 rad; two of the three places far off to the side): find the low
# ball with the camera (hold the camera pedal and move the view until it is in the middle),
# clutch to bring the hands back and extend the reach, and touch it with the jaws turned to
# point into the cube (within 15° of its way in: the approach's axis, straight down in the
# fixture frame), without touching the glass. Without the clutch the far cubes are out of
# the masters' reach; a touch at a wrong angle completes once the wrist is turned while it
# lasts. The high ball is there to be told apart. Frames and units as in
# wrist_articulation_1.yaml.
name: wrist_articulation_2
title: Wrist Articulation 2
instrument: PSM1
time_limit_s: 300.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - touching the glass (pushed hard, it breaks and ends the exercise)
  - pressing hard on the balls
  - touching a ball with the jaws not pointing into the cube (it does not count)
  - reaching out without the clutch (the masters run out of room)

props:
  - {name: glass_bottom, role: glass, shape: box, size: [0.075, 0.075, 0.004], pose: {xyz: [0.0, 0.0, 0.002]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: glass_front,  role: glass, shape: box, size: [0.004, 0.075, 0.070], pose: {xyz: [0.0375, 0.0, 0.035]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: glass_back,   role: glass, shape: box, size: [0.004, 0.075, 0.070], pose: {xyz: [-0.0375, 0.0, 0.035]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: glass_left,   role: glass, shape: box, size: [0.075, 0.004, 0.070], pose: {xyz: [0.0, 0.0375, 0.035]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: glass_right,  role: glass, shape: box, size: [0.075, 0.004, 0.070], pose: {xyz: [0.0, -0.0375, 0.035]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: low_stand,    role: environment, shape: cylinder, radius: 0.003, length: 0.012, pose: {xyz: [-0.012, -0.008, 0.010]}}
  - {name: low_ball,     role: target, shape: sphere, radius: 0.007, pose: {xyz: [-0.012, -0.008, 0.022]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  - {name: high_stand,   role: environment, shape: cylinder, radius: 0.003, length: 0.026, pose: {xyz: [0.012, 0.010, 0.017]}}
  - {name: high_ball,    role: target, shape: sphere, radius: 0.007, pose: {xyz: [0.012, 0.010, 0.037]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}

approach: {name: opening, pose: {xyz: [0.0, 0.0, 0.100]}}

repetitions:
  - fixture_pose: {xyz: [0.075, -0.06, 0.0], rpy: [0.0, 0.0, 0.3]}
  - fixture_pose: {xyz: [0.01, 0.015, 0.0], rpy: [0.50, 0.0, 0.9]}
  - fixture_pose: {xyz: [-0.01, -0.095, 0.0], rpy: [0.0, -0.50, -0.7]}

steps:
  - instruction: Hold the camera pedal and move the view until the low ball is in the middle.
    success: {centre: low_ball, within_deg: 8.0}
  - instruction: Clutch to extend your reach, then turn the jaws to point into the cube and touch the low ball, without touching the glass.
    success: {touch: low_ball, tool_axis_within_deg: 15.0}
    clutch_required: true

failure: [glass_broken]

penalties:
  glass_contact: {contact_role: glass, points: 5.0}
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 49.548 s × 1.5, economy 5.964 m × 1.25, master workspace 0.425 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 75.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 7.5, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.54, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 1.5, points_per_unit: 2.0}
