"""The fault tests' "no jump" measurement (test/faults/jumps.py) on the controller's
own control law, without ROS: ik_controller's loop on simulated time replayed through
:class:`~isle_academy_ros.control.console.Console`, one ``/clock`` step (10 ms, 10
periods) at a time, the newest master sample taken at each (latest wins)."""
import numpy as np
import pytest
from jumps import Step, explained_step, followed_motion, steps_beyond_the_master

from isle_academy_ros.control.console import Console, ConsoleConfig, latest_commands
from isle_academy_ros.geometry import transform
from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters
from isle_academy_ros.robot.kinematics import PSM_CHAIN, forward_kinematics

CART = cart_from_parameters(lambda n: CART_PARAMETER_DEFAULTS[n])
HOME = np.array([0.0, 0.0, 0.12, 0.0, 0.0, 0.0])
MS = 1_000_000
TICK = 10 * MS                      # one /clock step of the simulated graph
TIMEOUT = 100 * MS                  # input_timeout_s
SCALE = 0.2


class Controller:
    """ik_controller's loop without ROS: at each wake-up the gap since the last one, the
    newest master sample it could take, the periods due; the commands it sends, as
    ``(stamp_ns, tip)``."""

    def __init__(self):
        self.console = Console(ConsoleConfig(bases=CART.bases, scale=SCALE,
                                             input_timeout_s=TIMEOUT / 1e9))
        self.console.measured_joints('ECM', np.array(CART.ecm_joint_positions), 0)
        for psm in ('PSM1', 'PSM2'):
            self.console.measured_joints(psm, HOME, 0)
        self.last_wake = None
        self.commands = []

    def wake(self, now_ns, sample=None, periods=10):
        c = self.console
        if self.last_wake is not None:
            c.after_gap(now_ns - self.last_wake)
        self.last_wake = now_ns
        if sample is not None:
            stamp_ns, pose = sample
            c.master('MTMR', pose, stamp_ns, now_ns)
        out = []
        for k in range(periods):
            out += c.cycle(now_ns - (periods - 1 - k) * MS)
        for o in latest_commands(out):
            if o.kind == 'servo_jp' and o.arm == 'PSM1':
                self.commands.append((now_ns, forward_kinematics(PSM_CHAIN, o.value)[:3, 3]))


def hand(speed_m_s):
    """The trainee's right hand moving along HRSV x at ``speed_m_s``: its pose at a time."""
    return lambda t_ns: transform(None, [0.30 + speed_m_s * t_ns / 1e9, -0.12, -0.25])


def measure(controller, samples, indices=None):
    stamps = [s for s, _ in controller.commands]
    tips = [tip for _, tip in controller.commands]
    indices = range(len(stamps) - 1) if indices is None else indices
    return steps_beyond_the_master(stamps, tips, [s for s, _ in samples],
                                   [pose[:3, 3] for _, pose in samples], SCALE, TIMEOUT,
                                   indices)


def steps_of(controller):
    tips = np.array([tip for _, tip in controller.commands])
    return np.linalg.norm(np.diff(tips, axis=0), axis=1)


def test_the_master_s_motion_bounds_a_step_and_a_silence_cuts_it():
    stamps = [0, 10 * MS, 20 * MS, 200 * MS, 210 * MS]
    positions = [[0, 0, 0], [0.001, 0, 0], [0.003, 0, 0], [0.5, 0, 0], [0.502, 0, 0]]
    assert followed_motion(stamps, positions, 0, 20 * MS, TIMEOUT) == pytest.approx(0.003)
    # the silence 20 -> 200 ms is longer than the timeout: the controller re-anchored
    assert followed_motion(stamps, positions, 0, 210 * MS, TIMEOUT) == pytest.approx(0.003)
    assert explained_step(100 * MS, 110 * MS, stamps, positions, SCALE, TIMEOUT) == \
        pytest.approx(SCALE * 0.003)        # samples from a timeout before the first
    # the controller's own periods stopped longer than the timeout: it held
    assert explained_step(20 * MS, 200 * MS, stamps, positions, SCALE, TIMEOUT) == 0.0
    tips = [[0, 0, 0], [0.0006, 0, 0], [0.0006, 0.002, 0]]
    beyond, closest = steps_beyond_the_master([10 * MS, 20 * MS, 30 * MS], tips, stamps,
                                              positions, SCALE, TIMEOUT, [0, 1])
    assert [s.index for s in beyond] == [1] and closest == beyond[0]
    assert closest == Step(1, pytest.approx(0.002), pytest.approx(SCALE * 0.003))


def test_master_input_stopped_on_simulated_time_the_arm_catches_up_in_one_step_no_jump():
    """The fault of the flaky run: master_input stopped while the hand moves. The physics
    runs on for its pace lead (50 ms) past the last master the controller had and holds;
    meanwhile the master is not silent for the controller's clock (50 < 100 ms), so the
    arm neither moves nor re-anchors. Continued, master_input sends what it had queued
    faster than the controller wakes, and the controller takes the newest: the first
    command after the stall moves the arm as far as the hand went over several samples,
    twice an ordinary step and more (1.07 mm in that run, the steps after it 0.52 mm at
    most), and exactly as far as the master took it."""
    move = hand(0.26)                   # α · 0.26 m/s: 0.52 mm per 10-ms step, as in that run
    c, samples = Controller(), []
    for k in range(40):                 # following
        samples.append((k * TICK, move(k * TICK)))
        c.wake(k * TICK, samples[-1])
    stopped_at = len(c.commands)
    for k in range(40, 45):             # master_input stopped: its input queues up
        samples.append((k * TICK, move(k * TICK)))
        c.wake(k * TICK)
    held = steps_of(c)[stopped_at - 1:]
    assert np.all(held == 0.0), 'the arm moved while its master was held back'
    assert c.console.pairs['PSM1'].state == 'ENABLED'     # not silent on its clock
    # the physics held; continued, master_input has sent two of its queued samples by the
    # controller's first wake-up, then one a wake-up (a busy process), the newest winning
    queue = [s for s in samples if s[0] >= 40 * TICK]
    for k in range(45, 60):
        samples.append((k * TICK, move(k * TICK)))
        queue.append(samples[-1])
        forwarded, queue = queue[:2 if k == 45 else 1], queue[2 if k == 45 else 1:]
        c.wake(k * TICK, forwarded[-1])
    steps = steps_of(c)
    first = len(held) + stopped_at - 1
    across, after = steps[first], steps[first + 1:first + 4].max()
    ordinary = float(np.median(steps[10:stopped_at - 1]))
    print(f'\nordinary step {ordinary * 1e3:.3f} mm, across the stall {across * 1e3:.3f} mm, '
          f'then {after * 1e3:.3f} mm at most')
    assert ordinary == pytest.approx(SCALE * 0.26 * TICK / 1e9, rel=0.05)
    assert after == pytest.approx(ordinary, rel=0.05)
    # what a bound of 1 mm, or of the steps right after it, called a jump
    assert across > 1e-3 and across > 1.9 * after
    beyond, _ = measure(c, samples)
    assert beyond == [], beyond


@pytest.mark.parametrize('anchored', [True, False])
def test_a_controller_stalled_past_its_timeout_holds_and_one_that_does_not_jumps(anchored):
    """ik_controller stalled 2 s on wall time while the hand moved 5 cm: its loop holds
    and re-anchors (Console.after_gap), and the measurement finds no jump; a controller
    that skipped that (as before it did) slews the arm after the master, and the
    measurement says so, at the very first step after the gap."""
    move = hand(0.025)
    c, samples = Controller(), []
    if not anchored:
        c.console.after_gap = lambda gap_ns: []
    for k in range(40):
        samples.append((k * TICK, move(k * TICK)))
        c.wake(k * TICK, samples[-1])
    resumed = 240                        # 2 s later; the master went on all along
    samples += [(k * TICK, move(k * TICK)) for k in range(40, resumed)]
    last_before = len(c.commands) - 1
    c.wake(resumed * TICK, samples[-1], periods=1)   # past its catch-up limit: one period
    for k in range(resumed + 1, resumed + 30):
        samples.append((k * TICK, move(k * TICK)))
        c.wake(k * TICK, samples[-1])
    beyond, _ = measure(c, samples, range(last_before, len(c.commands) - 1))
    if anchored:
        assert beyond == []
    else:
        assert beyond and beyond[0].index == last_before and beyond[0].explained_m == 0.0
