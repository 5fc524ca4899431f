# Node pedal_detector (isle_academy_ros.pedals.pedal_detector_node): foot sole poses
# (console frame) -> /footpedals/<pedal> (sensor_msgs/Joy, buttons=[0|1|2]).
pedal_detector:
  ros__parameters:
    layout_file: ''              # '' = the package's config/pedals.yaml
    rate_hz: 10.0                # steady republish of every pedal's value
    # The mini-map (docs/interfaces.md, "The pedal mini-map"): /footpedals/minimap/image
    # (rgb8) and /footpedals/minimap/markers (frame console), plus /footpedals/click per press.
    minimap:
      rate_hz: 10.0              # image + markers rate; 0 = no mini-map (clicks still sent)
      pixels_per_m: 300.0        # image scale: the block + 0.10 m margin -> 252 x 144 px
    # Shift of the whole pedal block in the console frame, [x, y, z] (m); run-time settable:
    #   set it with a parameter update, e.g. to fit a trainee's seat position.
    pedal_block_offset: [0.0, 0.0, 0.0]
    debounce_s: 0.03             # a press/release must hold this long (~3 tracker samples)
    tap_window_s: 0.3            # press + release within this -> 2 (quick tap), then 0
    foot_timeout_s: 0.2          # no foot pose for this long -> its pedal is released
    max_floor_offset_m: 0.05     # ~/calibrate_floor refuses soles further from z = 0
