analytics:
  ros__parameters:
    summary_path: ""          # JSON summary of the final breakdown (bringup: next to the bag)
    live_rate_hz: 10.0        # /score/total
    breakdown_rate_hz: 2.0    # /score/breakdown
