# Ring Tower Transfer 1 — lift the ring off its tower and lower it over the other tower.
# The towers are welded to the table but tear off when pulled harder than 3 N, or when
# the instrument knocks one faster than 0.15 m/s (six times the emulated expert's
# cruising tip speed of 25 mm/s): that fails the exercise at once.
# Frames and units as in wrist_articulation_1.yaml. As in sea_spikes_1.yaml, the fixture
# yaw (2.783 rad) turns its x axis across the jaws of the instrument at its home roll:
# each ring rests flat on three pins and is taken by its rim on the +y side.
name: ring_tower_transfer_1
title: Ring Tower Transfer 1
instrument: PSM1
time_limit_s: 240.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - pulling on a tower (over 3 N tears it off and ends the exercise)
  - knocking a tower (faster than 0.15 m/s knocks it loose and ends the exercise)
  - dropping the ring away from a tower

props:
  - {name: start_pin_a, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.015, 0.0, 0.006]}}
  - {name: start_pin_b, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [-0.015, 0.0, 0.006]}}
  - {name: start_pin_c, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0, -0.015, 0.006]}}
  - {name: start_tower, role: tower, shape: cylinder, radius: 0.003, length: 0.035, mass: 0.01, attach_force_n: 3.0, detach_speed_m_s: 0.15, pose: {xyz: [0.0, 0.0, 0.0175]}}
  - {name: ring, role: ring, shape: ring, radius: 0.015, thickness: 0.002, mass: 0.003, pose: {xyz: [0.0, 0.0, 0.0135]}}
  - {name: goal_tower, role: tower, shape: cylinder, radius: 0.003, length: 0.035, mass: 0.01, attach_force_n: 3.0, detach_speed_m_s: 0.15, pose: {xyz: [0.055, 0.0, 0.0175]}}

approach: {name: above_ring, pose: {xyz: [0.0, 0.015, 0.06]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 2.783]}
  - fixture_pose: {xyz: [0.015, -0.02, 0.0], rpy: [0.0, 0.0, 2.783]}
  - fixture_pose: {xyz: [-0.01, 0.02, 0.0], rpy: [0.0, 0.0, 2.783]}

steps:
  - instruction: Lift the ring off its tower.
    success: {grasp: ring}
  - instruction: Lower the ring over the other tower.
    success: {place: ring, onto: goal_tower}

failure: [tower_detached]

penalties:
  environment_collision: {contact_role: environment, points: 2.0}
  tower_contact: {contact_role: tower, points: 1.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 48.993 s × 1.5, economy 5.874 m × 1.25, master workspace 0.437 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 74.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 7.4, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.55, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 1.5, points_per_unit: 2.0}
