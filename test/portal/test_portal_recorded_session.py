"""A real session: ``bringup --trainee alice`` runs the whole graph (~1 min), registers the
finished bag in the portal store itself, and alice's portal page shows it with the total
of the live ``/score/final`` (as bringup received it, ``--summary-json``)."""
import json
import subprocess
import sys
from pathlib import Path

import pytest
import ros_harness
from populate import PASSWORD
from starlette.testclient import TestClient

from isle_academy_ros.portal.app import PortalConfig, create_app
from isle_academy_ros.store.accounts import create_user
from isle_academy_ros.store.database import open_store
from isle_academy_ros.store.queries import trainee_sessions

# a whole session on wall time: minutes when the 2 cores are shared with other graphs
pytestmark = [pytest.mark.graph, pytest.mark.slow, pytest.mark.timeout(900)]

BRINGUP = Path(sys.prefix) / 'bin' / 'bringup'


def test_a_session_run_by_bringup_for_alice_appears_on_her_page_with_the_live_total(tmp_path):
    url = f'sqlite:///{tmp_path}/portal.db'
    store = open_store(url)
    alice = create_user(store, 'alice', 'trainee', PASSWORD)
    lease = ros_harness.DomainLease()
    try:
        result = subprocess.run(
            [str(BRINGUP), '--trainee', 'alice', '--store', url, '--domain-id',
             str(lease.domain_id), '--bag-root', str(tmp_path / 'bags'), '--log-dir',
             str(tmp_path / 'logs'), '--session-name', 'alice_session', '--summary-json',
             str(tmp_path / 'live_final.json')],
            cwd=ros_harness.REPO, env=ros_harness.ros_environment(lease.domain_id),
            capture_output=True, text=True, timeout=780, start_new_session=True)
    finally:
        lease.release()
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert 'registered in sqlite' in result.stdout and 'imported as session' in result.stdout
    live = json.loads((tmp_path / 'live_final.json').read_text())   # as /score/final sent it
    rows = trainee_sessions(store, alice, 'alice')
    assert len(rows) == 1 and rows[0].total == live['total'] and rows[0].state == live['state']
    assert rows[0].live_total == live['total'] and not rows[0].repaired
    with TestClient(create_app(PortalConfig(store, 'k')), base_url='http://127.0.0.1') as http:
        from portal_client import PortalClient
        PortalClient(http).login('alice')
        page = http.get('/trainees/alice').text
        assert f'<td class="n total">{live["total"]:.2f}</td>' in page
        assert 'alice_session' in page
        report = http.get(f'/sessions/{rows[0].id}').text
        assert 'Score breakdown' in report and 'Pedal timeline' in report
        # the report compares whole breakdowns; on a loaded machine metric values may differ
        # a little (samples the live node missed), the total never (the ingest checks it)
        assert ('identical to the live final' in report
                or f'live total {live["total"]:.2f}' in report)
        assert f'<strong id="stored-total">{live["total"]:.2f}</strong>' in report
    store.close()
