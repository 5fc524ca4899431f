"""Whether an arm's commands jumped: each step of the arm measured against the motion of
the master that drives it (pure numpy, no ROS; used by the node fault tests).

The controller maps the master onto the instrument, ``p_d = p_EE0 + α (p_M − p_M0)``, and
solves IK toward it with its steps bounded, so between two of its commands the tip moves
at most α times as far as the master moved between the samples the two were computed
from (the camera-view → arm-base map is a rotation: distances keep). Which samples those
were is not known from outside, but it is bounded: each command's sample was stamped no
later than the command and, the master being followed only while heard within the
controller's ``input_timeout_s``, no earlier than that before it. Across a silence of the
master or of the controller's own periods longer than that timeout the controller holds
and re-anchors, so nothing of the master's motion across it may show in the arm.

A step farther than that is a jump: the arm going somewhere its master did not take it
(a lost anchor, a hold that drifted, a target from before a silence). A step that only
looks large, because several of the master's samples came at once after a stall (the
newest wins) or because the observer missed a command in between, is accounted for.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ['Step', 'followed_motion', 'explained_step', 'steps_beyond_the_master',
           'IK_TOLERANCE_M']

#: What a command may be off its target (m): the controller's IK position tolerance
#: (isle_academy_ros.control.console), for each of the two commands of a step.
IK_TOLERANCE_M = 2e-5


class Step(NamedTuple):
    """One step of the arm: ``index`` (from command ``index`` to ``index + 1``), how far
    the tip moved (m), and how far its master's motion could take it (m)."""
    index: int
    moved_m: float
    explained_m: float


def followed_motion(master_stamps_ns, master_positions, start_ns: int, end_ns: int,
                    timeout_ns: int) -> float:
    """How far the master moved (m) over the samples stamped ``start_ns`` .. ``end_ns``:
    the largest distance between two of them with no silence longer than ``timeout_ns``
    between (across such a silence the controller re-anchors)."""
    stamps = np.asarray(master_stamps_ns, dtype=np.int64)
    positions = np.asarray(master_positions, dtype=float).reshape(-1, 3)
    order = np.argsort(stamps, kind='stable')
    stamps, positions = stamps[order], positions[order]
    inside = (stamps >= start_ns) & (stamps <= end_ns)
    stamps, positions = stamps[inside], positions[inside]
    farthest = 0.0
    runs = np.split(np.arange(len(stamps)), np.flatnonzero(np.diff(stamps) > timeout_ns) + 1)
    for run in runs:
        if len(run) > 1:
            p = positions[run]
            farthest = max(farthest, float(np.linalg.norm(p[:, None] - p[None], axis=2).max()))
    return farthest


def explained_step(stamp0_ns: int, stamp1_ns: int, master_stamps_ns, master_positions,
                   scale: float, timeout_ns: int) -> float:
    """How far (m) the tip may move from a command stamped ``stamp0_ns`` to the next one,
    stamped ``stamp1_ns`` (the controller's clock), following the master (positions m,
    stamped on the same clock) at motion scale ``scale``: nothing when the controller's
    own periods stopped longer than ``timeout_ns`` between them (it held and
    re-anchors), else ``scale`` times the master's motion from ``timeout_ns`` before
    the first to the second."""
    if stamp1_ns - stamp0_ns > timeout_ns:
        return 0.0
    return scale * followed_motion(master_stamps_ns, master_positions,
                                   stamp0_ns - timeout_ns, stamp1_ns, timeout_ns)


def steps_beyond_the_master(command_stamps_ns, tips, master_stamps_ns, master_positions,
                            scale: float, timeout_ns: int, indices,
                            tolerance_m: float = IK_TOLERANCE_M) -> tuple[list[Step], Step]:
    """The steps ``indices`` of the commands (stamps in ns of the controller's clock, tip
    positions m, in the order sent) that went farther than their master took them (by
    more than ``tolerance_m``), and the step of them that came closest to doing so."""
    stamps = np.asarray(command_stamps_ns, dtype=np.int64)
    tips = np.asarray(tips, dtype=float).reshape(-1, 3)
    beyond, closest = [], None
    for k in indices:
        step = Step(int(k), float(np.linalg.norm(tips[k + 1] - tips[k])),
                    explained_step(int(stamps[k]), int(stamps[k + 1]), master_stamps_ns,
                                   master_positions, scale, timeout_ns))
        if closest is None or step.moved_m - step.explained_m > \
                closest.moved_m - closest.explained_m:
            closest = step
        if step.moved_m > step.explained_m + tolerance_m:
            beyond.append(step)
    if closest is None:
        raise ValueError('no step to measure')
    return beyond, closest
