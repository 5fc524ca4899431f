"""Contacts and grasps in the PyBullet world: contact monitoring and forces, the
glass, tower and excessive-force events, grasp, release, drop and placed, objects that
fell, and the events they make.
"""
from __future__ import annotations

import math

import numpy as np
import pybullet

from isle_academy_ros.geometry import inverse, quaternion_to_rotation, transform
from isle_academy_ros.geometry import rotation_to_quaternion
from isle_academy_ros.interfaces.events import SimEvent, SimEventType
from isle_academy_ros.interfaces.scene import PropShape
from isle_academy_ros.robot.arms import PSM_ARMS
from isle_academy_ros.simulation.placing import Goal, GoalForm, Held, distance_to_goal, placed_on
from isle_academy_ros.simulation.world_records import _Arm, _Body, _Contact, _Grasp
from isle_academy_ros.simulation.world_scene import TOUCHED_COLOUR

__all__ = ['WorldContacts']


class WorldContacts:
    """The contacts and grasps of :class:`~isle_academy_ros.simulation.world_stepping.World`
    (a mixin: the client, bodies, arms and contacts are the world's)."""

    def _update_contacts(self) -> list[SimEvent]:
        c = self.client
        seen: dict[tuple, tuple] = {}
        for arm in PSM_ARMS:
            state = self.arms[arm]
            for point in c.getContactPoints(bodyA=state.uid):
                other = point[2]
                if other == state.uid or other not in self.bodies:
                    continue
                key = (arm, state.link_names.get(point[3], str(point[3])), other)
                force = float(point[9])
                if key not in seen or force > seen[key][0]:
                    seen[key] = (force, tuple(round(v, 5) for v in point[5]), point[3])
        self._seen = seen
        events = []
        broken = []
        for key, (force, position, link) in seen.items():
            contact = self._contacts.get(key)
            body = self.bodies[key[2]]
            if contact is None:
                contact = self._contacts[key] = _Contact(self.time_ns, self.time_ns, force,
                                                         position)
                events.append(self._contact_event('contact_begin', key, force, position))
                category = self._category(body)
                if category in ('instrument', 'environment'):
                    events.append(self._contact_event(f'{category}_collision', key, force,
                                                      position))
                if body.role == 'target' and not body.touched:
                    body.touched = True
                    c.changeVisualShape(body.uid, -1, rgbaColor=list(TOUCHED_COLOUR))
                events += self._knocked_loose(body, key[0], link, force)
            else:
                contact.last_ns = self.time_ns
                contact.max_force_n = max(contact.max_force_n, force)
            prop = body.prop
            limit = prop.excessive_force_n if prop is not None else None
            if limit and force > limit and (key[0], key[2]) not in self._excessive:
                self._excessive.add((key[0], key[2]))  # once per instrument and body
                events.append(self._contact_event('excessive_force', key, force, position))
            if prop is not None and prop.break_force_n and force > prop.break_force_n and \
                    key[2] not in broken:
                broken.append(key[2])
                events.append(self._contact_event('glass_broken', key, force, position))
        release_ns = int(self.config.contact_release_s * 1e9)
        for key in [k for k, v in self._contacts.items()
                    if (k not in seen and self.time_ns - v.last_ns > release_ns)
                    or k[2] in broken]:
            contact = self._contacts.pop(key)
            events.append(self._contact_event('contact_end', key, contact.max_force_n,
                                              contact.position))
        for uid in broken:
            self._remove_prop(uid)
        if broken:
            self._seen = {k: v for k, v in seen.items() if k[2] in self.bodies}
        touching = {(k[0], k[2]) for k in self._contacts}
        self._excessive &= touching
        return events

    def _category(self, body: _Body) -> str:
        if body.role in ('instrument', 'camera'):
            return 'instrument'
        if body.role == 'environment':
            return 'environment'
        return 'object'

    def _remove_prop(self, uid: int) -> None:
        c = self.client
        for arm in self.arms.values():
            if arm.grasp is not None and arm.grasp.uid == uid:
                c.removeConstraint(arm.grasp.cid)
                arm.grasp = None
            if arm.handed is not None and arm.handed[0] == uid:
                arm.handed = None
        body = self.bodies[uid]
        if body.attach_cid is not None:
            c.removeConstraint(body.attach_cid)
        for other in self.bodies.values():  # props welded to this one come loose
            if other.prop is not None and other.prop.attach_to == body.name and \
                    other.attach_cid is not None:
                c.removeConstraint(other.attach_cid)
                other.attach_cid = None
        c.removeBody(uid)
        self.props.pop(body.name, None)
        self._removed[uid] = self.bodies.pop(uid)

    def _update_attachments(self) -> list[SimEvent]:
        c = self.client
        events = []
        for body in list(self.bodies.values()):
            limit = body.prop.attach_force_n if body.prop is not None else None
            if body.attach_cid is None or not limit:
                continue
            force = float(np.linalg.norm(c.getConstraintState(body.attach_cid)[:3]))
            if force > limit:
                events.append(self._detach(body, force, reason='force'))
        return events

    def _detach(self, body: _Body, force: float, **details) -> SimEvent:
        """Remove ``body``'s weld; the ``tower_detached`` event that says why."""
        self.client.removeConstraint(body.attach_cid)
        body.attach_cid = None
        return self._body_event('tower_detached', body, force, **details)

    def _knocked_loose(self, body: _Body, arm: str, link: int, force: float) -> list[SimEvent]:
        """A welded body that an instrument's link strikes faster than its
        ``detach_speed_m_s`` comes loose: the weld is removed, and the ``tower_detached``
        event says ``reason`` speed and the link's ``speed_m_s`` (a weld that carried too
        much force says force)."""
        limit = body.prop.detach_speed_m_s if body.prop is not None else None
        if not limit or body.attach_cid is None:
            return []
        uid = self.arms[arm].uid
        velocity = self.client.getBaseVelocity(uid)[0] if link < 0 else \
            self.client.getLinkState(uid, link, computeLinkVelocity=1)[6]
        speed = float(np.linalg.norm(velocity))
        if speed <= limit:
            return []
        return [self._detach(body, force, instrument=arm, reason='speed',
                             speed_m_s=round(speed, 4))]

    def _update_grasps(self) -> list[SimEvent]:
        events = []
        for name in PSM_ARMS:
            arm = self.arms[name]
            if len(arm.jaw_joints) != 2:
                continue
            jaw_links = [arm.link_names[j] for j in arm.jaw_joints]
            touching = [{k[2] for k in self._seen if k[0] == name and k[1] == link}
                        for link in jaw_links]
            both = touching[0] & touching[1]
            jaw = self._jaw_position(arm)
            if arm.grasp is None:
                if arm.handed is not None and \
                        arm.jaw_setpoint > arm.handed[1] + self.config.jaw_open_margin_rad:
                    arm.handed = None   # opened since it handed its object over
                    self._apply_drives(arm)
                if self.time_ns < arm.regrasp_from_ns:
                    continue            # it just slipped from these jaws
                closing = arm.jaw_setpoint < jaw - self.config.jaw_closing_margin_rad
                # A body the other instrument holds cannot give way to the jaws as a free
                # one does: pushed by the first jaw to reach it, it loads the other's weld
                # until that lets go (a handover would drop what both hands had). Held,
                # it is taken by a closing jaw as soon as one touches it.
                held = {o.grasp.uid for o in self.arms.values()
                        if o is not arm and o.grasp is not None}
                handover = held & (touching[0] | touching[1]) \
                    if arm.jaw_setpoint < jaw else set()
                candidates = [uid for uid in (both if closing else set()) | handover
                              if self.bodies[uid].movable and
                              (arm.handed is None or uid != arm.handed[0])]
                if candidates:
                    events += self._grasp(name, arm, candidates[0], jaw)
                continue
            grasp = arm.grasp
            if grasp.uid in touching[0] | touching[1]:
                grasp.last_touch_ns = self.time_ns
            pull = float(np.linalg.norm(self.client.getConstraintState(grasp.cid)[:3]))
            reason = None
            if arm.jaw_setpoint > grasp.jaw_rad + self.config.jaw_open_margin_rad:
                reason = 'jaw_opened'
            elif self.time_ns - grasp.last_touch_ns > self.config.contact_release_s * 1e9:
                reason = 'contact_lost'
            elif pull > self.config.grasp_release_force_n:
                reason = 'pulled_out'
            if reason:
                events += self._release(name, arm, reason, pull)
        return events

    def _jaw_position(self, arm: _Arm) -> float:
        a, b = self.client.getJointStates(arm.uid, arm.jaw_joints)
        return a[0] + b[0]

    def _grasp(self, name: str, arm: _Arm, uid: int, jaw: float) -> list[SimEvent]:
        """``name``'s jaws take body ``uid``. A body the other instrument holds is
        handed over: one fixed constraint holds a body (two would fight, the arms being
        driven each to its own setpoint), so the other's grasp ends, a ``release``
        (``handed_over``, no drop), and its jaws take the body again only after they open."""
        c = self.client
        events = []
        for other_name, other in self.arms.items():
            if other is not arm and other.grasp is not None and other.grasp.uid == uid:
                given, other.grasp = other.grasp, None
                other.handed = (uid, given.jaw_rad)
                c.removeConstraint(given.cid)
                self._apply_drives(other)
                events.append(self._body_event('release', self.bodies[uid], 0.0,
                                               instrument=other_name, reason='handed_over'))
        link = c.getLinkState(arm.uid, arm.wrist_link, computeForwardKinematics=True)
        T_link = transform(quaternion_to_rotation(link[1]), link[0])  # its inertial frame
        T_rel = inverse(T_link) @ self._base_pose(uid)
        cid = c.createConstraint(arm.uid, arm.wrist_link, uid, -1, pybullet.JOINT_FIXED,
                                 [0, 0, 0], parentFramePosition=T_rel[:3, 3].tolist(),
                                 childFramePosition=[0, 0, 0],
                                 parentFrameOrientation=rotation_to_quaternion(
                                     T_rel[:3, :3]).tolist())
        c.changeConstraint(cid, maxForce=4.0 * self.config.grasp_release_force_n)
        arm.grasp = _Grasp(uid, cid, jaw, self.time_ns)
        self._apply_drives(arm)
        return events + [self._body_event('grasp', self.bodies[uid], 0.0, instrument=name)]

    def _release(self, name: str, arm: _Arm, reason: str, pull: float) -> list[SimEvent]:
        c = self.client
        grasp, arm.grasp = arm.grasp, None
        if reason != 'jaw_opened':
            # A slipped object is out of the grip for a moment: shut jaws still touching it
            # took it again at the next step, dozens of grasps and drops a second while
            # pressed on the table.
            arm.regrasp_from_ns = self.time_ns + round(self.config.regrasp_after_slip_s * 1e9)
        c.removeConstraint(grasp.cid)
        self._apply_drives(arm)
        body = self.bodies.get(grasp.uid)
        if body is None:
            return []
        events = [self._body_event('release', body, pull, instrument=name, reason=reason)]
        goal = self._goal_under(body)
        if goal is None:
            events.append(self._body_event('drop', body, pull, instrument=name, reason=reason))
        else:
            events.append(self._body_event('placed', body, pull, instrument=name,
                                           reason=reason, onto=goal))
        return events

    def goal_under(self, name: str) -> str | None:
        """The target or tower the body ``name``, let go where it is now, counts as placed
        on (:func:`~isle_academy_ros.simulation.placing.placed_on`: a ring with the goal
        through its hole, anything else resting on it); of several, the nearest; None if
        there is none."""
        uid = self.props.get(name)
        return None if uid is None else self._goal_under(self.bodies[uid])

    def _goal_under(self, body: _Body) -> str | None:
        held = self._held(body)
        nearest, best = None, math.inf
        for other in self.bodies.values():
            if other.uid == body.uid or other.role not in ('target', 'tower'):
                continue
            goal = self._goal(other)
            if placed_on(held, goal, self.config.place_tolerance_m):
                distance = distance_to_goal(held, goal)
                if distance < best:
                    nearest, best = other.name, distance
        return nearest

    def _held(self, body: _Body) -> Held:
        prop = body.prop
        hole = None
        if prop is not None and prop.shape == PropShape.RING:
            hole = prop.radius_m - prop.thickness_m / 2.0
        return Held(self._base_pose(body.uid), self.client.getAABB(body.uid), hole)

    def _goal(self, body: _Body) -> Goal:
        T = self._base_pose(body.uid)
        aabb = self.client.getAABB(body.uid)
        prop = body.prop
        shape = prop.shape if prop is not None else PropShape.BOX
        if shape == PropShape.SPHERE:
            return Goal(body.name, GoalForm.POINT, T, aabb, radius_m=prop.radius_m)
        if shape == PropShape.CYLINDER:   # its frame at its middle
            return Goal(body.name, GoalForm.POST, T, aabb,
                        axis_span_m=(-prop.length_m / 2.0, prop.length_m / 2.0))
        if shape == PropShape.MESH:       # an upright mesh: its extent above its frame
            return Goal(body.name, GoalForm.POST, T, aabb,
                        axis_span_m=(aabb[0][2] - T[2, 3], aabb[1][2] - T[2, 3]))
        return Goal(body.name, GoalForm.BLOCK, T, aabb)

    def _update_falls(self) -> list[SimEvent]:
        events = []
        for body in self.bodies.values():
            if not body.movable or body.fell:
                continue
            position, _ = self.client.getBasePositionAndOrientation(body.uid)
            if position[2] < self.config.fell_below_z_m:
                body.fell = True
                events.append(self._body_event('object_fell', body, 0.0))
        return events

    def _contact_event(self, kind: str, key: tuple, force: float,
                       position: tuple) -> SimEvent:
        arm, part, other = key
        body = self.bodies.get(other) or self._removed.get(other) or \
            _Body(other, f'body_{other}', 'unknown')
        return SimEvent(SimEventType(kind), arm, part, body.name, body.role, body.repetition,
                        round(force, 4), tuple(position), self.time_ns)

    def _body_event(self, kind: str, body: _Body, force: float, instrument: str | None = None,
                    **extra) -> SimEvent:
        position, _ = self.client.getBasePositionAndOrientation(body.uid)
        return SimEvent(SimEventType(kind), instrument, None, body.name, body.role,
                        body.repetition, round(force, 4), tuple(round(v, 5) for v in position),
                        self.time_ns, **extra)
