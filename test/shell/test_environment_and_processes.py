"""The environment every executable prepares, and process stop escalation."""
import sys

from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.shell.processes import StopTimeouts, start_process, wait_until


def test_the_venv_prefix_joins_the_ament_path_once_and_discovery_stays_local():
    env = prepare_ros_environment({}, prefix=sys.prefix)
    assert env['AMENT_PREFIX_PATH'].split(':')[0] == sys.prefix
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    again = prepare_ros_environment(dict(env), prefix=sys.prefix)
    assert again['AMENT_PREFIX_PATH'] == env['AMENT_PREFIX_PATH']


def test_an_explicit_discovery_range_and_other_prefixes_are_kept(tmp_path):
    env = prepare_ros_environment({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET',
                                   'AMENT_PREFIX_PATH': '/opt/ros/jazzy'}, prefix=str(tmp_path))
    assert env == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'AMENT_PREFIX_PATH': '/opt/ros/jazzy'}


def test_a_process_that_ignores_sigint_and_sigterm_is_killed(tmp_path):
    stubborn = ('import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); '
                'signal.signal(signal.SIGTERM, signal.SIG_IGN); print("ready", flush=True); '
                'time.sleep(60)')
    process = start_process('stubborn', [sys.executable, '-c', stubborn],
                            log_path=tmp_path / 'stubborn.log')
    assert wait_until(lambda: 'ready' in (tmp_path / 'stubborn.log').read_text(), 20.0)
    code, how = process.stop(StopTimeouts(sigint_s=0.3, sigterm_s=0.3, sigkill_s=5.0))
    assert how == 'SIGKILL' and code == -9 and not process.running()


def test_a_process_that_exits_on_sigint_stops_at_the_first_step(tmp_path):
    process = start_process('polite', [sys.executable, '-c', 'import time; time.sleep(60)'],
                            log_path=tmp_path / 'polite.log')
    code, how = process.stop(StopTimeouts(sigint_s=10.0))
    assert how == 'SIGINT' and code != 0


def test_a_running_node_is_found_by_its_executable_domain_and_parent_and_seen_stopped(
        tmp_path):
    import os
    import signal

    from isle_academy_ros.shell.processes import process_state, running_processes
    script = tmp_path / 'some_node'
    script.write_text('import time\nprint("ready", flush=True)\ntime.sleep(60)\n')
    process = start_process('some_node', [sys.executable, str(script)],
                            env={**os.environ, 'ROS_DOMAIN_ID': '77'},
                            log_path=tmp_path / 'some_node.log')
    try:
        assert wait_until(lambda: 'ready' in (tmp_path / 'some_node.log').read_text(), 20.0)
        [found] = [p for p in running_processes() if p.name == 'some_node']
        assert (found.pid, found.parent, found.domain_id) == (process.pid, os.getpid(), 77)
        assert all(p.pid != os.getpid() for p in running_processes())
        os.kill(process.pid, signal.SIGSTOP)
        assert wait_until(lambda: process_state(process.pid) == 'T', 5.0)
        os.kill(process.pid, signal.SIGCONT)
    finally:
        process.stop(StopTimeouts(sigint_s=5.0))
    assert process_state(process.pid) == 'gone'


def test_a_process_usage_counts_its_cpu_time_and_memory(tmp_path):
    import os

    from isle_academy_ros.shell.processes import process_usage
    script = tmp_path / 'busy'
    # about 0.3 s of CPU and 50 MB held, then idle until stopped
    script.write_text('import time\nblock = bytearray(50 * 2**20)\nblock[::4096] = b"x" * '
                      'len(block[::4096])\nend = time.process_time() + 0.3\n'
                      'while time.process_time() < end: pass\n'
                      'print("done", flush=True)\ntime.sleep(60)\n')
    process = start_process('busy', [sys.executable, str(script)], env=dict(os.environ),
                            log_path=tmp_path / 'busy.log')
    try:
        assert wait_until(lambda: 'done' in (tmp_path / 'busy.log').read_text(), 20.0)
        usage = process_usage(process.pid)
        assert 0.3 <= usage.cpu_s < 5.0
        assert usage.rss_bytes > 50 * 2**20
        mine = process_usage(os.getpid())
        assert mine.cpu_s > 0 and mine.rss_bytes > 0
    finally:
        process.stop(StopTimeouts(sigint_s=5.0))
    assert process_usage(process.pid) is None


def test_a_process_of_composed_nodes_is_found_by_its_group(tmp_path):
    import os

    from isle_academy_ros.shell.processes import COMPOSED_EXECUTABLE, running_processes
    script = tmp_path / COMPOSED_EXECUTABLE
    script.write_text('import time\nprint("ready", flush=True)\ntime.sleep(60)\n')
    process = start_process('grp', [sys.executable, str(script), 'grp', '--node', 'x'],
                            env={**os.environ, 'ROS_DOMAIN_ID': '77'},
                            log_path=tmp_path / 'grp.log')
    try:
        assert wait_until(lambda: 'ready' in (tmp_path / 'grp.log').read_text(), 20.0)
        [found] = [p for p in running_processes() if p.pid == process.pid]
        assert found.name == 'grp'
    finally:
        process.stop(StopTimeouts(sigint_s=5.0))
