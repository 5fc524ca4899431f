"""The ``cohort`` command: sessions through a fake bringup (how outcomes are kept), usage
errors, and one real session through the whole graph."""
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from matplotlib.image import imread

from isle_academy_ros.input.learning import Learning
from isle_academy_ros.input.skill import TRAITS
from isle_academy_ros.study.cohort import NOVICE_LEVEL_RANGE, plan_sessions
from isle_academy_ros.bringup.cohort_engines import graph_engine
from isle_academy_ros.study.cohort_cli import parse_args, run_study
from corridors import final_json
from ros_harness import REPO, ros_environment

COHORT = Path(sys.prefix) / 'bin' / 'cohort'

#: Stands in for bringup: logs its argv, then acts on the trainee's practice.run —
#: 1 passes (total 40 + 10 × trainee), 2 times out (exit 3), 3 crashes (exit 1),
#: 4 interrupts the cohort (SIGINT to its parent, as Ctrl-C would) and waits to be stopped.
FAKE_BRINGUP = textwrap.dedent('''
    import json, os, signal, sys, time
    argv = sys.argv[1:]
    with open(os.environ['FAKE_ARGV_LOG'], 'a') as log:
        log.write(json.dumps(argv) + '\\n')
    params = dict(argv[i + 1].split(':=') for i, a in enumerate(argv) if a == '--trainee-param')
    summary = argv[argv.index('--summary-json') + 1]
    run, seed = int(params['practice.run']), int(params['skill.seed'])
    if run == 1:
        trainee = seed // 1000 % 1000
        with open(summary, 'w') as out:
            json.dump({**json.loads(FINAL), 'total': 40.0 + 10 * trainee}, out)
        sys.exit(0)
    if run == 4:
        os.kill(os.getppid(), signal.SIGINT)
        time.sleep(30)
    sys.exit({2: 3, 3: 1}[run])
''').replace('FINAL', repr(json.dumps(final_json())))


def fake_study(tmp_path, monkeypatch, runs, learning=Learning.PRACTICE):
    fake = tmp_path / 'fake_bringup.py'
    fake.write_text(FAKE_BRINGUP)
    monkeypatch.setenv('FAKE_ARGV_LOG', str(tmp_path / 'argv.jsonl'))
    args = parse_args(['--trainees', '2', '--runs', str(runs), '--scenarios', 'wa1',
                       '--levels', '0.2,0.25', '--out', str(tmp_path / 'study'),
                       '--domain-id', '7', '--seed', '4', '--timeout-s', '60',
                       '--engine', 'graph'])
    plan = plan_sessions(args.levels, args.runs, args.scenarios, seed=args.seed,
                         learning=learning)
    code = run_study(args, {'wa1': 'Wrist Articulation 1'}, args.levels, plan,
                     graph_engine(args, [sys.executable, str(fake)]))
    document = json.loads((tmp_path / 'study' / 'cohort.json').read_text())
    argvs = [json.loads(line) for line in (tmp_path / 'argv.jsonl').read_text().splitlines()]
    return code, document, argvs


def test_each_session_runs_bringup_headless_on_simulated_time_with_the_trainee_params(
        tmp_path, monkeypatch):
    code, document, argvs = fake_study(tmp_path, monkeypatch, runs=1)
    assert code == 0 and len(argvs) == 2
    argv = argvs[1]
    for flag in ('--sim-time', '--no-record'):
        assert flag in argv
    assert argv[argv.index('--scenario') + 1] == 'wa1'
    assert argv[argv.index('--domain-id') + 1] == '7'
    assert argv[argv.index('--timeout-s') + 1] == '60'
    params = [argv[i + 1] for i, a in enumerate(argv) if a == '--trainee-param']
    assert params == ['skill.level:=0.25', 'practice.run:=1', 'skill.seed:=4002001']
    names = [a[a.index('--session-name') + 1] for a in argvs]
    assert len(set(names)) == 2
    assert [s['total'] for s in document['sessions']] == [50.0, 60.0]
    assert document['study']['levels'] == [0.2, 0.25] and document['study']['skill'] == 'levels'


def test_a_trainee_learning_from_feedback_gets_its_learnt_trait_levels_in_the_next_run(
        tmp_path, monkeypatch):
    code, document, argvs = fake_study(tmp_path, monkeypatch, runs=2,
                                       learning=Learning.FEEDBACK)
    assert code == 0 and len(argvs) == 4 and document['study']['learning'] == 'feedback'
    params = [[a[i + 1] for i, flag in enumerate(a) if flag == '--trainee-param'] for a in argvs]
    assert all('practice.run:=1' in p for p in params)      # the formula left out
    assert not any(p.startswith('trait_level.') for run1 in params[:2] for p in run1)
    # the fake's run 1 lost nothing, so trainee 2 goes on at 0.25 in every trait
    second = [p for p in params[3] if p.startswith('trait_level.')]
    assert len(second) == len(TRAITS) and all(p.endswith(':=0.25') for p in second)
    assert document['sessions'][3]['trait_levels'] == {name: 0.25 for name in TRAITS}


def test_sessions_that_time_out_or_crash_are_kept_with_their_state_and_total_zero(
        tmp_path, monkeypatch):
    code, document, _ = fake_study(tmp_path, monkeypatch, runs=3)
    assert code == 1
    sessions = document['sessions']
    assert [(s['trainee'], s['run'], s['state'], s['total']) for s in sessions] == [
        (1, 1, 'passed', 50.0), (2, 1, 'passed', 60.0), (1, 2, 'timeout', 0.0),
        (2, 2, 'timeout', 0.0), (1, 3, 'error', 0.0), (2, 3, 'error', 0.0)]
    assert [s['exit_code'] for s in sessions[2:]] == [3, 3, 1, 1]
    assert sessions[0]['final']['state'] == 'passed' and sessions[2]['final'] is None
    study = tmp_path / 'study'
    csv = (study / 'cohort.csv').read_text().splitlines()
    assert csv[1:4] == ['1,0.200,1,50.00', '1,0.200,2,0.00', '1,0.200,3,0.00']
    assert 'average,,1,55.00' in csv
    assert '0.00 (timeout)' in (study / 'cohort.md').read_text()
    assert imread(study / 'wa1.png').shape[:2] == (500, 800)


def test_ctrl_c_stops_the_running_session_and_keeps_the_sessions_that_ended(
        tmp_path, monkeypatch):
    import signal
    # As cohort's main() does, so Ctrl-C works even where SIGINT started ignored.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        code, document, argvs = fake_study(tmp_path, monkeypatch, runs=4)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert code == 130
    assert len(document['sessions']) == 6 and len(argvs) == 7   # the 7th was stopped
    assert 'average,,3,0.00' in (tmp_path / 'study' / 'cohort.csv').read_text()


def test_an_unknown_scenario_or_an_existing_study_is_refused_before_anything_runs(tmp_path):
    def cohort(*extra):
        return subprocess.run([str(COHORT), '--trainees', '1', '--runs', '1', *extra],
                              capture_output=True, text=True, timeout=60)
    result = cohort('--scenarios', 'no_such_scenario', '--out', str(tmp_path / 'a'))
    assert result.returncode == 2 and "no such scenario 'no_such_scenario'" in result.stderr
    (tmp_path / 'b').mkdir()
    (tmp_path / 'b' / 'cohort.json').write_text('{}')
    result = cohort('--scenarios', 'wrist_articulation_1', '--out', str(tmp_path / 'b'))
    assert result.returncode == 2 and 'a study is there already' in result.stderr
    assert (tmp_path / 'b' / 'cohort.json').read_text() == '{}'


def test_levels_must_match_the_trainees_and_exclude_a_skill_preset(capsys):
    with pytest.raises(SystemExit):
        parse_args(['--trainees', '3', '--runs', '1', '--scenarios', 'a', '--levels', '0.2'])
    assert '--levels gives 1 level(s) for 3 trainees' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parse_args(['--trainees', '1', '--runs', '1', '--scenarios', 'a', '--levels', '0.2',
                    '--skill', 'expert'])
    assert 'not allowed with argument' in capsys.readouterr().err


@pytest.mark.graph
@pytest.mark.slow
def test_one_novice_session_runs_through_the_graph_and_writes_every_file(ros_domain,
                                                                          tmp_path):
    out = tmp_path / 'study'
    result = subprocess.run(
        [str(COHORT), '--trainees', '1', '--runs', '1', '--scenarios', 'wrist_articulation_1',
         '--out', str(out), '--domain-id', str(ros_domain), '--timeout-s', '120',
         '--engine', 'graph'],
        cwd=REPO, env=ros_environment(ros_domain), capture_output=True, text=True,
        timeout=270)
    logs = '\n'.join(p.read_text() for p in (out / 'logs').glob('*.out'))
    assert result.returncode == 0, result.stdout + result.stderr + logs
    document = json.loads((out / 'cohort.json').read_text())
    [session] = document['sessions']
    assert session['state'] == 'passed' and session['total'] > 0, logs
    assert session['final']['title'] == 'Wrist Articulation 1'
    assert NOVICE_LEVEL_RANGE[0] <= session['level'] <= NOVICE_LEVEL_RANGE[1]
    simulated_s = session['final']['metrics'][0]['value']
    print(f"\ncohort: one WA1 session {session['wall_s']:.1f} s wall, {simulated_s:.1f} s "
          f"simulated (ratio {simulated_s / session['wall_s']:.2f})")
    assert (out / 'cohort.csv').read_text().splitlines()[1].startswith('1,')
    assert imread(out / 'wrist_articulation_1.png').shape[:2] == (500, 800)
    assert (out / 'cohort.md').is_file()

