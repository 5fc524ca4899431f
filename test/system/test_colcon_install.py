"""The package builds with colcon like any ament_python package, and every executable
resolves from the install through the ament index exactly as `ros2 run` does, starts,
and shows its node in the graph."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from isle_academy_ros.bringup.graph import GRAPH
from isle_academy_ros.shell.processes import StopTimeouts, start_process
from ros_harness import REPO, Observer, ros_environment

pytestmark = pytest.mark.graph

PACKAGE = 'isle_academy_ros'
EXECUTABLES = [node.executable for node in GRAPH] + ['replay', 'bringup', 'cohort']


@pytest.fixture(scope='module')
def install(tmp_path_factory):
    root = tmp_path_factory.mktemp('colcon')
    env = dict(os.environ, PATH=f'{Path(sys.prefix) / "bin"}:{os.environ["PATH"]}')
    result = subprocess.run(
        [str(Path(sys.prefix) / 'bin' / 'colcon'), '--log-base', str(root / 'log'), 'build',
         '--base-paths', str(REPO), '--build-base', str(root / 'build'),
         '--install-base', str(root / 'install'), '--packages-select', PACKAGE],
        cwd=root, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return root / 'install'


def installed_environment(install, domain):
    """What sourcing install/setup.bash would give: the package prefix first on the ament
    index and its site-packages on the Python path."""
    prefix = install / PACKAGE
    env = ros_environment(domain)
    env['AMENT_PREFIX_PATH'] = f'{prefix}:{env["AMENT_PREFIX_PATH"]}'
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' / \
        'site-packages'
    env['PYTHONPATH'] = f'{site}:{env.get("PYTHONPATH", "")}'
    return env


def ros2_run_path(env, executable):
    """`ros2 run` resolves <prefix of the package>/lib/<package>/<executable>."""
    code = ('import sys; from ament_index_python.packages import get_package_prefix; '
            f'print(get_package_prefix("{PACKAGE}"))')
    prefix = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                            text=True, check=True).stdout.strip()
    return Path(prefix) / 'lib' / PACKAGE / executable


def test_the_install_carries_the_share_files_and_every_executable(install):
    share = install / PACKAGE / 'share' / PACKAGE
    for relative in ('package.xml', 'config/cart.yaml', 'config/scenarios/wrist_articulation_1.yaml',
                     'urdf/psm.urdf', 'urdf/ecm.urdf', 'launch/isle_academy.launch.py'):
        assert (share / relative).is_file(), relative
    marker = install / PACKAGE / 'share/ament_index/resource_index/packages' / PACKAGE
    assert marker.is_file()
    env = installed_environment(install, 0)
    for executable in EXECUTABLES:
        path = ros2_run_path(env, executable)
        assert path.is_relative_to(install) and os.access(path, os.X_OK), path


def test_every_installed_node_starts_and_joins_the_graph(install, ros_domain, tmp_path):
    env = installed_environment(install, ros_domain)
    share = install / PACKAGE / 'share' / PACKAGE / 'config'
    processes = []
    observer = Observer(ros_domain)
    try:
        for node in GRAPH:
            argv = [str(ros2_run_path(env, node.executable)), '--ros-args']
            for name in node.param_files:
                argv += ['--params-file', str(share / name)]
            if node.executable == 'recorder':
                argv += ['-p', f'bag_root:={tmp_path / "bags"}']
            processes.append(start_process(node.executable, argv, env=env, cwd=tmp_path,
                                           log_path=tmp_path / f'{node.executable}.log'))
        wanted = {node.executable for node in GRAPH}
        joined = observer.wait_for(lambda: wanted <= set(observer.node_names()), 60.0)
        logs = {p.name: p.log_tail() for p in processes}
        assert joined, f'missing: {wanted - set(observer.node_names())}; logs: {logs}'
        # Each process imports the installed copy, not the checkout.
        origin = subprocess.run([sys.executable, '-c', 'import isle_academy_ros; '
                                 'print(isle_academy_ros.__file__)'], env=env, cwd=tmp_path,
                                capture_output=True, text=True, check=True).stdout
        assert str(install) in origin
    finally:
        observer.close()
        results = [p.stop(StopTimeouts(8.0, 3.0, 2.0)) for p in reversed(processes)]
    assert all(how in ('SIGINT', 'exited') for _, how in results), results


def test_installed_bringup_cohort_and_replay_answer_on_the_command_line(install):
    env = installed_environment(install, 0)
    result = subprocess.run([str(ros2_run_path(env, 'bringup')), '--help'], env=env,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and '--without' in result.stdout
    result = subprocess.run([str(ros2_run_path(env, 'cohort')), '--help'], env=env,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and '--trainees' in result.stdout
    result = subprocess.run([str(ros2_run_path(env, 'replay')), '--ros-args', '-p',
                             'bag:=/nonexistent/bag'], env=env, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode != 0 and 'nonexistent' in result.stdout + result.stderr
