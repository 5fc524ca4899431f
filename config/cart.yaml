# The patient-side cart, shared by arm_sim and ik_controller. Frame `world`: origin at the
# centre of the table top, x forward (away from the trainee), y left, z up; metres.
# Each arm's base is its remote centre of motion (port_m); its zero-configuration shaft
# points from the port at aim_m. PSM1 is the right-hand instrument, PSM2 the left.
/**:
  ros__parameters:
    cart:
      PSM1: {port_m: [-0.03, -0.08, 0.20], aim_m: [0.0, 0.0, 0.03], roll_rad: 0.0}
      PSM2: {port_m: [-0.03, 0.08, 0.20], aim_m: [0.0, 0.0, 0.03], roll_rad: 0.0}
      ECM:
        port_m: [-0.10, 0.0, 0.22]
        aim_m: [0.0, 0.0, 0.03]
        roll_rad: 0.0
        joint_positions: [0.0, 0.0, 0.03, 0.0]   # yaw, pitch (rad), insertion (m), roll (rad)
