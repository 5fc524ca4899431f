# Ring Handover 1 — the bimanual exercise: the right instrument (PSM1) takes the ring off
# its stand and brings it to the glowing spot between the instruments; the left one (PSM2)
# takes it there while the right one still holds it; the right one lets go and the left
# one drops the ring over the sea spike on the left. Frames and units as in
# wrist_articulation_1.yaml; the fixture's yaw (2.783 rad) as in sea_spikes_1.yaml, so
# its +y side is towards PSM1 (the right) and its -y side towards PSM2 (the left).
name: ring_handover_1
title: Ring Handover 1
instrument: PSM1
time_limit_s: 240.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - letting go with the right instrument before the left one holds the ring
  - dropping the ring away from the spike
  - touching the table or the stand

props:
  - {name: pin_a, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.015, 0.03, 0.006]}}
  - {name: pin_b, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [-0.015, 0.03, 0.006]}}
  - {name: pin_c, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0, 0.015, 0.006]}}
  - {name: ring, role: ring, shape: ring, radius: 0.015, thickness: 0.002, mass: 0.003, pose: {xyz: [0.0, 0.03, 0.0135]}}
  - {name: handover_spot, role: marker, shape: sphere, radius: 0.005, rgba: [1.0, 0.85, 0.1, 0.6], pose: {xyz: [0.0, 0.0, 0.045]}}
  - {name: spike, role: target, shape: mesh, mesh: sea_spike.obj, pose: {xyz: [0.0, -0.05, 0.0]}}

approach: {name: above_ring, pose: {xyz: [0.0, 0.045, 0.05]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 2.783]}
  - fixture_pose: {xyz: [0.01, -0.01, 0.0], rpy: [0.0, 0.0, 2.783]}

steps:
  - instruction: Take the ring off its stand with the right instrument.
    success: {grasp: ring}
  - instruction: Bring the ring to the glowing spot between the instruments.
    success: {reach: handover_spot, within_m: 0.008}
  - instruction: Take the ring with the left instrument while the right one still holds it.
    instrument: PSM2
    success: {grasp: ring}
  - instruction: Let go with the right instrument, then drop the ring over the sea spike with the left one.
    instrument: PSM2
    success: {place: ring, onto: spike}

penalties:
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 57.651 s × 1.5, economy 6.774 m × 1.25, master workspace 0.425 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 87.0, points_per_s: 1.0}
  economy_of_motion:
    start_points: 50.0
    threshold: 8.5
    points_per_unit: 2.5
    rotation_weight_m_per_rad: 0.01
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.54, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 0.0, points_per_unit: 2.0}
