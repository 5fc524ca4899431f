"""``calibrate`` end to end: expert sessions headless, thresholds written into a copy of
the scenario files; the committed files hold what calibrate writes, and the same seed
writes the same again, also when the sessions run on a Dask distributed cluster."""
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from distributed import LocalCluster

from ros_harness import REPO, ros_environment

pytestmark = pytest.mark.slow

CALIBRATE = Path(sys.prefix) / 'bin' / 'calibrate'
SCENARIO = 'wrist_articulation_1'


def calibrate(*args, timeout=600):
    return subprocess.run([str(CALIBRATE), *args], capture_output=True, text=True,
                          env=ros_environment(0), timeout=timeout)


def committed(name):
    """The committed file's text and the runs and seed its provenance line names."""
    text = (REPO / 'config' / 'scenarios' / f'{name}.yaml').read_text()
    found = re.search(r'^# Thresholds by calibrate: `calibrate --runs (\d+) --seed (\d+)`',
                      text, re.MULTILINE)
    assert found, f'{name}.yaml: its thresholds do not say they came from calibrate'
    return text, int(found[1]), int(found[2])


@pytest.mark.timeout(900)
def test_the_committed_thresholds_are_what_calibrate_writes_and_writes_again(tmp_path):
    directory = tmp_path / 'config'
    shutil.copytree(REPO / 'config', directory)
    text, runs, seed = committed(SCENARIO)
    written = directory / 'scenarios' / f'{SCENARIO}.yaml'
    args = ['--scenarios', SCENARIO, '--runs', str(runs), '--seed', str(seed),
            '--config-dir', str(directory), '--jobs', '2']
    result = calibrate(*args)
    assert result.returncode == 0, result.stderr[-2000:]
    assert SCENARIO in result.stdout
    assert written.read_text() == text, 'the committed file is not what calibrate writes'
    written.write_text(text.replace('threshold_s: ', 'threshold_s: 1', 1))   # tampered
    # again, on the engine's local cluster (two single-thread worker processes)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host='127.0.0.1',
                      dashboard_address=None) as cluster:
        again = calibrate(*args, '--scheduler', cluster.scheduler_address)
        ran = cluster.scheduler.task_prefixes['expert_session'].state_counts['memory']
    assert ran == runs, f'the cluster ran {ran} of the {runs} sessions'
    assert again.returncode == 0, again.stderr[-2000:]
    assert written.read_text() == text, 'the same seed wrote something else on a cluster'


def test_unknown_exercises_and_bad_counts_are_refused(tmp_path):
    unknown = calibrate('--scenarios', 'no_such_exercise', '--dry-run')
    assert unknown.returncode == 2 and 'unknown scenarios' in unknown.stderr
    assert calibrate('--runs', '0', '--dry-run').returncode == 2
    unreachable = calibrate('--scenarios', SCENARIO, '--scheduler', 'tcp://127.0.0.1:9',
                            '--dry-run')
    assert unreachable.returncode == 2, unreachable.stderr[-2000:]
    assert 'cannot reach the Dask scheduler at tcp://127.0.0.1:9' in unreachable.stderr
