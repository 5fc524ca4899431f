"""The console control law without ROS: teleop through the camera view, clutch, stale and
external inputs, the pedals, the jaw and catch-up bookkeeping."""
import numpy as np
import pytest

from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters
from isle_academy_ros.control.console import CAMERA_SETTLE_S, Console, ConsoleConfig, Output, \
    latest_commands
from isle_academy_ros.robot.kinematics import ECM_CHAIN, ECM_SCOPE_TIPS, PSM_CHAIN, \
    forward_kinematics
from isle_academy_ros.geometry import inverse, transform
from isle_academy_ros.geometry.frames import T_TIP_VIEW

CART = cart_from_parameters(lambda n: CART_PARAMETER_DEFAULTS[n])
HOME = np.array([0.0, 0.0, 0.12, 0.0, 0.0, 0.0])
MASTER = transform(None, [0.35, -0.12, -0.25])
MS = 1_000_000


def console(**overrides):
    c = Console(ConsoleConfig(bases=CART.bases, **overrides))
    c.measured_joints('ECM', np.array(CART.ecm_joint_positions), 0)
    for psm in ('PSM1', 'PSM2'):
        c.measured_joints(psm, HOME, 0)
    return c


def run(c, start_ns, periods, master=None, mtm='MTMR'):
    """Feed ``master`` every period (a fresh input) and run ``periods`` periods."""
    out = []
    for k in range(periods):
        now = start_ns + k * MS
        if master is not None:
            out += c.master(mtm, master, now, now)
        out += c.cycle(now)
    return out


def tip_in_view(c, psm='PSM1', scope=0):
    world_view = c.ecm_tip @ ECM_SCOPE_TIPS[scope] @ T_TIP_VIEW
    return (inverse(world_view) @ CART.bases[psm]
            @ forward_kinematics(PSM_CHAIN, c.commanded[psm]))[:3, 3]


def test_the_ecm_tip_comes_from_the_ecm_joints_given():
    c = console()
    np.testing.assert_allclose(c.ecm_tip, CART.bases['ECM'] @ forward_kinematics(
        ECM_CHAIN, np.array(CART.ecm_joint_positions)))


def test_the_instrument_moves_alpha_times_the_master_in_the_camera_view():
    c = console(scale=0.2)
    out = run(c, 0, 5, MASTER)
    assert Output('state', ('MTMR', 'PSM1'), 'ENABLED') in out
    start = tip_in_view(c)
    move = np.array([0.03, -0.02, 0.04])
    run(c, 5 * MS, 400, transform(None, MASTER[:3, 3] + move))
    np.testing.assert_allclose(tip_in_view(c), start + 0.2 * move, atol=1e-4)


def test_clutch_holds_and_release_resumes_without_a_jump():
    c = console()
    run(c, 0, 5, MASTER)
    held = c.commanded['PSM1'].copy()
    c.pedal('clutch', 1)
    out = run(c, 5 * MS, 50, transform(None, MASTER[:3, 3] + [0.05, 0.0, 0.0]))
    assert Output('state', ('MTMR', 'PSM1'), 'CLUTCHED') in out
    np.testing.assert_array_equal(c.commanded['PSM1'], held)
    c.pedal('clutch', 0)
    run(c, 55 * MS, 20, transform(None, MASTER[:3, 3] + [0.05, 0.0, 0.0]))
    np.testing.assert_allclose(c.commanded['PSM1'], held, atol=1e-9)   # re-anchored


def test_a_stale_master_makes_the_arm_hold_and_an_old_stamp_is_refused():
    c = console(input_timeout_s=0.1, max_stamp_age_s=0.5)
    run(c, 0, 5, MASTER)
    out = run(c, 200 * MS, 1)                       # nothing for 200 ms
    assert Output('state', ('MTMR', 'PSM1'), 'CLUTCHED') in out
    refused = c.master('MTMR', MASTER, 1, 2_000 * MS)
    assert refused and refused[0].kind == 'warning' and 'stamped' in refused[0].value


def test_an_external_servo_cp_overrides_the_master_and_unreachable_ones_hold():
    c = console()
    run(c, 0, 5, MASTER)
    goal = forward_kinematics(PSM_CHAIN, HOME + [0.1, -0.05, 0.02, 0, 0, 0])
    out = []
    for k in range(5, 300):                      # streamed, like a dVRK client would
        assert c.servo_cp('PSM1', goal, 'PSM1_base', 0, k * MS) == []
        out += c.master('MTMR', MASTER, k * MS, k * MS) + c.cycle(k * MS)
    assert Output('state', ('MTMR', 'PSM1'), 'DISABLED') in out
    np.testing.assert_allclose(forward_kinematics(PSM_CHAIN, c.commanded['PSM1'])[:3, 3],
                               goal[:3, 3], atol=1e-5)
    reached = c.commanded['PSM1'].copy()
    c.servo_cp('PSM1', transform(None, [3.0, 0.0, 0.0]), 'PSM1_base', 0, 305 * MS)
    out = c.cycle(306 * MS)
    assert any(o.kind == 'warning' and 'out of reach' in o.value for o in out)
    np.testing.assert_array_equal(c.commanded['PSM1'], reached)
    assert c.servo_cp('PSM1', goal, 'nowhere', 0, 307 * MS)[0].kind == 'warning'


def test_the_switch_pedal_swaps_arms_and_cam_minus_toggles_the_scope():
    c = console()
    out = c.pedal('arm_switch', 1)
    assert c.assignment() == (('MTMR', 'PSM2'), ('MTML', 'PSM1'))
    assert any(o.kind == 'info' for o in out)
    assert c.pedal('arm_switch', 1) == []           # held, not a new press
    assert c.pedal('cam_minus', 1)[0] == Output('scope', None, 30)
    c.pedal('cam_minus', 0)
    assert c.pedal('cam_minus', 1)[0] == Output('scope', None, 0)


def test_the_jaw_follows_the_gripper_at_its_rate_limit():
    c = console(rate_hz=1000.0)
    run(c, 0, 1, MASTER)
    c.gripper('MTMR', 0.0, 0)
    first = [o.value for o in c.cycle(MS) if o.kind == 'jaw']
    c.gripper('MTMR', np.radians(60), 2 * MS)
    jaws = [o.value for k in range(100) for o in c.cycle((3 + k) * MS) if o.kind == 'jaw']
    steps = np.diff(first + jaws)
    assert np.all(steps <= 2.0 * 1e-3 + 1e-12) and jaws[-1] > first[0]


def test_only_the_newest_command_per_arm_survives_a_catch_up_run():
    outputs = [Output('servo_jp', 'PSM1', 1), Output('state', ('MTMR', 'PSM1'), 'ENABLED'),
               Output('servo_jp', 'PSM1', 2), Output('jaw', 'PSM1', 0.1),
               Output('servo_jp', 'PSM2', 3), Output('jaw', 'PSM1', 0.2)]
    assert latest_commands(outputs) == [outputs[1], outputs[2], outputs[4], outputs[5]]


def test_a_bad_configuration_is_refused():
    with pytest.raises(ValueError, match='mtmr_drives'):
        ConsoleConfig(bases=CART.bases, mtmr_drives='PSM3')
    with pytest.raises(ValueError, match='scope_angle_deg'):
        ConsoleConfig(bases=CART.bases, scope_angle_deg=45)
    with pytest.raises(ValueError, match='max_joint_velocity'):
        ConsoleConfig(bases=CART.bases, max_joint_velocity=(1.0, 1.0))


def test_a_gap_in_the_periods_holds_the_arm_and_following_resumes_without_a_jump():
    """The controller's process stalled while the master moved on: the first period after
    the gap re-anchors at the master's new pose, so the instrument stays where it was."""
    c = console()
    run(c, 0, 20, MASTER)
    assert c.pairs['PSM1'].state == 'ENABLED'
    before = c.commanded['PSM1'].copy()
    assert c.after_gap(50 * MS) == []                     # shorter than input_timeout_s
    said = c.after_gap(2000 * MS)                         # 2 s without a period
    assert Output('state', ('MTMR', 'PSM1'), 'CLUTCHED') in said
    moved = transform(None, [0.40, -0.12, -0.25])         # 5 cm while it was stalled
    run(c, 2020 * MS, 5, moved)
    assert c.pairs['PSM1'].state == 'ENABLED'
    assert np.allclose(c.commanded['PSM1'], before, atol=1e-9)


def camera_move(c):
    """Both masters still, then the camera pedal held while the right one moves 2 cm and
    released: the ECM commands sent, and a feed(now_ns) that runs a period with the
    masters where they are."""
    left = transform(None, MASTER[:3, 3] * [1, -1, 1])
    right = MASTER

    def feed(now_ns):
        return c.master('MTMR', right, now_ns, now_ns) + \
            c.master('MTML', left, now_ns, now_ns) + c.cycle(now_ns)
    out = [o for k in range(5) for o in feed(k * MS)]
    assert Output('state', ('MTMR', 'PSM1'), 'ENABLED') in out
    c.pedal('camera', 1)
    right = transform(None, MASTER[:3, 3] + [0.0, 0.02, 0.0])
    sent = [o.value for k in range(5, 100) for o in feed(k * MS) if o.kind == 'ecm_servo_jp']
    assert np.max(np.abs(sent[-1] - np.array(CART.ecm_joint_positions))) > 1e-3
    c.pedal('camera', 0)
    return sent, feed


def test_after_a_camera_move_the_instruments_hold_until_the_ecm_took_the_last_command():
    """Released, the camera pedal gives the masters back to the instruments only once the
    ECM reports the last camera command as its setpoint: until then the view still moves,
    and an instrument following in it would be dragged along."""
    c = console()
    sent, feed = camera_move(c)
    held = c.commanded['PSM1'].copy()
    waiting = [o for k in range(100, 150) for o in feed(k * MS)]
    assert not [o for o in waiting if o.kind == 'state' and o.value == 'ENABLED']
    np.testing.assert_array_equal(c.commanded['PSM1'], held)
    c.measured_joints('ECM', np.array(CART.ecm_joint_positions), 150 * MS)   # not yet
    assert Output('state', ('MTMR', 'PSM1'), 'ENABLED') not in feed(150 * MS)
    c.measured_joints('ECM', sent[-1], 151 * MS)          # the last one: the view is still
    assert Output('state', ('MTMR', 'PSM1'), 'ENABLED') in feed(151 * MS)


def test_an_ecm_that_never_reports_the_camera_command_holds_the_instruments_briefly():
    c = console()
    _, feed = camera_move(c)
    resumed = next(k for k in range(100, 1000)
                   if Output('state', ('MTMR', 'PSM1'), 'ENABLED') in feed(k * MS))
    assert (resumed - 99) * MS / 1e9 == pytest.approx(CAMERA_SETTLE_S, abs=0.003)
