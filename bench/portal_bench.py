"""The ``portal`` entry of ``make bench``: the trainee dashboard served by a real
``portal`` process over a store of 10,000 sessions (100 trainees × 4 scenarios × 25 runs;
the dashboard lists one trainee's 100 sessions and draws 4 learning curves with cohort
means over all 10,000), in pages per second, against a static file of the same server;
and ingest throughput of synthetic scored bags in sessions per second, against scoring the
same bags alone (the ``score`` code the ingest runs on each)."""
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'test' / 'portal'))

__all__ = ['portal']


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _rate(client, path: str, seconds: float = 4.0) -> float:
    """Requests per second of GET ``path`` over one keep-alive connection."""
    count, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        answer = client.get(path)
        assert answer.status_code == 200, (path, answer.status_code)
        count += 1
    return count / (time.perf_counter() - start)


def _dashboard(folder: Path) -> dict:
    import httpx
    from populate import PASSWORD, many_sessions

    from isle_academy_ros.store.accounts import create_user, set_password
    from isle_academy_ros.store.database import open_store
    url = f'sqlite:///{folder}/portal.db'
    store = open_store(url)
    start = time.perf_counter()
    stored = many_sessions(store)
    fill_s = time.perf_counter() - start
    create_user(store, 'bench_admin', 'admin', PASSWORD)
    set_password(store, 'bench_admin', PASSWORD)
    store.close()
    port = _free_port()
    server = subprocess.Popen([str(Path(sys.prefix) / 'bin' / 'portal'), '--db', url, '--port',
                               str(port)], env=dict(os.environ, ISLE_PORTAL_SECRET='bench'),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=folder)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                socket.create_connection(('127.0.0.1', port), timeout=0.5).close()
                break
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise RuntimeError('the portal did not start')
                time.sleep(0.05)
        with httpx.Client(base_url=f'http://127.0.0.1:{port}', timeout=60.0) as client:
            page = client.get('/login').text
            token = page.split('name="csrf_token" value="')[1].split('"')[0]
            client.post('/login', data={'username': 'bench_admin', 'password': PASSWORD,
                                        'csrf_token': token})
            dashboard = '/trainees/trainee0042'
            assert 'learning curve: scenario_3' in client.get(dashboard).text
            static = _rate(client, '/static/portal.css')
            pages = _rate(client, dashboard)
    finally:
        server.terminate()
        server.wait(timeout=30)
    return {'stored sessions': stored, 'store fill sessions/s': stored / fill_s,
            'dashboard pages/s': pages, 'static file requests/s (baseline)': static,
            'ratio dashboard/static time': static / pages}


def _ingest(folder: Path, bags: int = 20) -> dict:
    from synthetic import T0, write_scored_bag

    from isle_academy_ros.analytics.rescore import score_bag
    from isle_academy_ros.store.database import open_store
    from isle_academy_ros.store.ingest import ingest_paths
    root = folder / 'bags'
    for k in range(bags):
        write_scored_bag(root / f'run{k:03d}', f'trainee{k % 5}', t0=T0 + k * 10**11,
                         samples=1000)
    start = time.perf_counter()
    for bag in sorted(root.iterdir()):
        score_bag(bag)
    score_s = time.perf_counter() - start
    store = open_store(f'sqlite:///{folder}/ingest.db')
    start = time.perf_counter()
    outcomes = ingest_paths(store, [root])
    ingest_s = time.perf_counter() - start
    start = time.perf_counter()
    again = ingest_paths(store, [root])
    rerun_s = time.perf_counter() - start
    store.close()
    assert [o.status for o in outcomes] == ['imported'] * bags
    assert [o.status for o in again] == ['duplicate'] * bags
    return {'ingest sessions/s (10 s bags)': bags / ingest_s,
            'score only sessions/s (baseline)': bags / score_s,
            'ratio ingest/score time': ingest_s / score_s,
            're-run (all duplicates) sessions/s': bags / rerun_s}


def portal() -> dict:
    from isle_academy_ros.environment import prepare_ros_environment
    prepare_ros_environment()
    with tempfile.TemporaryDirectory() as folder:
        result = _dashboard(Path(folder))
        result.update(_ingest(Path(folder)))
    return result


if __name__ == '__main__':
    for key, value in portal().items():
        print(f'  {key:<44} {value:12.3f}')
