"""The URDF generated from the DH chains: committed files, independent parsing, PyBullet."""
import math
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
from urdf_parser_py.urdf import URDF

from isle_academy_ros.robot.kinematics import (
    ECM_CHAIN, ECM_SCOPE_TIPS, PSM_CHAIN, PSM_JAW_LIMITS_RAD, link_frames,
)
from isle_academy_ros.robot.urdf_model import (
    PSM_JAW_JOINTS, PSM_JAW_LINKS, URDF_FILES, LinkBody, Shape, generated_urdfs, main,
    urdf_text, write_urdfs,
)
from isle_academy_ros.geometry.se3 import quaternion_to_rotation, rot_z, rotation_angle

URDF_DIR = Path(__file__).resolve().parents[2] / 'urdf'
ARMS = {
    'PSM': (PSM_CHAIN, {'tool_tip': PSM_CHAIN.tool_tip}),
    'ECM': (ECM_CHAIN, {'tool_tip': ECM_CHAIN.tool_tip, 'tip_0deg': ECM_SCOPE_TIPS[0],
                        'tip_30deg': ECM_SCOPE_TIPS[30]}),
}


def urdf_path(arm):
    return URDF_DIR / URDF_FILES[arm]


def rpy_matrix(roll, pitch, yaw):
    """URDF fixed-axis rpy, written out independently of the package: Rz Ry Rx."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def origin_matrix(origin):
    T = np.eye(4)
    if origin is not None:
        T[:3, :3] = rpy_matrix(*(origin.rpy or (0, 0, 0)))
        T[:3, 3] = origin.xyz or (0, 0, 0)
    return T


def urdf_link_poses(robot, joint_values):
    """Pose in the root frame of every link, composing the parsed joint origins and
    motions in double precision (an FK independent of kinematics.py)."""
    poses = {robot.get_root(): np.eye(4)}
    pending = list(robot.joints)
    while pending:
        for joint in list(pending):
            if joint.parent not in poses:
                continue
            motion = np.eye(4)
            value = joint_values.get(joint.name, 0.0)
            axis = np.array(joint.axis if joint.axis is not None else (1, 0, 0), dtype=float)
            if joint.type == 'revolute':
                assert abs(abs(axis[2]) - 1.0) < 1e-15 and abs(axis[:2]).max() == 0.0
                motion[:3, :3] = rot_z(value * axis[2])
            elif joint.type == 'prismatic':
                motion[:3, 3] = value * axis
            poses[joint.child] = poses[joint.parent] @ origin_matrix(joint.origin) @ motion
            pending.remove(joint)
    return poses


@pytest.fixture(scope='module')
def parsed():
    return {arm: URDF.from_xml_string(urdf_path(arm).read_text()) for arm in ARMS}


@pytest.fixture(scope='module')
def bullet():
    client = p.connect(p.DIRECT)
    yield client
    p.disconnect(client)


def load(bullet, arm):
    body = p.loadURDF(str(urdf_path(arm)), useFixedBase=True,
                      flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=bullet)
    joints, links = {}, {}
    for i in range(p.getNumJoints(body, physicsClientId=bullet)):
        info = p.getJointInfo(body, i, physicsClientId=bullet)
        joints[info[1].decode()] = i
        links[info[12].decode()] = i
    return body, joints, links


def test_the_committed_urdf_files_are_exactly_what_the_dh_chains_generate():
    for name, text in generated_urdfs().items():
        committed = (URDF_DIR / name).read_text(encoding='utf-8')
        assert committed == text, (f'urdf/{name} is stale: run '
                                   '`python -m isle_academy_ros.robot.urdf_model`')


def test_the_generator_writes_the_same_files_on_demand(tmp_path):
    assert main([str(tmp_path)]) == 0
    for name in URDF_FILES.values():
        assert (tmp_path / name).read_text() == (URDF_DIR / name).read_text()
    assert sorted(path.name for path in write_urdfs(tmp_path)) == sorted(URDF_FILES.values())


def test_the_generator_refuses_bad_arguments_and_shapes(capsys):
    assert main(['a', 'b']) == 2
    assert 'usage' in capsys.readouterr().err
    bodies = {name: LinkBody(0.1, Shape('cone', (0.01,))) for name in ECM_CHAIN.link_names}
    with pytest.raises(ValueError, match=r"unknown shape kind 'cone'"):
        urdf_text(ECM_CHAIN, bodies, [])


@pytest.mark.parametrize('arm', ARMS)
def test_an_independent_parser_sees_the_chain_joint_names_types_and_limits(parsed, arm):
    chain, tips = ARMS[arm]
    robot = parsed[arm]
    assert robot.get_root() == 'base'
    joints = {j.name: j for j in robot.joints}
    for joint, parent, child in zip(chain.joints, chain.link_names[:-1], chain.link_names[1:]):
        parsed_joint = joints[joint.name]
        assert parsed_joint.type == joint.kind
        assert (parsed_joint.parent, parsed_joint.child) == (parent, child)
        assert list(parsed_joint.axis) == [0.0, 0.0, 1.0]
        limit = parsed_joint.limit
        assert (limit.lower, limit.upper) == (joint.lower, joint.upper)
        assert (limit.effort, limit.velocity) == (joint.effort_limit, joint.velocity_limit)
    for tip in tips:
        assert joints[f'{tip}_joint'].type == 'fixed'
        assert joints[f'{tip}_joint'].parent == chain.link_names[-1]
    moving = [j.name for j in robot.joints if j.type != 'fixed']
    expected = list(chain.joint_names) + (list(PSM_JAW_JOINTS) if arm == 'PSM' else [])
    assert moving == expected


def test_the_psm_jaws_open_mirrored_by_half_the_jaw_angle_each(parsed):
    joints = {j.name: j for j in parsed['PSM'].joints}
    jaw_1, jaw_2 = (joints[name] for name in PSM_JAW_JOINTS)
    assert (jaw_1.child, jaw_2.child) == PSM_JAW_LINKS
    assert jaw_1.parent == jaw_2.parent == 'outer_wrist_yaw_link'
    assert list(jaw_1.axis) == [0.0, 0.0, 1.0] and list(jaw_2.axis) == [0.0, 0.0, -1.0]
    for jaw in (jaw_1, jaw_2):
        assert jaw.limit.lower == pytest.approx(PSM_JAW_LIMITS_RAD[0] / 2)
        assert jaw.limit.upper == pytest.approx(PSM_JAW_LIMITS_RAD[1] / 2)


def test_opening_the_jaws_moves_the_finger_boxes_apart(parsed):
    robot = parsed['PSM']
    links = {link.name: link for link in robot.links}

    def finger_centres(jaw_angle):
        values = dict.fromkeys(PSM_CHAIN.joint_names, 0.0)
        values['outer_insertion'] = 0.1
        values.update(dict.fromkeys(PSM_JAW_JOINTS, jaw_angle / 2))
        poses = urdf_link_poses(robot, values)
        return [poses[name] @ np.append(links[name].collisions[0].origin.xyz, 1.0)
                for name in PSM_JAW_LINKS]

    closed = finger_centres(0.0)
    thickness = links['jaw_1'].collisions[0].geometry.size[0]
    assert np.linalg.norm(closed[0] - closed[1]) == pytest.approx(thickness)  # touching
    opened = finger_centres(1.0)
    assert np.linalg.norm(opened[0] - opened[1]) > thickness + 0.004


@pytest.mark.parametrize('arm', ARMS)
def test_urdf_link_frames_equal_the_dh_frames_in_double_precision(parsed, arm):
    chain, tips = ARMS[arm]
    rng = np.random.default_rng(5)
    for _ in range(1000):
        q = rng.uniform(chain.lower, chain.upper)
        poses = urdf_link_poses(parsed[arm], dict(zip(chain.joint_names, q)))
        frames = link_frames(chain, q)
        for name, frame in zip(chain.link_names, frames):
            np.testing.assert_allclose(poses[name], frame, atol=1e-12)
        for tip, offset in tips.items():
            np.testing.assert_allclose(poses[tip], frames[-1] @ offset, atol=1e-12)


@pytest.mark.parametrize('arm', ARMS)
def test_every_moving_link_has_a_sensible_mass_and_inertia(parsed, arm):
    for link in parsed[arm].links:
        inertial = link.inertial
        assert inertial is not None, link.name
        assert 0.05 <= inertial.mass <= 2.0, link.name
        I = inertial.inertia
        moments = sorted([I.ixx, I.iyy, I.izz])
        assert moments[0] > 0.0 and moments[0] + moments[1] >= moments[2], link.name


def test_the_instrument_shaft_is_a_4_mm_cylinder_and_the_links_at_the_rcm_do_not_collide(
        parsed):
    links = {link.name: link for link in parsed['PSM'].links}
    shaft = links['outer_roll_link'].collisions[0].geometry
    assert shaft.radius == 0.004 and shaft.length > 0.4
    assert links['outer_yaw_link'].collisions == []
    assert links['outer_pitch_link'].collisions == []
    for name in ('outer_wrist_pitch_link', 'outer_wrist_yaw_link', *PSM_JAW_LINKS):
        assert max(links[name].collisions[0].geometry.size) <= 0.011


def bullet_tolerances(bullet, body):
    """PyBullet's pip build computes in single precision (its link frames are float32
    values, ~1e-7 relative); there the comparison can only hold to a few float32 ulps.
    A double-precision build is held to 1e-9 m / 1e-9 rad."""
    state = p.getLinkState(body, 0, computeForwardKinematics=True, physicsClientId=bullet)
    values = list(state[4]) + list(state[5])
    single = all(float(np.float32(v)) == v for v in values)
    return (3e-7, 3e-6) if single else (1e-9, 1e-9)


@pytest.mark.parametrize('arm', ARMS)
def test_forward_kinematics_agrees_with_pybullet_link_frames(bullet, arm):
    chain, tips = ARMS[arm]
    body, joints, links = load(bullet, arm)
    position_tol, angle_tol = bullet_tolerances(bullet, body)
    rng = np.random.default_rng(17)
    worst_position = worst_angle = 0.0
    for _ in range(2000):
        q = rng.uniform(chain.lower, chain.upper)
        for name, value in zip(chain.joint_names, q):
            p.resetJointState(body, joints[name], value, physicsClientId=bullet)
        jaw = rng.uniform(*PSM_JAW_LIMITS_RAD)
        if arm == 'PSM':
            for name in PSM_JAW_JOINTS:
                p.resetJointState(body, joints[name], jaw / 2, physicsClientId=bullet)
        frames = link_frames(chain, q)
        expected = dict(zip(chain.link_names[1:], frames[1:]))
        expected.update({tip: frames[-1] @ offset for tip, offset in tips.items()})
        if arm == 'PSM':
            for link, sign in zip(PSM_JAW_LINKS, (1.0, -1.0)):
                jaw_frame = np.eye(4)
                jaw_frame[:3, :3] = rot_z(sign * jaw / 2)
                expected[link] = frames[-1] @ jaw_frame
        for link, T in expected.items():
            state = p.getLinkState(body, links[link], computeForwardKinematics=True,
                                   physicsClientId=bullet)
            position, quaternion = np.array(state[4]), state[5]
            R = quaternion_to_rotation(quaternion, tolerance=1e-5)
            worst_position = max(worst_position, float(np.abs(position - T[:3, 3]).max()))
            worst_angle = max(worst_angle, rotation_angle(R.T @ T[:3, :3]))
    assert set(expected) == set(links)
    assert worst_position <= position_tol
    assert worst_angle <= angle_tol


@pytest.mark.parametrize('arm', ARMS)
def test_pybullet_position_drives_track_a_1khz_streamed_setpoint(arm):
    chain, _ = ARMS[arm]
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.setTimeStep(1e-3, physicsClientId=client)
        body, joints, _ = load(client, arm)
        indices = [joints[name] for name in chain.joint_names]
        middle = (chain.lower + chain.upper) / 2
        middle[2] = 0.8 * chain.upper[2]           # deep insertion: the largest gravity load
        amplitude = 0.3 * (chain.upper - chain.lower) / 2
        amplitude[2] = 0.15 * chain.upper[2]
        for index, value in zip(indices, middle):
            p.resetJointState(body, index, value, physicsClientId=client)
        worst = np.zeros(chain.dof)
        for k in range(2000):
            setpoint = middle + amplitude * np.sin(2 * math.pi * 0.5 * k * 1e-3) * min(1, k / 500)
            for index, joint, value in zip(indices, chain.joints, setpoint):
                p.setJointMotorControl2(body, index, p.POSITION_CONTROL, targetPosition=value,
                                        force=joint.effort_limit,
                                        maxVelocity=joint.velocity_limit, positionGain=1.0,
                                        velocityGain=1.0, physicsClientId=client)
            p.stepSimulation(physicsClientId=client)
            measured = np.array([s[0] for s in p.getJointStates(body, indices,
                                                                physicsClientId=client)])
            assert np.all(np.isfinite(measured))
            worst = np.maximum(worst, np.abs(measured - setpoint))
        assert np.all(worst < 1e-3), worst
    finally:
        p.disconnect(client)
