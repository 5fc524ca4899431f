"""``ingest``: import recorded bag folders into the session store.

    ingest BAG_OR_FOLDER [...] [--db URL] [--trainee ID] [--no-repair]

Each bag is imported in one transaction (all its rows or none: a killed ingest loses
nothing and a re-run completes it) and at most once: the store keys a session by the
sha256 of its ``.mcap`` files, so importing it again (also from a copy) is a no-op. A bag
whose recorder died is first made whole with :func:`~isle_academy_ros.recording.repair.
repair_bag` (original kept as ``.orig``; ``--no-repair`` refuses it instead). The stored
score is recomputed from the bag with :func:`~isle_academy_ros.analytics.rescore.score_bag`
(the ``score`` command) and its state and total must equal the session's live final
(``score.json`` the analytics node wrote into the bag folder, else the last
``/score/final`` recorded): otherwise, or when no run ended in the bag, the bag is refused
with the reason. Whether the whole breakdown is identical is stored too: metric values
(path length, ...) can differ a little when the live node missed samples the recorder
got, or the reverse, on a loaded machine.

Exit 0 when every bag is stored (new or already), 1 if any was refused, 2 if the store
cannot be opened or nothing was named.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from mcap.exceptions import McapError
from sqlalchemy import select
from sqlalchemy.exc import IntegrityError

from isle_academy_ros import __version__
from isle_academy_ros.store import StoreError
from isle_academy_ros.store.accounts import AccountError, ensure_trainee, utc_now, \
    valid_username
from isle_academy_ros.store.database import Store
from isle_academy_ros.store.records import PenaltyRecord
from isle_academy_ros.store.schema import PenaltyEvent, Session

__all__ = ['IngestRefused', 'BagSummary', 'IngestOutcome', 'SUMMARY_FILE', 'bag_checksum',
           'read_bag', 'ingest_bag', 'ingest_paths', 'main']

#: The live final breakdown the analytics node writes into the bag folder.
SUMMARY_FILE = 'score.json'
_TERMINAL = ('passed', 'failed', 'aborted')
#: Totals are rounded to 1e-6 by the scorer; live and recomputed must agree to that.
TOTAL_TOLERANCE = 1e-6


class IngestRefused(StoreError):
    """The bag cannot be imported; the message says why."""


@dataclass(frozen=True)
class BagSummary:
    """What the store keeps of one bag (times naive UTC, from the recorder's clock)."""
    path: Path
    name: str
    trainee: str
    scenario: str
    title: str
    started_at: datetime
    ended_at: datetime
    state: str
    total: float
    breakdown: dict
    live_total: float
    live_breakdown_equal: bool
    software_version: str
    checksum: str
    repaired: bool
    penalties: tuple[PenaltyRecord, ...]


@dataclass(frozen=True)
class IngestOutcome:
    """``status``: ``imported``, ``duplicate`` (``session_id`` is the stored one) or
    ``refused`` (``reason``)."""
    path: Path
    status: str
    session_id: int | None = None
    reason: str = ''
    summary: BagSummary | None = None


def _utc(ns: int) -> datetime:
    return datetime.fromtimestamp(ns / 1e9, timezone.utc).replace(tzinfo=None)


def _mcap_files(path: Path) -> list[Path]:
    from isle_academy_ros.recording.errors import RecordingError
    from isle_academy_ros.recording.repair import mcap_files_on_disk
    try:
        return [f for f in mcap_files_on_disk(path) if f.is_file()]
    except RecordingError:      # metadata.yaml names files that are not there
        return []


def bag_checksum(path: str | Path) -> str:
    """sha256 over the names and bytes of the bag's ``.mcap`` files, in split order."""
    digest = hashlib.sha256()
    for file in _mcap_files(Path(path)):
        digest.update(file.name.encode() + b'\0')
        with open(file, 'rb') as stream:
            for block in iter(lambda: stream.read(1 << 20), b''):
                digest.update(block)
    return digest.hexdigest()


def _needs_repair(path: Path) -> str:
    """Why the bag is not whole ('' if it is)."""
    from isle_academy_ros.recording.bag_metadata import METADATA_FILE
    from isle_academy_ros.recording.repair import is_finished
    for file in _mcap_files(path):
        if not is_finished(file):
            return f'{file.name} was never finished (its recorder died)'
    if not (path / METADATA_FILE).is_file():
        return f'{METADATA_FILE} is missing'
    return ''


def _repair(path: Path) -> None:
    from isle_academy_ros.recording.errors import RecordingError
    from isle_academy_ros.recording.repair import repair_bag
    try:
        repair_bag(path, backup=True)
    except (RecordingError, McapError, OSError) as err:
        raise IngestRefused(f'damaged and cannot be repaired: {err}') from err


def _live_final(path: Path, recorded: dict | None) -> dict:
    summary = path / SUMMARY_FILE
    if summary.is_file():
        try:
            return json.loads(summary.read_text(encoding='utf-8'))
        except (ValueError, OSError) as err:
            raise IngestRefused(f'{SUMMARY_FILE} cannot be read: {err}') from err
    if recorded is None:
        raise IngestRefused(f'no live final score to check against (no {SUMMARY_FILE}, '
                            'no /score/final in the bag)')
    return recorded


def read_bag(path: str | Path, *, trainee: str = '', repair: bool = True) -> BagSummary:
    """Check, repair if allowed, score and summarize bag folder ``path`` (IngestRefused
    with the reason when it cannot be stored; the store is not touched)."""
    from isle_academy_ros.analytics.rescore import score_bag
    from isle_academy_ros.recording.bag_reader import BagReader
    from isle_academy_ros.recording.decoding import decoded_messages
    from isle_academy_ros.recording.errors import RecordingError
    path = Path(path)
    if not path.is_dir():
        raise IngestRefused('not a bag folder')
    if not _mcap_files(path):
        raise IngestRefused('no .mcap file in this folder')
    damage = _needs_repair(path)
    repaired = False
    if damage:
        if not repair:
            raise IngestRefused(f'damaged: {damage}; run `repair` on it or ingest without '
                                '--no-repair')
        _repair(path)
        repaired = True
    try:
        scorer = score_bag(path)
        events, recorded_final, penalties = [], None, []
        with BagReader(path, strict=False) as reader:
            facts = dict(reader.session)
            for item in decoded_messages(reader, ['/scenario/events', '/score/final',
                                                  '/score/penalty_events']):
                if item.topic == '/scenario/events':
                    events.append((item.log_time_ns, json.loads(item.message.data)))
                elif item.topic == '/score/final':
                    recorded_final = json.loads(item.message.data)
                else:
                    penalties.append(json.loads(item.message.data))
    except (RecordingError, McapError, OSError, ValueError) as err:
        raise IngestRefused(f'cannot be read: {err}') from err
    final = scorer.final
    if final is None:
        raise IngestRefused('no run ended in this bag: nothing to score')
    live = _live_final(path, recorded_final)
    try:
        same = (live['state'] == final['state']
                and abs(float(live['total']) - float(final['total'])) <= TOTAL_TOLERANCE)
    except (KeyError, TypeError, ValueError) as err:
        raise IngestRefused(f'the live final is not a score breakdown: {err!r}') from err
    if not same:
        raise IngestRefused(f'the score recomputed from the bag ({final["state"]}, total '
                            f'{final["total"]:.6f}) differs from the live final '
                            f'({live.get("state")}, total {live.get("total")})')
    who = facts.get('trainee_id', '')
    if trainee and who and trainee != who:
        raise IngestRefused(f'the bag belongs to trainee {who!r}, not {trainee!r}')
    who = who or trainee
    if not who:
        raise IngestRefused('the bag names no trainee (record with `bringup --trainee ID` '
                            'or ingest with --trainee ID)')
    if not valid_username(who):
        raise IngestRefused(f'{who!r} is not a valid trainee id')
    start_ns = int(facts.get('start_time_ns') or 0)
    starts = [t for t, e in events if e.get('type') == 'started']
    ends = [t for t, e in events if e.get('type') in _TERMINAL]
    started_ns = starts[-1] if starts else start_ns
    ended_ns = ends[-1] if ends else started_ns
    return BagSummary(
        path=path.resolve(), name=facts.get('session_name') or path.name, trainee=who,
        scenario=final['scenario'], title=final.get('title', ''), started_at=_utc(started_ns),
        ended_at=_utc(max(ended_ns, started_ns)), state=final['state'],
        total=float(final['total']), breakdown=final, live_total=float(live['total']),
        live_breakdown_equal=live == final,
        software_version=facts.get('package_version') or '', checksum=bag_checksum(path),
        repaired=repaired,
        penalties=tuple(PenaltyRecord(float(p.get('elapsed_s', 0.0)), str(p.get('penalty', '')),
                                      str(p.get('instrument', '')), str(p.get('body', '')),
                                      float(p.get('points', 0.0))) for p in penalties))


def _stored(store: Store, checksum: str) -> int | None:
    with store.reading() as db:
        return db.scalar(select(Session.id).where(Session.checksum == checksum))


def store_summary(store: Store, summary: BagSummary, *, attempts: int = 2) -> IngestOutcome:
    """Insert one summarized bag in one transaction (``duplicate`` if its checksum is
    stored already, also when another ingest stored it a moment ago). A clash on a new
    trainee's account (two consoles registering them at once) is retried."""
    for attempt in range(attempts):
        try:
            return IngestOutcome(summary.path, 'imported', _insert(store, summary),
                                 summary=summary)
        except IntegrityError:
            known = _stored(store, summary.checksum)
            if known is not None:
                return IngestOutcome(summary.path, 'duplicate', known, summary=summary)
            if attempt + 1 == attempts:
                raise
        except AccountError as err:
            return IngestOutcome(summary.path, 'refused', reason=str(err))
    raise AssertionError('unreachable')


def _insert(store: Store, summary: BagSummary) -> int:
    with store.transaction() as db:
        user = ensure_trainee(db, summary.trainee)
        row = Session(
            trainee_id=user.id, name=summary.name, scenario=summary.scenario,
            title=summary.title, started_at=summary.started_at, ended_at=summary.ended_at,
            state=summary.state, total=summary.total, live_total=summary.live_total,
            live_breakdown_equal=summary.live_breakdown_equal,
            breakdown_json=json.dumps(summary.breakdown, sort_keys=True),
            software_version=summary.software_version, bag_path=str(summary.path),
            checksum=summary.checksum, repaired=summary.repaired, ingested_at=utc_now(),
            penalties=[PenaltyEvent(elapsed_s=p.elapsed_s, penalty=p.penalty,
                                    instrument=p.instrument, body=p.body, points=p.points)
                       for p in summary.penalties])
        db.add(row)
        db.flush()
        return row.id


def ingest_bag(store: Store, path: str | Path, *, trainee: str = '',
               repair: bool = True) -> IngestOutcome:
    """Import one bag folder (see module docstring); never raises for a bad bag."""
    path = Path(path)
    if path.is_dir() and _mcap_files(path) and not _needs_repair(path):
        known = _stored(store, bag_checksum(path))     # cheap: no scoring for a re-run
        if known is not None:
            return IngestOutcome(path, 'duplicate', known)
    try:
        summary = read_bag(path, trainee=trainee, repair=repair)
    except IngestRefused as err:
        return IngestOutcome(path, 'refused', reason=str(err))
    return store_summary(store, summary)


def ingest_paths(store: Store, paths: list[Path], *, trainee: str = '', repair: bool = True,
                 report=None) -> list[IngestOutcome]:
    """Ingest bag folders and folders of bags; ``report(outcome)`` after each."""
    from isle_academy_ros.reports.report_cli import find_bags
    outcomes = []
    for path in paths:
        try:
            bags = find_bags([path])
        except FileNotFoundError:
            bags = []
        if not bags:
            outcome = IngestOutcome(path, 'refused', reason='no bag folder here')
            outcomes.append(outcome)
            if report:
                report(outcome)
            continue
        for bag in bags:
            outcome = ingest_bag(store, bag, trainee=trainee, repair=repair)
            outcomes.append(outcome)
            if report:
                report(outcome)
    return outcomes


def describe(outcome: IngestOutcome) -> str:
    if outcome.status == 'imported':
        s = outcome.summary
        note = ' (repaired first)' if s.repaired else ''
        return (f'{outcome.path}: imported as session {outcome.session_id} ({s.trainee}, '
                f'{s.scenario}, {s.state}, total {s.total:.2f}){note}')
    if outcome.status == 'duplicate':
        return f'{outcome.path}: already stored as session {outcome.session_id}'
    return f'{outcome.path}: refused: {outcome.reason}'


def main(argv: list[str] | None = None) -> None:
    from isle_academy_ros.environment import prepare_ros_environment
    from isle_academy_ros.store.database import default_url, open_store
    parser = argparse.ArgumentParser(prog='ingest', description=__doc__.split('\n')[0])
    parser.add_argument('bags', type=Path, nargs='+', help='bag folders or folders of bags')
    parser.add_argument('--db', default=None, help='database URL (default $ISLE_PORTAL_DB '
                        'or sqlite:///data/portal.db)')
    parser.add_argument('--trainee', default='', help='trainee id for bags that name none')
    parser.add_argument('--no-repair', action='store_true',
                        help='refuse damaged bags instead of repairing them')
    args = parser.parse_args(argv)
    prepare_ros_environment()
    try:
        store = open_store(args.db or default_url())
    except StoreError as err:
        print(f'ingest: {err}', file=sys.stderr)
        sys.exit(2)
    try:
        outcomes = ingest_paths(store, args.bags, trainee=args.trainee,
                                repair=not args.no_repair,
                                report=lambda o: print(f'ingest: {describe(o)}', flush=True))
    finally:
        store.close()
    counts = {k: sum(o.status == k for o in outcomes) for k in ('imported', 'duplicate',
                                                                'refused')}
    print(f'ingest: {counts["imported"]} imported, {counts["duplicate"]} already stored, '
          f'{counts["refused"]} refused (isle_academy_ros {__version__})', flush=True)
    sys.exit(1 if counts['refused'] else 0)


if __name__ == '__main__':
    main()
