# Ring Tower Transfer 2 — two rings, each from its tower to the tower across from it.
# Tearing any tower off (a pull over 3 N, or a knock by the instrument faster than
# 0.15 m/s) fails the exercise at once.
# Frames and units as in wrist_articulation_1.yaml. As in sea_spikes_1.yaml, the fixture
# yaw (2.783 rad) turns its x axis across the jaws of the instrument at its home roll:
# each ring rests flat on three pins and is taken by its rim on the +y side.
name: ring_tower_transfer_2
title: Ring Tower Transfer 2
instrument: PSM1
time_limit_s: 360.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - pulling on a tower (over 3 N tears it off and ends the exercise)
  - knocking a tower (faster than 0.15 m/s knocks it loose and ends the exercise)
  - dropping a ring away from a tower

props:
  - {name: first_pin_a, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.015, 0.0, 0.006]}}
  - {name: first_pin_b, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [-0.015, 0.0, 0.006]}}
  - {name: first_pin_c, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0, -0.015, 0.006]}}
  - {name: first_tower, role: tower, shape: cylinder, radius: 0.003, length: 0.035, mass: 0.01, attach_force_n: 3.0, detach_speed_m_s: 0.15, pose: {xyz: [0.0, 0.0, 0.0175]}}
  - {name: first_ring, role: ring, shape: ring, radius: 0.015, thickness: 0.002, mass: 0.003, pose: {xyz: [0.0, 0.0, 0.0135]}}
  - {name: second_pin_a, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.015, -0.045, 0.006]}}
  - {name: second_pin_b, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [-0.015, -0.045, 0.006]}}
  - {name: second_pin_c, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0, -0.06, 0.006]}}
  - {name: second_tower, role: tower, shape: cylinder, radius: 0.003, length: 0.035, mass: 0.01, attach_force_n: 3.0, detach_speed_m_s: 0.15, pose: {xyz: [0.0, -0.045, 0.0175]}}
  - {name: second_ring, role: ring, shape: ring, radius: 0.015, thickness: 0.002, mass: 0.003, pose: {xyz: [0.0, -0.045, 0.0135]}}
  - {name: third_tower, role: tower, shape: cylinder, radius: 0.003, length: 0.035, mass: 0.01, attach_force_n: 3.0, detach_speed_m_s: 0.15, pose: {xyz: [0.055, 0.0, 0.0175]}}
  - {name: fourth_tower, role: tower, shape: cylinder, radius: 0.003, length: 0.035, mass: 0.01, attach_force_n: 3.0, detach_speed_m_s: 0.15, pose: {xyz: [0.055, -0.045, 0.0175]}}

approach: {name: above_first_ring, pose: {xyz: [0.0, 0.015, 0.06]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.01, 0.0], rpy: [0.0, 0.0, 2.783]}
  - fixture_pose: {xyz: [0.015, -0.01, 0.0], rpy: [0.0, 0.0, 2.783]}

steps:
  - instruction: Lift the first ring off its tower.
    success: {grasp: first_ring}
  - instruction: Lower it over the tower across from it.
    success: {place: first_ring, onto: third_tower}
  - instruction: Lift the second ring off its tower.
    success: {grasp: second_ring}
  - instruction: Lower it over the tower across from it.
    success: {place: second_ring, onto: fourth_tower}

failure: [tower_detached]

penalties:
  environment_collision: {contact_role: environment, points: 2.0}
  tower_contact: {contact_role: tower, points: 1.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 66.016 s × 1.5, economy 7.741 m × 1.25, master workspace 0.432 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 100.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 9.7, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.54, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 1.5, points_per_unit: 2.0}
