"""Files the project writes over (a session's score.json, a bag's metadata.yaml, a
calibrated scenario, a cohort's tables, the console's URL file) are replaced in one step: a
reader that polls for the file sees none or all of it, and a process stopped while it writes
leaves the previous file whole."""
import os
import stat

import pytest

from isle_academy_ros import files
from isle_academy_ros.files import write_atomically


def test_a_file_is_replaced_with_text_or_bytes(tmp_path):
    target = tmp_path / 'score.json'
    write_atomically(target, '{"total": 1}')
    assert target.read_text() == '{"total": 1}'
    write_atomically(target, b'{"total": 2}')
    assert target.read_bytes() == b'{"total": 2}'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['score.json']


def test_the_file_appears_only_once_it_is_whole(tmp_path, monkeypatch):
    # What CI once saw: the bridge created console_url.txt, and the test that polled for it
    # read it before the URL was in it ('' + '&width=...' is not a URL).
    target = tmp_path / 'console_url.txt'
    seen_at_rename = []
    real_replace = os.replace

    def look_then_replace(source, destination):
        seen_at_rename.append((target.exists(), open(source, encoding='utf-8').read()))
        real_replace(source, destination)
    monkeypatch.setattr(files.os, 'replace', look_then_replace)
    write_atomically(target, 'http://127.0.0.1:8000/?token=abc\n')
    assert seen_at_rename == [(False, 'http://127.0.0.1:8000/?token=abc\n')]
    assert target.read_text() == 'http://127.0.0.1:8000/?token=abc\n'


def test_a_secret_is_written_readable_by_its_owner_only(tmp_path):
    target = tmp_path / 'console_url.txt'
    write_atomically(target, 'http://127.0.0.1:8000/?token=abc\n', mode=0o600)
    assert stat.S_IMODE(target.stat().st_mode) == 0o600


def test_a_write_stopped_halfway_leaves_the_previous_file_and_no_partial(tmp_path, monkeypatch):
    target = tmp_path / 'metadata.yaml'
    target.write_text('the previous, whole file\n')

    def ctrl_c_before_the_rename(source, destination):
        raise KeyboardInterrupt
    monkeypatch.setattr(files.os, 'replace', ctrl_c_before_the_rename)
    with pytest.raises(KeyboardInterrupt):
        write_atomically(target, 'a new file that never finished being written\n')
    monkeypatch.undo()
    assert target.read_text() == 'the previous, whole file\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['metadata.yaml']


def test_a_full_disk_is_an_oserror_and_the_previous_file_stays(tmp_path, monkeypatch):
    target = tmp_path / 'cohort.csv'
    target.write_bytes(b'run,total\n1,80\n')
    real_fdopen = os.fdopen

    class FullDisk:
        def __init__(self, fd, *args, **kwargs):
            self.file = real_fdopen(fd, *args, **kwargs)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.file.close()

        def write(self, data):
            raise OSError(28, 'No space left on device')
    monkeypatch.setattr(files.os, 'fdopen', FullDisk)
    with pytest.raises(OSError, match='No space'):
        write_atomically(target, b'run,total\n1,80\n2,85\n')
    monkeypatch.undo()
    assert target.read_bytes() == b'run,total\n1,80\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['cohort.csv']


def test_an_exclusive_write_keeps_a_file_that_is_there_and_leaves_no_partial(tmp_path):
    target = tmp_path / 'portal_secret'
    write_atomically(target, 'first key\n', mode=0o600, exclusive=True)
    assert target.read_text() == 'first key\n' and stat.S_IMODE(target.stat().st_mode) == 0o600
    with pytest.raises(FileExistsError):
        write_atomically(target, 'second key\n', mode=0o600, exclusive=True)
    assert target.read_text() == 'first key\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['portal_secret']


def test_the_portal_key_is_made_once_whole_and_kept_by_a_second_portal(tmp_path, monkeypatch):
    from isle_academy_ros.portal import portal_cli
    monkeypatch.delenv('ISLE_PORTAL_SECRET', raising=False)
    target = tmp_path / 'data' / 'portal_secret'
    key = portal_cli.load_secret(target)
    assert len(key) == 64 and target.read_text() == key + '\n'
    assert stat.S_IMODE(target.stat().st_mode) == 0o600
    assert portal_cli.load_secret(target) == key
    # another portal that wrote the file between this one's look and its write wins: both
    # go on with the key on disk
    other = tmp_path / 'raced' / 'portal_secret'
    real_write = portal_cli.write_atomically

    def another_portal_first(path, data, **kwargs):
        real_write(path, 'the other portal key\n', **kwargs)
        real_write(path, data, **kwargs)
    monkeypatch.setattr(portal_cli, 'write_atomically', another_portal_first)
    assert portal_cli.load_secret(other) == 'the other portal key'
    assert other.read_text() == 'the other portal key\n'


def test_two_writers_at_once_each_write_their_own_partial_file(tmp_path, monkeypatch):
    # a second portal writes its key while the first is about to link its own: each has
    # its own partial file, so the second's key is whole on disk, the first is told the
    # file is there, and no partial file is left (with one <name>.partial for both, the
    # second truncated and took the first's)
    target = tmp_path / 'portal_secret'
    real_link = os.link
    second = []

    def the_other_writes_first(source, destination):
        if not second:
            second.append(True)
            write_atomically(target, 'second key\n', mode=0o600, exclusive=True)
        real_link(source, destination)
    monkeypatch.setattr(files.os, 'link', the_other_writes_first)
    with pytest.raises(FileExistsError):
        write_atomically(target, 'first key\n', mode=0o600, exclusive=True)
    assert target.read_text() == 'second key\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['portal_secret']
