"""The replay schedule, driven by a fake monotonic clock (no sleeping, no DDS)."""
import pytest

from isle_academy_ros.recording.bag_reader import BagMessage
from isle_academy_ros.recording.replay_core import ReplayTimeline, run_replay

T0 = 1_700_000_000_000_000_000
MS = 1_000_000


def bag(*offsets_ms):
    return [BagMessage('/a', 'std_msgs/msg/String', bytes([i]), T0 + int(o * MS), T0)
            for i, o in enumerate(offsets_ms)]


class FakeClock:
    """Monotonic ns; waiting jumps straight to the deadline. ``publish_cost_ns`` is how
    long each publish takes; ``stop_after`` publishes make the next wait say stop."""

    def __init__(self, start_ns=5_000 * MS, publish_cost_ns=0, stop_after=None):
        self.now = start_ns
        self.start = start_ns
        self.publish_cost_ns = publish_cost_ns
        self.stop_after = stop_after
        self.sent = []     # (monotonic ns at publish, message)
        self.clock = []    # bag times given to on_clock

    def now_ns(self):
        return self.now

    def wait_until(self, deadline_ns):
        if self.stop_after is not None and len(self.sent) >= self.stop_after:
            return False
        self.now = max(self.now, deadline_ns)
        return True

    def publish(self, message):
        self.sent.append((self.now, message))
        self.now += self.publish_cost_ns

    def offsets_ms(self):
        return [(t - self.start) / MS for t, _ in self.sent]


def test_messages_keep_their_recorded_spacing_at_rate_one():
    clock = FakeClock()
    result = run_replay(lambda: bag(0, 10, 35, 35, 100), clock.publish,
                        now_ns=clock.now_ns, wait_until=clock.wait_until)
    assert clock.offsets_ms() == [0, 10, 35, 35, 100]
    assert (result.published, result.passes, result.stopped) == (5, 1, False)


def test_rate_two_halves_every_gap():
    clock = FakeClock()
    run_replay(lambda: bag(0, 10, 30), clock.publish, now_ns=clock.now_ns,
               wait_until=clock.wait_until, rate=2.0)
    assert clock.offsets_ms() == [0, 5, 15]


def test_a_slow_publish_does_not_shift_the_later_deadlines():
    clock = FakeClock(publish_cost_ns=7 * MS)
    run_replay(lambda: bag(0, 5, 20, 40), clock.publish, now_ns=clock.now_ns,
               wait_until=clock.wait_until)
    # 5 ms is missed (published at 7 ms), but 20 and 40 are on time again
    assert clock.offsets_ms() == [0, 7, 20, 40]


def test_the_start_offset_skips_the_beginning_and_plays_from_there():
    clock = FakeClock()
    run_replay(lambda: bag(0, 10, 20, 50), clock.publish, now_ns=clock.now_ns,
               wait_until=clock.wait_until, start_offset_ns=15 * MS)
    assert [m.data for _, m in clock.sent] == [bytes([2]), bytes([3])]
    assert clock.offsets_ms() == [5, 35]


def test_loop_starts_over_until_stopped():
    clock = FakeClock(stop_after=7)
    result = run_replay(lambda: bag(0, 10, 20), clock.publish, now_ns=clock.now_ns,
                        wait_until=clock.wait_until, loop=True)
    assert [m.data[0] for _, m in clock.sent] == [0, 1, 2, 0, 1, 2, 0]
    assert (result.published, result.passes, result.stopped) == (7, 3, True)


def test_an_empty_bag_ends_even_with_loop():
    clock = FakeClock()
    result = run_replay(list, clock.publish, now_ns=clock.now_ns,
                        wait_until=clock.wait_until, loop=True)
    assert (result.published, result.stopped) == (0, False)


def test_the_clock_ticks_with_bag_time_while_waiting_and_at_each_message():
    clock = FakeClock()
    run_replay(lambda: bag(0, 30), clock.publish, now_ns=clock.now_ns,
               wait_until=clock.wait_until, on_clock=clock.clock.append,
               clock_period_ns=10 * MS)
    assert [(t - T0) / MS for t in clock.clock] == [0, 10, 20, 30]


def test_the_timeline_maps_bag_time_to_monotonic_time_and_back():
    timeline = ReplayTimeline(origin_ns=T0, start_ns=1_000, rate=0.5)
    assert timeline.deadline_ns(T0 + 10 * MS) == 1_000 + 20 * MS
    assert timeline.bag_time_ns(1_000 + 20 * MS) == T0 + 10 * MS


@pytest.mark.parametrize('rate', [0.0, -1.0, float('inf'), float('nan')])
def test_a_rate_that_is_not_positive_and_finite_is_refused(rate):
    with pytest.raises(ValueError, match='rate must be a finite number > 0'):
        run_replay(list, print, now_ns=lambda: 0, wait_until=lambda _: True, rate=rate)


def test_a_negative_start_offset_is_refused():
    with pytest.raises(ValueError, match='start offset must be >= 0'):
        run_replay(list, print, now_ns=lambda: 0, wait_until=lambda _: True,
                   start_offset_ns=-1)


def test_a_duration_plays_only_that_much_bag_time_after_the_offset():
    clock = FakeClock()
    run_replay(lambda: bag(0, 10, 20, 30, 40), clock.publish, now_ns=clock.now_ns,
               wait_until=clock.wait_until, start_offset_ns=10 * MS, duration_ns=20 * MS)
    assert [m.data for _, m in clock.sent] == [bytes([1]), bytes([2]), bytes([3])]


def test_remap_rules_map_recorded_names_to_published_ones():
    from isle_academy_ros.recording.replay_core import parse_remaps, remapped
    remaps = parse_remaps(['/MTMR/measured_cp:=/recorded/MTMR/measured_cp'])
    assert remapped(['/MTMR/measured_cp', '/clock_x'], remaps) == {
        '/MTMR/measured_cp': '/recorded/MTMR/measured_cp', '/clock_x': '/clock_x'}


@pytest.mark.parametrize('rule', ['/a=/b', 'a:=/b', '/a:=', '/a:=b'])
def test_a_malformed_remap_rule_is_refused_naming_it(rule):
    from isle_academy_ros.recording.replay_core import parse_remaps
    with pytest.raises(ValueError, match=r'remap .*expected "/old_topic:=/new_topic"'):
        parse_remaps([rule])


def test_two_topics_remapped_onto_one_name_are_refused():
    from isle_academy_ros.recording.replay_core import parse_remaps, remapped
    with pytest.raises(ValueError, match='would both be published on /b'):
        remapped(['/a', '/b'], parse_remaps(['/a:=/b']))


class ManualTime:
    def __init__(self):
        self.ns = 0

    def __call__(self):
        return self.ns


def test_a_paused_clock_stands_still_and_resumes_where_it_stopped():
    from isle_academy_ros.recording.replay_core import PlaybackClock
    real = ManualTime()
    clock = PlaybackClock(real)
    real.ns = 100
    assert clock.pause() and not clock.pause()
    real.ns = 500
    assert clock.now_ns() == 100
    assert clock.resume() and not clock.resume()
    real.ns = 600
    assert clock.now_ns() == 200


def test_a_step_releases_exactly_one_message_and_jumps_the_paused_clock_to_it():
    from isle_academy_ros.recording.replay_core import PlaybackClock
    clock = PlaybackClock(ManualTime(), paused=True)
    assert not PlaybackClock(ManualTime()).step()       # running: nothing to step
    assert clock.step()
    assert clock.wait_until(1_000)                      # a /clock tick on the way ...
    assert clock.wait_until(5_000)                      # ... and the message itself
    clock.published()
    assert clock.now_ns() == 5_000 and clock.paused
    clock.stop()
    assert not clock.wait_until(9_000)                  # paused, no step: only stop ends it
