"""How far PSM1's wrist turned in a session, from its joint positions (as on
``/PSM1/measured_js``): for the wrist-articulation checks headless and through the graph."""
import numpy as np

from isle_academy_ros.robot.kinematics import PSM_CHAIN, forward_kinematics

__all__ = ['jaws_turn_deg']


def jaws_turn_deg(joints, every: int = 10) -> float:
    """The largest angle (deg) between any two directions of PSM1's jaws (its tip's z axis,
    by forward kinematics of the joint positions, every ``every``-th sample)."""
    jaws = np.array([forward_kinematics(PSM_CHAIN, np.asarray(q, dtype=float))[:3, 2]
                     for q in list(joints)[::every]])
    if len(jaws) < 2:
        return 0.0
    return float(np.degrees(np.arccos(np.clip(jaws @ jaws.T, -1.0, 1.0)).max()))
