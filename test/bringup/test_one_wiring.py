"""One wiring: the graph's nodes and the headless executor build the same cores from the
same parameter files. A value changed in a copy of ``config/`` reaches the cores of a
headless session, and both a graph run and a headless run of the same copy."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from isle_academy_ros.bringup.composition import Composition
from isle_academy_ros.bringup.lockstep import SessionSetup, _Lockstep, run_session
from ros_harness import REPO, ros_environment

BRINGUP = Path(sys.prefix) / 'bin' / 'bringup'


def config_copy(tmp_path, changes):
    """``config/`` copied to ``tmp_path``, with ``changes`` ({file: {section: {name: value}}})
    written into the copies' ``ros__parameters`` (dotted names into nested groups)."""
    directory = tmp_path / 'config'
    shutil.copytree(REPO / 'config', directory)
    for name, sections in changes.items():
        path = directory / name
        data = yaml.safe_load(path.read_text())
        for section, values in sections.items():
            for dotted, value in values.items():
                group = data[section]['ros__parameters']
                *parents, leaf = dotted.split('.')
                for parent in parents:
                    group = group.setdefault(parent, {})
                group[leaf] = value
        path.write_text(yaml.safe_dump(data))
    return directory


def test_values_changed_in_the_config_files_reach_every_headless_core(tmp_path):
    directory = config_copy(tmp_path, {
        'ik_controller.yaml': {'/**': {'scale': 0.35, 'camera_gain': 0.7}},
        'arm_sim.yaml': {'/**': {'physics_rate_hz': 800.0, 'grasp_release_force_n': 6.5,
                                 'scene_rate_hz': 5.0, 'endoscope.fov_y_deg': 50.0}},
        'cart.yaml': {'/**': {'cart.ECM.joint_positions': [0.0, 0.1, 0.03, 0.0]}},
        'trainee.yaml': {'trainee': {'rate_hz': 60.0, 'skill.approach_gain_per_s': 2.5,
                                     'right_hand_home_m': [0.3, -0.1, -0.2]}},
        'pedal_detector.yaml': {'pedal_detector': {'debounce_s': 0.05}},
        'scenario_manager.yaml': {'scenario_manager': {'time_limit_s': 42.0,
                                                       'camera_check_rate_hz': 10.0}},
    })
    cores = _Lockstep('wrist_articulation_1', Composition(directory))
    try:
        assert cores.console.config.scale == 0.35 and cores.console.config.camera_gain == 0.7
        assert cores.world.config.physics_rate_hz == 800.0
        assert cores.world.config.grasp_release_force_n == 6.5
        assert cores.world.config.ecm_joint_positions == (0.0, 0.1, 0.03, 0.0)
        assert cores.camera.fov_y_deg == 50.0
        assert cores.rates_hz == {'physics': 800.0, 'state': 100.0, 'trainee': 60.0,
                                  'scene': 5.0, 'camera': 10.0, 'judge': 2.0}
        assert cores.trainee.skill.approach_gain_per_s == 2.5
        assert cores.detector.config.debounce_s == 0.05
        assert cores.session.definition.time_limit_s == 42.0
    finally:
        cores.world.close()


def test_the_shipped_config_files_give_the_cores_their_own_defaults():
    """The files and the code agree: read headless, the shipped files make the cores the
    nodes' defaults make (one home per default, repeated in the files for the reader)."""
    cores = _Lockstep('wrist_articulation_1', Composition())
    try:
        from isle_academy_ros.control.console import ConsoleConfig
        from isle_academy_ros.simulation.world_config import WorldConfig
        assert cores.console.config.scale == ConsoleConfig.scale
        assert cores.console.config.rate_hz == ConsoleConfig.rate_hz
        assert cores.world.config.physics_rate_hz == WorldConfig.physics_rate_hz
        assert cores.rates_hz['trainee'] == 90.0
    finally:
        cores.world.close()


@pytest.mark.graph
@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_time_limit_changed_in_the_config_ends_a_graph_and_a_headless_run_alike(
        ros_domain, tmp_path):
    directory = config_copy(tmp_path, {
        'scenario_manager.yaml': {'scenario_manager': {'time_limit_s': 4.0}}})
    summary = tmp_path / 'final.json'
    out = tmp_path / 'bringup.out'
    with open(out, 'w') as log:
        code = subprocess.run(
            [str(BRINGUP), '--config-dir', str(directory), '--sim-time', '--no-record',
             '--domain-id', str(ros_domain), '--log-dir', str(tmp_path / 'logs'),
             '--linger-s', '0', '--summary-json', str(summary), '--timeout-s', '60',
             '--wall-timeout-s', '400'],
            cwd=REPO, env=ros_environment(ros_domain), stdout=log, stderr=subprocess.STDOUT,
            timeout=480).returncode
    assert code == 0, out.read_text()[-3000:]
    graph = json.loads(summary.read_text())
    headless = run_session(SessionSetup('wrist_articulation_1', config_dir=str(directory)))
    for final in (graph, headless):
        assert (final['state'], final['reason']) == ('failed', 'time limit exceeded'), final
        time_metric = next(m for m in final['metrics'] if m['name'] == 'time')
        assert time_metric['value'] == pytest.approx(4.0, abs=1e-3)
