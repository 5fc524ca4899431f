"""The PyBullet world: the arms of ``urdf/`` on their cart mounts, the table, scenario
props, position drives, contact monitoring, grasping, breakable and detachable props,
and the endoscope image.

The events of :meth:`World.step` and the frames and units are described in
:mod:`~isle_academy_ros.simulation.world_stepping`.

A façade over the modules that hold these concerns, so that every name stays importable
from here: :mod:`~isle_academy_ros.simulation.world_scene` (scene building: prop bodies,
attachments), :mod:`~isle_academy_ros.simulation.world_contacts` (contacts, forces and
their events, grasps), :mod:`~isle_academy_ros.simulation.world_stepping` (the
:class:`World` with its stepping loop, state and render) and
:mod:`~isle_academy_ros.simulation.world_records` (the records they share).
"""
from __future__ import annotations

from isle_academy_ros.robot.arms import PSM_ARMS
from isle_academy_ros.simulation.world_config import SCENE_RATE_HZ, WorldConfig, world_config
from isle_academy_ros.simulation.world_records import ArmState
from isle_academy_ros.simulation.world_scene import RING_SEGMENTS, ROLE_COLOURS, TABLE_NAME, \
    TOUCHED_COLOUR, ring_segments, wire_segments
from isle_academy_ros.simulation.world_stepping import ECM_JOINTS, JAW_JOINTS, PSM_JOINTS, World

__all__ = ['WorldConfig', 'world_config', 'SCENE_RATE_HZ', 'World', 'ArmState', 'TABLE_NAME', 'PSM_ARMS', 'ring_segments',
           'wire_segments',
           'ROLE_COLOURS', 'TOUCHED_COLOUR', 'RING_SEGMENTS', 'PSM_JOINTS', 'ECM_JOINTS',
           'JAW_JOINTS']
