# The recorder: every topic of the graph into <bag_root>/<session_name>/ (rosbag2 MCAP).
recorder:
  ros__parameters:
    bag_root: bags                  # relative to the working directory
    session_name: ""                # "" -> session_<YYYYmmdd_HHMMSS> (local time)
    include_topics: []              # exact topic names; [] = all
    exclude_topics: ["/rosout", "/parameter_events"]
    session:
      scenario: ""                  # copied into the isle_academy_session record
      trainee_id: ""
    discovery_period_s: 0.5         # how often new topics are looked for
    flush_period_s: 0.5             # a kill -9 loses at most about this + 0.5 s
    chunk_size_kib: 256             # MCAP chunk size before a forced flush
    subscription_depth: 1000        # keep_last depth of each recording subscription (4 s at 250 Hz)
    drain_period_s: 0.02            # the subscriptions are polled this often (depth must cover it)
    max_bagfile_size_mib: 0.0       # split into <session>_1.mcap ... past this size (0: never)
    max_bagfile_duration_s: 0.0     # ... or past this span of recorded time (0: never)
    metadata_period_s: 5.0          # metadata.yaml rewritten at most this often (repair rebuilds it)
