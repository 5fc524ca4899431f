"""bringup --trainee: the id reaches the recorder, bad ids and --no-record are refused,
and the ingest step stores the finished bag (or says why not)."""
import pytest
from synthetic import write_scored_bag

from isle_academy_ros.bringup.cli import Bringup, parse_args
from isle_academy_ros.bringup.graph import GRAPH
from isle_academy_ros.store.database import open_store
from isle_academy_ros.store.register import register_bag


def test_the_trainee_id_is_recorded_as_a_string_by_the_recorder_only():
    bringup = Bringup(parse_args(['--trainee', '0042']))
    by_name = {node.executable: bringup.node_argv(node) for node in GRAPH}
    assert "session.trainee_id:='0042'" in by_name['recorder']
    others = [a for name, argv in by_name.items() if name != 'recorder' for a in argv]
    assert not any('trainee_id' in a for a in others)


@pytest.mark.parametrize('argv, message', [
    (['--trainee', '../alice'], '--trainee: 1-64 letters'),
    (['--trainee', 'alice bob'], '--trainee: 1-64 letters'),
    (['--trainee', 'alice', '--no-record'], 'drop --no-record'),
])
def test_a_bad_trainee_id_or_no_recording_is_a_usage_error(argv, message, capsys):
    with pytest.raises(SystemExit):
        parse_args(argv)
    assert message in capsys.readouterr().err


def test_the_ingest_step_registers_the_bag_once_and_reports_a_refusal(tmp_path):
    url = f'sqlite:///{tmp_path}/portal.db'
    write_scored_bag(tmp_path / 'bags' / 's1', 'alice')
    assert register_bag(tmp_path / 'bags' / 's1', 'alice', url)[0]
    stored, line = register_bag(tmp_path / 'bags' / 's1', 'alice', url)
    assert stored and 'already stored as session 1' in line
    stored, line = register_bag(tmp_path / 'bags' / 's1', 'bob', url)
    assert stored                     # known by checksum: nothing is re-read or changed
    write_scored_bag(tmp_path / 'bags' / 's2', 'alice', samples=120)
    stored, line = register_bag(tmp_path / 'bags' / 's2', 'bob', url)
    assert not stored and "belongs to trainee 'alice', not 'bob'" in line
    stored, line = register_bag(tmp_path / 'bags' / 's3', 'alice', 'nonsense://')
    assert not stored and 'session not registered' in line
    store = open_store(url)
    with store.reading() as db:
        from sqlalchemy import func, select

        from isle_academy_ros.store.schema import Session
        assert db.scalar(select(func.count(Session.id))) == 1
    store.close()
