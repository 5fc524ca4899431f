"""make profile: where each node of the demo graph spends its Python time.

Starts the demo through bringup on wall time (as ``make bench`` "graph budget" does),
lets it warm up, then samples every node process at once with py-spy (``--nonblocking``:
the nodes are not paused, so the profile costs them nothing but a little cache) for
``--seconds`` of its session, and writes under ``--out`` (default ``bench/results/profile``):

- ``<node>.txt``: py-spy's collapsed stacks of the samples in which a thread was running
  (``frame;frame;… count``; py-spy leaves out the ones waiting, by their OS state),
  openable with any flame-graph tool or speedscope;
- ``summary.txt``: per node, its running samples as cores (samples / rate / seconds,
  threads added up), the functions most of them were in (self) and the ones of this
  project they sat under (inclusive).

Needs py-spy (requirements.txt) and the right to read other processes' memory (root, or
``kernel.yama.ptrace_scope`` 0).
"""
from __future__ import annotations

import argparse
import collections
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE_FRAME = 'isle_academy_ros/'


def folded(text: str) -> list[tuple[list[str], int]]:
    """py-spy's raw output: each line a ``;``-joined stack, a space, a sample count."""
    stacks = []
    for line in text.splitlines():
        stack, _, count = line.rpartition(' ')
        if stack and count.isdigit():
            stacks.append((stack.split(';'), int(count)))
    return stacks


def summarise(stacks: list[tuple[list[str], int]], samples_per_core: float,
              shown: int = 8) -> tuple[float, list, list]:
    """(the running samples as cores, the top ``shown`` self frames with their shares of
    them, the top ``shown`` inclusive frames of this project's code)."""
    busy = sum(n for _, n in stacks)
    own = collections.Counter()
    inclusive = collections.Counter()
    for stack, n in stacks:
        own[stack[-1]] += n
        for frame in {f for f in stack if PACKAGE_FRAME in f}:
            inclusive[frame] += n
    return (busy / samples_per_core,
            [(f, n / max(busy, 1)) for f, n in own.most_common(shown)],
            [(f, n / max(busy, 1)) for f, n in inclusive.most_common(shown)])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=15.0)
    parser.add_argument('--warmup-s', type=float, default=5.0)
    parser.add_argument('--rate', type=int, default=200, help='samples per second per node')
    parser.add_argument('--out', type=Path, default=REPO / 'bench' / 'results' / 'profile')
    args = parser.parse_args(argv)
    sys.path.insert(0, str(REPO / 'test'))
    sys.path.insert(0, str(REPO / 'bench'))
    from graph_budget import demo_nodes, start_demo
    from ros_harness import DomainLease

    from isle_academy_ros.shell.processes import wait_until
    py_spy = Path(sys.prefix) / 'bin' / 'py-spy'
    if not py_spy.is_file():
        print(f'profile: {py_spy} is missing: make venv', file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    lease = DomainLease()
    bringup, _ = start_demo(lease.domain_id, 'profile')
    try:
        time.sleep(args.warmup_s)
        nodes = demo_nodes(bringup)
        samplers = {name: subprocess.Popen(
            [str(py_spy), 'record', '--pid', str(pid), '--duration', str(int(args.seconds)),
             '--rate', str(args.rate), '--format', 'raw', '--threads',
             '--nonblocking', '--output', str(args.out / f'{name}.txt')],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for name, pid in nodes.items()}
        failed = {}
        for name, sampler in samplers.items():
            _, err = sampler.communicate(timeout=args.seconds + 60)
            if sampler.returncode:
                failed[name] = err.decode(errors='replace').strip().splitlines()[-1:]
        wait_until(lambda: not bringup.running(), 900.0)
    finally:
        bringup.stop()
        lease.release()
    lines = [f'py-spy, {args.rate} samples/s per node, {args.seconds:g} s of the demo '
             f'(after {args.warmup_s:g} s) on wall time', '']
    for name in sorted(nodes):
        path = args.out / f'{name}.txt'
        if name in failed or not path.is_file():
            lines += [f'== {name}: not sampled {failed.get(name, "")}', '']
            continue
        cores, own, inclusive = summarise(folded(path.read_text()), args.rate * args.seconds)
        lines.append(f'== {name}: {cores:.2f} cores busy (its running samples)')
        lines += [f'  self {s:6.1%}  {f}' for f, s in own]
        lines += [f'  incl {s:6.1%}  {f}' for f, s in inclusive]
        lines.append('')
    (args.out / 'summary.txt').write_text('\n'.join(lines))
    print('\n'.join(lines))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
