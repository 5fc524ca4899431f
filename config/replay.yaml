# Replay: plays a recorded bag back onto the graph, then exits (unless loop).
replay:
  ros__parameters:
    bag: ""                         # required: a bag folder or a bare .mcap file
    rate: 1.0                       # playback speed factor (2.0 = twice as fast)
    start_offset_s: 0.0             # skip this much of the bag's start
    loop: false                     # start over after the last message
    include_topics: []              # exact topic names; [] = all recorded topics
    exclude_topics: []
    publish_clock: false            # publish the bag time on /clock (rosgraph_msgs/Clock)
    clock_rate_hz: 100.0            # /clock rate while waiting between messages
    wait_for_subscribers_s: 0.0     # > 0: wait up to this long for a subscriber per topic
    start_delay_s: 0.0              # pause before the first message
