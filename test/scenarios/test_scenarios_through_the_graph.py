"""The shipped scenarios, performed by the expert trainee through the full graph.

The graph and headless lockstep are one composition with two executors (see
test/bringup/test_one_wiring.py), and every one of the fourteen scenarios is played by the
expert headless with the same assertions (test/bringup/test_lockstep_sessions.py). Here
every one of them is played through the graph as well, so that every path an exercise's
work takes through the topics is exercised: touches and the clutch (Clutch 1), the camera
pedal and the scope pedal moving the ECM (Camera 0, Camera Targeting 1), the energy pedals
(Energy Switching 1), grasp, carry and place through the jaw topics (Sea Spikes, Ring
Tower Transfer), following a wire (Roller Coaster); and the wrist turned to touch (Wrist
Articulation 1 and 2, the second with the camera found and the clutch used; recorded, their
wrist joints read back from the bag); the arm-switch pedal handing the right master to
PSM2 (Arm Switch, recorded); both hands, the ring handed from PSM1 to PSM2 (Ring Handover,
recorded). A novice's penalties go through the graph in the energy test below.

Each test runs bringup on simulated time (every node a process, the trainee driving the
arms through its devices only) and reads the final breakdown bringup received on
``/score/final``: the run passes, every repetition completed, and it scores well.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.decoding import decoded_messages
from isle_academy_ros.scenarios.definition import list_scenarios, load_scenario
from isle_academy_ros.study.calibration import CalibrationRule
from ros_harness import REPO, logs_tail, ros_environment
from wrist import farthest_tip_m, jaws_turn_deg

pytestmark = [pytest.mark.graph, pytest.mark.slow]

BRINGUP = Path(sys.prefix) / 'bin' / 'bringup'
SCENARIOS = REPO / 'config' / 'scenarios'
#: An expert loses only a few points: penalties they happen to take and little time.
EXPERT_MINIMUM_TOTAL = 70.0
#: Wall seconds a session may take at most (a last guard: sessions are bounded on their
#: simulated clock by their time limit, and bringup's --timeout-s counts simulated time).
WALL_GUARD_S = 540.0


def run_graph_session(scenario, domain, tmp_path, *extra, time_limit_s=None, record=False):
    """bringup for ``scenario`` on simulated time, ended by the scenario's time limit (or
    ``time_limit_s``) on the simulated clock at the latest, recorded to
    ``tmp_path/bags/<scenario>`` with ``record``; (exit code, final breakdown, output)."""
    definition = load_scenario(SCENARIOS / f'{scenario}.yaml')
    limit_s = time_limit_s or definition.time_limit_s
    if time_limit_s is not None:
        extra = (*extra, '--time-limit-s', str(time_limit_s))
    extra = (*extra, *(('--bag-root', str(tmp_path / 'bags')) if record else ('--no-record',)))
    summary = tmp_path / 'final.json'
    out = tmp_path / 'bringup.out'
    with open(out, 'w') as log:
        code = subprocess.run(
            [str(BRINGUP), '--scenario', scenario, '--sim-time',
             '--domain-id', str(domain), '--log-dir', str(tmp_path / 'logs'),
             '--session-name', scenario, '--linger-s', '0', '--summary-json', str(summary),
             '--timeout-s', str(limit_s + 30.0), '--wall-timeout-s', str(WALL_GUARD_S),
             *extra],
            cwd=REPO, env=ros_environment(domain), stdout=log, stderr=subprocess.STDOUT,
            timeout=WALL_GUARD_S + 40.0).returncode
    final = json.loads(summary.read_text()) if summary.exists() else None
    output = out.read_text()
    if code != 0 or final is None or final['state'] != 'passed':
        output += logs_tail(tmp_path / 'logs')
    return code, final, output


#: Played by the wrist, arm-switch and handover tests below, with their recordings; every
#: other scenario by the expert test.
WRIST_TESTS = ('wrist_articulation_1', 'wrist_articulation_2')
ARM_SWITCH_TEST = 'arm_switch_1'
HANDOVER_TEST = 'ring_handover_1'
RECORDED_TESTS = (*WRIST_TESTS, ARM_SWITCH_TEST, HANDOVER_TEST)
THROUGH_THE_GRAPH = tuple(n for n in list_scenarios(SCENARIOS) if n not in RECORDED_TESTS)


def test_there_are_fourteen_scenarios_and_the_graph_plays_every_one():
    names = list_scenarios(SCENARIOS)
    assert len(names) == 14 and set(RECORDED_TESTS) <= set(names)
    assert sorted((*THROUGH_THE_GRAPH, *RECORDED_TESTS)) == sorted(names)


# One rerun: on a fresh clone the expert on Sea Spikes 1 once completed no step in its 240 s
# (it never grasped the ring) and passed at once on a rerun (83.0); the stall is not
# understood yet (the trainee and Sea Spikes are reworked by issue 16). Twice is a failure.
@pytest.mark.flaky(reruns=1)
@pytest.mark.timeout(600)
@pytest.mark.parametrize('scenario', THROUGH_THE_GRAPH)
def test_the_expert_trainee_passes_the_scenario_through_the_graph(scenario, ros_domain,
                                                                  tmp_path):
    code, final, output = run_graph_session(scenario, ros_domain, tmp_path)
    assert code == 0 and final is not None, output[-6000:]
    print(f"{scenario}: {final['state']} total {final['total']:.2f}")
    assert final['state'] == 'passed', output[-6000:]
    assert final['repetitions_completed'] == final['repetitions']
    assert final['total'] >= EXPERT_MINIMUM_TOTAL, json.dumps(final, indent=1)


@pytest.mark.timeout(600)
@pytest.mark.parametrize('scenario', WRIST_TESTS)
def test_through_the_graph_the_expert_turns_the_wrist(scenario, ros_domain, tmp_path):
    """The wrist articulation exercises want a touch with the jaws pointing into the
    tilted cube (Wrist Articulation 2 the camera pedal and the clutch as well): the expert
    passes them through the graph, and the wrist joints the recorder kept on
    /PSM1/measured_js turn the jaws through 45° and more (as headless, in
    test/bringup/test_lockstep_sessions.py)."""
    code, final, output = run_graph_session(scenario, ros_domain, tmp_path, record=True)
    assert code == 0 and final is not None, output[-6000:]
    assert final['state'] == 'passed', output[-6000:]
    assert final['repetitions_completed'] == final['repetitions']
    assert final['total'] >= EXPERT_MINIMUM_TOTAL, json.dumps(final, indent=1)
    with BagReader(tmp_path / 'bags' / scenario) as reader:
        joints = [m.message.position
                  for m in decoded_messages(reader, ['/PSM1/measured_js'])]
    turned = jaws_turn_deg(joints)
    print(f"{scenario} through the graph: total {final['total']:.2f}, the jaws "
          f"turned through {turned:.1f}° ({len(joints)} recorded joint states)")
    assert len(joints) > 1000 and turned >= 45.0


@pytest.mark.timeout(600)
def test_through_the_graph_the_expert_takes_psm2_with_the_arm_switch(ros_domain, tmp_path):
    """Arm Switch is judged on PSM2, its first touch counts only after an arm-switch
    press and its last only with the left instrument's energy pedal: the expert passes it
    through the graph, the recorder kept its presses on /footpedals/arm_switch and
    /footpedals/coag_left, and PSM2 (/PSM2/measured_js) travels while the right hand
    drives it."""
    code, final, output = run_graph_session(ARM_SWITCH_TEST, ros_domain, tmp_path,
                                            record=True)
    assert code == 0 and final is not None, output[-6000:]
    assert final['state'] == 'passed', output[-6000:]
    assert final['repetitions_completed'] == final['repetitions']
    assert final['total'] >= EXPERT_MINIMUM_TOTAL, json.dumps(final, indent=1)
    with BagReader(tmp_path / 'bags' / ARM_SWITCH_TEST) as reader:
        presses = [m.message.buttons[0] for m in
                   decoded_messages(reader, ['/footpedals/arm_switch'])]
    with BagReader(tmp_path / 'bags' / ARM_SWITCH_TEST) as reader:
        energy = [m.message.buttons[0] for m in
                  decoded_messages(reader, ['/footpedals/coag_left'])]
    with BagReader(tmp_path / 'bags' / ARM_SWITCH_TEST) as reader:
        joints = [m.message.position for m in decoded_messages(reader, ['/PSM2/measured_js'])]
    reach = farthest_tip_m(joints)
    print(f'{ARM_SWITCH_TEST} through the graph: total {final["total"]:.2f}, the arm switch '
          f'shown pressed in {presses.count(1)} of {len(presses)} states, the PSM2 tip went '
          f'{reach * 1e3:.1f} mm from where it stood at most')
    assert 1 in presses, 'the arm-switch pedal was never pressed'
    assert 1 in energy, "the left instrument's energy pedal was never pressed"
    assert reach > 0.02, 'PSM2 did not move'


@pytest.mark.timeout(600)
def test_through_the_graph_the_expert_hands_the_ring_from_psm1_to_psm2(ros_domain, tmp_path):
    """Ring Handover, the bimanual exercise: the right hand's PSM1 takes the ring and
    brings it to the spot between the instruments, the left hand's PSM2 takes it there
    and drops it over the spike. The expert passes it through the graph; in the bag, the
    ring passes from PSM1 to PSM2 (a release ``handed_over``, and no drop), and PSM2
    (/PSM2/measured_js) travels, driven by the left master (/MTML/measured_cp moves)."""
    code, final, output = run_graph_session(HANDOVER_TEST, ros_domain, tmp_path, record=True)
    assert code == 0 and final is not None, output[-6000:]
    assert final['state'] == 'passed', output[-6000:]
    assert final['repetitions_completed'] == final['repetitions']
    assert final['total'] >= EXPERT_MINIMUM_TOTAL, json.dumps(final, indent=1)
    with BagReader(tmp_path / 'bags' / HANDOVER_TEST) as reader:
        events = [json.loads(m.message.data)
                  for m in decoded_messages(reader, ['/sim/events'])]
    with BagReader(tmp_path / 'bags' / HANDOVER_TEST) as reader:
        joints = [m.message.position for m in decoded_messages(reader, ['/PSM2/measured_js'])]
    with BagReader(tmp_path / 'bags' / HANDOVER_TEST) as reader:
        left = [(m.message.pose.position.x, m.message.pose.position.y,
                 m.message.pose.position.z)
                for m in decoded_messages(reader, ['/MTML/measured_cp'])]
    handed = [e for e in events if e['type'] == 'release' and e.get('reason') == 'handed_over']
    reach = farthest_tip_m(joints)
    span = max(np.linalg.norm(np.asarray(p) - left[0]) for p in left)
    print(f'{HANDOVER_TEST} through the graph: total {final["total"]:.2f}, {len(handed)} '
          f'handovers, the PSM2 tip went {reach * 1e3:.1f} mm from where it stood at most, '
          f'the left master {span * 1e3:.1f} mm')
    assert [e['instrument'] for e in handed] == ['PSM1'] * final['repetitions']
    assert not [e for e in events if e['type'] == 'drop'], 'the ring was dropped'
    assert reach > 0.02, 'PSM2 did not move'
    assert span > 0.02, 'the left hand did not drive'


#: Simulated seconds the novice gets (see the test).
NOVICE_TIME_LIMIT_S = 90.0


def penalty(final, name):
    return next(p for p in final['penalties'] if p['name'] == name)


@pytest.mark.timeout(600)
def test_a_novice_on_energy_switching_is_penalised_through_the_graph(ros_domain, tmp_path):
    """A novice presses the wrong energy pedal (missed targets), presses it early (energy
    on nothing) and pushes into the targets, each taking its points, and strays further
    from the hands' home than the experts (scored by the rule), from the real trainee
    through the whole graph. The run is cut at
    90 s of simulated time (it needs about 100 s to pass both repetitions): it then ends
    by itself as failed by the time limit, the penalties taken so far in the final."""
    code, final, output = run_graph_session(
        'energy_switching_1', ros_domain, tmp_path, '--trainee-param', 'skill.level:=0.0',
        '--trainee-param', 'skill.seed:=5', time_limit_s=NOVICE_TIME_LIMIT_S)
    assert code == 0 and final is not None, output[-6000:]
    assert final['state'] == 'passed' or 'time limit' in final.get('reason', ''), final
    summary = {p['name']: (p.get('value', p.get('count')), p['points'])
               for p in final['penalties']}
    print(f"novice: {final['state']} total {final['total']:.2f} penalties {summary}")
    missed, energy = penalty(final, 'missed_targets'), penalty(final, 'misapplied_energy')
    assert missed['value'] >= 1 and missed['points'] == pytest.approx(
        (missed['value'] - missed['threshold']) * missed['points_per_unit'])
    assert energy['value'] > energy['threshold'] and energy['points'] > 0.0
    # the novice's hands range further than the expert's (the threshold is the experts'
    # median × CalibrationRule.factor; how far beyond it varies from run to run: 0.56 m
    # against 0.57 in one, so the points are checked to follow the rule, not to be > 0)
    workspace = penalty(final, 'master_workspace_range')
    assert workspace['value'] > workspace['threshold'] / CalibrationRule().factor
    assert workspace['points'] == pytest.approx(
        max(0.0, workspace['value'] - workspace['threshold']) * workspace['points_per_unit'])
    assert final['penalty_points'] >= missed['points'] + energy['points'] + workspace['points']
