"""The fixed-rate loop's schedule and statistics, and the loop on a real rclpy clock."""
import threading

import pytest

from isle_academy_ros.shell.fixed_rate import LoopTiming, cycles_due

MS = 1_000_000


def test_nothing_is_due_before_the_deadline():
    assert cycles_due(5 * MS, 6 * MS, MS, 50) == (0, 6 * MS, 0)


def test_overdue_periods_run_back_to_back():
    assert cycles_due(6 * MS, 6 * MS, MS, 50) == (1, 7 * MS, 0)
    assert cycles_due(9 * MS + 10, 6 * MS, MS, 50) == (4, 10 * MS, 0)   # a 4 ms /clock tick


def test_far_overdue_periods_are_dropped_and_the_schedule_restarts():
    assert cycles_due(100 * MS, 6 * MS, MS, 50) == (1, 101 * MS, 94)


def test_timing_reports_periods_per_clock_second_and_wakeup_gaps():
    timing = LoopTiming(1000.0, start_wall_s=0.0)
    wall, clock = 0.0, 0
    for k in range(100):                       # 4 periods per wake-up, every 4 ms
        timing.wake(wall, clock)
        timing.ran(4, 0, 1e-4)
        wall, clock = wall + 0.004, clock + 4 * MS
    stats = timing.report(wall, clock)
    assert stats['rate_hz'] == pytest.approx(1000.0)
    assert stats['wakeups_per_s'] == pytest.approx(250.0)
    assert stats['wakeup_gap_p50_ms'] == pytest.approx(4.0)
    assert stats['busy_fraction'] == pytest.approx(0.025)
    assert timing.report(wall + 1.0, clock + 1000 * MS)['rate_hz'] == 0.0


@pytest.mark.graph
def test_the_loop_runs_its_periods_on_the_wall_clock(ros_domain):
    import rclpy
    from rclpy.clock import Clock, ClockType

    from isle_academy_ros.shell.fixed_rate import FixedRateLoop
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    try:
        clock = Clock(clock_type=ClockType.STEADY_TIME)
        counted, done = [], threading.Event()

        def body(now_ns, periods):
            counted.append(periods)
            if sum(counted) >= 200:
                done.set()
        loop = FixedRateLoop(clock, 1000.0, body, on_error=lambda err: None)
        start = clock.now().nanoseconds
        loop.start()
        assert done.wait(10.0), 'the loop did not run 200 periods'
        elapsed_s = (clock.now().nanoseconds - start) / 1e9
        loop.stop()
        # 200 periods of 1 ms cannot have run in (much) less than 0.2 s of clock time.
        assert elapsed_s >= 0.19
    finally:
        rclpy.shutdown(context=context)
