"""How well the scripted trainee operates, and how practice changes it.

Pure. A skill *level* runs from 0 (a first-time novice) to 1 (an expert); each
behavioural trait of :class:`Skill` is interpolated between its novice and expert value,
so one number places a virtual trainee; each trait may also have a level of its own (a
trainee that learns from feedback, :mod:`isle_academy_ros.input.learning`, improves the
traits its runs taught). The practice formula raises the level with every run of the same
scenario instead: the gap to expert shrinks by ``exp(-learning_rate)`` per run, the
power-law-like learning curve novices show over their first sessions.

Units: m, s, m/s; probabilities in [0, 1].
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

__all__ = ['Skill', 'TRAITS', 'skill_for_level', 'skill_for_levels', 'check_levels',
           'practised_level',
           'skill_from_parameters', 'PRACTICE_DEFAULTS', 'TRAIT_LEVEL_PREFIX', 'FROM_LEVEL']


@dataclass(frozen=True)
class Skill:
    """How the person moves.

    Hands: ``tip_speed_m_s``: instrument-tip speed aimed for; ``approach_gain_per_s``:
    slows the tip near a goal; ``approach_tolerance_m``: how close a via point must be
    before the next; ``tremor_m``: hand tremor (standard deviation); ``overshoot``: the
    fraction of a move's length by which the tip passes a via point before correcting;
    ``path_inefficiency``: the sideways bow of a move, as a fraction of its length;
    ``hesitation_s``: the pause before each step; ``push_m``: how far past a target's
    centre the trainee aims, and ``push_hold_s`` how long they keep pressing after the
    touch (too much of either is excessive force); ``grasp_tolerance_m``: how precisely
    the jaws are placed before closing. Wrists: ``wrist_speed_rad_s``: how fast the hand
    turns the jaws towards the direction a step asks for; ``wrist_error_deg``: how far
    off that direction the person aims (the standard deviation of each try's error).

    Clutch habits: ``hand_radius_m``: how far the hand strays from its comfortable home
    before the trainee clutches to re-centre (large: a wide master workspace);
    ``recentre_speed_m_s``. Feet: ``pedal_mistake_rate``: the chance of pressing the wrong
    energy pedal first; ``energy_early_m``: how far from the target the energy pedal
    goes down (early: energy applied to nothing). ``perceived_scale``: the
    master-to-instrument scale the person has learnt; ``foot_speed_m_s``;
    ``tracker_noise_m``: the jitter of a real foot tracker. ``seed``: the person's
    randomness."""
    tip_speed_m_s: float = 0.025
    approach_gain_per_s: float = 3.0
    approach_tolerance_m: float = 0.003
    hand_radius_m: float = 0.15
    recentre_speed_m_s: float = 0.3
    tremor_m: float = 0.0002
    overshoot: float = 0.0
    path_inefficiency: float = 0.0
    hesitation_s: float = 0.0
    push_m: float = 0.0
    push_hold_s: float = 0.0
    grasp_tolerance_m: float = 0.0006
    wrist_speed_rad_s: float = 1.2
    wrist_error_deg: float = 2.0
    pedal_mistake_rate: float = 0.0
    energy_early_m: float = 0.012
    perceived_scale: float = 0.2
    foot_speed_m_s: float = 0.6
    tracker_noise_m: float = 0.0004
    seed: int = 7


#: Trait → (novice value, expert value); the level interpolates linearly between them.
TRAITS = {
    'tip_speed_m_s': (0.014, 0.025),
    'tremor_m': (0.0012, 0.0002),
    'overshoot': (0.30, 0.0),
    'path_inefficiency': (0.30, 0.0),
    'hesitation_s': (2.0, 0.0),
    'push_m': (0.008, 0.0),
    'push_hold_s': (0.8, 0.0),
    'hand_radius_m': (0.22, 0.15),
    'pedal_mistake_rate': (0.6, 0.0),
    'energy_early_m': (0.05, 0.012),
    'wrist_speed_rad_s': (0.5, 1.2),
    'wrist_error_deg': (9.0, 2.0),
}


def practised_level(level: float, run: int, learning_rate: float) -> float:
    """The level after ``run - 1`` earlier runs of the same scenario: the gap to expert
    (1 - level) shrinks by ``exp(-learning_rate)`` per run."""
    if not (0.0 <= level <= 1.0 and math.isfinite(level)):
        raise ValueError(f'skill level must be in [0, 1], got {level}')
    if run < 1:
        raise ValueError(f'practice run must be >= 1, got {run}')
    if not (learning_rate >= 0.0 and math.isfinite(learning_rate)):
        raise ValueError(f'learning rate must be >= 0, got {learning_rate}')
    return 1.0 - (1.0 - level) * math.exp(-learning_rate * (run - 1))


def skill_for_level(level: float, base: Skill = Skill()) -> Skill:
    """``base`` with every trait of :data:`TRAITS` set for ``level`` (0 novice, 1 expert)."""
    return skill_for_levels({name: level for name in TRAITS}, base)


def check_levels(levels: Mapping[str, float]) -> None:
    """ValueError unless ``levels`` names every trait of :data:`TRAITS` (and nothing else)
    with a level in [0, 1]."""
    if set(levels) != set(TRAITS):
        raise ValueError(f'levels must name every trait: missing '
                         f'{sorted(set(TRAITS) - set(levels))}, unknown '
                         f'{sorted(set(levels) - set(TRAITS))}')
    for name, level in levels.items():
        if not (0.0 <= level <= 1.0 and math.isfinite(level)):
            raise ValueError(f'skill level of {name} must be in [0, 1], got {level}')


def skill_for_levels(levels: Mapping[str, float], base: Skill = Skill()) -> Skill:
    """``base`` with each trait of :data:`TRAITS` set for its own level in ``levels``
    (0 novice, 1 expert; every trait named: :func:`check_levels`)."""
    check_levels(levels)
    return replace(base, **{name: novice + (expert - novice) * levels[name]
                            for name, (novice, expert) in TRAITS.items()})


#: The practice model's parameters (``practice.run``, ``practice.learning_rate``) and the
#: level (``skill.level``) when none is given.
PRACTICE_DEFAULTS = {'skill.level': 1.0, 'practice.run': 1, 'practice.learning_rate': 0.35}
#: ``trait_level.<trait>``: that trait's own level (0..1), in place of the practised
#: ``skill.level`` (what a trainee learning from feedback has reached in each trait);
#: :data:`FROM_LEVEL` (the default): the practised ``skill.level``.
TRAIT_LEVEL_PREFIX = 'trait_level.'
FROM_LEVEL = -1.0


def skill_from_parameters(get) -> tuple[Skill, float]:
    """The person's skill and practised level from parameters (``get(name, default)``:
    the trainee node's ``declare_parameter`` or a parameter file read headless):
    ``skill.<field>`` for every :class:`Skill` field that is not a level trait, then
    ``skill.level``, ``practice.run`` and ``practice.learning_rate``; a trait whose
    ``trait_level.<trait>`` is set (not :data:`FROM_LEVEL`) takes that level instead."""
    defaults = Skill()
    body = Skill(**{name: type(getattr(defaults, name))(get(f'skill.{name}',
                                                            getattr(defaults, name)))
                    for name in defaults.__dataclass_fields__ if name not in TRAITS})
    level = practised_level(float(get('skill.level', PRACTICE_DEFAULTS['skill.level'])),
                            int(get('practice.run', PRACTICE_DEFAULTS['practice.run'])),
                            float(get('practice.learning_rate',
                                      PRACTICE_DEFAULTS['practice.learning_rate'])))
    levels = {}
    for name in TRAITS:
        own = float(get(f'{TRAIT_LEVEL_PREFIX}{name}', FROM_LEVEL))
        levels[name] = level if own == FROM_LEVEL else own
    return skill_for_levels(levels, body), level
