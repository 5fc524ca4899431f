"""The short soak: sessions of the whole graph back to back for 150 s on wall time, the
scenarios in turn, through the ``soak`` command as a user runs it; every node of the graph
is sampled in every session, nothing grows beyond the stated bounds (SoakBounds: RSS
slope within a session ≤ 6 MB/min, descriptors ≤ 8), every session ends with a final,
and the report and the plot are written."""
import json
import subprocess

import pytest

from demo_run import processes_on_domain
from isle_academy_ros.bringup.graph import GRAPH
from ros_harness import REPO, ros_environment

pytestmark = pytest.mark.graph

DURATION_S = 150


# the soak lets the session running at its deadline end (up to its scenario's time limit):
# the run's own timeout, not the suite's 300 s, bounds it
@pytest.mark.timeout(DURATION_S + 960)
def test_a_short_soak_finds_no_growth_and_reports_every_node(ros_domain, tmp_path):
    out = tmp_path / 'soak'
    run = subprocess.run([str(REPO / '.venv' / 'bin' / 'soak'), '--duration-s', str(DURATION_S),
                          '--out', str(out), '--domain-id', str(ros_domain)],
                         cwd=REPO, env=ros_environment(ros_domain), capture_output=True,
                         text=True, timeout=DURATION_S + 900)
    print(run.stdout)
    assert run.returncode == 0, run.stdout + run.stderr
    report = json.loads((out / 'soak.json').read_text())
    assert len(report['sessions']) >= 2 and report['growth'] == []
    assert all(s['state'] is not None and s['bag_bytes'] > 0 and s['tracebacks'] == []
               and s['died'] == []
               for s in report['sessions'])
    scenarios = [s['scenario'] for s in report['sessions']]
    assert len(set(scenarios)) == len(scenarios), 'the scenarios are taken in turn'
    nodes = {n['node']: n for n in report['nodes']}
    assert {node.executable for node in GRAPH} <= set(nodes)
    for name, trend in nodes.items():
        assert trend['sessions'] == len(report['sessions']), name
        assert 20 < trend['peak_rss_mb'] < 400 and trend['peak_fds'] > 3, name
    assert (out / 'rss.png').read_bytes()[:4] == b'\x89PNG'
    assert processes_on_domain(ros_domain) == []
