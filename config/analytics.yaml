analytics:
  ros__parameters:
    summary_path: ""          # JSON summary of the final breakdown (bringup: next to the bag)
    live_rate_hz: 10.0        # /score/total
    breakdown_rate_hz: 2.0    # /score/breakdown
    final_grace_s: 2.0        # longest wait (wall s on wall time), after a run ends, for samples
                              # stamped before its end; a loaded machine delays them that long
