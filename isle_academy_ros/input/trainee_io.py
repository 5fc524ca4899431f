"""The trainee's senses and devices: what the person sees (:class:`Observation`), what
their devices report (:class:`Devices`), the device rate and the pedals they work by name.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ['Observation', 'Devices', 'DEVICE_RATE_HZ', 'SCOPE_PEDAL', 'CAMERA_PEDAL',
           'CLUTCH_PEDAL', 'ARM_SWITCH_PEDAL', 'MAX_TICK_S', 'tick_seconds']

#: How often (Hz) the person's devices report (a VR runtime's rate).
DEVICE_RATE_HZ = 90.0

#: The longest step one device tick advances the person by (s): after a longer stall
#: the person resumes from where they were rather than jump.
MAX_TICK_S = 0.1


def tick_seconds(last_ns: int | None, now_ns: int, nominal_s: float) -> float:
    """How far a tick at ``now_ns`` advances the person: the time since the last tick
    (a timer that is late fires once, and the person keeps moving through the ticks it
    missed), at most :data:`MAX_TICK_S`; ``nominal_s`` for the first tick or when the
    clock did not advance (or went back, a simulation restarted)."""
    if last_ns is None or now_ns <= last_ns:
        return nominal_s
    return min((now_ns - last_ns) / 1e9, MAX_TICK_S)

#: The scope pedal (toggles 0°/30°), the camera pedal, the clutch and the arm switch.
SCOPE_PEDAL, CAMERA_PEDAL, CLUTCH_PEDAL = 'cam_minus', 'camera', 'clutch'
ARM_SWITCH_PEDAL = 'arm_switch'


@dataclass(frozen=True)
class Observation:
    """What the person sees, in ``world`` (m). ``step``: the awaited step (as in
    ``/scenario/status`` ``current_step``), ``step_id`` changes with every new step;
    ``tip``/``view``: 4×4 poses of the instrument tip and of ``camera_view`` (through
    the scope in use), None until seen; ``props``: name → scene prop (live positions);
    ``approach``/``withdraw``: the fixture's way in and the point to withdraw to between
    repetitions, ``approach_axis`` the way in's direction (unit, where the jaws point
    going in); ``pedals``: the pedals shown pressed; ``instrument``: the PSM the scenario
    judges (the tip is its tip), ``drives``: the PSM the right hand (MTMR) was last shown
    following, None until shown."""
    state: str
    step: dict | None = None
    step_id: tuple = ()
    tip: np.ndarray | None = None
    view: np.ndarray | None = None
    props: dict = field(default_factory=dict)
    approach: np.ndarray | None = None
    withdraw: np.ndarray | None = None
    pedals: frozenset = frozenset()
    scope_deg: int = 0
    approach_axis: np.ndarray | None = None
    instrument: str | None = None
    drives: str | None = None


@dataclass(frozen=True)
class Devices:
    right_hand: np.ndarray      # 4×4 in HRSV
    left_hand: np.ndarray       # 4×4 in HRSV
    right_trigger: float        # 0 released (jaws open) .. 1 squeezed (closed)
    left_trigger: float
    left_sole: np.ndarray       # 4×4 in console
    right_sole: np.ndarray      # 4×4 in console
    phase: str

