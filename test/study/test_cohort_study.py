"""The cohort study the VR Isle Academy paper reports, reproduced headless: four novice
virtual trainees practise three times, learning from each run's feedback, and the average
score rises from the first run to the third. ``make test`` runs it on Wrist Articulation 1
(about two minutes); ``make study`` runs the paper's five exercises, Wrist Articulation 1,
Clutch, Camera 0, Sea Spikes 1 and Roller Coaster 1, and asks for the rise on four of
them at least (about 35 minutes on two cores: the novices' sessions are long, and the
costly contacts of a ring wedged on its wire run slower than real time). The same study
without learning, on a Dask distributed cluster, gives the same first runs and no rise:
the rise comes from the feedback, not from the run index."""
import json
import subprocess
import sys
from pathlib import Path

import pytest
from distributed import LocalCluster
from matplotlib.image import imread

from ros_harness import REPO, ros_environment

pytestmark = pytest.mark.slow

COHORT = Path(sys.prefix) / 'bin' / 'cohort'
PAPER_SCENARIOS = ('wrist_articulation_1', 'clutch_1', 'camera_0', 'sea_spikes_1',
                   'roller_coaster_1')
#: The paper's study asks for a rise on this many of its five exercises at least.
RISING_AT_LEAST = 4


def cohort(out, scenarios, runs, *extra, trainees=4):
    """``trainees`` novices (their levels drawn in turn from the seed: the first k of four
    are the same k), ``runs`` runs, as a user would run it; cohort.json."""
    result = subprocess.run(
        [str(COHORT), '--trainees', str(trainees), '--runs', str(runs), '--scenarios',
         ','.join(scenarios), '--skill', 'novice', '--seed', '1', '--out', str(out), *extra],
        cwd=REPO, env=ros_environment(0), capture_output=True, text=True, timeout=7100)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return json.loads((out / 'cohort.json').read_text())


def outcomes(sessions):
    """What a study keeps of each session, but its name and wall time."""
    return [(s['trainee'], s['level'], s['run'], s['scenario'], s['seed'], s['state'],
             s['total'], s['final']) for s in sessions]


def averages(sessions, scenario, trainees=(1, 2, 3, 4)):
    """The average total of ``trainees`` in each run on ``scenario``."""
    return {run: sum(s['total'] for s in sessions if s['scenario'] == scenario and
                     s['run'] == run and s['trainee'] in trainees) / len(trainees)
            for run in (1, 2, 3)}


def four_novices_three_runs(tmp_path, scenarios, rising_at_least=None):
    """Run the cohort as a user would; assert the average rises from run 1 to run 3 on
    each scenario (on ``rising_at_least`` of them, when given) and that the later runs had
    what the earlier ones taught."""
    out = tmp_path / 'cohort'
    document = cohort(out, scenarios, 3)
    sessions = document['sessions']
    assert document['study']['engine'] == 'lockstep' and len(sessions) == 4 * 3 * len(scenarios)
    assert document['study']['learning'] == 'feedback'
    print()
    rising = []
    for scenario in scenarios:
        average = averages(sessions, scenario)
        print(f'{scenario}: average by run ' +
              ', '.join(f'{run}: {value:.1f}' for run, value in average.items()))
        if average[3] > average[1]:
            rising.append(scenario)
        assert imread(out / f'{scenario}.png').shape[:2] == (500, 800)
        for s in sessions:
            if s['scenario'] == scenario:   # run 1 as drawn; later runs at learnt levels
                assert bool(s['trait_levels']) == (s['run'] > 1), s['session']
    print((out / 'cohort.md').read_text())
    needed = len(scenarios) if rising_at_least is None else rising_at_least
    assert len(rising) >= needed, f'the average rose on {rising} only'
    return sessions


@pytest.mark.timeout(1200)
def test_four_novices_improve_over_three_runs_from_feedback_and_not_without(tmp_path):
    scenario = PAPER_SCENARIOS[0]
    sessions = four_novices_three_runs(tmp_path, [scenario])
    # the first two of them without learning, on the engine's local cluster (two
    # single-thread workers): the same first runs, and no rise
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host='127.0.0.1',
                      dashboard_address=None) as cluster:
        unlearnt = cohort(tmp_path / 'distributed', [scenario], 3, '--learning', 'none',
                          '--scheduler', cluster.scheduler_address, trainees=2)['sessions']
        ran = cluster.scheduler.task_prefixes['run_lockstep_session'].state_counts['memory']
    assert ran == 6, f'the cluster ran {ran} of the 6 sessions'
    assert outcomes([s for s in unlearnt if s['run'] == 1]) == outcomes(
        [s for s in sessions if s['run'] == 1 and s['trainee'] <= 2]), \
        "a cluster's sessions ended otherwise"
    learnt, flat = averages(sessions, scenario, (1, 2)), averages(unlearnt, scenario, (1, 2))
    print('trainees 1 and 2 with feedback: average by run ' +
          ', '.join(f'{run}: {value:.1f}' for run, value in learnt.items()))
    print('trainees 1 and 2 without learning: average by run ' +
          ', '.join(f'{run}: {value:.1f}' for run, value in flat.items()))
    rise = learnt[3] - learnt[1]
    assert rise > 0 and flat[3] - flat[1] < rise / 2, (learnt, flat)


@pytest.mark.study
@pytest.mark.timeout(7200)
def test_four_novices_improve_over_three_runs_on_the_papers_five_exercises(tmp_path):
    four_novices_three_runs(tmp_path, PAPER_SCENARIOS, RISING_AT_LEAST)
