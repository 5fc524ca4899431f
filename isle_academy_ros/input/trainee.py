"""A scripted trainee: a person at the console who watches the endoscope view and works
through a scenario's steps with the devices only (hands, triggers and feet).

Pure: time is given in seconds; the :class:`Observation` says what the person sees (the
awaited step and its props, the instrument tip, the camera, the pedals the mini-map
shows pressed, the scope in use), all in ``world`` (m). The output is what the devices
would report: both hand (master) poses in ``HRSV``, the triggers, and both sole poses in
the ``console`` frame.

Hands: the right hand drives the instrument tip through via points to each step's goal
(:mod:`~isle_academy_ros.input.trainee_tasks`): touch a target (with the energy pedal
the step names, pressed as the tip nears it), take a ring in the jaws (trigger), carry
it and let go over its goal. When the hand has strayed ``hand_radius_m`` from its home
the trainee presses the clutch with the left foot, brings the hands home and releases,
as trainees re-centre on a real console. To centre the camera on a prop they hold the
camera pedal and move both hands, "grabbing the world". A scope step is a press of the
scope pedal (``cam_minus``).

Skill (:class:`~isle_academy_ros.input.skill.Skill`) shapes all of it: speed, tremor,
overshoot at via points, a bowed path, hesitation before each step, pressing too hard,
clutch habits and energy-pedal mistakes; a step that does not complete (a wrong pedal,
a missed grasp) is retried from its last via point, as a person would.

Feet: each sole moves like a person's foot, one minimum-jerk segment per waypoint (it
starts and stops at rest) at ``foot_speed_m_s`` on average: lift off the floor, move over
the pedal, lower onto its top, settle, push it down, hold, lift, move back, lower to rest.
Besides the pedals the steps need, a *pedal script* (:func:`parse_pedal_script`) makes
it press any pedal at given times, open loop, e.g. to exercise the pedal path and the
tracker faults of :mod:`isle_academy_ros.input.tracker_faults` through the graph.

A façade over the modules that hold these concerns, so that every name stays importable
from here: :mod:`~isle_academy_ros.input.trainee_io` (what the person sees, what the
devices report), :mod:`~isle_academy_ros.input.trainee_plans` (the per-step plans),
:mod:`~isle_academy_ros.input.trainee_hands` (hand motion, clutch re-centring),
:mod:`~isle_academy_ros.input.trainee_feet` (foot motion, the pedal script) and
:mod:`~isle_academy_ros.input.trainee_person` (the :class:`Trainee` stepping them).
"""
from __future__ import annotations

from isle_academy_ros.input.skill import Skill
from isle_academy_ros.input.trainee_feet import FOOT_CLEARANCE_M, SETTLE_S, FootMotion, \
    PedalFoot, ScriptedPress, minimum_jerk, parse_pedal_script, press_waypoints, \
    return_waypoints
from isle_academy_ros.input.trainee_hands import HAND_HOMES_M, hand_homes_from_parameters
from isle_academy_ros.input.trainee_io import CAMERA_PEDAL, CLUTCH_PEDAL, DEVICE_RATE_HZ, \
    SCOPE_PEDAL, Devices, Observation
from isle_academy_ros.input.trainee_person import Trainee
from isle_academy_ros.input.trainee_plans import CAMERA_HAND_GAIN, CAMERA_HAND_SPEED_M_S, \
    RETRY_AFTER_S, TOUCH_DEPTH_M, WIRE_TOLERANCE_M

__all__ = ['Skill', 'Observation', 'Devices', 'FootMotion', 'Trainee', 'ScriptedPress',
           'parse_pedal_script', 'minimum_jerk', 'FOOT_CLEARANCE_M', 'SETTLE_S', 'HAND_HOMES_M',
           'hand_homes_from_parameters', 'DEVICE_RATE_HZ',
           'PedalFoot', 'press_waypoints', 'return_waypoints', 'RETRY_AFTER_S',
           'TOUCH_DEPTH_M', 'WIRE_TOLERANCE_M', 'CAMERA_HAND_GAIN', 'CAMERA_HAND_SPEED_M_S',
           'SCOPE_PEDAL', 'CAMERA_PEDAL', 'CLUTCH_PEDAL']
