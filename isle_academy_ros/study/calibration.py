"""Scoring thresholds set by a procedure, not by hand: from the final breakdowns of the
emulated expert's sessions of an exercise, each threshold is the expert's median times a
factor, rounded up; the thresholds are written into the scenario file with a comment
saying how they were made (``calibrate``, docs/scenarios.md).

The rule (:class:`CalibrationRule`):
- ``scoring.time.threshold_s``: median session time × ``time_factor`` (1.5), rounded up
  to 1 s. Time gets the larger margin: on wall time a loaded machine adds lag, and the
  same run must score the same on wall time as on simulated time.
- ``scoring.economy_of_motion.threshold``: median economy of motion × ``factor`` (1.25),
  rounded up to 0.1 m.
- ``scoring.penalties.master_workspace_range.threshold``: median range × ``factor``,
  rounded up to 0.01 m.
The count penalties (collisions, drops, ...) keep their threshold of 0: every one counts,
which is a rule, not a measurement; ``instruments_out_of_view`` keeps its 1-s grace.
"""
from __future__ import annotations

import math
import re
import statistics
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ['CalibrationError', 'NoExpertPassed', 'CalibrationRule', 'Thresholds',
           'expert_thresholds', 'with_thresholds', 'PROVENANCE_PREFIX']

#: The comment line above ``scoring:`` that says where the thresholds came from.
PROVENANCE_PREFIX = '# Thresholds by calibrate:'


class CalibrationError(ValueError):
    """A calibration that cannot be made: no passed session, or a file whose scoring
    block is not where the rule writes."""


class NoExpertPassed(CalibrationError):
    """No expert session of an exercise passed: it has nothing to calibrate from."""


@dataclass(frozen=True)
class CalibrationRule:
    factor: float = 1.25
    time_factor: float = 1.5


@dataclass(frozen=True)
class Thresholds:
    """The calibrated thresholds and the expert medians they came from."""
    time_s: float
    economy_m: float
    workspace_m: float
    median_time_s: float
    median_economy_m: float
    median_workspace_m: float
    sessions: int


def _round_up(value: float, step: float) -> float:
    return round(math.ceil(round(value / step, 9)) * step, 6)


def _metric(final: dict, name: str) -> float:
    for entry in (*final.get('metrics', ()), *final.get('penalties', ())):
        if entry['name'] == name:
            return float(entry['value'])
    raise CalibrationError(f"a final breakdown without the metric {name!r}")


def expert_thresholds(finals: Sequence[dict], rule: CalibrationRule = CalibrationRule()
                      ) -> Thresholds:
    """The thresholds from the expert's final breakdowns (only passed sessions count; at
    least one must have passed)."""
    passed = [f for f in finals if f.get('state') == 'passed']
    if not passed:
        states = sorted({str(f.get('state')) for f in finals})
        raise NoExpertPassed(f'no expert session passed ({len(finals)} run, states '
                               f'{states}): the exercise cannot be calibrated')
    time_s = statistics.median(_metric(f, 'time') for f in passed)
    economy = statistics.median(_metric(f, 'economy_of_motion') for f in passed)
    workspace = statistics.median(_metric(f, 'master_workspace_range') for f in passed)
    return Thresholds(_round_up(time_s * rule.time_factor, 1.0),
                      _round_up(economy * rule.factor, 0.1),
                      _round_up(workspace * rule.factor, 0.01),
                      round(time_s, 3), round(economy, 3), round(workspace, 3), len(passed))


_TIME = re.compile(r'^(\s*time:\s*\{[^}\n]*\bthreshold_s:\s*)([-+0-9.eE]+)', re.MULTILINE)
_ECONOMY = re.compile(r'^(\s*economy_of_motion:(?:\s*\{[^}]*?|(?:\n\s+[^\n]*?)*?)'
                      r'\bthreshold:\s*)([-+0-9.eE]+)', re.MULTILINE)
_WORKSPACE = re.compile(r'^(\s*master_workspace_range:\s*\{[^}\n]*\bthreshold:\s*)'
                        r'([-+0-9.eE]+)', re.MULTILINE)
_SCORING = re.compile(r'^scoring:', re.MULTILINE)


def _replace_once(pattern: re.Pattern, text: str, value: str, what: str, source: str) -> str:
    found = pattern.findall(text)
    if len(found) != 1:
        raise CalibrationError(f'{source}: {what}: expected one entry in flow or block '
                               f'style under scoring:, found {len(found)}')
    return pattern.sub(lambda m: m.group(1) + value, text, count=1)


def with_thresholds(text: str, thresholds: Thresholds, provenance: str,
                    source: str = 'scenario') -> str:
    """The scenario file ``text`` with the calibrated thresholds in place and the comment
    line :data:`PROVENANCE_PREFIX` ``provenance`` right above ``scoring:`` (replacing an
    earlier one); everything else, comments included, as it was."""
    if len(_SCORING.findall(text)) != 1:
        raise CalibrationError(f'{source}: no top-level scoring: block')
    text = _replace_once(_TIME, text, f'{thresholds.time_s:.1f}', 'scoring.time.threshold_s',
                         source)
    text = _replace_once(_ECONOMY, text, f'{thresholds.economy_m:.1f}',
                         'scoring.economy_of_motion.threshold', source)
    text = _replace_once(_WORKSPACE, text, f'{thresholds.workspace_m:.2f}',
                         'scoring.penalties.master_workspace_range.threshold', source)
    lines = [line for line in text.split('\n') if not line.startswith(PROVENANCE_PREFIX)]
    index = next(i for i, line in enumerate(lines) if line.startswith('scoring:'))
    lines.insert(index, f'{PROVENANCE_PREFIX} {provenance}')
    return '\n'.join(lines)
