"""The portal in headless Chromium (Debian's ``chromium``, driven by playwright's Python
client with ``executable_path``: no browser download), against a real ``portal`` server
process on 127.0.0.1."""
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from populate import PASSWORD, centre
from synthetic import write_scored_bag

from isle_academy_ros.store.accounts import MAX_FAILURES, create_user
from isle_academy_ros.store.database import open_store
from isle_academy_ros.store.ingest import ingest_bag

pytestmark = pytest.mark.browser

CHROMIUM = Path('/usr/bin/chromium')
PORTAL = Path(sys.prefix) / 'bin' / 'portal'
FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync']


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def wait_for_port(port: int, process, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert process.poll() is None, 'the portal exited'
        try:
            with socket.create_connection(('127.0.0.1', port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.05)
    raise AssertionError(f'the portal did not listen on {port} within {timeout_s} s')


@pytest.fixture(scope='module')
def server(tmp_path_factory):
    """A portal process over a store with the centre's accounts and one real bag of alice."""
    root = tmp_path_factory.mktemp('browser')
    url = f'sqlite:///{root}/portal.db'
    store = open_store(url)
    centre(store)
    create_user(store, 'dave', 'trainee', PASSWORD)
    write_scored_bag(root / 'bags' / 'alice_recorded', 'alice', t0=1_900_000_000_000_000_000)
    recorded = ingest_bag(store, root / 'bags' / 'alice_recorded').session_id
    store.close()
    port = free_port()
    log = open(root / 'portal.log', 'w')
    process = subprocess.Popen([str(PORTAL), '--db', url, '--port', str(port)],
                               env=dict(os.environ, ISLE_PORTAL_SECRET='browser-test'),
                               stdout=log, stderr=subprocess.STDOUT, cwd=root)
    try:
        wait_for_port(port, process)
        yield {'base': f'http://127.0.0.1:{port}', 'recorded': recorded, 'log': root / 'portal.log'}
    finally:
        process.terminate()
        process.wait(timeout=30)
        log.close()


@pytest.fixture(scope='module')
def browser(tmp_path_factory):
    from playwright.sync_api import sync_playwright
    assert CHROMIUM.is_file(), 'Debian chromium missing: run `make system-deps`'
    with sync_playwright() as playwright:     # launch() gives it a new empty profile
        launched = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                                              args=FLAGS)
        yield launched
        launched.close()


@pytest.fixture
def page(browser):
    context = browser.new_context()
    opened = context.new_page()
    opened.set_default_timeout(20_000)
    yield opened
    context.close()


def log_in(page, base, username, password=PASSWORD):
    page.goto(f'{base}/login')
    page.fill('input[name=username]', username)
    page.fill('input[name=password]', password)
    page.click('button[type=submit]')
    page.wait_for_load_state()


def test_a_trainee_logs_in_sees_sessions_and_a_learning_curve_and_opens_a_report(server, page):
    log_in(page, server['base'], 'alice')
    assert page.url == f'{server["base"]}/trainees/alice'
    rows = page.locator('#sessions tr')
    assert rows.count() == 1 + 5                       # header + 4 made-up + 1 recorded
    assert page.locator('figure.curve svg').count() == 2
    assert page.locator('figure.curve[data-scenario=wrist_articulation_1] polyline').count() == 2
    page.click(f'a[href="/sessions/{server["recorded"]}"]')
    page.wait_for_load_state()
    assert page.locator('h2', has_text='Score breakdown').is_visible()
    assert page.locator('h2', has_text='Pedal timeline').is_visible()
    assert page.locator('#stored-total').inner_text() == '95.00'
    assert page.locator('text=identical to the live final').count() == 1


def test_an_instructor_logs_in_and_sees_the_group_table(server, page):
    log_in(page, server['base'], 'ines')
    assert page.url == f'{server["base"]}/groups'
    page.click('text=Group A')
    page.wait_for_load_state()
    table = page.locator('#group-table')
    assert table.is_visible()
    text = table.inner_text()
    assert 'alice' in text and 'bob' in text and 'carol' not in text
    alice_row = page.locator('#group-table tr', has_text='alice')
    # best per scenario: peg_transfer 55, wrist_articulation_1 95 (the recorded run)
    assert alice_row.locator('td.best').all_inner_texts() == ['55.00', '95.00']


def test_a_wrong_password_is_refused(server, page):
    log_in(page, server['base'], 'alice', 'not her password')
    assert page.url == f'{server["base"]}/login'
    assert page.locator('#login-error').inner_text() == 'Wrong user name or password.'
    page.goto(f'{server["base"]}/trainees/alice')
    assert page.url == f'{server["base"]}/login'         # not logged in


def test_after_too_many_failed_logins_the_account_is_throttled(server, page):
    for k in range(MAX_FAILURES - 1):
        log_in(page, server['base'], 'dave', f'wrong guess {k}')
        assert 'Wrong user name or password' in page.locator('#login-error').inner_text()
    log_in(page, server['base'], 'dave', 'wrong guess again')
    assert 'account is locked' in page.locator('#login-error').inner_text()
    log_in(page, server['base'], 'dave', PASSWORD)       # the right one: still locked
    assert 'account is locked' in page.locator('#login-error').inner_text()
    assert page.url == f'{server["base"]}/login'
    assert PASSWORD not in server['log'].read_text()
