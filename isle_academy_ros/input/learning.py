"""How the emulated trainee changes between runs: from what happened in its last run.

Pure. A trainee's skill is a level per trait of :data:`~isle_academy_ros.input.skill.TRAITS`
(0 novice .. 1 expert). After a run, each line of its final breakdown that cost points
teaches the traits :data:`LESSONS` names for it, as a person reads the feedback screen:
time lost → move faster and hesitate less; economy lost → steadier, straighter moves (a
novice's tremor is most of its extra path: with an expert's tremor alone, a level-0.13
novice's economy on Wrist Articulation 1 fell from 14.3 to 4.2 m); a contact penalty or
excessive force → press less and steadier; a master-workspace penalty → clutch sooner;
misapplied energy → check the pedal first; a run that timed out or failed → everything the
time line teaches, in full. Each taught trait closes ``rate`` × the lesson of its gap to
expert, the lesson being the share of that line's points lost (the largest of the lines
teaching it); a trait nothing taught stays where it was. So improvement over runs, or its
absence for a trainee that loses nothing, comes out of the sessions.

:class:`Learning` names the three ways a cohort's trainee changes between runs: from this
feedback, by the practice formula of :func:`~isle_academy_ros.input.skill.practised_level`
(the run index alone, kept as an explicit option), or not at all.
"""
from __future__ import annotations

import enum
import math
from collections.abc import Mapping

from isle_academy_ros.input.skill import TRAITS, check_levels
from isle_academy_ros.interfaces.breakdown import FinalBreakdown
from isle_academy_ros.interfaces.events import RunState
from isle_academy_ros.scenarios.model import PENALTY_METRICS

__all__ = ['Learning', 'LESSONS', 'CONTACT_LESSON', 'FAILED_RUN_LESSON', 'FULL_LESSON_POINTS',
           'FEEDBACK_RATE', 'uniform_levels', 'lessons', 'learn']


class Learning(enum.StrEnum):
    """How a trainee changes from one run of a scenario to the next."""
    FEEDBACK = 'feedback'     # from its last run's final breakdown (:func:`learn`)
    PRACTICE = 'practice'     # the practice formula on the run index
    NONE = 'none'             # not at all: every run at the same levels


#: A line of the final breakdown (metric or penalty) → the traits losing points on it teaches.
LESSONS: Mapping[str, tuple[str, ...]] = {
    'time': ('tip_speed_m_s', 'hesitation_s', 'wrist_speed_rad_s'),
    'economy_of_motion': ('tremor_m', 'path_inefficiency', 'overshoot'),
    'instrument_collisions': ('path_inefficiency', 'tremor_m'),
    'excessive_force': ('push_m', 'push_hold_s'),
    'master_workspace_range': ('hand_radius_m',),
    'drops': ('tremor_m', 'overshoot'),
    'missed_targets': ('tremor_m', 'overshoot', 'wrist_error_deg'),
    'misapplied_energy': ('pedal_mistake_rate', 'energy_early_m'),
}
#: What a scenario's own contact penalty (``glass_contact``, ...: a count of contacts with a
#: prop role, named in the scenario file; any penalty not of PENALTY_METRICS) teaches.
CONTACT_LESSON = ('push_m', 'push_hold_s', 'overshoot', 'tremor_m')
#: A run that did not pass (a time limit, a broken pane) teaches what the time line does, in full.
FAILED_RUN_LESSON = LESSONS['time']
#: A penalty of this many points or more is a full lesson (fewer: that share of one).
FULL_LESSON_POINTS = 10.0
#: The share of a trait's gap to expert that a full lesson closes.
FEEDBACK_RATE = 0.5


def uniform_levels(level: float) -> dict[str, float]:
    """Every trait at ``level``."""
    return {trait: float(level) for trait in TRAITS}


def _share(lost: float, at_stake: float) -> float:
    if not (math.isfinite(lost) and math.isfinite(at_stake)) or at_stake <= 0:
        return 0.0
    return min(1.0, max(0.0, lost / at_stake))


def lessons(final: FinalBreakdown) -> dict[str, float]:
    """Trait → lesson (0..1) of a run's final breakdown: for each trait, the largest share
    of points lost on a line that teaches it; traits no line teaches are left out. A
    metric's share is its points lost of its ``max_points``; a penalty's, its points of
    :data:`FULL_LESSON_POINTS`. A penalty metric (``PENALTY_METRICS``) teaches what
    :data:`LESSONS` says for it (maybe nothing); any other penalty is one of the scenario's
    contact penalties (:data:`CONTACT_LESSON`)."""
    taught: dict[str, float] = {}

    def teach(traits, share):
        for trait in traits:
            if share > 0:
                taught[trait] = max(taught.get(trait, 0.0), share)
    for metric in final.metrics:
        teach(LESSONS.get(metric.name, ()),
              _share(metric.max_points - metric.points, metric.max_points))
    for penalty in final.penalties:
        traits = LESSONS.get(penalty.name, ()) if penalty.name in PENALTY_METRICS \
            else CONTACT_LESSON
        teach(traits, _share(penalty.points, FULL_LESSON_POINTS))
    if final.state != RunState.PASSED:
        teach(FAILED_RUN_LESSON, 1.0)
    return taught


def learn(levels: Mapping[str, float], final: FinalBreakdown,
          rate: float = FEEDBACK_RATE) -> dict[str, float]:
    """The trait levels after a run at ``levels`` (every trait, each in [0, 1]) whose final
    breakdown is ``final``: each taught trait closes ``rate`` × its lesson of the gap to
    expert (see :func:`lessons`)."""
    if not (0.0 <= rate <= 1.0):
        raise ValueError(f'feedback rate must be in [0, 1], got {rate}')
    check_levels(levels)
    taught = lessons(final)
    return {trait: level + rate * taught.get(trait, 0.0) * (1.0 - level)
            for trait, level in levels.items()}
