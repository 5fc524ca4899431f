"""``score``: the final breakdown of a recorded session, computed from its bag alone.

    score BAG [--json OUT] [--all] [--quiet]

Reads the scored topics (``/scenario/definition``, ``/scenario/events``, ``/sim/events``,
``/PSM1|2/measured_js``, ``/PSM1|2/in_view``, ``/MTMR|L/measured_cp``, the energy pedals,
``/clock``) from the bag (folder or bare ``.mcap``, also a bag cut short by a crash) in
log-time order, applies the analytics node's rules
(:class:`~isle_academy_ros.analytics.score_keeper.ScoreKeeper`) and prints the final
breakdown of the last run (``--all``: every run). ``--json`` writes it (a list with
``--all``). Exit 0, 1 if no run ended in the bag, 2 if the bag cannot be read.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from isle_academy_ros.analytics.score_keeper import SCORED_TOPICS, ScoreKeeper
from isle_academy_ros.recording.bag_metadata import recorded_span_ns
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.decoding import decoded_messages
from isle_academy_ros.recording.errors import RecordingError
from isle_academy_ros.recording.progress import Progress

__all__ = ['score_bag', 'main']


def score_bag(path: str | Path, progress: Progress | None = None) -> ScoreKeeper:
    """Feed the scored topics of bag ``path`` to a :class:`ScoreKeeper` and return
    it (``.finals``, ``.final``, ``.problems``: damage the reader found). BagReadError if
    the bag cannot be opened."""
    scorer = ScoreKeeper()
    with BagReader(path, strict=False) as reader:
        first = None
        for item in decoded_messages(reader, SCORED_TOPICS):
            first = item.log_time_ns if first is None else first
            # publish time = the publisher's source timestamp, as the live node sees it
            scorer.feed(item.topic, item.message, item.publish_time_ns)
            if progress is not None:
                progress.update(item.log_time_ns - first)
        scorer.finish()  # the bag is over: nothing later can arrive
        scorer.problems = list(reader.problems) + scorer.problems
    return scorer


def main(argv: list[str] | None = None) -> None:
    from isle_academy_ros.analytics.breakdown import format_breakdown
    from isle_academy_ros.interfaces import FinalBreakdown, decode
    from isle_academy_ros.environment import prepare_ros_environment
    parser = argparse.ArgumentParser(prog='score', description=__doc__.split('\n')[0])
    parser.add_argument('bag', type=Path, help='bag folder or .mcap file')
    parser.add_argument('--json', type=Path, help='write the breakdown here as JSON')
    parser.add_argument('--all', action='store_true', help='every run, not only the last')
    parser.add_argument('--quiet', action='store_true', help='no progress, no table')
    args = parser.parse_args(argv)
    prepare_ros_environment()
    progress = None if args.quiet else Progress(f'score {args.bag.name}',
                                                recorded_span_ns(args.bag))
    try:
        scorer = score_bag(args.bag, progress)
    except RecordingError as err:
        print(f'score: {err}', file=sys.stderr)
        sys.exit(2)
    if progress is not None:
        progress.done()
    for problem in scorer.problems:
        print(f'score: warning: {problem}', file=sys.stderr)
    if not scorer.finals:
        print(f'score: {args.bag}: no run ended in this bag', file=sys.stderr)
        sys.exit(1)
    result = scorer.finals if args.all else scorer.final
    if not args.quiet:
        for final in (scorer.finals if args.all else [scorer.final]):
            print(format_breakdown(decode(FinalBreakdown, final)))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + '\n', encoding='utf-8')
    sys.exit(0)


if __name__ == '__main__':
    main()
