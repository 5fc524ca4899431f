"""The da Vinci Skills Simulator penalty metrics: each one's value and points from
synthetic stamped inputs, thresholds, the run's bounds, delivery order, and a bag scored
offline as the live node scores it."""
import dataclasses
import json
import random
from pathlib import Path

import numpy as np
import pytest

from isle_academy_ros.interfaces.codec import to_text
from isle_academy_ros.analytics.penalty_metrics import ConditionTime, metric_points
from isle_academy_ros.analytics.score_keeper import ScoreKeeper
from isle_academy_ros.analytics.scoring import SessionScorer
from isle_academy_ros.robot.kinematics import PSM_CHAIN, link_frames
from isle_academy_ros.scenarios.definition import PENALTY_METRICS, MetricRule, \
    definition_to_json, load_scenario
from corridors import scenario_event as typed_scenario_event, sim_event as typed_sim_event

SCENARIO = Path(__file__).resolve().parents[2] / 'config/scenarios/wrist_articulation_1.yaml'
S = 1_000_000_000


def ns(t):
    return int(round(t * S))


def frames(q):
    return link_frames(PSM_CHAIN, q)


def scenario_event(kind, t, **extra):
    return typed_scenario_event(kind, stamp_ns=ns(t), **extra)


def sim_event(kind, t, role='target', instrument='PSM1', body='ball', part='jaw_1'):
    return typed_sim_event(kind, stamp_ns=ns(t), role=role, instrument=instrument, body=body,
                           part=part)


#: The rules these tests assume (the shipped file's may be tuned): (threshold, points per unit).
RULES = {'instrument_collisions': (0.0, 3.0), 'excessive_force': (0.0, 3.0),
         'instruments_out_of_view': (1.0, 1.0), 'master_workspace_range': (0.25, 40.0),
         'drops': (0.0, 6.0), 'missed_targets': (0.0, 4.0), 'misapplied_energy': (0.0, 2.0)}


@pytest.fixture
def shipped():
    return load_scenario(SCENARIO)


@pytest.fixture
def definition(shipped):
    """Wrist Articulation 1 with the penalty rules of :data:`RULES`."""
    return dataclasses.replace(shipped, metrics=tuple(
        MetricRule(name, *RULES[name]) for name in PENALTY_METRICS))


def with_rule(definition, name, **changes):
    metrics = tuple(dataclasses.replace(m, **changes) if m.name == name else m
                    for m in definition.metrics)
    return dataclasses.replace(definition, metrics=metrics)


def penalty(final, name):
    return next(p for p in final['penalties'] if p['name'] == name)


def run(definition, inputs, start=1.0, end=10.0, outcome='passed'):
    """Feed ``inputs`` ((kind, args...) tuples) into a scorer whose run goes from ``start``
    to ``end`` (s); its final breakdown."""
    scorer = SessionScorer(definition, frames)
    scorer.on_scenario_event(scenario_event('started', start))
    feed(scorer, inputs)
    return scorer.on_scenario_event(scenario_event(outcome, end))


def feed(scorer, inputs):
    for kind, *args in inputs:
        if kind == 'sim':
            scorer.on_sim_event(args[0])
        elif kind == 'scenario':
            scorer.on_scenario_event(args[0])
        elif kind == 'view':
            scorer.on_in_view(args[0], args[1], ns(args[2]))
        elif kind == 'pedal':
            scorer.on_pedal(args[0], args[1], ns(args[2]))
        elif kind == 'master':
            scorer.on_master_position(args[0], args[1], ns(args[2]))


def test_a_metric_costs_its_points_per_unit_above_its_threshold_only():
    rule = MetricRule('instruments_out_of_view', threshold=1.0, points_per_unit=2.0)
    assert metric_points(rule, 0.4) == 0.0
    assert metric_points(rule, 1.0) == 0.0
    assert metric_points(rule, 3.5) == pytest.approx(5.0)


def test_condition_time_counts_only_after_the_start_and_clamps_late_changes():
    clock = ConditionTime(start_ns=ns(1.0))
    clock.set(ns(0.5), True)           # before the start: holds from the start on
    clock.set(ns(2.0), False)
    clock.set(ns(3.0), True)
    clock.set(ns(2.5), False)          # late: taken as happening at 3.0
    assert clock.seconds(ns(9.0)) == pytest.approx(1.0)
    assert clock.episodes == 1
    clock.set(ns(4.0), True)
    assert clock.seconds(ns(5.0)) == pytest.approx(2.0)
    assert clock.episodes_until(ns(5.0)) == 2


def test_every_penalty_metric_is_listed_with_its_rule_unit_and_points(definition):
    final = run(definition, [])
    names = [p['name'] for p in final['penalties']]
    assert names == [p.name for p in definition.penalties] + list(PENALTY_METRICS)
    for name, unit in PENALTY_METRICS.items():
        entry = penalty(final, name)
        rule = next(m for m in definition.metrics if m.name == name)
        assert entry['unit'] == unit and entry['value'] == 0
        assert (entry['threshold'], entry['points_per_unit']) == \
            (rule.threshold, rule.points_per_unit)
        assert entry['points'] == 0.0 and 'count' in entry
    assert final['total'] == pytest.approx(100.0)


def test_collisions_excessive_forces_drops_and_missed_targets_are_counted_inside_the_run(
        definition):
    inputs = [('sim', sim_event('instrument_collision', 0.5, role='instrument')),  # before
              ('sim', sim_event('instrument_collision', 2.0, role='instrument')),
              ('sim', sim_event('instrument_collision', 2.1, role='camera', instrument='PSM2')),
              ('sim', sim_event('excessive_force', 3.0)),
              ('sim', sim_event('drop', 4.0, role='movable', body='block')),
              ('sim', sim_event('placed', 4.5, role='movable', body='block')),  # not a drop
              ('scenario', scenario_event('missed_target', 5.0, body='ball')),
              ('sim', sim_event('drop', 11.0, role='movable', body='block'))]   # after
    final = run(definition, inputs)
    rules = {m.name: m for m in definition.metrics}
    expected = {'instrument_collisions': 2, 'excessive_force': 1, 'drops': 1,
                'missed_targets': 1}
    for name, count in expected.items():
        entry = penalty(final, name)
        assert entry['value'] == entry['count'] == count, name
        assert entry['points'] == pytest.approx(count * rules[name].points_per_unit), name
    assert final['penalty_points'] == pytest.approx(sum(
        count * rules[name].points_per_unit for name, count in expected.items()))
    assert final['total'] == pytest.approx(100.0 - final['penalty_points'])


def test_a_count_metric_is_free_up_to_its_threshold(definition):
    definition = with_rule(definition, 'excessive_force', threshold=1.0)
    scorer = SessionScorer(definition, frames)
    scorer.on_scenario_event(scenario_event('started', 0.0))
    first = scorer.on_sim_event(sim_event('excessive_force', 1.0))
    second = scorer.on_sim_event(sim_event('excessive_force', 2.0))
    assert (first['penalty'], first['points']) == ('excessive_force', 0.0)
    assert second['points'] == 3.0
    assert [p['penalty'] for p in scorer.take_penalty_events()] == ['excessive_force'] * 2
    final = scorer.on_scenario_event(scenario_event('passed', 3.0))
    assert penalty(final, 'excessive_force')['points'] == pytest.approx(3.0)


def test_with_the_shipped_rules_a_drop_costs_more_than_an_excessive_force(shipped):
    definition = shipped
    drop = run(definition, [('sim', sim_event('drop', 2.0, role='movable', body='block'))])
    force = run(definition, [('sim', sim_event('excessive_force', 2.0))])
    assert penalty(drop, 'drops')['points'] > penalty(force, 'excessive_force')['points'] > 0
    assert drop['total'] < force['total']


def test_time_out_of_view_is_that_of_the_scenario_instrument_inside_the_run(definition):
    inputs = [('view', 'PSM1', False, 0.5),   # out before the start: counts from 1.0
              ('view', 'PSM1', True, 2.0),
              ('view', 'PSM2', False, 2.5),   # not the scenario's instrument
              ('view', 'PSM1', False, 4.0),
              ('view', 'PSM1', False, 4.1),   # repeated at the scene rate
              ('view', 'PSM1', True, 6.5),
              ('view', 'PSM1', False, 9.5)]   # still out at the end (10.0)
    entry = penalty(run(definition, inputs), 'instruments_out_of_view')
    assert entry['value'] == pytest.approx(1.0 + 2.5 + 0.5)
    assert entry['count'] == 3 and entry['unit'] == 's'
    assert entry['points'] == pytest.approx((4.0 - 1.0) * 1.0)


def test_with_a_step_on_psm2_both_instruments_count_for_the_view_and_the_energy(definition):
    """A step naming PSM2 (a handover): the time out of view counts while either
    instrument is out, and the energy is applied to a target by either."""
    grasp = dataclasses.replace(definition.steps[-1], kind='grasp', instrument='PSM2')
    both = dataclasses.replace(definition, steps=(*definition.steps, grasp))
    view = [('view', 'PSM1', False, 2.0), ('view', 'PSM1', True, 3.0),
            ('view', 'PSM2', False, 2.5), ('view', 'PSM2', True, 4.0)]
    assert penalty(run(both, view), 'instruments_out_of_view')['value'] == \
        pytest.approx(2.0)                                  # out from 2.0 until 4.0
    assert penalty(run(definition, view), 'instruments_out_of_view')['value'] == \
        pytest.approx(1.0), 'PSM2 does not count where no step names it'
    energy = [('sim', sim_event('contact_begin', 2.0, instrument='PSM2')),
              ('pedal', 'coag', True, 3.0), ('pedal', 'coag', False, 4.0),
              ('sim', sim_event('contact_end', 5.0, instrument='PSM2'))]
    assert penalty(run(both, energy), 'misapplied_energy')['value'] == 0.0
    assert penalty(run(definition, energy), 'misapplied_energy')['value'] == \
        pytest.approx(1.0)


def test_an_instrument_never_reported_is_taken_as_in_view(definition):
    assert penalty(run(definition, [('view', 'PSM2', False, 2.0)]),
                   'instruments_out_of_view')['value'] == 0.0


def test_master_workspace_range_is_the_larger_box_diagonal_inside_the_run(definition):
    inputs = [('master', 'MTMR', (5.0, 5.0, 5.0), 0.5),          # before the start
              ('master', 'MTMR', (0.3, 0.0, -0.2), 2.0),
              ('master', 'MTMR', (0.6, 0.1, -0.2), 3.0),
              ('master', 'MTMR', (0.4, -0.1, 0.0), 4.0),
              ('master', 'MTML', (0.3, 0.2, -0.2), 2.0),
              ('master', 'MTML', (0.35, 0.2, -0.2), 3.0),
              ('master', 'MTML', (9.0, 9.0, 9.0), 12.0)]          # after the end
    entry = penalty(run(definition, inputs), 'master_workspace_range')
    diagonal = 0.412           # ‖(0.3, 0.2, 0.2)‖ = 0.41231 m, to the mm
    assert entry['value'] == pytest.approx(diagonal) and entry['unit'] == 'm'
    assert entry['masters_m'] == {'MTML': pytest.approx(0.05), 'MTMR': pytest.approx(diagonal)}
    assert entry['points'] == pytest.approx((diagonal - 0.25) * 40.0)
    assert entry['count'] == 1           # masters over the threshold


def test_energy_is_misapplied_while_a_pedal_is_down_away_from_a_target(definition):
    inputs = [('pedal', 'coag', True, 2.0),
              ('sim', sim_event('contact_begin', 2.5)),               # on the target
              ('sim', sim_event('contact_begin', 2.6, role='glass', body='glass_front')),
              ('sim', sim_event('contact_end', 3.0)),                 # off it again
              ('pedal', 'coag', False, 3.5),
              ('sim', sim_event('contact_begin', 4.0, instrument='PSM2')),  # not PSM1
              ('pedal', 'bicoag_left', True, 4.5),
              ('pedal', 'clutch', True, 4.6),                         # not an energy pedal
              ('pedal', 'bicoag_left', False, 5.0),
              ('sim', sim_event('contact_begin', 6.0)),
              ('scenario', scenario_event('repetition_completed', 6.5)),  # its props go
              ('pedal', 'coag', True, 7.0),
              ('pedal', 'coag', False, 7.4)]
    entry = penalty(run(definition, inputs), 'misapplied_energy')
    assert entry['value'] == pytest.approx(0.5 + 0.5 + 0.5 + 0.4)
    assert entry['count'] == 4 and entry['unit'] == 's'
    assert entry['points'] == pytest.approx(1.9 * 2.0)


def test_the_final_does_not_depend_on_the_order_the_inputs_arrived_in(definition):
    inputs = [('view', 'PSM1', k % 3 != 0, 1.0 + 0.3 * k) for k in range(20)] + \
        [('pedal', 'coag', k % 2 == 0, 1.1 + 0.45 * k) for k in range(14)] + \
        [('master', 'MTMR', (0.01 * k, 0.02 * np.sin(k), 0.0), 1.0 + 0.1 * k)
         for k in range(60)] + \
        [('sim', sim_event('contact_begin' if k % 2 == 0 else 'contact_end', 1.2 + 0.7 * k))
         for k in range(10)] + \
        [('sim', sim_event('excessive_force', 3.3)), ('sim', sim_event('drop', 5.1)),
         ('scenario', scenario_event('missed_target', 4.4, body='ball'))]
    shuffled = list(inputs)
    random.Random(7).shuffle(shuffled)
    ordered, reordered = run(definition, inputs), run(definition, shuffled)
    assert ordered == reordered
    assert all(penalty(ordered, n)['value'] > 0 for n in PENALTY_METRICS
               if n != 'instrument_collisions')


def test_the_live_breakdown_tallies_the_timed_metrics_up_to_now(definition):
    scorer = SessionScorer(definition, frames)
    scorer.on_in_view('PSM1', False, ns(0.5))             # kept before the start
    scorer.on_scenario_event(scenario_event('started', 1.0))
    scorer.on_pedal('coag', True, ns(2.0))
    scorer.on_master_position('MTMR', (0.0, 0.0, 0.0), ns(1.5))
    scorer.on_master_position('MTMR', (0.3, 0.4, 0.0), ns(2.5))
    live = scorer.breakdown(ns(4.0))
    assert live['state'] == 'running'
    assert penalty(live, 'instruments_out_of_view')['value'] == pytest.approx(3.0)
    assert penalty(live, 'misapplied_energy')['value'] == pytest.approx(2.0)
    assert penalty(live, 'master_workspace_range')['value'] == pytest.approx(0.5)
    assert live['total'] == pytest.approx(100.0 - live['penalty_points'])


def test_a_failed_run_scores_zero_but_lists_every_metric(definition):
    final = run(definition, [('sim', sim_event('drop', 2.0, role='movable', body='block')),
                             ('view', 'PSM1', False, 3.0)], outcome='failed')
    assert final['state'] == 'failed' and final['total'] == 0.0
    assert penalty(final, 'drops')['points'] == 6.0
    assert penalty(final, 'instruments_out_of_view')['value'] == pytest.approx(7.0)
    assert final['penalty_points'] == pytest.approx(6.0 + 6.0)


def test_a_definition_without_penalty_metrics_scores_as_before(definition):
    old = definition_to_json(definition)
    del old['metrics']
    keeper = ScoreKeeper()
    keeper.on_definition(json.dumps(old))
    keeper.on_scenario_event(scenario_event('started', 0.0))
    keeper.on_sim_event(sim_event('drop', 1.0))
    keeper.on_scenario_event(scenario_event('passed', 2.0))
    final = keeper.finish()
    assert [p['name'] for p in final['penalties']] == ['glass_contact', 'environment_collision']


# -- the keeper: ROS messages, send times, waiting for the streams ----------------------
def pose(t, xyz):
    from geometry_msgs.msg import PoseStamped

    from isle_academy_ros.shell.messages import ns_to_stamp
    msg = PoseStamped()
    msg.header.stamp = ns_to_stamp(ns(t))
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = xyz
    return msg


def joy(t, value):
    from sensor_msgs.msg import Joy

    from isle_academy_ros.shell.messages import ns_to_stamp
    msg = Joy(buttons=[value])
    msg.header.stamp = ns_to_stamp(ns(t))
    return msg


def started_keeper(definition, live_tally=True):
    from std_msgs.msg import String
    keeper = ScoreKeeper(live_tally=live_tally)
    keeper.feed('/scenario/definition', String(data=json.dumps(definition_to_json(definition))))
    keeper.feed('/scenario/events', String(data=to_text(scenario_event('started', 1.0))))
    return keeper


def test_the_keeper_routes_masters_pedals_and_in_view_with_their_times(definition):
    from std_msgs.msg import Bool, String
    keeper = started_keeper(definition)
    keeper.feed('/MTMR/measured_cp', pose(1.5, (0.1, 0.0, 0.0)))
    keeper.feed('/MTMR/measured_cp', pose(2.0, (0.5, 0.0, 0.0)))
    keeper.feed('/footpedals/coag', joy(2.0, 1))
    keeper.feed('/footpedals/coag', joy(2.5, 2))         # the quick tap, at the release
    keeper.feed('/PSM1/in_view', Bool(data=False), ns(3.0))
    keeper.feed('/PSM1/in_view', Bool(data=True))         # no send time: dropped
    assert keeper.dropped_samples == 1
    keeper.feed('/scenario/events', String(data=to_text(scenario_event('passed', 4.0))))
    assert keeper.ending                                  # the streams' samples may lag
    keeper.feed('/footpedals/coag', joy(4.1, 0))
    assert keeper.ending                                  # MTMR has not passed the end
    keeper.feed('/MTMR/measured_cp', pose(3.9, (0.9, 0.0, 0.0)))   # late, inside
    keeper.feed('/MTMR/measured_cp', pose(4.2, (2.0, 0.0, 0.0)))   # after the end
    final = keeper.final
    assert final is not None and not keeper.ending
    assert penalty(final, 'master_workspace_range')['value'] == pytest.approx(0.8)
    assert penalty(final, 'misapplied_energy')['value'] == pytest.approx(0.5)
    assert penalty(final, 'instruments_out_of_view')['value'] == pytest.approx(1.0)


def test_on_simulated_time_the_latest_clock_times_in_view(definition):
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Bool, String

    from isle_academy_ros.shell.messages import ns_to_stamp
    keeper = started_keeper(definition)
    wall = 1_800_000_000 * S
    keeper.feed('/clock', Clock(clock=ns_to_stamp(ns(2.0))))
    keeper.feed('/PSM1/in_view', Bool(data=False), wall)
    keeper.feed('/clock', Clock(clock=ns_to_stamp(ns(5.0))))
    keeper.feed('/PSM1/in_view', Bool(data=True), wall + 1)
    keeper.feed('/scenario/events', String(data=to_text(scenario_event('aborted', 6.0))))
    final = keeper.finish()
    assert penalty(final, 'instruments_out_of_view')['value'] == pytest.approx(3.0)


def test_the_keeper_hands_out_the_live_penalty_events_of_every_count_metric(definition):
    from std_msgs.msg import String
    keeper = started_keeper(definition)
    for event in (sim_event('instrument_collision', 2.0, role='instrument'),
                  sim_event('excessive_force', 2.1), sim_event('drop', 2.2, role='movable'),
                  sim_event('contact_begin', 2.3, role='glass', body='glass_front')):
        keeper.feed('/sim/events', String(data=to_text(event)))
    keeper.feed('/scenario/events', String(data=to_text(
        scenario_event('missed_target', 2.4, body='ball', reason='another target'))))
    taken = keeper.take_penalty_events()
    assert [(p['penalty'], p['points']) for p in taken] == [
        ('instrument_collisions', 3.0), ('excessive_force', 3.0), ('drops', 6.0),
        ('glass_contact', 5.0), ('missed_targets', 4.0)]
    assert taken[-1]['body'] == 'ball' and taken[0]['elapsed_s'] == pytest.approx(1.0)
    assert keeper.take_penalty_events() == []


def test_a_bag_scores_offline_what_the_keeper_scored_live(definition, tmp_path):
    """In view is timed by the publisher's source time, which the bag keeps as the
    publish time: offline equals live exactly, though the receive times differ."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool, String

    from isle_academy_ros.analytics.rescore import score_bag
    from isle_academy_ros.environment import prepare_ros_environment
    from isle_academy_ros.recording.bag_qos import OfferedQos
    from isle_academy_ros.recording.bag_writer import BagWriter
    from isle_academy_ros.recording.definitions import DefinitionCache
    from isle_academy_ros.shell.messages import ns_to_stamp
    prepare_ros_environment()
    t0 = 1_800_000_000 * S

    def at(t):
        return t0 + ns(t)
    rows = [(at(0.1), at(0.1), '/scenario/definition',
             String(data=json.dumps(definition_to_json(definition)))),
            (at(1.0), at(1.0), '/scenario/events',
             String(data=to_text(typed_scenario_event('started', stamp_ns=at(1.0)))))]
    for k in range(81):
        t = 1.0 + 0.1 * k
        rows.append((at(t) + 700_000, at(t), '/PSM1/in_view', Bool(data=not 20 <= k < 45)))
        rows.append((at(t) + 300_000, at(t), '/MTMR/measured_cp',
                     pose(0, (0.4 * np.sin(k / 9), 0.05, 0.0))))
        rows[-1][3].header.stamp = ns_to_stamp(at(t))
        rows.append((at(t) + 200_000, at(t), '/footpedals/coag', joy(0, int(30 <= k < 40))))
        rows[-1][3].header.stamp = ns_to_stamp(at(t))
        js = JointState(name=list(PSM_CHAIN.joint_names),
                        position=[0.1 * np.sin(t), 0.0, 0.12, 0.0, 0.0, 0.0])
        js.header.stamp = ns_to_stamp(at(t))
        rows.append((at(t) + 100_000, at(t), '/PSM1/measured_js', js))
    for t, event in ((3.0, sim_event('excessive_force', 0)), (4.0, sim_event('drop', 0))):
        event = dataclasses.replace(event, stamp_ns=at(t))
        rows.append((at(t), at(t), '/sim/events', String(data=to_text(event))))
    end = typed_scenario_event('passed', stamp_ns=at(8.5))
    rows.append((at(8.5) + 50_000, at(8.5), '/scenario/events', String(data=to_text(end))))
    rows.sort(key=lambda r: r[0])
    types = {'/PSM1/in_view': 'std_msgs/msg/Bool', '/MTMR/measured_cp':
             'geometry_msgs/msg/PoseStamped', '/footpedals/coag': 'sensor_msgs/msg/Joy',
             '/PSM1/measured_js': 'sensor_msgs/msg/JointState'}
    definitions = DefinitionCache()
    with BagWriter(tmp_path / 'run') as bag:
        for topic in dict.fromkeys(r[2] for r in rows):
            bag.add_topic(topic, definitions.definition(types.get(topic, 'std_msgs/msg/String')),
                          [OfferedQos()])
        for log_ns, publish_ns, topic, msg in rows:
            bag.write(topic, serialize_message(msg), log_ns, publish_ns)

    live = ScoreKeeper(live_tally=True)       # as the node: source time for in_view
    for _, publish_ns, topic, msg in rows:
        live.feed(topic, msg, publish_ns)
    live.finish()
    offline = score_bag(tmp_path / 'run').final
    assert offline == live.final
    assert penalty(offline, 'instruments_out_of_view')['value'] == pytest.approx(2.5)
    assert penalty(offline, 'misapplied_energy')['value'] == pytest.approx(1.0)
    assert penalty(offline, 'drops')['count'] == 1
    assert penalty(offline, 'master_workspace_range')['value'] > 0.5
