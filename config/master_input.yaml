# master_input: VR controller poses (vr_world) → MTM poses (HRSV). The viewer placement
# comes from config/console.yaml. SI units.
master_input:
  ros__parameters:
    gripper_open_rad: 1.0472             # master gripper opening with the trigger released (60°)
