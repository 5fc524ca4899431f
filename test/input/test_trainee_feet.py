"""The emulated feet: minimum-jerk foot moves, scripted pedal presses judged by the real
pedal detector, and tracker faults judged by the real tracker monitor (pure, no ROS)."""
from pathlib import Path

import numpy as np
import pytest

from isle_academy_ros.config import ConfigError
from isle_academy_ros.geometry import transform
from isle_academy_ros.input.tracker_faults import (WRONG_ID_SUFFIX, FaultyTracker,
                                                   parse_fault_episodes)
from isle_academy_ros.input.trainee import (FOOT_CLEARANCE_M, SETTLE_S, FootMotion,
                                            Observation, Skill, Trainee, minimum_jerk,
                                            parse_pedal_script)
from isle_academy_ros.pedals import (PedalDetector, PedalValue, TrackerMonitor, TrackerState,
                                     load_pedal_layout)

LAYOUT = load_pedal_layout(Path(__file__).resolve().parents[2] / 'config' / 'pedals.yaml')
DT = 1.0 / 90.0
WAITING = Observation('waiting')


def test_a_foot_move_starts_and_stops_at_rest_and_keeps_its_mean_speed():
    assert (minimum_jerk(0.0), minimum_jerk(0.5), minimum_jerk(1.0)) == (0.0, 0.5, 1.0)
    foot = FootMotion(np.zeros(3), speed_m_s=0.5)
    foot.go((0.1, 0.0, 0.0))                      # 0.2 s at 0.5 m/s on average
    xs = []
    while not foot.arrived:
        foot.step(0.01)
        xs.append(foot.position[0])
    speeds = np.diff([0.0, *xs]) / 0.01
    assert len(xs) == 20
    assert speeds[0] < 0.05 and speeds[-1] < 0.05 and max(speeds) == pytest.approx(0.94, abs=0.03)


def test_a_pause_holds_the_foot_still():
    foot = FootMotion(np.zeros(3), speed_m_s=1.0)
    foot.go((0.0, 0.0, 0.1), 0.5, (0.0, 0.0, 0.0))
    foot.step(0.3)
    np.testing.assert_allclose(foot.position, [0.0, 0.0, 0.1])
    assert not foot.arrived
    foot.step(0.5)                                  # 0.1 s up + 0.5 s pause + 0.1 s down
    assert foot.arrived and foot.position[2] == 0.0


def run_script(script, seconds):
    trainee = Trainee(Skill(tremor_m=0.0, tracker_noise_m=0.0), LAYOUT,
                      transform(None, [0.35, -0.12, -0.25]), transform(None, [0.35, 0.12, -0.25]),
                      parse_pedal_script(script, LAYOUT))
    detector = PedalDetector(LAYOUT)
    events, path = [], []
    for i in range(int(seconds / DT)):
        devices = trainee.step(DT, WAITING)
        for foot, sole in (('left', devices.left_sole), ('right', devices.right_sole)):
            events += detector.update_foot(foot, (i + 1) * DT, *sole[:3, 3])
        path.append(devices.left_sole[:3, 3].copy())
    return trainee, events, np.array(path)


def test_a_scripted_press_lifts_moves_lowers_presses_holds_and_returns_to_rest():
    trainee, events, path = run_script('clutch 0.5 1.0', 4.0)
    clutch = LAYOUT.pedal('clutch')
    assert [(e.pedal, e.value) for e in events] == [('clutch', PedalValue.PRESSED),
                                                    ('clutch', PedalValue.RELEASED)]
    assert events[1].t_s - events[0].t_s == pytest.approx(1.0, abs=0.15)   # the hold
    assert path[:, 2].max() == pytest.approx(clutch.top_height_m + FOOT_CLEARANCE_M)
    on_top = np.isclose(path[:, 2], clutch.top_height_m, atol=1e-9)
    assert on_top.sum() * DT >= SETTLE_S - DT                      # rests before pushing
    np.testing.assert_allclose(path[-1], trainee.left_rest)
    assert trainee.scripted['left'].phase == 'idle'


def test_scripted_presses_of_the_right_foot_run_alongside_the_left():
    _, events, _ = run_script('coag 0.2 0.5; clutch 0.3 0.5', 3.0)
    assert {(e.pedal, e.value) for e in events} == {
        (p, v) for p in ('coag', 'clutch') for v in (PedalValue.PRESSED, PedalValue.RELEASED)}


@pytest.mark.parametrize('text, message', [
    ('clutch 1.0', r"entry 0 \('clutch 1.0'\): expected '<pedal> <start_s> <hold_s>'"),
    ('brake 1 1', r"no pedal 'brake'"),
    ('clutch soon 1', 'must be numbers'),
])
def test_a_bad_pedal_script_names_the_field_and_entry(text, message):
    with pytest.raises(ConfigError, match=r"field 'feet.pedal_script' .*" + message):
        parse_pedal_script(text, LAYOUT)


@pytest.mark.parametrize('text, message', [
    ('left stuck 1 1', 'kind must be one of dropout, frozen, no_position, wrong_id'),
    ('middle frozen 1 1', 'foot must be one of left, right'),
    ('left frozen 1 0', 'duration_s > 0'),
    ('left frozen 1', "expected '<foot> <kind> <start_s> <duration_s>'"),
])
def test_a_bad_fault_episode_names_the_field_and_entry(text, message):
    with pytest.raises(ConfigError, match=r"field 'faults.episodes' entry 0 .*" + message):
        parse_fault_episodes(text)


def monitor_through(kind, seconds=2.0):
    """Feed a tracker with ``kind`` from 0.5 s for 1.0 s into a TrackerMonitor; return the
    monitor's states over time and what was published under which ids."""
    tracker = FaultyTracker('left', 'tl', parse_fault_episodes(f'left {kind} 0.5 1.0'))
    monitor = TrackerMonitor('left', 'tl', timeout_s=0.25, stuck_timeout_s=0.5)
    rng = np.random.default_rng(1)
    states, ids = [], set()
    for i in range(int(seconds / DT)):
        t = i * DT
        report = tracker.report(t, transform(None, [0.4, 0.2, 0.1] + rng.normal(0, 4e-4, 3)))
        if report is not None:
            ids.add(report[0])
            if report[0] == 'tl':
                try:
                    p, q = report[1][:3, 3], (0.0, 0.0, 0.0, 1.0)
                    monitor.update(t, 'vr_world', p, q)
                except ValueError:
                    pass
        states.append((t, monitor.health(t).state))
    return states, ids


@pytest.mark.parametrize('kind, fault_state', [
    ('dropout', TrackerState.LOST), ('frozen', TrackerState.STUCK),
    ('no_position', TrackerState.STUCK), ('wrong_id', TrackerState.LOST)])
def test_each_fault_kind_drives_the_tracker_monitor_into_its_fault_and_back(kind, fault_state):
    states, ids = monitor_through(kind)
    during = {s for t, s in states if 1.2 <= t < 1.5}
    assert during == {fault_state}
    assert states[-1][1] is TrackerState.OK and all(s is TrackerState.OK for t, s in states
                                                     if 0.05 < t < 0.5)
    assert ids == ({'tl', 'tl' + WRONG_ID_SUFFIX} if kind == 'wrong_id' else {'tl'})
