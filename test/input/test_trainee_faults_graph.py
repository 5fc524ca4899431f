"""trainee → feet_trackers → pedal_detector as processes: a scripted clutch press and a
stuck-tracker episode, both configured by the trainee's parameters."""
import pytest

from ros_harness import CONFIG

pytestmark = pytest.mark.graph

# Trainee time (s since its first tick): the left foot reaches the clutch at ~3.6 s and
# holds it until ~7.6 s; from 4.5 s to 6.0 s its tracker reports a valid rotation and no
# position, as a stuck VR tracker does. (The first 3 s leave room for discovery on a
# loaded machine: samples sent before feet_trackers matches the trainee are not seen.)
SCRIPT = 'clutch 3.0 4.0'
EPISODE = 'left no_position 4.5 1.5'


def left_statuses(diagnostics):
    return [(ns, s) for ns, msg in list(diagnostics) for s in msg.status
            if s.name == 'feet_trackers: left foot']


def clutch_changes(clutch):
    out = []
    for ns, msg in list(clutch):
        if not out or out[-1][1] != msg.buttons[0]:
            out.append((ns, msg.buttons[0]))
    return out


def test_a_stuck_episode_set_by_parameter_warns_and_releases_the_clutch(launcher, observer):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import Joy

    from isle_academy_ros.shell.qos import EVENTS
    clutch = observer.collect(Joy, '/footpedals/clutch', qos=EVENTS)
    diagnostics = observer.collect(DiagnosticArray, '/diagnostics', qos=EVENTS)
    # Timeouts of 1 s (not 0.25 / 0.2 s) so that a stall of the pose stream on a loaded
    # machine does not add a release: the stuck detection (0.5 s) must do it. Without
    # console.yaml (whose values are the code defaults): with it, `-p` would not override
    # a value set in feet_trackers.yaml.
    launcher.start('feet_trackers', params=['timeout_s:=1.0'])
    launcher.start('pedal_detector', params=['foot_timeout_s:=1.0'])
    assert observer.wait_for(lambda: clutch and diagnostics, 20.0), 'pedal nodes not up'
    launcher.start('trainee', param_files=[CONFIG / 'console.yaml', CONFIG / 'trainee.yaml'],
                   params=[f'feet.pedal_script:={SCRIPT}', f'faults.episodes:={EPISODE}'])

    assert observer.wait_for(lambda: any(v == 1 for _, v in clutch_changes(clutch)), 20.0), \
        f'the scripted press never pressed the clutch: {clutch_changes(clutch)}'
    pressed_ns = next(ns for ns, v in clutch_changes(clutch) if v == 1)

    def faulty():
        return [(ns, s) for ns, s in left_statuses(diagnostics) if ns > pressed_ns
                and s.level[0] >= 1]
    assert observer.wait_for(lambda: any('stuck' in s.message and s.level[0] == 2
                                         for _, s in faulty()), 10.0), \
        f'no stuck report: {[(s.level[0], s.message) for _, s in left_statuses(diagnostics)]}'
    first_fault_ns = faulty()[0][0]

    def recovered_ns():
        return next((ns for ns, s in left_statuses(diagnostics)
                     if ns > first_fault_ns and s.level[0] == 0), None)
    assert observer.wait_for(lambda: recovered_ns() is not None, 10.0), 'tracker never OK again'
    released = [ns for ns, v in clutch_changes(clutch) if v == 0 and ns > pressed_ns]
    assert released and released[0] < recovered_ns(), \
        'the clutch was not released while the tracker was stuck'
    # After the episode the foot still holds the pedal down: pressed again, then the
    # script lifts the foot and releases it.
    assert observer.wait_for(
        lambda: [v for _, v in clutch_changes(clutch)] == [0, 1, 0, 1, 0], 15.0), \
        f'clutch changes: {[v for _, v in clutch_changes(clutch)]}'
    print(f'\nleft tracker WARN/ERROR messages: '
          f'{sorted({s.message.split(" for ")[0] for _, s in faulty()})}')
