"""The portal's pages through its ASGI app (no browser): login, dashboards, reports,
CSV, group table, admin (SQLite and PostgreSQL)."""
import csv
import io
import zipfile

from populate import PASSWORD
from synthetic import write_scored_bag

from isle_academy_ros.store.ingest import ingest_bag


def test_a_trainee_logs_in_and_lands_on_their_sessions(portal):
    new_client, ids, _ = portal
    client = new_client()
    answer = client.login('alice')
    assert answer.status_code == 303
    page = client.http.get('/', follow_redirects=True)
    assert page.url.path == '/trainees/alice'
    assert page.text.count('/sessions/') >= len(ids['alice'])
    assert 'learning curve: wrist_articulation_1' in page.text and '<svg' in page.text
    assert '80.00' in page.text and '72.50' in page.text


def test_pages_need_a_login(portal):
    new_client, ids, _ = portal
    client = new_client()
    for path in ('/trainees/alice', f'/sessions/{ids["alice"][0]}', '/groups', '/admin',
                 '/trainees/alice/sessions.csv'):
        answer = client.http.get(path, follow_redirects=False)
        assert answer.status_code == 303 and answer.headers['location'] == '/login', path


def test_the_sessions_table_filters_by_scenario_and_date(portal):
    new_client, _, _ = portal
    client = new_client()
    client.login('alice')
    page = client.http.get('/trainees/alice', params={'scenario': 'peg_transfer'}).text
    table = page.split('id="sessions"')[1].split('</table>')[0]
    assert '55.00' in table and '80.00' not in table
    page = client.http.get('/trainees/alice', params={'from': '2026-03-04',
                                                      'to': '2026-03-04'}).text
    table = page.split('id="sessions"')[1].split('</table>')[0]
    assert '80.00' in table and '60.00' not in table and '55.00' not in table
    bad = client.http.get('/trainees/alice', params={'from': 'yesterday'})
    assert bad.status_code == 400 and 'is not a date' in bad.text


def test_the_csv_export_has_the_filtered_sessions(portal):
    new_client, ids, _ = portal
    client = new_client()
    client.login('alice')
    answer = client.http.get('/trainees/alice/sessions.csv',
                             params={'scenario': 'wrist_articulation_1'})
    assert answer.headers['content-type'].startswith('text/csv')
    rows = list(csv.DictReader(io.StringIO(answer.text)))
    assert [float(r['total']) for r in rows] == [80.0, 72.5, 60.0]
    assert {r['trainee'] for r in rows} == {'alice'}


def test_an_instructor_sees_the_group_table_of_best_and_latest(portal):
    new_client, _, _ = portal
    client = new_client()
    client.login('ines')
    groups = client.http.get('/', follow_redirects=True)
    assert groups.url.path == '/groups'
    assert 'Group A' in groups.text and 'Group B' not in groups.text
    link = groups.text.split('href="/groups/')[1].split('"')[0]
    table = client.http.get(f'/groups/{link}').text
    assert 'alice' in table and 'bob' in table and 'carol' not in table
    assert '80.00' in table and '40.00 (2)' in table and '50.00' in table
    assert client.http.get('/trainees/bob').status_code == 200


def test_a_session_page_shows_the_report_from_its_bag_with_downloads(store, tmp_path):
    from starlette.testclient import TestClient

    from isle_academy_ros.portal.app import PortalConfig, create_app
    from isle_academy_ros.store.accounts import create_user
    live = write_scored_bag(tmp_path / 'bags' / 'alice_run', 'alice')
    create_user(store, 'alice', 'trainee', PASSWORD)
    session_id = ingest_bag(store, tmp_path / 'bags' / 'alice_run').session_id
    with TestClient(create_app(PortalConfig(store, 'k')), base_url='http://127.0.0.1') as http:
        from portal_client import PortalClient
        client = PortalClient(http)
        client.login('alice')
        page = http.get(f'/sessions/{session_id}').text
        assert 'Score breakdown' in page and 'Pedal timeline' in page
        assert 'identical to the live final' in page
        assert f'<strong id="stored-total">{live["total"]:.2f}</strong>' in page
        archive = zipfile.ZipFile(io.BytesIO(http.get(f'/sessions/{session_id}/bag.zip').content))
        assert sorted(archive.namelist()) == ['alice_run/alice_run_0.mcap',
                                              'alice_run/metadata.yaml', 'alice_run/score.json']
        one = http.get(f'/sessions/{session_id}/files/metadata.yaml')
        assert one.status_code == 200 and b'rosbag2_bagfile_information' in one.content


def test_an_admin_creates_accounts_groups_and_memberships(portal):
    new_client, _, store = portal
    client = new_client()
    client.login('ada')
    token = client.token('/admin')
    made = client.http.post('/admin/users', data={'username': 'dora', 'role': 'trainee',
                                                  'password': PASSWORD, 'csrf_token': token})
    assert made.status_code == 200 and 'account dora created' in made.text
    client.http.post('/admin/groups', data={'group': 'Group C', 'csrf_token': token})
    client.http.post('/admin/members', data={'group': 'Group C', 'username': 'dora',
                                             'csrf_token': token})
    bad = client.http.post('/admin/users', data={'username': 'dora', 'role': 'trainee',
                                                 'csrf_token': token})
    assert bad.status_code == 400 and 'exists already' in bad.text
    dora = new_client()
    assert dora.login('dora').status_code == 303
    assert 'dora' in client.http.get('/admin', params={'q': 'dor'}).text


def test_only_an_admin_opens_the_accounts_page(portal):
    new_client, _, _ = portal
    for name in ('alice', 'ines'):
        client = new_client()
        client.login(name)
        assert client.http.get('/admin').status_code == 403
    client = new_client()
    client.login('alice')
    assert client.http.get('/groups').status_code == 403


def test_logout_ends_the_session(portal):
    new_client, _, _ = portal
    client = new_client()
    client.login('alice')
    token = client.token('/trainees/alice')
    assert client.http.post('/logout', data={'csrf_token': token},
                            follow_redirects=False).status_code == 303
    assert client.http.get('/trainees/alice', follow_redirects=False).status_code == 303
