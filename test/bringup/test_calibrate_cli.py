"""``calibrate`` end to end: expert sessions headless, thresholds written into a copy of
the scenario files; the committed files hold what calibrate writes, and the same seed
writes the same again."""
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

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
    assert calibrate(*args).returncode == 0
    assert written.read_text() == text, 'the same seed wrote something else'


def test_unknown_exercises_and_bad_counts_are_refused(tmp_path):
    unknown = calibrate('--scenarios', 'no_such_exercise', '--dry-run')
    assert unknown.returncode == 2 and 'unknown scenarios' in unknown.stderr
    assert calibrate('--runs', '0', '--dry-run').returncode == 2
