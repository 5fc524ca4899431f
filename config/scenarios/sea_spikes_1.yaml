# Sea Spikes 1 — take the ring off its stand and drop it over the sea spike, once for each
# fixture position. Frames and units as in wrist_articulation_1.yaml. The fixture's x axis
# runs across the instrument's jaws at its home roll (yaw 2.783 rad), so the jaws reach
# the ring's rim on its +y side, where the stand's three pins leave it free.
name: sea_spikes_1
title: Sea Spikes 1
instrument: PSM1
time_limit_s: 240.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - dropping the ring away from the spike
  - touching the table or the stand

props:
  - {name: pin_a, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.015, 0.0, 0.006]}}
  - {name: pin_b, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [-0.015, 0.0, 0.006]}}
  - {name: pin_c, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0, -0.015, 0.006]}}
  - {name: ring, role: ring, shape: ring, radius: 0.015, thickness: 0.002, mass: 0.003, pose: {xyz: [0.0, 0.0, 0.0135]}}
  - {name: spike, role: target, shape: mesh, mesh: sea_spike.obj, pose: {xyz: [0.055, 0.0, 0.0]}}

approach: {name: above_ring, pose: {xyz: [0.0, 0.015, 0.05]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 2.783]}
  - fixture_pose: {xyz: [0.015, -0.02, 0.0], rpy: [0.0, 0.0, 2.783]}
  - fixture_pose: {xyz: [-0.01, 0.02, 0.0], rpy: [0.0, 0.0, 2.783]}

steps:
  - instruction: Take the ring off its stand with the jaws.
    success: {grasp: ring}
  - instruction: Carry the ring over the sea spike and let it drop onto it.
    success: {place: ring, onto: spike}

penalties:
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 47.693 s × 1.5, economy 5.631 m × 1.25, master workspace 0.438 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 72.0, points_per_s: 1.0}
  economy_of_motion:
    start_points: 50.0
    threshold: 7.1
    points_per_unit: 2.5
    rotation_weight_m_per_rad: 0.01
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.55, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 0.0, points_per_unit: 2.0}
