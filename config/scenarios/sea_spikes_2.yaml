# Sea Spikes 2 — two rings, two sea spikes: drop each ring over its own spike, after
# bringing that spike to the middle of the view with the camera and re-centring the hands
# with the clutch, the ring held (the paper's Sea Spikes combine the drop with camera moves
# and clutching).
# Frames and units as in wrist_articulation_1.yaml. As in sea_spikes_1.yaml, the fixture
# yaw (2.783 rad) turns its x axis across the jaws of the instrument at its home roll:
# each ring rests flat on three pins and is taken by its rim on the +y side.
name: sea_spikes_2
title: Sea Spikes 2
instrument: PSM1
time_limit_s: 360.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - dropping a ring away from its spike
  - touching the table or the stands
  - letting go of a ring while you move the camera

props:
  - {name: first_pin_a, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.015, 0.0, 0.006]}}
  - {name: first_pin_b, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [-0.015, 0.0, 0.006]}}
  - {name: first_pin_c, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0, -0.015, 0.006]}}
  - {name: first_ring, role: ring, shape: ring, radius: 0.015, thickness: 0.002, mass: 0.003, pose: {xyz: [0.0, 0.0, 0.0135]}}
  - {name: second_pin_a, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.015, -0.045, 0.006]}}
  - {name: second_pin_b, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [-0.015, -0.045, 0.006]}}
  - {name: second_pin_c, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0, -0.06, 0.006]}}
  - {name: second_ring, role: ring, shape: ring, radius: 0.015, thickness: 0.002, mass: 0.003, pose: {xyz: [0.0, -0.045, 0.0135]}}
  - {name: first_spike, role: target, shape: mesh, mesh: sea_spike.obj, pose: {xyz: [0.055, 0.0, 0.0]}}
  - {name: second_spike, role: target, shape: mesh, mesh: sea_spike.obj, pose: {xyz: [0.055, -0.045, 0.0]}}

approach: {name: above_first_ring, pose: {xyz: [0.0, 0.015, 0.05]}}

repetitions:
  - fixture_pose: {xyz: [0.0, 0.01, 0.0], rpy: [0.0, 0.0, 2.783]}
  - fixture_pose: {xyz: [0.015, -0.01, 0.0], rpy: [0.0, 0.0, 2.783]}

steps:
  - instruction: Take the first ring off its stand.
    success: {grasp: first_ring}
  - instruction: Hold the camera pedal and bring the first sea spike to the middle of the view, the ring still held.
    success: {centre: first_spike, within_deg: 5.0}
  - instruction: Clutch to bring your hands back to the middle, then drop the ring over the first sea spike.
    success: {place: first_ring, onto: first_spike}
    clutch_required: true
  - instruction: Take the second ring off its stand.
    success: {grasp: second_ring}
  - instruction: Hold the camera pedal and bring the second sea spike to the middle of the view, the ring still held.
    success: {centre: second_spike, within_deg: 5.0}
  - instruction: Clutch to bring your hands back to the middle, then drop the ring over the second sea spike.
    success: {place: second_ring, onto: second_spike}
    clutch_required: true

penalties:
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 74.836 s × 1.5, economy 8.194 m × 1.25, master workspace 0.432 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 113.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 10.3, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.54, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 1.5, points_per_unit: 2.0}
