"""Damaged inputs for the parser fuzz tests of test/faults, and the rule they check.

The rule: a parser fed a file either returns its value or raises the package's own error
(:class:`~isle_academy_ros.errors.IsleError`) with a message that names the file (and,
for YAML, the field or the place of the syntax error); never another exception type,
and never a hang (:func:`time_limit`).

Strategies here damage a file the way disks, editors and killed processes do: bytes
(cut short, bits flipped, a range zeroed), lines (deleted, duplicated, a scalar replaced
by a value of another YAML type) and the parsed tree (a node replaced by generated YAML,
a key dropped).
"""
from __future__ import annotations

import copy
import re
import signal
import time
from contextlib import contextmanager

import yaml
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from isle_academy_ros.errors import IsleError

#: Every fuzz test: reproducible in CI (derandomize), no wall-clock deadline (a loaded
#: CI host would make it flaky; :func:`time_limit` catches the hangs instead).
FUZZ = settings(derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def fuzz(examples: int) -> settings:
    """:data:`FUZZ` with ``examples`` examples."""
    return settings(FUZZ, max_examples=examples)

#: Seconds one parse may take before it counts as a hang.
PARSE_LIMIT_S = 5.0


class Hang(AssertionError):
    """A parser did not come back within its time limit."""


@contextmanager
def time_limit(seconds: float = PARSE_LIMIT_S):
    """Raise :class:`Hang` inside the block after ``seconds``; pytest-timeout's own
    alarm (same signal) is put back afterwards with the time it had left."""
    def expire(signum, frame):
        raise Hang(f'no outcome within {seconds} s')
    previous = signal.signal(signal.SIGALRM, expire)
    outer, _ = signal.setitimer(signal.ITIMER_REAL, seconds)
    started = time.monotonic()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer:
            signal.setitimer(signal.ITIMER_REAL,
                             max(outer - (time.monotonic() - started), 1e-3))


#: How a YAML refusal may say where the problem is, besides naming the file.
YAML_PLACES = ("field '", 'malformed YAML', 'cannot read', 'not UTF-8 text')


def parsed_or_refused(parse, path, *, names=(), places=YAML_PLACES):
    """``parse()`` within the time limit: its value, or ``None`` when it raised an
    :class:`IsleError` whose message names ``path`` (or one of ``names``) and one of
    ``places``. Any other exception propagates, failing the test."""
    try:
        with time_limit():
            return parse()
    except IsleError as err:
        message = str(err)
        assert any(str(p) in message for p in (path, *names)), \
            f'{type(err).__name__} does not name the file {path}: {message}'
        if places:
            assert any(p in message for p in places), \
                f'{type(err).__name__} does not say where in {path}: {message}'
        return None


# ----- bytes --------------------------------------------------------------------------
@st.composite
def damaged_bytes(draw, data: bytes, *, max_flips: int = 8):
    """``data`` cut short, with bits flipped, with a range zeroed, or several of these."""
    out = bytearray(data)
    kinds = draw(st.lists(st.sampled_from(['truncate', 'flip', 'zero']), min_size=1,
                          max_size=3))
    for kind in kinds:
        if not out:
            break
        if kind == 'truncate':
            del out[draw(st.integers(0, len(out) - 1)):]
        elif kind == 'flip':
            for _ in range(draw(st.integers(1, max_flips))):
                at = draw(st.integers(0, len(out) - 1))
                out[at] ^= 1 << draw(st.integers(0, 7))
        else:
            start = draw(st.integers(0, len(out) - 1))
            length = draw(st.integers(1, max(1, min(4096, len(out) - start))))
            out[start:start + length] = bytes(len(out[start:start + length]))
    return bytes(out)


# ----- YAML text ----------------------------------------------------------------------
#: Scalars of other YAML types (and awkward ones of the same type), as YAML text.
OTHER_SCALARS = (
    '[1, 2]', '[]', '{a: 1}', '{}', '"text"', "''", '.nan', '.inf', '-.inf', '-1', '0',
    '-0.0', '1.0e+308', '1' + '0' * 400, '-' + '9' * 400, '~', 'null', 'true', 'no',
    '2001-12-14', '2001-13-45', '0x1F', '0o17', '1_000', '"\\0"', '&a 1', '*undefined',
    '!!binary aGVsbG8=', '!!python/none ""', '[[[[[]]]]]', '"' + 'x' * 5000 + '"',
)

_SCALAR_LINE = re.compile(r'^(\s*(?:- )?[A-Za-z_/*][\w/*.]*:\s+)(\S[^#\n]*?)(\s*(?:#.*)?)$')
_FLOW_VALUE = re.compile(r'(?<=[:,\[]) ?(-?[\w.+~]+)(?=[,\]}])')


@st.composite
def damaged_yaml_text(draw, text: str):
    """``text`` with lines deleted or duplicated, or a value replaced by another YAML
    type (in a ``key: value`` line or inside a flow collection)."""
    lines = text.splitlines(keepends=True)
    for kind in draw(st.lists(st.sampled_from(['delete', 'duplicate', 'scalar', 'flow']),
                              min_size=1, max_size=3)):
        if not lines:
            break
        at = draw(st.integers(0, len(lines) - 1))
        if kind == 'delete':
            del lines[at]
        elif kind == 'duplicate':
            lines.insert(at, lines[at])
        else:
            pattern = _SCALAR_LINE if kind == 'scalar' else _FLOW_VALUE
            candidates = [i for i, line in enumerate(lines) if pattern.search(line)]
            if not candidates:
                continue
            i = draw(st.sampled_from(candidates))
            matches = list(pattern.finditer(lines[i]))
            match = draw(st.sampled_from(matches))
            value = draw(st.sampled_from(OTHER_SCALARS))
            group = 2 if kind == 'scalar' else 1
            lines[i] = lines[i][:match.start(group)] + value + lines[i][match.end(group):]
    return ''.join(lines)


# ----- YAML trees ---------------------------------------------------------------------
def yaml_scalars():
    return st.one_of(
        st.none(), st.booleans(), st.integers(-10**6, 10**6), st.integers(),
        st.sampled_from([10**400, -10**400, 2**63, -2**63 - 1]),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=20),
        st.sampled_from(['', '~', 'x.obj', '../x.obj', 'none', 'a\0.obj', 'n' * 300 + '.obj',
                         '/', '.']))


def yaml_values(keys=()):
    """Any YAML value: scalars, lists and mappings of them, keys mostly from ``keys``
    (and some that are not strings: YAML keys may be numbers, booleans or null)."""
    odd_keys = st.one_of(st.text(max_size=8), st.integers(-2, 2), st.booleans(), st.none())
    key = st.one_of(st.sampled_from(sorted(keys)), odd_keys) if keys else odd_keys
    return st.recursive(yaml_scalars(), lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(key, inner, max_size=4)),
        max_leaves=12)


def tree_keys(tree) -> set[str]:
    """Every string mapping key in ``tree``."""
    found: set[str] = set()
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            found.update(k for k in node if isinstance(k, str))
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
    return found


def _paths(tree, prefix=()):
    """Paths (tuples of keys/indices) to every node of ``tree`` below the root."""
    if isinstance(tree, dict):
        items = tree.items()
    elif isinstance(tree, list):
        items = enumerate(tree)
    else:
        return
    for key, value in items:
        yield prefix + (key,)
        yield from _paths(value, prefix + (key,))


@st.composite
def damaged_tree(draw, tree):
    """A deep copy of ``tree`` with one to three nodes replaced by generated YAML or
    removed (a mapping key dropped, a list item deleted)."""
    tree = copy.deepcopy(tree)
    values = yaml_values(tree_keys(tree))
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(tree))
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = tree
        for key in path[:-1]:
            parent = parent[key]
        if draw(st.booleans()):
            parent[path[-1]] = draw(values)
        else:
            del parent[path[-1]]
    return tree


def dump(tree) -> str:
    """YAML text of a generated tree (any Python value PyYAML's safe dumper takes)."""
    return yaml.safe_dump(tree, allow_unicode=True, sort_keys=False)
