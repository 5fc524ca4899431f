"""scenario_manager + analytics as processes; an outside node plays arm_sim, the masters
and the pedals over DDS, makes every penalty metric happen once, and checks the final
breakdown a late dashboard gets against the summary file; a broken pane fails the run at
once."""
import json

import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool, String

from isle_academy_ros.geometry import transform
from isle_academy_ros.shell.messages import joint_state, pose_stamped
from isle_academy_ros.shell.qos import EVENTS, EVENT_LOG, LATCHED
from ros_harness import CONFIG

pytestmark = pytest.mark.graph

DRILL = 'penalty_drill'
#: The drill's penalty rules: (threshold, points per unit).
RULES = {'instrument_collisions': (0.0, 3.0), 'excessive_force': (0.0, 3.0),
         'instruments_out_of_view': (1.0, 1.0), 'master_workspace_range': (0.25, 40.0),
         'drops': (0.0, 6.0), 'missed_targets': (0.0, 4.0), 'misapplied_energy': (0.0, 2.0)}


def latest(messages):
    return json.loads(messages[-1][1].data) if messages else {}


def penalty(final, name):
    return next(p for p in final['penalties'] if p['name'] == name)


@pytest.fixture
def drill_dir(tmp_path):
    """Wrist Articulation 1 cut to one repetition whose step is to touch the ball, with
    a second target beside it (touching that one is a missed target)."""
    raw = yaml.safe_load((CONFIG / 'scenarios' / 'wrist_articulation_1.yaml').read_text())
    raw['name'], raw['title'] = DRILL, 'Penalty drill'
    raw['repetitions'] = raw['repetitions'][:1]
    raw['props'].append({'name': 'decoy', 'role': 'target', 'shape': 'sphere',
                         'radius': 0.005, 'pose': {'xyz': [0.02, 0.02, 0.03]}})
    raw['steps'] = [{'instruction': 'Touch the ball.', 'success': {'touch': 'ball'}}]
    raw['scoring']['penalties'] = {name: {'threshold': threshold, 'points_per_unit': points}
                                   for name, (threshold, points) in RULES.items()}
    directory = tmp_path / 'scenarios'
    directory.mkdir()
    (directory / f'{DRILL}.yaml').write_text(yaml.safe_dump(raw))
    return directory


class World:
    """The test's side of the graph: what arm_sim, master_input and pedal_detector would
    publish, and what a dashboard would watch."""

    def __init__(self, observer):
        self.observer = observer
        self.now = observer.node.get_clock().now
        self.status = observer.collect(String, '/scenario/status', LATCHED)
        self.events = observer.collect(String, '/scenario/events', EVENT_LOG)
        self.penalties = observer.collect(String, '/score/penalty_events', EVENTS)
        self.breakdowns = observer.collect(JointState, '/score/breakdown')
        self.heard = observer.collect(String, '/analytics/status', LATCHED)
        self.command = observer.publisher(String, '/scenario/command', EVENTS)
        self.sim = observer.publisher(String, '/sim/events', EVENTS)
        self.in_view = observer.publisher(Bool, '/PSM1/in_view', EVENTS)
        self.mtmr = observer.publisher(PoseStamped, '/MTMR/measured_cp')
        self.coag = observer.publisher(Joy, '/footpedals/coag', EVENTS)
        self.joints = observer.publisher(JointState, '/PSM1/measured_js')

    def wait(self, predicate, timeout_s=10.0):
        return self.observer.wait_for(predicate, timeout_s)

    def connected(self):
        return (self.command.get_subscription_count() > 0 and
                self.sim.get_subscription_count() >= 2 and
                self.coag.get_subscription_count() >= 2 and
                all(p.get_subscription_count() >= 1
                    for p in (self.in_view, self.mtmr, self.joints)))

    def sim_event(self, kind, role, body, instrument='PSM1'):
        stamp = self.now().nanoseconds
        self.sim.publish(String(data=json.dumps({
            'type': kind, 'instrument': instrument, 'part': 'jaw_1', 'body': body,
            'role': role, 'repetition': 0, 'force_n': 4.0, 'position_m': [0, 0, 0],
            'stamp_ns': stamp, 'sim_time_ns': stamp})))

    def pedal(self, value):
        """Press (1) or release (0) coag now; the stamp (ns) it carries."""
        msg = Joy(buttons=[value])
        stamp = self.now()
        msg.header.stamp = stamp.to_msg()
        self.coag.publish(msg)
        return stamp.nanoseconds

    def live(self, name):
        """The latest /score/breakdown value of ``penalty_<name>``."""
        if not self.breakdowns:
            return None
        msg = self.breakdowns[-1][1]
        return msg.velocity[list(msg.name).index(f'penalty_{name}')]

    def penalty_names(self):
        return [json.loads(m.data)['penalty'] for _, m in self.penalties]

    def start(self, name):
        assert self.wait(lambda: latest(self.status).get('state') == 'waiting', 20.0)
        assert self.wait(self.connected, 20.0), 'the nodes never subscribed'
        assert self.observer.command_until(self.command, String(data=f'start {name}'),
                                           lambda: latest(self.status).get('state') == 'running')
        assert self.wait(lambda: self.breakdowns and
                         'penalty_drops' in self.breakdowns[-1][1].name), 'no live breakdown'


def final_and_summary(observer, summary):
    late = observer.collect(String, '/score/final', LATCHED)   # a dashboard joining now
    assert observer.wait_for(lambda: late, 10.0), 'the final breakdown is not latched'
    assert observer.wait_for(summary.is_file, 5.0), 'no summary file'
    return latest(late), json.loads(summary.read_text())


def test_every_penalty_metric_is_scored_live_and_in_the_final(launcher, observer, drill_dir,
                                                              tmp_path):
    summary = tmp_path / 'score.json'
    launcher.start('scenario_manager', params=['autostart:=false', f'scenario:={DRILL}',
                                               f'scenario_dir:={drill_dir}'])
    launcher.start('analytics', params=[f'summary_path:={summary}'])
    world = World(observer)
    world.in_view.publish(Bool(data=True))
    world.start(DRILL)
    world.joints.publish(joint_state(['j'] * 6, world.now().to_msg(), [0, 0, 0.12, 0, 0, 0]))

    world.sim_event('instrument_collision', 'instrument', 'PSM2')
    world.sim_event('excessive_force', 'target', 'ball')
    world.sim_event('drop', 'movable', 'ball')
    world.sim_event('placed', 'movable', 'ball')                # not a drop
    world.sim_event('contact_begin', 'target', 'decoy')         # scenario_manager: missed
    world.sim_event('contact_end', 'target', 'decoy')
    wanted = ['instrument_collisions', 'excessive_force', 'drops', 'missed_targets']
    assert world.wait(lambda: sorted(world.penalty_names()) == sorted(wanted)), \
        world.penalty_names()
    assert any(json.loads(m.data)['type'] == 'missed_target' for _, m in world.events)

    # 0.5 m master box diagonal: corners (0.2, -0.1, -0.2) and (0.5, 0.3, -0.2)
    for k in range(11):
        xyz = [0.2 + 0.03 * k, -0.1 + 0.04 * k, -0.2]
        world.mtmr.publish(pose_stamped(transform(None, xyz), 'HRSV', world.now().to_msg()))
    assert world.wait(lambda: world.live('master_workspace_range') ==
                      pytest.approx(0.5, abs=1e-6))
    # what the analytics took, per topic, as bringup reads it before it starts a session
    assert world.wait(lambda: latest(world.heard).get('topics', {}).get(
        '/MTMR/measured_cp') == 11), latest(world.heard)
    assert latest(world.heard)['topics']['/PSM1/measured_js'] == 1
    assert '/footpedals/coag' not in latest(world.heard)['topics']

    out_since = world.now().nanoseconds
    world.in_view.publish(Bool(data=False))
    assert world.wait(lambda: (world.live('instruments_out_of_view') or 0) >= 1.5)
    out_s = (world.now().nanoseconds - out_since) / 1e9
    world.in_view.publish(Bool(data=True))
    back_s = (world.now().nanoseconds - out_since) / 1e9

    pressed = world.pedal(1)
    assert world.wait(lambda: (world.live('misapplied_energy') or 0) >= 0.5)
    released = world.pedal(0)
    assert world.wait(lambda: world.live('misapplied_energy') ==
                      pytest.approx((released - pressed) / 1e9, abs=1e-6))

    world.sim_event('contact_begin', 'target', 'ball')          # the step: passed
    assert world.wait(lambda: latest(world.status).get('state') == 'passed')
    final, from_file = final_and_summary(observer, summary)
    assert from_file == final
    assert final['state'] == 'passed'
    rules = {p['name']: p for p in final['penalties']}
    for name, count, points in (('instrument_collisions', 1, 3.0), ('excessive_force', 1, 3.0),
                                ('drops', 1, 6.0), ('missed_targets', 1, 4.0)):
        assert (rules[name]['value'], rules[name]['points']) == (count, points), name
    assert rules['drops']['points'] > rules['excessive_force']['points']
    assert rules['master_workspace_range']['value'] == pytest.approx(0.5, abs=1e-6)
    assert rules['master_workspace_range']['points'] == pytest.approx(10.0, abs=1e-4)
    out_of_view = rules['instruments_out_of_view']
    assert out_s <= out_of_view['value'] + 0.01 and out_of_view['value'] <= back_s + 0.01
    assert out_of_view['points'] == pytest.approx(max(0.0, out_of_view['value'] - 1.0), abs=1e-6)
    energy = rules['misapplied_energy']
    assert energy['value'] == pytest.approx((released - pressed) / 1e9, abs=1e-6)
    assert energy['points'] == pytest.approx(2.0 * energy['value'], abs=1e-5)
    assert final['penalty_points'] == pytest.approx(sum(p['points'] for p in final['penalties']))
    assert final['total'] == pytest.approx(final['efficiency_points'] - final['penalty_points'])
    assert final['total'] > 0


def test_a_broken_pane_fails_the_run_at_once_and_scores_zero(launcher, observer, tmp_path):
    summary = tmp_path / 'score.json'
    launcher.start('scenario_manager', params=['autostart:=false'])
    launcher.start('analytics', params=[f'summary_path:={summary}'])
    world = World(observer)
    world.start('wrist_articulation_1')
    world.sim_event('glass_broken', 'glass', 'glass_front')
    assert world.wait(lambda: latest(world.status).get('state') == 'failed')
    failed = next(json.loads(m.data) for _, m in world.events
                  if json.loads(m.data)['type'] == 'failed')
    assert failed['reason'] == 'glass_broken: glass_front'
    assert failed['repetition'] == 1 and failed['elapsed_s'] < 5.0
    final, from_file = final_and_summary(observer, summary)
    assert from_file == final
    assert final['state'] == 'failed' and final['total'] == 0.0
    assert [p['name'] for p in final['penalties']][-7:] == [
        'instrument_collisions', 'excessive_force', 'instruments_out_of_view',
        'master_workspace_range', 'drops', 'missed_targets', 'misapplied_energy']
