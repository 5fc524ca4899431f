"""make bench "graph budget": the whole demo graph through bringup on wall time (recorder
included), measured from outside while its session runs, twice in the same run: each node
a process of its own, then with ``bringup --compose`` (the ``composed:`` lines):

- the CPU share of each node process and their sum (from /proc: user + system time over
  the window, in cores: 1.0 is one core), and the resident memory of each and in total;
- how soon the graph is ready: the first ``/PSM1/servo_jp`` (the trainee's hand reached
  the arm through master_input and ik_controller) after bringup started;
- ik_controller's wake-up gaps (p50, and the median and worst of its per-second p99) and
  periods run per second, from ``/ik_controller/timing``;
- arm_sim's real-time factor and state batches per second, from ``/arm_sim/timing``;
- the messages per second of the busiest topics, from the session's own bag.

It only subscribes to the two timing topics and ``/PSM1/servo_jp`` (raw), so it adds
little to what it measures. The goals (issue 14, 2-core machine): the sum ≤ 1.0 core,
wake-up gap p99 ≤ 2 ms, real-time factor 1.0 at the documented state rate (100 batches/s), RSS ≤ 600 MB in all,
ready ≤ 5 s.
"""
from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

#: Seconds of the session left out before the window opens (the nodes' start-up).
WARMUP_S = 4.0
#: The window the CPU shares are measured over (s of wall time).
WINDOW_S = 20.0
#: How many of the busiest recorded topics are reported.
TOPICS_SHOWN = 8


def start_demo(domain_id: int, session: str, *options: str):
    """The demo through bringup on wall time, on ``domain_id``, recorded as ``session``
    under a new temporary folder, with bringup's ``options``: (the bringup process, that
    folder)."""
    sys.path.insert(0, str(REPO / 'test'))
    from ros_harness import ros_environment

    from isle_academy_ros.shell.processes import start_process
    root = Path(tempfile.mkdtemp(prefix=f'bench_{session}_'))
    bringup = start_process('bringup', [
        str(Path(sys.prefix) / 'bin' / 'bringup'), '--domain-id', str(domain_id),
        '--bag-root', str(root), '--log-dir', str(root / 'logs'), '--session-name', session,
        '--linger-s', '0', *options], env=ros_environment(domain_id), cwd=REPO,
        log_path=root / 'bringup.log')
    return bringup, root


def demo_nodes(bringup) -> dict[str, int]:
    """The node processes bringup started, by name (a group's with ``--compose``): their
    pids."""
    from isle_academy_ros.shell.processes import running_processes
    return {p.name: p.pid for p in running_processes() if p.parent == bringup.pid}


def cpu_shares(first: dict, last: dict, wall_s: float) -> dict[str, float]:
    """Cores used by each process over ``wall_s``, from two usage samples by name (a
    process gone, or new, in between is left out)."""
    return {name: (last[name].cpu_s - first[name].cpu_s) / wall_s
            for name in first if name in last and last[name] is not None}


def graph_budget(window_s: float = WINDOW_S, warmup_s: float = WARMUP_S) -> dict[str, float]:
    """The demo measured twice in this run: each node a process (as ``ros2 run`` starts
    them), then ``bringup --compose`` (the light nodes several to a process)."""
    result = measure_demo(window_s, warmup_s)
    composed = measure_demo(window_s, warmup_s, '--compose')
    return result | {f'composed: {key}': value for key, value in composed.items()
                     if not key.startswith('recorded /')}


def measure_demo(window_s: float, warmup_s: float, *options: str) -> dict[str, float]:
    sys.path.insert(0, str(REPO / 'test'))
    from ros_harness import DomainLease, Observer
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from isle_academy_ros.recording.bag_metadata import read_metadata
    from isle_academy_ros.shell.processes import process_usage, wait_until

    lease = DomainLease()
    observer = Observer(lease.domain_id, 'bench_budget')
    ik_timing = observer.collect(String, '/ik_controller/timing')
    sim_timing = observer.collect(String, '/arm_sim/timing')
    commands = observer.collect(JointState, '/PSM1/servo_jp', raw=True)
    started = time.monotonic()
    bringup, root = start_demo(lease.domain_id, 'budget', *options)
    try:
        if not wait_until(lambda: commands, 120.0):
            return {'error: no /PSM1/servo_jp within 120 s': 1.0}
        ready_s = commands[0][0] / 1e9 - started
        time.sleep(max(0.0, warmup_s - (time.monotonic() - started)))
        pids = demo_nodes(bringup)
        first = {name: process_usage(pid) for name, pid in pids.items()}
        opened, reports = time.monotonic(), (len(ik_timing), len(sim_timing))
        rss_peak = dict.fromkeys(pids, 0)
        while time.monotonic() - opened < window_s and bringup.running():
            for name, pid in pids.items():
                usage = process_usage(pid)
                if usage is not None:
                    rss_peak[name] = max(rss_peak[name], usage.rss_bytes)
            time.sleep(0.5)
        last = {name: process_usage(pid) for name, pid in pids.items()}
        wall_s = time.monotonic() - opened
        if wall_s < 0.5 * window_s:
            return {'error: the session ended before the window closed': 1.0}
        shares = cpu_shares(first, last, wall_s)
        ik = [json.loads(m.data) for _, m in ik_timing[reports[0]:]]
        sim = [json.loads(m.data) for _, m in sim_timing[reports[1]:]]
        wait_until(lambda: not bringup.running(), 900.0)
    finally:
        bringup.stop()
        observer.close()
        lease.release()
    result = {f'cpu {name} (cores)': share for name, share in sorted(
        shares.items(), key=lambda item: -item[1])}
    result['cpu all nodes (cores; goal <= 1.0)'] = sum(shares.values())
    result['rss all nodes MB (goal <= 600)'] = sum(rss_peak.values()) / 2**20
    result['rss largest node MB'] = max(rss_peak.values()) / 2**20
    result['ready: first servo_jp after start s (goal <= 5)'] = ready_s
    if ik:
        result['ik wake-up gap p50 ms'] = statistics.median(r['wakeup_gap_p50_ms'] for r in ik)
        result['ik wake-up gap p99 ms, median second (goal <= 2)'] = statistics.median(
            r['wakeup_gap_p99_ms'] for r in ik)
        result['ik wake-up gap p99 ms, worst second'] = max(r['wakeup_gap_p99_ms'] for r in ik)
        result['ik wake-ups/s'] = statistics.median(r['wakeups_per_s'] for r in ik)
        result['ik periods/s (of 1000)'] = statistics.median(r['rate_hz'] for r in ik)
        result['ik solves/s'] = statistics.median(r['ik_solves_per_s'] for r in ik)
    if sim:
        result['arm_sim real-time factor'] = statistics.median(r['real_time_factor'] for r in sim)
        target = statistics.median(r['target_state_rate_hz'] for r in sim)
        result[f'arm_sim state batches/s (of {target:g})'] = statistics.median(
            r['state_rate_hz'] for r in sim)
        result['arm_sim fell behind (times)'] = sum(r['fell_behind'] for r in sim)
    information = read_metadata(root / 'budget' / 'metadata.yaml')
    span_s = information['duration']['nanoseconds'] / 1e9
    rates = sorted(((t['message_count'] / span_s, t['topic_metadata']['name'])
                    for t in information['topics_with_message_count']), reverse=True)
    result['recorded messages/s, all topics'] = float(np.sum([r for r, _ in rates]))
    for rate, topic in rates[:TOPICS_SHOWN]:
        result[f'recorded {topic} /s'] = rate
    return result


if __name__ == '__main__':
    for key, value in graph_budget().items():
        print(f'  {key:<56} {value:12.3f}')
