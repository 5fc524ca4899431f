"""Run inside the second "host" of the two-namespace test: the portal's live subscriber
(:class:`~isle_academy_ros.portal.live_node.LiveScores`) on ROS_DOMAIN_ID until it has seen a
final score, printed as JSON on stdout (exit 1 after ``argv[1]`` seconds without)."""
import dataclasses
import json
import os
import sys
import time

from isle_academy_ros.portal.live_node import LiveScores


def main() -> None:
    timeout_s = float(sys.argv[1])
    live = LiveScores(int(os.environ['ROS_DOMAIN_ID']))
    print('listening', flush=True)
    deadline = time.monotonic() + timeout_s
    seen_running = False
    try:
        while time.monotonic() < deadline:
            rows = live.snapshot()
            seen_running = seen_running or any(not r.final and r.total > 0 for r in rows)
            finals = [r for r in rows if r.final]
            if finals:
                print(json.dumps({'final': dataclasses.asdict(finals[0]),
                                  'saw_running_total': seen_running}), flush=True)
                return
            time.sleep(0.05)
    finally:
        live.close()
    sys.exit(1)


if __name__ == '__main__':
    main()
