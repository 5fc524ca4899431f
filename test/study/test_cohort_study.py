"""The cohort study the VR Isle Academy paper reports, reproduced headless: four novice
virtual trainees practise three times, and the average score rises from the first run to
the third. ``make test`` runs it on Wrist Articulation 1 (about a minute); ``make study``
runs the paper's three scenarios, Wrist Articulation 1, Sea Spikes 1 and Roller Coaster 1
(about 8 minutes on two cores: their novice sessions are long)."""
import json
import subprocess
import sys
from pathlib import Path

import pytest
from matplotlib.image import imread

from ros_harness import REPO, ros_environment

pytestmark = pytest.mark.slow

COHORT = Path(sys.prefix) / 'bin' / 'cohort'
PAPER_SCENARIOS = ('wrist_articulation_1', 'sea_spikes_1', 'roller_coaster_1')


def four_novices_three_runs(tmp_path, scenarios):
    """Run the cohort as a user would; assert the average rises on each scenario."""
    out = tmp_path / 'cohort'
    result = subprocess.run(
        [str(COHORT), '--trainees', '4', '--runs', '3', '--scenarios', ','.join(scenarios),
         '--skill', 'novice', '--seed', '1', '--out', str(out)],
        cwd=REPO, env=ros_environment(0), capture_output=True, text=True, timeout=3500)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    document = json.loads((out / 'cohort.json').read_text())
    sessions = document['sessions']
    assert document['study']['engine'] == 'lockstep' and len(sessions) == 4 * 3 * len(scenarios)
    print()
    for scenario in scenarios:
        average = {run: sum(s['total'] for s in sessions
                            if s['scenario'] == scenario and s['run'] == run) / 4
                   for run in (1, 2, 3)}
        print(f'{scenario}: average by run ' +
              ', '.join(f'{run}: {value:.1f}' for run, value in average.items()))
        assert average[3] > average[1], scenario
        assert imread(out / f'{scenario}.png').shape[:2] == (500, 800)
    print((out / 'cohort.md').read_text())


@pytest.mark.timeout(1200)
def test_four_novices_improve_over_three_runs(tmp_path):
    four_novices_three_runs(tmp_path, PAPER_SCENARIOS[:1])


@pytest.mark.study
@pytest.mark.timeout(3600)
def test_four_novices_improve_over_three_runs_on_each_scenario_of_the_paper(tmp_path):
    four_novices_three_runs(tmp_path, PAPER_SCENARIOS)
