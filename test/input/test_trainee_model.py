"""The scripted trainee: drives the tip to its goals and re-centres with the clutch pedal."""
from pathlib import Path

import numpy as np

from isle_academy_ros.geometry import transform
from isle_academy_ros.input.trainee import FootMotion, Observation, Skill, Trainee
from isle_academy_ros.pedals.layout import load_pedal_layout

LAYOUT = load_pedal_layout(Path(__file__).resolve().parents[2] / 'config' / 'pedals.yaml')
DT = 1.0 / 90.0


def make(skill=Skill(tremor_m=0.0, tracker_noise_m=0.0)):
    return Trainee(skill, LAYOUT, transform(None, [0.35, -0.12, -0.25]),
                   transform(None, [0.35, 0.12, -0.25]))


def simulate(trainee, target, approach, seconds, scale=0.2):
    """A perfect teleop loop: the tip moves by scale × the hand's motion unless clutched."""
    tip = np.zeros(3)
    clutch_pressed = False
    hand = trainee.right[:3, 3].copy()
    pressed_seen = False
    for _ in range(int(seconds / DT)):
        obs = Observation('running', tip.copy(), approach, target, None, clutch_pressed)
        devices = trainee.step(DT, obs)
        new_hand = devices.right_hand[:3, 3]
        if not clutch_pressed:
            tip = tip + scale * (new_hand - hand)
        hand = new_hand.copy()
        sole = devices.left_sole[:3, 3]
        pedal = LAYOUT.pedal('clutch')
        clutch_pressed = pedal.contains(sole[0], sole[1]) and sole[2] < pedal.press_height_m
        pressed_seen |= clutch_pressed
    return tip, pressed_seen


def test_the_trainee_reaches_the_target_through_the_approach_point_using_the_clutch():
    trainee = make()
    approach, target = np.array([0.05, 0.03, 0.02]), np.array([0.08, 0.03, 0.0])
    tip, pressed = simulate(trainee, target, approach, 20.0)
    assert np.linalg.norm(tip - target) < 0.002
    assert pressed and trainee.clutch_presses >= 1
    assert trainee.goal == 'target'


def test_the_trainee_keeps_still_while_nothing_runs():
    trainee = make()
    before = trainee.right.copy()
    devices = trainee.step(DT, Observation('waiting', np.zeros(3), None, None, None, False))
    np.testing.assert_allclose(devices.right_hand, before)


def test_a_foot_moves_through_its_waypoints_at_its_speed():
    foot = FootMotion(np.zeros(3), speed_m_s=1.0)
    foot.go((0.1, 0.0, 0.0), (0.1, 0.1, 0.0))
    foot.step(0.15)
    np.testing.assert_allclose(foot.position, [0.1, 0.05, 0.0], atol=1e-12)
    foot.step(1.0)
    assert foot.arrived
