"""Refusals of the portal: other trainees' data, forms without CSRF token, path
traversal, SQL injection in search fields, cookie flags, passwords never in clear."""
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest
from populate import PASSWORD
from sqlalchemy import text
from starlette.routing import Route
from starlette.testclient import TestClient
from synthetic import write_scored_bag

from isle_academy_ros.portal.app import SESSION_COOKIE, PortalConfig, create_app
from isle_academy_ros.portal.security import RateLimiter, UnsafePath, safe_file_in
from isle_academy_ros.store.accounts import create_user
from isle_academy_ros.store.ingest import ingest_bag


def table_counts(store):
    with store.engine.connect() as connection:
        return {t: connection.execute(text(f'SELECT count(*) FROM {t}')).scalar()
                for t in ('users', 'groups', 'memberships', 'sessions', 'penalty_events')}


def test_a_trainee_gets_404_for_everything_of_another_trainee(portal):
    new_client, ids, _ = portal
    alice = new_client()
    alice.login('alice')
    bob_session = ids['bob'][0]
    for path in ('/trainees/bob', '/trainees/bob/sessions.csv', f'/sessions/{bob_session}',
                 f'/sessions/{bob_session}/bag.zip',
                 f'/sessions/{bob_session}/files/metadata.yaml', '/trainees/nobody',
                 '/sessions/999999'):
        answer = alice.http.get(path)
        assert answer.status_code == 404, path
        assert 'bob' not in answer.text.split('<main>')[1], path
    instructor = new_client()
    instructor.login('ines')
    for path in ('/trainees/carol', f'/sessions/{ids["carol"][0]}'):
        assert instructor.http.get(path).status_code == 404, path
    assert instructor.http.get(f'/sessions/{bob_session}').status_code == 200


def post_routes(app):
    for route in app.routes:
        if isinstance(route, Route) and 'POST' in (route.methods or ()):
            yield route.path.replace('{action}', 'users')


def test_every_form_posted_without_or_with_a_wrong_csrf_token_is_refused(portal):
    new_client, _, store = portal
    before = table_counts(store)
    anonymous = new_client()
    anonymous.http.get('/login')
    refused = anonymous.http.post('/login', data={'username': 'alice', 'password': PASSWORD})
    assert refused.status_code == 403 and 'CSRF' in refused.text
    admin = new_client()
    admin.login('ada')
    app = admin.http.app
    paths = list(post_routes(app))
    assert {'/login', '/logout', '/admin/users'} <= set(paths)
    for path in paths:
        form = {'username': 'eve', 'role': 'admin', 'password': PASSWORD, 'group': 'X'}
        assert admin.http.post(path, data=form).status_code == 403, path
        form['csrf_token'] = 'forged-token'
        assert admin.http.post(path, data=form).status_code == 403, path
    for action in ('password', 'groups', 'members'):
        assert admin.http.post(f'/admin/{action}', data={'username': 'alice',
                               'password': 'x' * 12, 'group': 'Group A'}).status_code == 403
    assert table_counts(store) == before
    assert admin.http.get('/admin').status_code == 200      # still logged in


def test_a_bag_file_name_with_dots_slashes_or_an_absolute_path_is_refused(store, tmp_path):
    write_scored_bag(tmp_path / 'bags' / 'run', 'alice')
    (tmp_path / 'secret.txt').write_text('not for the portal')
    os.symlink(tmp_path / 'secret.txt', tmp_path / 'bags' / 'run' / 'link.txt')
    create_user(store, 'alice', 'trainee', PASSWORD)
    session_id = ingest_bag(store, tmp_path / 'bags' / 'run').session_id
    with TestClient(create_app(PortalConfig(store, 'k')), base_url='http://127.0.0.1') as http:
        from portal_client import PortalClient
        PortalClient(http).login('alice')
        base = f'/sessions/{session_id}/files/'
        for name in ('..%2F..%2Fsecret.txt', '../../secret.txt', '%2E%2E/secret.txt',
                     '%2Fetc%2Fpasswd', '/etc/passwd', '%2E%2E', '%2E', 'link.txt',
                     f'..%2F{"..%2F" * 8}etc%2Fpasswd', '.hidden', 'x%00y'):
            answer = http.get(base + name)
            assert answer.status_code in (400, 404), name
            assert b'not for the portal' not in answer.content
            assert b'root:' not in answer.content
        assert http.get(base + 'score.json').status_code == 200
    for name in ('../x', '/etc/passwd', 'a/b', '..', '', 'a\\b'):
        with pytest.raises(UnsafePath):
            safe_file_in(tmp_path / 'bags' / 'run', name)
    with pytest.raises(UnsafePath, match='outside the bag folder'):
        safe_file_in(tmp_path / 'bags' / 'run', 'link.txt')


INJECTIONS = ("' OR '1'='1", "'; DROP TABLE sessions; --", '" OR 1=1 --', '%',
              "alice' --", "1; DELETE FROM users", "wrist_articulation_1' UNION SELECT * "
              "FROM users --")


def test_sql_injection_strings_in_every_search_field_change_nothing(portal):
    new_client, ids, store = portal
    before = table_counts(store)
    alice = new_client()
    alice.login('alice')
    own = alice.http.get('/trainees/alice').text.count('href="/sessions/')
    for attack in INJECTIONS:
        page = alice.http.get('/trainees/alice', params={'scenario': attack})
        assert page.status_code == 200 and 'No session matches.' in page.text, attack
        for field in ('from', 'to'):
            assert alice.http.get('/trainees/alice', params={field: attack}).status_code == 400
        csv_rows = alice.http.get('/trainees/alice/sessions.csv',
                                  params={'scenario': attack}).text.splitlines()
        assert len(csv_rows) == 1, attack           # the header only
        assert alice.http.get(f'/trainees/{attack}').status_code == 404
        assert new_client().login(attack, attack).status_code == 401
    admin = new_client()
    admin.login('ada')
    for attack in INJECTIONS:
        page = admin.http.get('/admin', params={'q': attack}).text
        assert page.split('id="users"')[1].split('</table>')[0].count('<td>') == 0, attack
    assert alice.http.get('/trainees/alice').text.count('href="/sessions/') == own
    assert table_counts(store) == before


def test_the_session_cookie_is_httponly_samesite_strict_signed_and_secure_behind_https(
        centre_store):
    store, _ = centre_store
    for https_only in (False, True):
        app = create_app(PortalConfig(store, 'k', https_only=https_only))
        with TestClient(app, base_url='https://127.0.0.1') as http:
            answer = http.get('/login')
            cookie = answer.headers['set-cookie']
            assert cookie.startswith(f'{SESSION_COOKIE}=')
            flags = {part.strip().lower() for part in cookie.split(';')}
            assert 'httponly' in flags and 'samesite=strict' in flags and 'path=/' in flags
            assert ('secure' in flags) == https_only
            assert "script-src" not in answer.headers['content-security-policy']
            assert "default-src 'none'" in answer.headers['content-security-policy']
            assert answer.headers['x-frame-options'] == 'DENY'
    app = create_app(PortalConfig(store, 'k'))
    with TestClient(app, base_url='http://127.0.0.1') as http:
        from portal_client import PortalClient
        client = PortalClient(http)
        client.login('alice')
        value = http.cookies[SESSION_COOKIE]
        assert http.get('/trainees/alice').status_code == 200
        http.cookies.set(SESSION_COOKIE, value[:-4] + ('AAAA' if value[-4:] != 'AAAA' else 'BBBB'),
                         domain='127.0.0.1')
        assert http.get('/trainees/alice', follow_redirects=False).status_code == 303


def test_logins_from_one_address_are_rate_limited(centre_store):
    store, _ = centre_store
    app = create_app(PortalConfig(store, 'k', login_attempts_per_min=3))
    with TestClient(app, base_url='http://127.0.0.1') as http:
        from portal_client import PortalClient
        client = PortalClient(http)
        codes = [client.login(f'user{k}', 'wrong password').status_code for k in range(5)]
        assert codes == [401, 401, 401, 429, 429]
        assert 'Too many login attempts' in client.login('alice').text
    clock = [0.0]
    limiter = RateLimiter(2, 60.0, clock=lambda: clock[0])
    assert [limiter.allow('a')[0] for _ in range(3)] == [True, True, False]
    clock[0] = 61.0
    assert limiter.allow('a') == (True, 0)


def test_passwords_are_never_stored_or_logged_in_clear(portal, caplog):
    new_client, _, store = portal
    caplog.set_level(logging.DEBUG)
    client = new_client()
    client.login('alice')
    client.login('alice', 'a wrong password typed')
    admin = new_client()
    admin.login('ada')
    admin.http.post('/admin/users', data={'username': 'dora', 'role': 'trainee',
                                          'password': 'dora secret pw 1',
                                          'csrf_token': admin.token('/admin')})
    logged = caplog.text
    assert 'login of' in logged and 'login refused' in logged
    for secret in (PASSWORD, 'a wrong password typed', 'dora secret pw 1'):
        assert secret not in logged
    with store.engine.connect() as connection:
        cells = [str(c) for row in connection.execute(text('SELECT * FROM users')) for c in row]
    for secret in (PASSWORD, 'dora secret pw 1'):
        assert not any(secret in cell for cell in cells)


def test_the_admin_command_reads_the_password_from_stdin_never_from_argv(tmp_path):
    url = f'sqlite:///{tmp_path}/portal.db'
    admin = Path(sys.prefix) / 'bin' / 'admin'
    made = subprocess.run([str(admin), '--db', url, 'create-user', 'ines', '--password-stdin'],
                          input='first instructor pw\n', capture_output=True, text=True,
                          timeout=60)
    assert made.returncode == 0, made.stderr
    assert 'created instructor ines' in made.stdout
    assert 'first instructor pw' not in made.stdout + made.stderr
    short = subprocess.run([str(admin), '--db', url, 'set-password', 'ines', '--password-stdin'],
                           input='short\n', capture_output=True, text=True, timeout=60)
    assert short.returncode == 1 and 'at least 10 characters' in short.stderr
    from isle_academy_ros.store.accounts import authenticate
    from isle_academy_ros.store.database import open_store
    store = open_store(url)
    assert authenticate(store, 'ines', 'first instructor pw').user.role == 'instructor'
    store.close()
    usage = subprocess.run([str(admin), '--db', url, 'create-user', 'x', '--password', 'p'],
                           capture_output=True, text=True, timeout=60)
    assert usage.returncode == 2                         # no such option
