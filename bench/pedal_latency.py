"""make bench "pedal latency": a tracked foot pushes the clutch, and how long until
``/footpedals/clutch`` says pressed: from the first tracker sample below the pedal's press
height (published by this bench) through feet_trackers and pedal_detector (its debounce
included) to this bench's subscription. Twice in the same run: the two pedal nodes alone,
then with the whole demo graph running beside them on another ROS domain (the same two
cores). The goal (issue 14): p50 ≤ debounce + 10 ms.

The foot is driven as in test/pedals/test_pedals_graph.py (its ``FeetDriver``: both
trackers at 90 Hz, 50 µm of noise): from 1 cm above the pedal top down 2.5 cm in 50 ms,
held 0.4 s, lifted.
"""
from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
#: Presses measured in each condition.
PRESSES = 15
#: The demo graph's scenario while the pedals are measured beside it: long enough to
#: outlast the presses.
LOAD_SCENARIO = 'sea_spikes_1'


def press_latencies(domain_id: int, log_dir: Path, presses: int = PRESSES) -> list[float]:
    """Start feet_trackers and pedal_detector on ``domain_id`` with their parameter files,
    push the clutch ``presses`` times; each press's latency (ms)."""
    sys.path.insert(0, str(REPO / 'test'))
    sys.path.insert(0, str(REPO / 'test' / 'pedals'))
    from ros_harness import NodeLauncher, Observer
    from test_pedals_graph import CLUTCH, FeetDriver, first_time
    from sensor_msgs.msg import Joy

    from isle_academy_ros.shell.qos import EVENTS
    log_dir.mkdir(parents=True, exist_ok=True)
    launcher = NodeLauncher(domain_id, log_dir)
    observer = Observer(domain_id, 'bench_pedals')
    driver = None
    try:
        clutch = observer.collect(Joy, '/footpedals/clutch', qos=EVENTS)
        launcher.start('feet_trackers', param_files=[REPO / 'config' / 'feet_trackers.yaml',
                                                     REPO / 'config' / 'console.yaml'])
        launcher.start('pedal_detector')
        driver = FeetDriver(observer)
        if not observer.wait_for(lambda: driver.subscribed() and clutch, 30.0):
            raise RuntimeError('the pedal nodes did not come up')
        driver.start()
        x, y = CLUTCH.centre
        above, down = (x, y, CLUTCH.top_height_m + 0.01), (x, y, CLUTCH.press_height_m - 0.015)
        driver.move('left', above, 0.3)
        observer.wait_for(lambda: driver.idle('left'), 3.0)
        time.sleep(0.5)
        latencies = []
        for _ in range(presses):
            push_ns = time.monotonic_ns()
            driver.arm()
            driver.move('left', down, 0.05)
            if not observer.wait_for(lambda: first_time(clutch, 1, push_ns) is not None, 5.0):
                raise RuntimeError('the clutch was not pressed')
            latencies.append((first_time(clutch, 1, push_ns) - driver.first_below_ns) / 1e6)
            driver.move('left', down, 0.4)
            driver.move('left', above, 0.05)
            released_after = first_time(clutch, 1, push_ns)
            if not observer.wait_for(
                    lambda: first_time(clutch, 0, released_after) is not None, 5.0):
                raise RuntimeError('the clutch was not released')
            observer.wait_for(lambda: driver.idle('left'), 3.0)
        return latencies
    finally:
        if driver is not None:
            driver.stop()
        launcher.stop_all()
        observer.close()


def debounce_ms() -> float:
    parameters = yaml.safe_load((REPO / 'config' / 'pedal_detector.yaml').read_text())
    return 1e3 * float(parameters['pedal_detector']['ros__parameters']['debounce_s'])


def pedal_latency(presses: int = PRESSES) -> dict[str, float]:
    sys.path.insert(0, str(REPO / 'test'))
    sys.path.insert(0, str(REPO / 'bench'))
    from graph_budget import start_demo
    from ros_harness import DomainLease

    goal = debounce_ms() + 10.0
    result: dict[str, float] = {'debounce ms': debounce_ms()}
    pedals, demo = DomainLease(), DomainLease()
    try:
        with tempfile.TemporaryDirectory(prefix='bench_pedals_') as tmp:
            alone = press_latencies(pedals.domain_id, Path(tmp) / 'alone', presses)
            bringup, _root = start_demo(demo.domain_id, 'pedal_load', '--scenario',
                                        LOAD_SCENARIO)
            try:
                time.sleep(5.0)            # the demo graph started and running
                beside = press_latencies(pedals.domain_id, Path(tmp) / 'beside', presses)
                demo_ran = bringup.running()
            finally:
                bringup.stop()
    finally:
        pedals.release()
        demo.release()
    for label, values in (('alone', alone), ('beside the demo graph', beside)):
        p50, p99 = np.percentile(values, [50, 99])
        result[f'press latency p50 ms, {label} (goal <= {goal:g})'] = float(p50)
        result[f'press latency p99 ms, {label}'] = float(p99)
    result['beside / alone, p50'] = statistics.median(beside) / statistics.median(alone)
    result['the demo graph ran throughout (1 = yes)'] = float(demo_ran)
    return result


if __name__ == '__main__':
    for key, value in pedal_latency().items():
        print(f'  {key:<56} {value:12.3f}')
