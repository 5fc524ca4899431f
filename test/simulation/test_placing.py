"""A released object counts as placed from its own geometry on the goal: a ring with the
goal through its hole, anything else resting on the goal; never from bounding boxes
that merely come close (issue 16: a ring that slipped on its Sea Spikes stand counted)."""
import math

import numpy as np
import pytest

from isle_academy_ros.geometry import transform
from isle_academy_ros.scenarios.definition import list_scenarios, load_scenario, scenario_path
from isle_academy_ros.scenarios.placement import scene_for_repetition
from isle_academy_ros.simulation.placing import Goal, GoalForm, Held, placed_on
from ros_harness import CONFIG
from sim_scenes import make_world

TOLERANCE_M = 0.01
HOLE_M = 0.014


def rot_x(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ring(xyz, tilt_rad=0.0):
    T = transform(rot_x(tilt_rad), xyz)
    lo, hi = np.asarray(xyz) - 0.016, np.asarray(xyz) + 0.016
    return Held(T, (tuple(lo), tuple(hi)), HOLE_M)


#: A 35-mm tower standing with its frame at its middle (z 17.5 mm) at x = 55 mm.
POST = Goal('tower', GoalForm.POST, transform(np.eye(3), [0.055, 0.0, 0.0175]),
            ((0.052, -0.003, 0.0), (0.058, 0.003, 0.035)), axis_span_m=(-0.0175, 0.0175))
MARKER = Goal('marker', GoalForm.POINT, transform(np.eye(3), [0.0, 0.0, 0.05]),
              ((-0.005, -0.005, 0.045), (0.005, 0.005, 0.055)), radius_m=0.005)
BLOCK = Goal('block', GoalForm.BLOCK, transform(np.eye(3), [0.0, 0.0, 0.015]),
             ((-0.02, -0.02, 0.0), (0.02, 0.02, 0.03)))


@pytest.mark.parametrize('xyz, tilt, placed', [
    ([0.055, 0.0, 0.01], 0.0, True),           # around the tower, low on it
    ([0.062, 0.004, 0.02], 0.0, True),         # off centre, the tower still in the hole
    ([0.055, 0.0, 0.04], 0.0, True),           # just above the top: drops onto it
    ([0.055, 0.0, 0.05], 0.0, False),          # well above the top
    ([0.055 + HOLE_M + 0.001, 0.0, 0.02], 0.0, False),   # the rim over the tower: its edge
    ([0.0, 0.0, 0.0135], 0.0, False),          # on a stand 55 mm away
    ([0.055, 0.0, 0.02], math.radians(40), True),        # tilted, still threaded
    ([0.055, 0.0, 0.02], math.pi / 2, False),            # edge-on to the tower
])
def test_a_ring_is_placed_on_a_post_only_with_the_post_through_its_hole(xyz, tilt, placed):
    assert placed_on(ring(xyz, tilt), POST, TOLERANCE_M) is placed


@pytest.mark.parametrize('xyz, tilt, placed', [
    ([0.0, 0.0, 0.05], math.radians(-35), True),     # riding the wire at the marker
    ([0.004, 0.0, 0.046], 0.0, True),
    ([0.0, 0.0, 0.075], 0.0, False),                 # beyond the marker's radius + 1 cm
    ([0.0, 0.02, 0.05], 0.0, False),                 # the marker outside the hole
])
def test_a_ring_is_at_a_marker_only_with_the_marker_in_its_hole(xyz, tilt, placed):
    assert placed_on(ring(xyz, tilt), MARKER, TOLERANCE_M) is placed


@pytest.mark.parametrize('centre, placed', [
    ([0.0, 0.0, 0.035], True), ([0.015, -0.015, 0.036], True),
    ([0.0, 0.0, 0.06], False),            # hovering 2.5 cm above the top
    ([0.026, 0.0, 0.035], False),         # beside it: its boxes touch, its centre is off
])
def test_anything_else_is_placed_when_it_rests_on_the_goal(centre, placed):
    cube = Held(transform(np.eye(3), centre),
                (tuple(np.asarray(centre) - 0.005), tuple(np.asarray(centre) + 0.005)))
    assert placed_on(cube, BLOCK, TOLERANCE_M) is placed


DIRECTORY = CONFIG / 'scenarios'
PLACE_STEPS = [(name, step) for name in list_scenarios(DIRECTORY)
               for step in load_scenario(scenario_path(name, DIRECTORY)).steps
               if step.kind == 'place']


def test_every_place_step_is_judged_here():
    assert {name for name, _ in PLACE_STEPS} >= {
        'sea_spikes_1', 'sea_spikes_2', 'ring_tower_transfer_1', 'ring_tower_transfer_2',
        'roller_coaster_1', 'roller_coaster_2', 'ring_handover_1'}


@pytest.mark.parametrize('name, step', PLACE_STEPS,
                         ids=[f'{n}:{s.body}->{s.onto}' for n, s in PLACE_STEPS])
def test_a_ring_let_go_on_its_stand_or_at_the_goals_edge_is_not_placed(name, step):
    """In the world of each exercise with a place step: the ring let go where it starts
    (its stand), with its rim over the goal (the goal's edge) and centred on the goal."""
    definition = load_scenario(scenario_path(name, DIRECTORY))
    scene = scene_for_repetition(definition, 0)
    world = make_world()
    try:
        world.set_scene(scene)
        props = {p.name: p for p in scene.props}
        body, goal = props[step.body], props[step.onto]
        uid = world.props[step.body]
        hole = body.radius_m - body.thickness_m / 2.0
        lo, hi = world.client.getAABB(world.props[step.onto])
        middle = np.array([goal.position_m[0], goal.position_m[1], (lo[2] + hi[2]) / 2.0])
        if goal.shape == 'sphere':
            middle[2] = goal.position_m[2]

        def let_go_at(position):
            world.client.resetBasePositionAndOrientation(uid, list(position),
                                                         list(body.orientation_xyzw))
            return world.goal_under(step.body)

        assert let_go_at(body.position_m) != step.onto, 'let go on its stand'
        edge = middle + np.array([hole + 0.001, 0.0, 0.0])
        assert let_go_at(edge) != step.onto, "let go with its rim over the goal's edge"
        assert let_go_at(middle) == step.onto, 'let go around the goal'
    finally:
        world.close()

