"""The PyBullet world on its own: props built from scenario data break, detach, change
colour and report force; grasps hold, carry and release; the arms keep their limits."""
import math

import numpy as np
import pytest

from corridors import scene_of
from isle_academy_ros.interfaces.codec import encode
from isle_academy_ros.config import ConfigError
from isle_academy_ros.geometry import inverse
from isle_academy_ros.scenarios.definition import load_scenario, scene_for_repetition
from isle_academy_ros.simulation.camera import CameraModel
from isle_academy_ros.simulation.world import ring_segments
from ros_harness import CONFIG
from sim_scenes import GRASP_DEPTH_M, JAW_OPEN_RAD, RING_RADIUS_M, ArmMover, make_world, \
    ring_on_peg_scene, wrist_pose

WRIST = CONFIG / 'scenarios' / 'wrist_articulation_1.yaml'
#: PSM1 joints whose shaft runs straight through the cube's opening onto the ball, at the
#: ball's surface (insertion) and turned so the shaft misses the ball and hits the glass.
BALL_SURFACE_INSERTION_M = 0.1773
INTO_GLASS = (0.0, 0.11, 0.23, 0.0, 0.0, 0.0)


def types(events):
    return [e.type for e in events]


@pytest.fixture
def wrist_world():
    world = make_world(psm_home=(0.0, 0.0, 0.12, 0.0, 0.0, 0.0))
    world.set_scene(scene_for_repetition(load_scenario(WRIST), 0))
    yield world
    world.close()


@pytest.fixture
def grasp_world():
    world = make_world()
    world.set_jaw_setpoint('PSM1', JAW_OPEN_RAD)
    mover = ArmMover(world)
    mover.run(300)
    yield world, mover
    world.close()


def test_pushing_into_the_glass_breaks_it_and_removes_the_pane(wrist_world):
    mover = ArmMover(wrist_world)
    wrist_world.set_joint_setpoint('PSM1', INTO_GLASS)
    mover.run(1500)
    broken = [e for e in mover.events if e.type == 'glass_broken']
    assert len(broken) == 1 and broken[0].role == 'glass'
    assert broken[0].force_n > 10.0 and broken[0].instrument == 'PSM1'
    assert broken[0].body not in wrist_world.props
    ends = [e for e in mover.events if e.type == 'contact_end' and
            e.body == broken[0].body]
    assert ends, 'the contacts with a broken pane end'
    assert wrist_world.counters['glass_broken'] == 1
    assert mover.violations == []


def test_touching_the_ball_gently_is_a_touch_without_excessive_force(wrist_world):
    mover = ArmMover(wrist_world)
    mover.move_joints((0.0, 0.0, 0.16, 0.0, 0.0, 0.0), 0.5)
    mover.move_joints((0.0, 0.0, BALL_SURFACE_INSERTION_M + 0.001, 0, 0, 0), 1.0)  # 2 cm/s
    mover.run(500)
    touches = [e for e in mover.events if e.type == 'contact_begin']
    # on its way in the tip passed through the marker over the opening: shown only
    assert 'start_spot' in wrist_world.props
    assert touches and {e.body for e in touches} == {'ball'}
    assert 'excessive_force' not in types(mover.events)
    assert any(m['name'] == 'ball' and m['rgba'][1] > 0.9 for m in wrist_world.scene_markers()), \
        'a touched target changes colour'
    assert mover.violations == []


def test_pressing_hard_on_the_ball_is_excessive_force(wrist_world):
    mover = ArmMover(wrist_world)
    wrist_world.set_joint_setpoint('PSM1', (0.0, 0.0, BALL_SURFACE_INSERTION_M + 0.02, 0, 0, 0))
    mover.run(1000)
    excessive = [e for e in mover.events if e.type == 'excessive_force']
    assert len(excessive) == 1 and excessive[0].body == 'ball'
    ball = next(p for p in load_scenario(WRIST).props if p.name == 'ball')
    assert excessive[0].force_n > ball.excessive_force_n


def test_a_ring_grasped_and_carried_follows_the_jaws_and_opening_drops_it(grasp_world):
    world, mover = grasp_world
    world.set_scene(ring_on_peg_scene(world))
    mover.run(200)
    assert types(mover.events) == [], 'the ring hangs still on its peg'
    start = world.prop_poses()['ring'][:3, 3]
    world.set_jaw_setpoint('PSM1', 0.0)
    mover.run(200)
    assert 'grasp' in types(mover.events) and world.arm_state('PSM1').grasping == 'ring'

    def ring_in_tip():
        return (inverse(world.arm_state('PSM1').tip_world) @ world.prop_poses()['ring'])[:3, 3]
    held = ring_in_tip()
    drift = []
    mover.move_by([0.0, 0.0, 0.01], on_step=lambda: drift.append(
        np.linalg.norm(ring_in_tip() - held)))
    mover.move_by(0.05 * wrist_pose(world)[:3, 0], on_step=lambda: drift.append(
        np.linalg.norm(ring_in_tip() - held)))
    moved = world.prop_poses()['ring'][:3, 3] - start
    assert np.linalg.norm(moved) > 0.05
    assert max(drift) < 0.002
    mover.events.clear()
    world.set_jaw_setpoint('PSM1', JAW_OPEN_RAD)
    mover.run(300)
    drop = [e for e in mover.events if e.type == 'drop']
    assert len(drop) == 1 and drop[0].body == 'ring' and drop[0].reason == 'jaw_opened'
    assert drop[0].position_m[2] > 0.02, 'released above the table'
    assert world.arm_state('PSM1').grasping is None
    assert mover.violations == []


def test_pulling_a_held_ring_hard_against_its_tower_detaches_the_tower(grasp_world):
    world, mover = grasp_world
    world.set_scene(ring_on_peg_scene(world, tower=True, attach_force_n=1.0))
    world.set_jaw_setpoint('PSM1', 0.0)
    mover.run(200)
    assert world.arm_state('PSM1').grasping == 'ring'
    assert 'tower_detached' not in types(mover.events), 'the tower holds the hanging ring'
    mover.move_by([0.0, 0.0, -0.03])
    detached = [e for e in mover.events if e.type == 'tower_detached']
    assert len(detached) == 1 and detached[0].body == 'peg'
    assert detached[0].force_n > 1.0 and detached[0].reason == 'force'
    assert mover.violations == []


def struck_tower_world(speed_m_s, detach_speed_m_s=0.1):
    """PSM1's jaws swept 2 cm along world x at ``speed_m_s`` into a tower standing 1.5 cm
    ahead of them, welded with 50 N and
    ``detach_speed_m_s``; the events."""
    world = make_world()
    mover = ArmMover(world)
    mover.run(300)
    T = wrist_pose(world)
    tower = {'name': 'tower', 'role': 'tower', 'shape': 'cylinder', 'radius_m': 0.003,
             'length_m': 0.035, 'mass_kg': 0.01,
             'position_m': (T[:3, 3] + 0.006 * T[:3, 1] + [0.015, 0.0, 0.0]).tolist(),
             'orientation_xyzw': [0.0, 0.0, 0.0, 1.0], 'attach_force_n': 50.0,
             'detach_speed_m_s': detach_speed_m_s}
    world.set_scene(scene_of({'scenario': 'test', 'repetition': 0, 'props': [tower],
                              'approach_position_m': None}))
    mover.run(100)
    mover.move_by([0.02, 0.0, 0.0], speed_m_s=speed_m_s)
    mover.run(100)
    world.close()
    assert mover.violations == [], (speed_m_s, detach_speed_m_s, mover.violations[:3])
    return mover.events


def knocked(events):
    return [e for e in events if e.type == 'tower_detached' and e.reason == 'speed']


def test_a_tower_knocked_faster_than_its_detach_speed_comes_loose_and_a_slow_touch_does_not():
    # at 2 cm/s the jaws touch the tower without knocking it loose; pushed on, the weld's
    # then tears it off by force (reason force), as before
    slow = struck_tower_world(0.02)
    touched = [k for k, e in enumerate(slow) if e.type == 'contact_begin' and e.body == 'tower']
    detached = [k for k, e in enumerate(slow) if e.type == 'tower_detached']
    assert touched and knocked(slow) == []
    assert all(slow[k].reason == 'force' and k > touched[0] for k in detached)
    fast = struck_tower_world(0.3)
    detached = [e for e in fast if e.type == 'tower_detached']
    assert len(detached) == 1 and detached[0].body == 'tower'
    assert detached[0].reason == 'speed' and detached[0].instrument == 'PSM1'
    assert detached[0].speed_m_s > 0.1
    assert encode(detached[0])['speed_m_s'] == detached[0].speed_m_s
    # the same knock with no detach speed set is not a knock
    assert knocked(struck_tower_world(0.3, detach_speed_m_s=None)) == []


def test_an_object_that_leaves_the_table_is_reported_once():
    world = make_world()
    world.set_scene(scene_of({'repetition': 0, 'props': [
        {'name': 'cube', 'role': 'movable', 'shape': 'box', 'size_m': [0.01] * 3,
         'mass_kg': 0.01, 'position_m': [0.35, 0.0, 0.02], 'orientation_xyzw': [0, 0, 0, 1]}]}))
    events = []
    for _ in range(800):
        events += world.step()
    assert types(events) == ['object_fell'] and events[0].body == 'cube'
    world.close()


def test_the_instruments_colliding_is_an_instrument_collision():
    world = make_world(psm_home=(0.0, 0.0, 0.12, 0.0, 0.0, 0.0))
    mover = ArmMover(world)
    # Both tips start mirrored about y = 0: move PSM1's tip onto PSM2's.
    offset = world.arm_state('PSM2').tip_world[:3, 3] - world.arm_state('PSM1').tip_world[:3, 3]
    mover.move_by(offset)
    collision = next(e for e in mover.events if e.type == 'instrument_collision')
    assert collision.role in ('instrument', 'camera') and collision.instrument == 'PSM1'
    assert mover.violations == []
    world.close()


def test_a_ring_is_built_from_segments_that_close_the_loop():
    parts = ring_segments(0.01, 0.002, 12)
    assert len(parts) == 12
    assert all(abs(np.linalg.norm(p[1]) - 0.01) < 1e-12 for p in parts)
    assert parts[0][0][0] * 2 * 12 > 2 * math.pi * 0.01  # segments overlap


def test_the_endoscope_renders_an_image_of_the_configured_size(wrist_world):
    camera = CameraModel(64, 48)
    image = wrist_world.render(camera)
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8
    assert image.std() > 1.0, 'the scene is not a blank picture'


def test_the_camera_model_sees_points_ahead_and_not_behind():
    camera = CameraModel(320, 240, 60.0)
    T = np.eye(4)
    assert camera.in_view(T, [0.0, 0.0, 0.1])
    assert not camera.in_view(T, [0.0, 0.0, -0.1])
    assert not camera.in_view(T, [0.2, 0.0, 0.1])
    assert camera.project([0.0, 0.0, 0.5]) == (160.0, 120.0)
    with pytest.raises(ValueError, match='fov_y_deg'):
        CameraModel(fov_y_deg=0.0)


def test_an_attached_prop_must_be_movable(tmp_path):
    import yaml
    raw = yaml.safe_load(WRIST.read_text())
    raw['props'][0]['attach_force_n'] = 2.0
    path = tmp_path / 'attached.yaml'
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"props\[0\]\.mass"):
        load_scenario(path)


def test_scene_data_carries_the_optional_physics_fields_and_survives_json(tmp_path):
    import json

    import yaml

    from isle_academy_ros.scenarios.definition import definition_from_json, definition_to_json
    raw = yaml.safe_load(WRIST.read_text())
    raw['props'].append({'name': 'hoop', 'role': 'ring', 'shape': 'ring', 'radius': 0.01,
                         'thickness': 0.002, 'mass': 0.003, 'rgba': [1, 0, 0, 1],
                         'attach_to': 'ball', 'attach_force_n': 0.5,
                         'pose': {'xyz': [0.0, 0.0, 0.05]}})
    path = tmp_path / 'extended.yaml'
    path.write_text(yaml.safe_dump(raw))
    definition = load_scenario(path)
    assert definition_from_json(json.loads(json.dumps(definition_to_json(definition)))) == \
        definition
    props = {p['name']: p for p in encode(scene_for_repetition(definition, 0))['props']}
    assert props['glass_front']['break_force_n'] == 10.0
    assert props['ball']['excessive_force_n'] == 3.0 and props['ball']['break_force_n'] is None
    assert props['hoop']['thickness_m'] == 0.002 and props['hoop']['attach_to'] == 'ball'
    raw['props'][-1]['attach_to'] = 'nowhere'
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=rf"props\[{len(raw['props']) - 1}\]\.attach_to"):
        load_scenario(path)


def test_a_ring_pulled_out_of_shut_jaws_is_not_taken_again_at_once(grasp_world):
    """A slipped grasp is out of the grip for 0.2 s: shut jaws still touching it do not
    re-take it at the next step (a grasp and a drop every few steps while pressed)."""
    world, mover = grasp_world
    world.set_scene(ring_on_peg_scene(world))       # the peg is static: pulling tears free
    world.set_jaw_setpoint('PSM1', 0.0)
    mover.run(200)
    assert world.arm_state('PSM1').grasping == 'ring'
    mover.events.clear()
    mover.move_by([0.0, 0.0, -0.01])
    kinds = types(mover.events)
    releases = [e for e in mover.events if e.type == 'release']
    assert releases and releases[0].reason == 'pulled_out'
    # at most one grasp per 0.2 s after the first slip, however long the jaws press
    window_s = (mover.events[-1].stamp_ns - releases[0].stamp_ns) / 1e9
    assert kinds.count('grasp') <= 1 + window_s / 0.2, kinds
    world.set_jaw_setpoint('PSM1', JAW_OPEN_RAD)     # open, and a ring between them again
    mover.run(300)
    world.set_scene(ring_on_peg_scene(world))
    mover.run(100)
    mover.events.clear()
    world.set_jaw_setpoint('PSM1', 0.0)
    mover.run(300)
    assert types(mover.events).count('grasp') == 1
    assert world.arm_state('PSM1').grasping == 'ring'


def test_a_ring_handed_from_psm1_to_psm2_is_held_by_both_then_by_psm2_and_never_dropped(
        grasp_world):
    """PSM1 takes the ring off its peg; PSM2's open jaws come onto its rim a quarter turn
    away (along PSM1's wrist z) and close: PSM2 holds it and PSM1's grasp ends, a release
    (``handed_over``) and no drop; PSM1 opens and withdraws, and PSM2 carries the ring
    away."""
    world, mover = grasp_world
    world.set_scene(ring_on_peg_scene(world))
    mover.run(200)
    world.set_jaw_setpoint('PSM1', 0.0)
    mover.run(200)
    mover.move_by([0.0, 0.0, 0.01])
    mover.move_by(0.05 * wrist_pose(world)[:3, 0])      # along the peg, off its end
    assert world.arm_state('PSM1').grasping == 'ring'
    T1, ring = wrist_pose(world), world.prop_poses()['ring']
    # PSM2's wrist for the rim at -z1: jaws along +z1 (towards the ring's centre), closing
    # across the ring's plane; its tip frame from its wrist as it stands
    left = ArmMover(world, 'PSM2')
    wrist_to_tip = inverse(wrist_pose(world, 'PSM2')) @ world.arm_state('PSM2').tip_world
    rim = -T1[:3, 2]

    def tip_target(back_m):
        T = np.eye(4)
        T[:3, :3] = np.column_stack([T1[:3, 0], -rim, np.cross(T1[:3, 0], -rim)])
        T[:3, 3] = ring[:3, 3] + (RING_RADIUS_M + GRASP_DEPTH_M + back_m) * rim
        return inverse(left.base) @ T @ wrist_to_tip
    world.set_jaw_setpoint('PSM2', JAW_OPEN_RAD)
    for back_m, seconds in ((0.03, 2.0), (0.0, 1.5)):
        solved = left.solver.solve(tip_target(back_m), left.q)
        assert solved.success, f'PSM2 cannot reach the ring {back_m * 1e3:.0f} mm out'
        left.move_joints(solved.q, seconds)
    assert world.arm_state('PSM2').grasping is None
    left.events.clear()
    world.set_jaw_setpoint('PSM2', 0.0)
    left.run(300)
    assert world.arm_state('PSM2').grasping == 'ring', types(left.events)
    # one weld holds the ring: PSM1's grasp passes to PSM2, no drop, PSM1's jaws still shut
    handed = [(e.type, e.instrument, e.reason) for e in left.events
              if e.type in ('grasp', 'release', 'drop', 'placed')]
    assert handed == [('release', 'PSM1', 'handed_over'), ('grasp', 'PSM2', None)]
    assert world.arm_state('PSM1').grasping is None
    left.events.clear()
    world.set_jaw_setpoint('PSM1', JAW_OPEN_RAD)
    left.run(300)
    assert not [e for e in left.events if e.type in ('grasp', 'release', 'drop', 'placed')], \
        'PSM1 opening takes nothing and lets nothing fall'
    assert world.arm_state('PSM2').grasping == 'ring'
    mover.move_by(-0.02 * wrist_pose(world)[:3, 1])
    assert world.arm_state('PSM2').grasping == 'ring', 'PSM1 withdrew its open jaws'
    start = world.prop_poses()['ring'][:3, 3]
    left.move_by([0.0, 0.03, 0.01])
    assert np.linalg.norm(world.prop_poses()['ring'][:3, 3] - start) > 0.025
    assert world.arm_state('PSM2').grasping == 'ring'
    assert mover.violations == [] and left.violations == []
