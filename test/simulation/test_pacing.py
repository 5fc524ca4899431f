"""The physics on simulated time waits for the slowest live input, and no longer for one
that went silent."""
import pytest

from isle_academy_ros.simulation.pacing import Pacer

MS = 1_000_000


def test_with_nothing_heard_the_physics_runs_free():
    assert Pacer(50 * MS, 2.0).may_advance(10_000 * MS, 100.0)


def test_the_physics_holds_while_a_live_topic_lags_more_than_the_lead():
    pacer = Pacer(50 * MS, 2.0)
    pacer.heard('/MTMR/measured_cp', 1_000 * MS, wall_s=100.0)
    pacer.heard('/PSM1/servo_jp', 1_040 * MS, wall_s=100.0)
    assert pacer.may_advance(1_050 * MS, 100.1)
    assert not pacer.may_advance(1_051 * MS, 100.1)
    assert pacer.lagging(1_060 * MS, 100.1) == ['/MTMR/measured_cp']
    pacer.heard('/MTMR/measured_cp', 1_030 * MS, wall_s=100.2)   # it caught up
    assert pacer.may_advance(1_060 * MS, 100.2)


def test_a_starved_node_still_holds_the_physics_for_the_silence_window():
    """A node the machine did not schedule for a second (a loaded laptop) is still waited
    for: the simulation must not run on without the trainee."""
    pacer = Pacer(50 * MS, 2.0)
    pacer.heard('/MTMR/measured_cp', 1_000 * MS, wall_s=100.0)
    assert not pacer.may_advance(1_200 * MS, 101.5)
    assert pacer.may_advance(1_200 * MS, 102.1)   # silent for 2 s: its node is gone


def test_unstamped_messages_do_not_pace_and_bad_limits_are_refused():
    pacer = Pacer(50 * MS, 2.0)
    pacer.heard('/feet/left/pose', 0, wall_s=100.0)
    assert pacer.may_advance(5_000 * MS, 100.0)
    with pytest.raises(ValueError):
        Pacer(0, 2.0)
    with pytest.raises(ValueError):
        Pacer(50 * MS, 0.0)


class _StillWorld:
    """A world the pacer never lets step: only its time is read."""
    step_ns = MS
    time_ns = 7_230 * MS

    def step(self):
        raise AssertionError('a held world must not step')


class _Sink:
    def __init__(self):
        self.clocks = []

    def publish_clock(self, sim_ns):
        self.clocks.append(sim_ns)


def test_while_the_physics_holds_the_clock_is_said_again():
    """A node that missed the last /clock (stopped or starved while it went out) hears the
    held time again within CLOCK_REPEAT_S, rather than wait for a time that never comes
    (and hold the physics, by lagging, until its topic counts as silent: 2 s)."""
    import time

    from isle_academy_ros.shell.processes import wait_until
    from isle_academy_ros.simulation.arm_sim_node import CLOCK_REPEAT_S, SimLoop
    sink = _Sink()
    loop = SimLoop(_StillWorld(), sink, {'clock': 10, 'state': 0, 'scene': 0, 'image': 0},
                   1.0, may_advance=lambda sim_ns: False)
    loop.start()
    try:
        start = time.monotonic()
        assert wait_until(lambda: len(sink.clocks) >= 3, 20 * CLOCK_REPEAT_S)
        assert time.monotonic() - start >= 2 * CLOCK_REPEAT_S * 0.9   # again, not a flood
    finally:
        loop.stop_requested.set()
        loop.join(timeout=2.0)
    assert set(sink.clocks) == {7_230 * MS} and loop.error is None


def test_the_physics_timing_says_how_it_kept_up_with_wall_time():
    from isle_academy_ros.simulation.pacing import PhysicsCounts, physics_timing
    before = PhysicsCounts(steps=1000, states=250, behind=0, held_s=0.0)
    after = PhysicsCounts(steps=2400, states=600, behind=1, held_s=0.5)
    timing = physics_timing(before, after, 2.0, 1e-3, 250.0)
    assert timing == {'steps_per_s': 700.0, 'real_time_factor': pytest.approx(0.7),
                      'state_rate_hz': 175.0,
                      'target_state_rate_hz': 250.0, 'fell_behind': 1.0,
                      'held_fraction': 0.25}
    with pytest.raises(ValueError, match='wall_s'):
        physics_timing(before, after, 0.0, 1e-3, 250.0)
