# Roller Coaster 2 — a longer, higher climb at 35° from a farther stand: ride the ring up
# the wire to the marker at the top, after bringing the marker to the middle of the view
# with the camera and re-centring the hands with the clutch (the paper's Roller Coaster
# combines the ride with camera moves and clutching). The two repetitions stand 7 cm
# apart, so the marker starts 12-22° off the view axis each time. The wire only climbs (see
# roller_coaster_1.yaml).
# Frames and units as in wrist_articulation_1.yaml. As in sea_spikes_1.yaml, the fixture
# yaw (2.783 rad) turns its x axis across the jaws of the instrument at its home roll:
# each ring rests flat on three pins and is taken by its rim on the +y side.
# The ring is wider (20 mm) than the others, for room around the wire; its pins stand
# clear of the wire (fixture y = 0).
name: roller_coaster_2
title: Roller Coaster 2
instrument: PSM1
time_limit_s: 300.0
# What to avoid, shown with the instructions (the console's HUD and menu).
avoid:
  - pulling the ring against the wire
  - letting go of the ring before the marker
  - touching the table or the stand
  - letting go of the ring while you move the camera

props:
  - {name: pin_a, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0173, 0.010, 0.006]}}
  - {name: pin_b, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [-0.0173, 0.010, 0.006]}}
  - {name: pin_c, role: environment, shape: cylinder, radius: 0.0015, length: 0.012, pose: {xyz: [0.0, -0.020, 0.006]}}
  - {name: ring, role: ring, shape: ring, radius: 0.020, thickness: 0.002, mass: 0.004, pose: {xyz: [0.0, 0.0, 0.0135]}}
  - {name: track, role: environment, shape: wire, radius: 0.0015, pose: {xyz: [0.0, 0.0, 0.0]}, points: [[-0.02, 0.0, 0.0065], [0.065, 0.0, 0.066]]}
  - {name: end_marker, role: target, shape: sphere, radius: 0.005, pose: {xyz: [0.065, 0.0, 0.066]}}

approach: {name: above_ring, pose: {xyz: [0.0, 0.020, 0.05]}}

repetitions:
  - fixture_pose: {xyz: [0.065, -0.05, 0.0], rpy: [0.0, 0.0, 2.783]}
  - fixture_pose: {xyz: [0.02, 0.0, 0.0], rpy: [0.0, 0.0, 2.783]}

steps:
  - instruction: Take the ring threaded on the wire.
    success: {grasp: ring}
  - instruction: Hold the camera pedal and bring the marker at the top of the wire to the middle of the view, the ring still held.
    success: {centre: end_marker, within_deg: 8.0}
  - instruction: Clutch to bring your hands back to the middle, then ride the ring all the way up the wire and let go at the marker at the top.
    success: {place: ring, onto: end_marker}
    clutch_required: true

penalties:
  environment_collision: {contact_role: environment, points: 2.0}

# Thresholds by calibrate: `calibrate --runs 3 --seed 1`, expert (level 1) medians of 3 passed sessions: time 41.575 s × 1.5, economy 3.991 m × 1.25, master workspace 0.368 m × 1.25, each rounded up
scoring:
  time: {start_points: 50.0, threshold_s: 63.0, points_per_s: 1.0}
  economy_of_motion: {start_points: 50.0, threshold: 5.0, points_per_unit: 2.5, rotation_weight_m_per_rad: 0.01}
  penalties:
    instrument_collisions:   {threshold: 0.0, points_per_unit: 3.0}
    excessive_force:         {threshold: 0.0, points_per_unit: 3.0}
    instruments_out_of_view: {threshold: 1.0, points_per_unit: 1.0}
    master_workspace_range:  {threshold: 0.46, points_per_unit: 40.0}
    drops:                   {threshold: 0.0, points_per_unit: 6.0}
    missed_targets:          {threshold: 0.0, points_per_unit: 4.0}
    misapplied_energy:       {threshold: 1.5, points_per_unit: 2.0}
