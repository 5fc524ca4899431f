"""Ingest of bag folders: scored from the bag and equal to the live final, idempotent,
damaged bags repaired or refused with the reason, never half-imported, and a killed
ingest completed by a re-run (SQLite and PostgreSQL)."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sqlalchemy import create_engine, func, select, text
from synthetic import T0, write_scored_bag

from isle_academy_ros.store.ingest import bag_checksum, ingest_bag, ingest_paths
from isle_academy_ros.store.schema import PenaltyEvent, Session, User

INGEST = Path(sys.prefix) / 'bin' / 'ingest'


def counts(store):
    with store.reading() as db:
        return (db.scalar(select(func.count(Session.id))),
                db.scalar(select(func.count(PenaltyEvent.id))),
                db.scalar(select(func.count(User.id))))


def test_a_bag_is_stored_with_the_score_recomputed_from_it_equal_to_the_live_final(
        store, tmp_path):
    live = write_scored_bag(tmp_path / 'run1', 'alice')
    outcome = ingest_bag(store, tmp_path / 'run1')
    assert outcome.status == 'imported', outcome.reason
    with store.reading() as db:
        row = db.get(Session, outcome.session_id)
        assert row.trainee.username == 'alice' and row.scenario == 'wrist_articulation_1'
        assert row.total == live['total'] and json.loads(row.breakdown_json) == live
        assert row.checksum == bag_checksum(tmp_path / 'run1') and not row.repaired
        assert row.bag_path == str((tmp_path / 'run1').resolve())
        assert [(p.penalty, p.points) for p in row.penalties] == [('glass_contact', 5.0)]
        assert row.ended_at > row.started_at and row.software_version == '0.1.0'


def test_importing_again_or_from_a_copy_stores_nothing_more(store, tmp_path):
    write_scored_bag(tmp_path / 'bags' / 'run1', 'alice')
    first = ingest_bag(store, tmp_path / 'bags' / 'run1')
    shutil.copytree(tmp_path / 'bags' / 'run1', tmp_path / 'copy')
    assert ingest_bag(store, tmp_path / 'bags' / 'run1').status == 'duplicate'
    again = ingest_bag(store, tmp_path / 'copy')
    assert (again.status, again.session_id) == ('duplicate', first.session_id)
    assert counts(store) == (1, 1, 1)


def _cut_summary(bag: Path) -> Path:
    """Drop the summary and footer of the bag's file (everything after the data-end
    record) and its metadata.yaml, as when the recorder is killed after its last flush."""
    from mcap.records import DataEnd
    from mcap.stream_reader import StreamReader
    file = next(bag.glob('*.mcap'))
    offset = None
    with open(file, 'rb') as stream:
        for record in StreamReader(stream, skip_magic=False).records:
            if isinstance(record, DataEnd):
                offset = stream.tell()
                break
    assert offset
    with open(file, 'r+b') as stream:
        stream.truncate(offset)
    (bag / 'metadata.yaml').unlink()
    return file


def test_a_damaged_bag_is_repaired_then_stored(store, tmp_path):
    live = write_scored_bag(tmp_path / 'crashed', 'alice')
    file = _cut_summary(tmp_path / 'crashed')
    outcome = ingest_bag(store, tmp_path / 'crashed')
    assert outcome.status == 'imported', outcome.reason
    assert outcome.summary.repaired and outcome.summary.total == live['total']
    assert file.with_name(file.name + '.orig').is_file()       # the original is kept
    assert (tmp_path / 'crashed' / 'metadata.yaml').is_file()
    assert ingest_bag(store, tmp_path / 'crashed').status == 'duplicate'


def test_a_damaged_bag_is_refused_with_the_reason_when_repair_is_not_allowed(store, tmp_path):
    write_scored_bag(tmp_path / 'crashed', 'alice')
    _cut_summary(tmp_path / 'crashed')
    outcome = ingest_bag(store, tmp_path / 'crashed', repair=False)
    assert outcome.status == 'refused' and 'damaged' in outcome.reason
    assert 'never finished' in outcome.reason and counts(store) == (0, 0, 0)


@pytest.mark.parametrize('spoil, reason', [
    ('garbage', 'cannot be repaired'),
    ('score', 'differs from the live final'),
    ('no_summary', 'no live final score'),
    ('no_trainee', 'names no trainee'),
    ('empty', 'no .mcap file'),
])
def test_a_bag_that_cannot_be_trusted_is_refused_and_nothing_is_stored(store, tmp_path,
                                                                        spoil, reason):
    bag = tmp_path / 'bad'
    write_scored_bag(bag, '' if spoil == 'no_trainee' else 'alice',
                     summary=spoil != 'no_summary', in_bag_final=spoil != 'no_summary')
    if spoil == 'garbage':
        next(bag.glob('*.mcap')).write_bytes(b'this is not an mcap file at all')
    elif spoil == 'score':
        final = json.loads((bag / 'score.json').read_text())
        final['total'] += 1.0
        (bag / 'score.json').write_text(json.dumps(final))
    elif spoil == 'empty':
        for file in bag.glob('*.mcap'):
            file.unlink()
    outcome = ingest_bag(store, bag)
    assert outcome.status == 'refused' and reason in outcome.reason, outcome.reason
    assert counts(store) == (0, 0, 0)


def test_a_live_breakdown_differing_only_in_metric_values_is_stored_and_flagged(store,
                                                                               tmp_path):
    bag = tmp_path / 'run'
    final = write_scored_bag(bag, 'alice')
    final['metrics'][1]['value'] += 0.01          # a sample the live node did not get
    (bag / 'score.json').write_text(json.dumps(final))
    outcome = ingest_bag(store, bag)
    assert outcome.status == 'imported', outcome.reason
    assert outcome.summary.total == final['total'] and not outcome.summary.live_breakdown_equal


def test_ingest_of_a_folder_of_bags_reports_each(store, tmp_path):
    for k in range(3):
        write_scored_bag(tmp_path / 'bags' / f'run{k}', 'bob', t0=T0 + k * 10**11,
                         samples=150 + 10 * k)
    outcomes = ingest_paths(store, [tmp_path / 'bags', tmp_path / 'missing'])
    assert [o.status for o in outcomes] == ['imported'] * 3 + ['refused']
    assert counts(store) == (3, 3, 1)


def _rows(url):
    engine = create_engine(url)
    try:
        with engine.connect() as connection:
            return connection.execute(text('SELECT count(*), count(DISTINCT checksum) '
                                           'FROM sessions')).one()
    except Exception:          # the ingest has not created the tables yet
        return (0, 0)
    finally:
        engine.dispose()


def test_killing_the_ingest_mid_way_loses_nothing_and_a_rerun_completes_it(store_url, tmp_path):
    bags = 24
    for k in range(bags):
        write_scored_bag(tmp_path / 'bags' / f'run{k:02d}', f'trainee{k % 3}',
                         t0=T0 + k * 10**11, samples=300 + k)
    env = dict(os.environ, ISLE_PORTAL_DB=store_url)
    process = subprocess.Popen([str(INGEST), str(tmp_path / 'bags')], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               start_new_session=True)
    deadline = time.monotonic() + 120
    while _rows(store_url)[0] < 3:
        assert process.poll() is None, process.stdout.read().decode()
        assert time.monotonic() < deadline, 'the ingest stored nothing in 120 s'
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    process.stdout.close()
    stored, distinct = _rows(store_url)
    assert 3 <= stored < bags and stored == distinct      # killed mid-way, no duplicate
    rerun = subprocess.run([str(INGEST), str(tmp_path / 'bags')], env=env,
                           capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f'{bags - stored} imported, {stored} already stored, 0 refused' in rerun.stdout
    assert _rows(store_url) == (bags, bags)
    engine = create_engine(store_url)
    with engine.connect() as connection:
        orphans = connection.execute(text(
            'SELECT count(*) FROM penalty_events p LEFT JOIN sessions s ON s.id = p.session_id '
            'WHERE s.id IS NULL')).scalar()
        penalties = connection.execute(text('SELECT count(*) FROM penalty_events')).scalar()
    engine.dispose()
    assert orphans == 0 and penalties == bags           # every session whole, none twice


def test_two_ingests_of_the_same_bag_at_once_store_it_once(store, tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from isle_academy_ros.store.ingest import read_bag, store_summary
    write_scored_bag(tmp_path / 'run', 'newcomer')
    summary = read_bag(tmp_path / 'run')
    with ThreadPoolExecutor(4) as pool:
        outcomes = list(pool.map(lambda _: store_summary(store, summary), range(4)))
    assert sorted(o.status for o in outcomes) == ['duplicate'] * 3 + ['imported']
    assert counts(store) == (1, 1, 1)
