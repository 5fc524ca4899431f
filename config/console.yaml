# The trainee's physical console in the VR tracking space (vr_world, REP-103, metres,
# radians), shared by trainee, master_input and feet_trackers (bringup passes this file
# to each). Defaults in code are the same values.
/**:
  ros__parameters:
    viewer_position_m: [0.0, 0.0, 1.2]   # HRSV origin (the eyes at the viewer) in vr_world
    viewer_yaw_rad: 0.0                  # heading of HRSV about vr_world z
    # The console frame (floor, middle of the pedal block's front edge): x, y, z, yaw.
    console_pose_xyz_yaw: [0.45, 0.0, 0.0, 0.0]
    # Foot trackers: the node subscribes /vr/trackers/<id>/pose for each foot.
    left_tracker_id: tracker_left_foot
    right_tracker_id: tracker_right_foot
    # The sole point (under the ball of the foot) in each tracker's frame.
    left_sole_offset_xyz: [0.08, 0.0, -0.07]
    left_sole_offset_rpy: [0.0, 0.0, 0.0]
    right_sole_offset_xyz: [0.08, 0.0, -0.07]
    right_sole_offset_rpy: [0.0, 0.0, 0.0]
