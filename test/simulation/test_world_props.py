"""Mesh and wire props in the PyBullet world: a static mesh is solid where it has
triangles (concavities included) and nowhere else, a movable one lands on it, a
ring threaded on a sloped wire rides it downhill; both show up as markers.

The props sit at y = -0.3 m, well to the side of the arms (near y = ±0.08 m)."""
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from visualization_msgs.msg import Marker

from corridors import scene_of
from isle_academy_ros.geometry import quaternion_to_rotation, rotation_to_quaternion
from isle_academy_ros.simulation.markers import marker_array
from isle_academy_ros.simulation.world import wire_segments
from ros_harness import CONFIG
from sim_scenes import make_world

SPIKE = CONFIG / 'scenarios' / 'meshes' / 'sea_spike.obj'
#: The sea spike (see its file): 40 mm square plate 4 mm thick, spike 12 mm wide at
#: its base. Scaled ×3 in z here, so the plate top is 12 mm above the table.
SPIKE_SCALE = [1.0, 1.0, 3.0]
PLATE_TOP_M = 0.004 * SPIKE_SCALE[2]
SPIKE_AT = np.array([0.2, -0.3, 0.0])
BALL_RADIUS_M = 0.004
RING_RADIUS_M, RING_THICKNESS_M, WIRE_RADIUS_M = 0.015, 0.002, 0.001
SLOPE_RAD = math.radians(35.0)  # steeper than the friction angle, atan(1.0 × 0.5)
IDENTITY = [0.0, 0.0, 0.0, 1.0]


def ball(name, xyz):
    return {'name': name, 'role': 'movable', 'shape': 'sphere', 'radius_m': BALL_RADIUS_M,
            'mass_kg': 0.005, 'position_m': list(xyz), 'orientation_xyzw': IDENTITY}


def spike(name='spike', mass_kg=0.0, at=SPIKE_AT, scale=SPIKE_SCALE):
    return {'name': name, 'role': 'environment' if mass_kg == 0 else 'movable',
            'shape': 'mesh', 'mesh_path': str(SPIKE), 'scale': list(scale), 'mass_kg': mass_kg,
            'position_m': list(at), 'orientation_xyzw': IDENTITY}


def run(world, steps):
    events = []
    for _ in range(steps):
        events += world.step()
    return events


@pytest.fixture
def world():
    world = make_world()
    yield world
    world.close()


def test_a_ball_rests_on_a_static_mesh_beside_its_spike_and_falls_past_it_elsewhere(world):
    on_plate = SPIKE_AT + [0.013, 0.013, PLATE_TOP_M + 0.01]  # between spike and plate edge
    beside = SPIKE_AT + [0.0, 0.05, PLATE_TOP_M + 0.01]       # over bare table
    world.set_scene(scene_of({'repetition': 0, 'props': [spike(), ball('on_plate', on_plate),
                                                ball('beside', beside)]}))
    run(world, 600)
    poses = world.prop_poses()
    rest = poses['on_plate'][:3, 3]
    # The convex hull of plate and spike would hold the ball higher, on its sloping side.
    assert rest[2] == pytest.approx(PLATE_TOP_M + BALL_RADIUS_M, abs=1e-3)
    assert np.linalg.norm(rest[:2] - on_plate[:2]) < 2e-3, 'it stays where it landed'
    assert poses['beside'][2, 3] == pytest.approx(BALL_RADIUS_M, abs=1e-3), 'on the table'
    assert 'spike' not in poses, 'a static mesh is not movable'


def test_a_movable_mesh_lands_on_a_static_one_as_its_convex_hull(world):
    # Bullet has no collision between two concave triangle meshes: a movable spike that
    # were one would drop through the static plate onto the table.
    # The static spike twice as wide: its plate's top is free 12-40 mm from its centre
    # along x and y; the small spike's plate, 20 mm wide, drops onto that at 16-36 mm.
    wide, small = [2.0, 2.0, SPIKE_SCALE[2]], [0.5, 0.5, 0.5]
    drop_at = SPIKE_AT + [0.026, 0.026, PLATE_TOP_M + 0.01]
    world.set_scene(scene_of({'repetition': 0, 'props': [
        spike(scale=wide), spike('small', mass_kg=0.005, at=drop_at, scale=small)]}))
    events = run(world, 600)
    T = world.prop_poses()['small']
    # (+1 mm: Bullet pads a convex hull by its collision margin)
    assert T[2, 3] == pytest.approx(PLATE_TOP_M + 1e-3, abs=5e-4), 'its bottom on the plate'
    assert T[2, 2] > 0.99, 'upright'
    assert np.linalg.norm(T[:2, 3] - drop_at[:2]) < 3e-3
    assert 'object_fell' not in [e.type for e in events]


def sloped_wire(origin):
    """A 0.4 m wire descending along +x at SLOPE_RAD, bent 2 mm down in its middle (so
    the ring passes a joint between capsules): (points in world, direction, up normal)."""
    d = np.array([math.cos(SLOPE_RAD), 0.0, -math.sin(SLOPE_RAD)])
    up = np.array([math.sin(SLOPE_RAD), 0.0, math.cos(SLOPE_RAD)])
    points = [-0.2 * d, -0.002 * up, 0.2 * d]
    return [origin + p for p in points], d, up


def distance_to_polyline(p, points):
    out = math.inf
    for a, b in zip(points, points[1:]):
        t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        out = min(out, float(np.linalg.norm(p - (a + t * (b - a)))))
    return out


def test_a_ring_threaded_on_a_sloped_wire_slides_downhill_and_stays_on_it(world):
    origin = np.array([0.0, -0.3, 0.2])
    points, d, up = sloped_wire(origin)
    # Ring axis (its z) along the wire, its rim resting on the wire 10 cm from the top.
    hang_m = RING_RADIUS_M - RING_THICKNESS_M / 2 - WIRE_RADIUS_M
    start = points[0] + 0.1 * d - (hang_m - 3e-4) * up
    R = np.column_stack([[0.0, 1.0, 0.0], np.cross(d, [0.0, 1.0, 0.0]), d])
    world.set_scene(scene_of({'repetition': 0, 'props': [
        {'name': 'rail', 'role': 'environment', 'shape': 'wire', 'radius_m': WIRE_RADIUS_M,
         'mass_kg': 0.0, 'points_m': [(p - origin).tolist() for p in points],
         'position_m': origin.tolist(), 'orientation_xyzw': IDENTITY},
        {'name': 'ring', 'role': 'ring', 'shape': 'ring', 'radius_m': RING_RADIUS_M,
         'thickness_m': RING_THICKNESS_M, 'mass_kg': 0.003, 'position_m': start.tolist(),
         'orientation_xyzw': rotation_to_quaternion(R).tolist()}]}))
    # Threaded, the ring's centre is at most its inner radius plus the wire's radius
    # from the wire's centre line (+1 mm for the 12-sided ring); off the wire it falls.
    limit_m = hang_m + 2 * WIRE_RADIUS_M + 1e-3
    worst, events = 0.0, []
    for _ in range(40):
        events += run(world, 10)
        centre = world.prop_poses()['ring'][:3, 3]
        worst = max(worst, distance_to_polyline(centre, points))
    assert worst < limit_m, f'the ring left the wire ({worst:.4f} m from it)'
    assert centre[0] - start[0] > 0.05, 'it slid downhill'
    assert np.dot(centre - points[1], d) > 0.0, 'past the bend in the middle'
    assert np.dot(centre - points[2], d) < 0.0, 'still before the lower end'
    assert 'object_fell' not in [e.type for e in events]


def test_wire_segments_run_between_consecutive_points_along_their_z_axis():
    points = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.1], [0.0, 0.0, 0.0], [0.03, 0.04, 0.0]]
    parts = wire_segments(points)
    assert [p[0] for p in parts] == pytest.approx([0.1, 0.1, 0.05])
    for (length, middle, q), a, b in zip(parts, points, points[1:]):
        assert middle == pytest.approx(((np.add(a, b)) / 2).tolist())
        z = quaternion_to_rotation(q)[:, 2]  # straight up, straight down (a half turn), flat
        assert z == pytest.approx((np.subtract(b, a) / length).tolist(), abs=1e-12)


def test_meshes_and_wires_become_a_mesh_resource_and_a_line_strip_marker(world):
    points = [[0.0, 0.0, 0.0], [0.05, 0.0, -0.02], [0.1, 0.01, -0.03]]
    world.set_scene(scene_of({'repetition': 0, 'props': [spike(), {
        'name': 'rail', 'role': 'environment', 'shape': 'wire', 'radius_m': WIRE_RADIUS_M,
        'points_m': points, 'position_m': [0.0, -0.3, 0.1], 'orientation_xyzw': IDENTITY}]}))
    shapes = {s['name']: s for s in world.scene_markers()}
    assert shapes['spike']['mesh_path'] == str(SPIKE)
    assert [list(p) for p in shapes['rail']['points_m']] == points
    markers = {m.text: m for m in marker_array(list(shapes.values()), Time(), 'world').markers
               if m.text}
    mesh, wire = markers['spike'], markers['rail']
    assert mesh.type == Marker.MESH_RESOURCE and mesh.mesh_resource == SPIKE.as_uri()
    assert mesh.mesh_resource.startswith('file:///')
    assert (mesh.scale.x, mesh.scale.y, mesh.scale.z) == tuple(SPIKE_SCALE)
    assert mesh.pose.position.x == pytest.approx(SPIKE_AT[0])
    assert wire.type == Marker.LINE_STRIP and wire.scale.x == 2 * WIRE_RADIUS_M
    assert [[p.x, p.y, p.z] for p in wire.points] == points
    assert wire.pose.position.z == pytest.approx(0.1)


def test_an_object_let_go_between_two_close_goals_is_placed_on_the_one_it_rests_on():
    world = make_world()
    try:
        def post(name, y):
            return {'name': name, 'role': 'target', 'shape': 'box', 'size_m': [0.04, 0.04, 0.03],
                    'position_m': [0.0, y, 0.015], 'orientation_xyzw': [0, 0, 0, 1]}
        cube = {'name': 'cube', 'role': 'movable', 'shape': 'box', 'size_m': [0.01] * 3,
                'mass_kg': 0.01, 'position_m': [0.0, -0.036, 0.035],
                'orientation_xyzw': [0, 0, 0, 1]}
        world.set_scene(scene_of({'repetition': 0, 'props': [post('first', 0.0), post('second', -0.045),
                                                    cube]}))
        assert world.goal_under('cube') == 'second', 'it rests on the second post'
    finally:
        world.close()
