"""bringup's command line and how it starts each node."""
import dataclasses

import pytest

from isle_academy_ros.analytics.breakdown import format_breakdown
from isle_academy_ros.interfaces.breakdown import FinalBreakdown, MetricLine, PenaltyLine
from isle_academy_ros.bringup import cli
from isle_academy_ros.bringup.cli import Bringup, flowing_streams, parse_args, \
    unheard_streams
from isle_academy_ros.bringup.graph import GRAPH


def test_defaults_run_the_wrist_articulation_scenario_with_every_node():
    args = parse_args([])
    assert args.scenario == 'wrist_articulation_1' and args.without == [] and not args.no_record


def test_without_takes_a_comma_list_and_rejects_unknown_nodes(capsys):
    assert parse_args(['--without', 'trainee,master_input']).without == ['trainee', 'master_input']
    with pytest.raises(SystemExit):
        parse_args(['--without', 'trainee,no_such_node'])
    assert "unknown node(s) ['no_such_node']" in capsys.readouterr().err


def test_domain_ids_outside_the_safe_range_are_refused(capsys):
    with pytest.raises(SystemExit):
        parse_args(['--domain-id', '250'])
    assert '--domain-id must be in 0..101' in capsys.readouterr().err


def test_each_node_gets_its_parameter_files_and_the_session_settings(tmp_path):
    bringup = Bringup(parse_args(['--scenario', 'wrist_articulation_1', '--session-name', 's1',
                                  '--bag-root', str(tmp_path)]))
    by_name = {node.executable: bringup.node_argv(node) for node in GRAPH}
    for node in GRAPH:
        argv = by_name[node.executable]
        files = [argv[i + 1] for i, a in enumerate(argv) if a == '--params-file']
        assert [f.rsplit('/', 1)[1] for f in files] == list(node.param_files)
    assert 'autostart:=false' in by_name['scenario_manager']
    assert 'session_name:=s1' in by_name['recorder']
    assert f'summary_path:={tmp_path}/s1/score.json' in by_name['analytics']


def test_trainee_params_reach_the_trainee_after_its_parameter_files_and_no_other_node():
    bringup = Bringup(parse_args(['--trainee-param', 'skill.level:=0.2',
                                  '--trainee-param', 'practice.run:=3']))
    by_name = {node.executable: bringup.node_argv(node) for node in GRAPH}
    trainee = by_name['trainee']
    last_file = max(i for i, a in enumerate(trainee) if a == '--params-file')
    assert trainee[last_file + 2:] == ['-p', 'skill.level:=0.2', '-p', 'practice.run:=3']
    others = [a for name, argv in by_name.items() if name != 'trainee' for a in argv]
    assert 'skill.level:=0.2' not in others and 'practice.run:=3' not in others


def test_a_trainee_param_without_name_and_value_or_without_a_trainee_is_refused(capsys):
    for bad in ('skill.level=0.2', ':=0.2', 'skill level:=0.2'):
        with pytest.raises(SystemExit):
            parse_args(['--trainee-param', bad])
        assert 'expected NAME:=VALUE' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parse_args(['--without', 'trainee', '--trainee-param', 'skill.level:=0.2'])
    assert 'the trainee is not started' in capsys.readouterr().err


def test_without_recording_analytics_writes_no_summary_and_summary_json_is_bringups_own(
        tmp_path):
    args = parse_args(['--no-record', '--summary-json', str(tmp_path / 'final.json')])
    analytics = next(node for node in GRAPH if node.executable == 'analytics')
    assert not any(a.startswith('summary_path:=') for a in Bringup(args).node_argv(analytics))
    assert args.summary_json == tmp_path / 'final.json'
    assert parse_args([]).summary_json is None


def test_the_final_breakdown_prints_every_metric_and_the_total():
    final = FinalBreakdown('t', 'T', 'passed', 'all repetitions completed', 3, 3,
                           (MetricLine('time', 12.5, 's', 50.0, 50.0),),
                           (PenaltyLine('glass_contact', 2, 5.0, 10.0),), 50.0, 10.0, 40.0)
    text = format_breakdown(final)
    assert 'time' in text and 'glass_contact' in text and '40.00' in text
    failed = format_breakdown(dataclasses.replace(final, state='failed', total=0.0,
                                                  reason='time limit exceeded'))
    assert '(failed: time limit exceeded, 3/3 repetitions)' in failed


@pytest.mark.graph
def test_a_command_line_override_wins_over_every_parameter_file(ros_domain):
    """rcl ranks a node's own YAML above `-p` when a shared `/**` file comes before it;
    the graph's file order must keep `-p` (what users type) on top."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node

    from isle_academy_ros.config import share_path
    trainee = next(node for node in GRAPH if node.executable == 'trainee')
    argv = ['trainee', '--ros-args']
    for name in trainee.param_files:
        argv += ['--params-file', str(share_path('config', name))]
    argv += ['-p', 'rate_hz:=50.0']
    context = Context()
    rclpy.init(args=argv, context=context, domain_id=ros_domain)
    try:
        node = Node('trainee', context=context)
        assert node.declare_parameter('rate_hz', 1.0).value == 50.0
        assert node.declare_parameter('console_pose_xyz_yaw', [0.0]).value == [0.45, 0.0, 0.0, 0.0]
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_the_console_with_tracked_feet_keeps_the_pedal_nodes_and_tells_the_bridge(capsys):
    from isle_academy_ros.bringup.graph import CONSOLE_NODE
    page = parse_args(['--console'])
    assert {'trainee', 'feet_trackers', 'pedal_detector'} <= set(page.without)
    assert 'pedals_from:=feet' not in Bringup(page).node_argv(CONSOLE_NODE)
    feet = parse_args(['--console', '--tracked-feet'])
    assert 'trainee' in feet.without
    assert not {'feet_trackers', 'pedal_detector'} & set(feet.without)
    bridge = Bringup(feet).node_argv(CONSOLE_NODE)
    assert 'pedals_from:=feet' in bridge
    files = [bridge[i + 1].rsplit('/', 1)[1] for i, a in enumerate(bridge) if a == '--params-file']
    assert files == ['bridge.yaml', 'console.yaml']    # the tracker ids of the feet
    with pytest.raises(SystemExit):
        parse_args(['--tracked-feet'])
    assert '--tracked-feet goes with --console' in capsys.readouterr().err


def test_a_session_waits_until_every_listener_has_heard_every_expected_stream():
    expected = ['/PSM1/measured_js', '/MTMR/measured_cp']
    heard_by = {'recorder': {'/PSM1/measured_js': 3, '/MTMR/measured_cp': 1},
                'analytics': {'/PSM1/measured_js': 2, '/MTMR/measured_cp': 0}}
    assert unheard_streams(expected, heard_by) == ['/MTMR/measured_cp (analytics)']
    assert unheard_streams(expected, {'recorder': {}}) == [
        '/PSM1/measured_js (recorder)', '/MTMR/measured_cp (recorder)']
    heard_by['analytics']['/MTMR/measured_cp'] = 1
    assert unheard_streams(expected, heard_by) == []
    assert unheard_streams(expected, {}) == []     # neither recorder nor analytics runs


def test_a_session_waits_for_the_masters_the_emulated_trainee_drives_not_for_a_persons():
    arms = {'/PSM1/measured_js', '/PSM2/measured_js'}
    masters = {'/MTMR/measured_cp', '/MTML/measured_cp'}
    graph = {'arm_sim', 'pedal_detector', 'master_input', 'trainee', 'recorder'}
    flowing = flowing_streams(graph)
    assert arms | masters <= flowing
    assert any(t.startswith('/footpedals/') for t in flowing)
    # the console: a person's masters and pedals publish nothing until touched
    console = graph - {'trainee', 'pedal_detector'} | {'bridge'}
    assert flowing_streams(console) == arms
    assert flowing_streams(graph - {'master_input'}) & masters == set()
    assert flowing_streams(set()) == set()


class ManagerThatMissesStarts:
    """Stands in for bringup's session monitor: the scenario manager shows the run taken
    only from the ``takes``-th start sent (never when None)."""

    def __init__(self, takes):
        self.takes, self.sent = takes, []

    def send_start(self, scenario):
        self.sent.append(scenario)

    def run_begun(self, scenario):
        return self.takes is not None and len(self.sent) >= self.takes


def test_a_start_not_shown_taken_is_sent_again_until_it_is_and_then_no_more(
        monkeypatch, capsys):
    monkeypatch.setattr(cli, 'START_RESEND_S', 0.01)
    bringup = Bringup(parse_args([]))
    manager = ManagerThatMissesStarts(takes=3)
    assert bringup.start_run(manager, 'sea_spikes_1')
    assert manager.sent == ['sea_spikes_1'] * 3
    said = capsys.readouterr().out
    assert said.count('sent it again') == 2 and '[bringup] sent start sea_spikes_1' in said
    first_time = ManagerThatMissesStarts(takes=1)
    assert bringup.start_run(first_time, 'sea_spikes_1') and len(first_time.sent) == 1


def test_a_start_never_taken_gives_up_after_its_stage_wait_and_says_so(monkeypatch, capsys):
    monkeypatch.setattr(cli, 'START_RESEND_S', 0.01)
    monkeypatch.setattr(cli, 'STAGE_WAITS', dataclasses.replace(cli.STAGE_WAITS,
                                                                run_started_s=0.3))
    manager = ManagerThatMissesStarts(takes=None)
    assert not Bringup(parse_args([])).start_run(manager, 'sea_spikes_1')
    assert len(manager.sent) > 3
    assert 'timed out after 0.3 s waiting for the scenario manager to start sea_spikes_1' in \
        capsys.readouterr().out
