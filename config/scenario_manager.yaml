scenario_manager:
  ros__parameters:
    scenario: wrist_articulation_1   # a file name under scenario_dir, without .yaml
    scenario_dir: ""                 # empty: the package's share/config/scenarios
    autostart: true                  # start at once (bringup starts it by command instead)
    status_rate_hz: 2.0
    time_limit_s: 0.0                # > 0: overrides the scenario files' time limits (s)
    camera_check_rate_hz: 20.0       # how often a "centre the camera" step is judged
