"""How far a PSM's wrist turned in a session, and where its tip went, from its joint
positions (as on ``/PSM1/measured_js``): for the wrist-articulation and arm-switch checks
headless and through the graph."""
import numpy as np

from isle_academy_ros.bringup.lockstep import SessionSetup
from isle_academy_ros.robot.kinematics import PSM_CHAIN, forward_kinematics

__all__ = ['jaws_turn_deg', 'closest_tip_approach_m', 'farthest_tip_m']


def jaws_turn_deg(joints, every: int = 10) -> float:
    """The largest angle (deg) between any two directions of PSM1's jaws (its tip's z axis,
    by forward kinematics of the joint positions, every ``every``-th sample)."""
    jaws = np.array([forward_kinematics(PSM_CHAIN, np.asarray(q, dtype=float))[:3, 2]
                     for q in list(joints)[::every]])
    if len(jaws) < 2:
        return 0.0
    return float(np.degrees(np.arccos(np.clip(jaws @ jaws.T, -1.0, 1.0)).max()))


def closest_tip_approach_m(joints, point, every: int = 10) -> float:
    """How close (m) PSM1's tip came to ``point`` (world), by forward kinematics of its
    joint positions from the base the package's cart configuration mounts it on."""
    base = SessionSetup('').composition().cart().bases
    tips = np.array([(base['PSM1'] @ forward_kinematics(PSM_CHAIN, np.asarray(q, float)))[:3, 3]
                     for q in list(joints)[::every]])
    return float(np.linalg.norm(tips - np.asarray(point, float), axis=1).min())


def farthest_tip_m(joints, every: int = 10) -> float:
    """How far (m) the tip got at most from where it stood at the first of ``joints``
    (forward kinematics in the arm's base frame); 0 for fewer than two samples."""
    tips = np.array([forward_kinematics(PSM_CHAIN, np.asarray(q, float))[:3, 3]
                     for q in list(joints)[::every]])
    if len(tips) < 2:
        return 0.0
    return float(np.linalg.norm(tips - tips[0], axis=1).max())
