# Node feet_trackers (isle_academy_ros.pedals.feet_trackers_node): two VR foot trackers,
# poses in vr_world (REP-103: x forward, y left, z up, m) -> foot sole poses in console.
feet_trackers:
  ros__parameters:
    # No message for timeout_s -> LOST; position NaN/(0,0,0) or frozen bit-identical for
    # longer than stuck_timeout_s -> STUCK (both ERROR, no /feet/<foot>/pose published).
    timeout_s: 0.25
    stuck_timeout_s: 0.5
    check_rate_hz: 20.0          # health checks between messages
    diagnostics_period_s: 1.0    # steady /diagnostics; also sent on every change
    # The console placement in vr_world, the tracker IDs and the tracker-to-sole offsets
    # are shared with the trainee emulator: see config/console.yaml (bringup passes both).
