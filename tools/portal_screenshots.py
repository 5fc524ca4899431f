"""Screenshots of the portal for docs/portal.md, taken in headless Debian Chromium:
a store with a small made-up centre (test/portal/populate.py) and one synthetic recorded
bag, a real ``portal`` process on 127.0.0.1, then login, trainee dashboard, session
report and group table as PNG files in docs/images/.

    .venv/bin/python tools/portal_screenshots.py
"""
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'test' / 'portal'))
OUT = REPO / 'docs' / 'images'


def main() -> None:
    from playwright.sync_api import sync_playwright
    from populate import PASSWORD, centre
    from synthetic import write_scored_bag
    from test_portal_browser import FLAGS, free_port, wait_for_port

    from isle_academy_ros.store.database import open_store
    from isle_academy_ros.store.ingest import ingest_bag
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        url = f'sqlite:///{root}/portal.db'
        store = open_store(url)
        centre(store)
        write_scored_bag(root / 'bags' / 'alice_recorded', 'alice', t0=1_900_000_000_000_000_000)
        recorded = ingest_bag(store, root / 'bags' / 'alice_recorded').session_id
        store.close()
        port = free_port()
        server = subprocess.Popen([str(Path(sys.prefix) / 'bin' / 'portal'), '--db', url,
                                   '--port', str(port)], cwd=root,
                                  env=dict(os.environ, ISLE_PORTAL_SECRET='screenshots'),
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        base = f'http://127.0.0.1:{port}'
        try:
            wait_for_port(port, server)
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path='/usr/bin/chromium',
                                                     headless=True, args=FLAGS)
                page = browser.new_page(viewport={'width': 1200, 'height': 800})
                page.goto(f'{base}/login')
                page.screenshot(path=str(OUT / 'portal_login.png'))
                for who, shots in (('alice', (('/trainees/alice', 'portal_trainee.png'),
                                              (f'/sessions/{recorded}', 'portal_report.png'))),
                                   ('ines', (('/groups/1', 'portal_group.png'),))):
                    page.goto(f'{base}/login')
                    page.fill('input[name=username]', who)
                    page.fill('input[name=password]', PASSWORD)
                    page.click('button[type=submit]')
                    page.wait_for_load_state()
                    for path, name in shots:
                        page.goto(base + path)
                        page.screenshot(path=str(OUT / name), full_page=True)
                    page.click('text=Log out')
                browser.close()
        finally:
            server.terminate()
            server.wait(timeout=30)
    for name in sorted(OUT.glob('portal_*.png')):
        print(name.relative_to(REPO))


if __name__ == '__main__':
    main()
