# Wrist Articulation 1 — for each cube pose (the glass cube turned and tilted another way
# each time): first place the instrument at the glowing spot over the cube's opening, then touch the
# ball inside without touching the glass, with the jaws turned to point into the cube
# (within 15° of its way in: straight down in the fixture frame, so the wrist follows the
# cube's tilt of up to 0.5 rad); a touch at a wrong angle completes once the wrist is
# turned while it lasts.
# Frames: `world` has its origin at the centre of the training table's top surface, x
# forward (away from the trainee), y left, z up; lengths in m, angles in rad, times in s.
# Prop poses are given in the fixture frame, which `repetitions[k].fixture_pose` places
# in `world`.
name: wrist_articulation_1
title: Wrist Articulation 1
instrument: PSM1
time_limit_s: 240.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - touching the glass (pushed hard, it breaks and ends the exercise)
  - pressing hard on the ball
  - touching the ball with the jaws not pointing into the cube (it does not count)

# Glass panes give a little (contact stiffness, N/m) and break when pushed harder than
# break_force_n (N); pressing on the ball harder than excessive_force_n is reported.
props:
  - {name: glass_bottom, role: glass, shape: box, size: [0.070, 0.070, 0.004], pose: {xyz: [0.0, 0.0, 0.002]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: glass_front,  role: glass, shape: box, size: [0.004, 0.070, 0.060], pose: {xyz: [0.035, 0.0, 0.030]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: glass_back,   role: glass, shape: box, size: [0.004, 0.070, 0.060], pose: {xyz: [-0.035, 0.0, 0.030]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: glass_left,   role: glass, shape: box, size: [0.070, 0.004, 0.060], pose: {xyz: [0.0, 0.035, 0.030]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: glass_right,  role: glass, shape: box, size: [0.070, 0.004, 0.060], pose: {xyz: [0.0, -0.035, 0.030]}, contact_stiffness_n_m: 5000.0, break_force_n: 10.0}
  - {name: ball_stand,   role: environment, shape: cylinder, radius: 0.003, length: 0.020, pose: {xyz: [0.0, 0.0, 0.014]}}
  - {name: ball,         role: target, shape: sphere, radius: 0.009, pose: {xyz: [0.0, 0.0, 0.030]}, contact_stiffness_n_m: 500.0, excessive_force_n: 3.0}
  # Where the instrument is placed first: shown only (a marker has no collision).
  - {name: start_spot,   role: marker, shape: sphere, radius: 0.005, pose: {xyz: [0.0, 0.0, 0.075]}, rgba: [1.0, 0.9, 0.2, 0.6]}

# The trainee enters through the open top face; each repetition turns and tilts the cube.
approach: {name: opening, pose: {xyz: [0.0, 0.0, 0.095]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  - fixture_pose: {xyz: [0.01, 0.015, 0.0], rpy: [0.50, 0.0, 0.6]}
  - fixture_pose: {xyz: [-0.01, -0.01, 0.0], rpy: [0.0, -0.50, -0.5]}

steps:
  - instruction: Place the instrument at the glowing spot over the cube's opening.
    success: {reach: start_spot, within_m: 0.006}
  - instruction: Touch the ball inside the glass cube with the jaws pointing into the cube, without touching the glass.
    success: {touch_role: target, tool_axis_within_deg: 15.0}

penalties:
  glass_contact: {contact_role: glass, points: 5.0}
  environment_collision: {contact_role: environment, points: 2.0}

# Run-ending events (see /sim/events): breaking a pane fails the exercise at once.
failure: [glass_broken]

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 28.506 s × 1.5, economy 3.722 m × 1.25, master workspace 0.423 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 43.0, points_per_s: 1.0}
  economy_of_motion:
    start_points: 50.0
    threshold: 4.7            # summed link motion, m (+ rotation weighted below)
    points_per_unit: 2.5
    rotation_weight_m_per_rad: 0.01
  # The da Vinci Skills Simulator penalty metrics: points_per_unit for every unit of the
  # measured value (count, s or m) above threshold.
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.53, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 0.0, points_per_unit: 2.0}
