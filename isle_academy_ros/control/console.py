"""The surgeon's console as a controller: two masters, the pedals and the camera arm
driving two instruments, one control period at a time (no ROS here).

Each period, for each master/instrument pair (MTMR drives ``mtmr_drives``, MTML the
other PSM; the arm-switch pedal swaps them): the master pose (HRSV, clamped into the
console workspace) gives the desired instrument pose in the camera view
(:class:`~isle_academy_ros.control.teleop.TeleopPair`); that pose is taken into the arm's
base frame through the ECM tip (forward kinematics of the ECM's setpoint joints, with the
selected scope: the view the endoscope was commanded to, so a camera still settling after
a move does not drag the instruments along) and the cart mount, solved by IK from the
last command (warm start, step
bounded by ``max_joint_velocity`` × period) and commanded. IK runs only when an input
changed or the last solve had not arrived yet; an unchanged command is repeated every
``1 / hold_publish_rate_hz``. A fresh external ``servo_cp`` takes precedence over the
master for that arm. Clutch or camera pedal (and after a camera move, until the ECM reports
the last camera command taken), a stale or invalid input (NaN/inf, non-unit
quaternion, older than ``input_timeout_s``) make the arm hold, and so does a gap in the
periods themselves (:meth:`Console.after_gap`: the controller's process stalled);
following resumes with every anchor re-taken so nothing jumps.

Frames: masters in ``HRSV`` (axes of ``camera_view``), instrument commands as joint
vectors (rad, m) and as tip poses in ``ECM_tip``; times are ns of the caller's clock.
The caller hands inputs in and takes :class:`Output` items back, in order.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from isle_academy_ros.control.ik import IKSolver
from isle_academy_ros.robot.kinematics import ECM_CHAIN, ECM_SCOPE_TIPS, PSM_CHAIN, \
    forward_kinematics
from isle_academy_ros.control.teleop import CLUTCHED, DISABLED, FOLLOWING, CameraControl, \
    TeleopConfig, TeleopPair, WorkspaceLimits, resolve_scale
from isle_academy_ros.geometry import inverse
from isle_academy_ros.geometry.frames import ECM_TIP, T_TIP_VIEW, WORLD, base_frame
from isle_academy_ros.robot.arms import PSM_ARMS

__all__ = ['MASTERS', 'PSMS', 'PEDALS', 'ConsoleConfig', 'console_config', 'Console', 'Output',
           'latest_commands']

MASTERS = ('MTMR', 'MTML')
PSMS = PSM_ARMS
PEDALS = ('clutch', 'camera', 'cam_minus', 'arm_switch')

#: After a camera move the instruments hold until the ECM's setpoint is within this of the
#: last camera command (rad, m), or for this long (s) at most.
CAMERA_TAKEN_RAD = 1e-6
CAMERA_SETTLE_S = 0.25

#: Output kinds that command an arm: only the newest of each per arm needs sending.
COMMANDS = ('servo_jp', 'jaw', 'ecm_servo_jp')


class Output(NamedTuple):
    """Something for the ROS side to send or say. ``kind``: ``servo_jp`` (value: q; see
    :meth:`Console.tip_in_ecm` for its pose), ``jaw`` (rad), ``ecm_servo_jp`` (q), ``state`` (arm:
    (mtm, psm), value: DISABLED / ENABLED / CLUTCHED), ``workspace_limited`` (arm: mtm,
    bool), ``scope`` (deg), ``scale``, ``warning`` / ``info`` (text)."""
    kind: str
    arm: Any
    value: Any


def latest_commands(outputs: list[Output]) -> list[Output]:
    """``outputs`` with only the newest command per (kind, arm), in their order: after
    a run of catch-up periods only the final commands are worth sending."""
    newest = {(o.kind, o.arm): i for i, o in enumerate(outputs) if o.kind in COMMANDS}
    return [o for i, o in enumerate(outputs)
            if o.kind not in COMMANDS or newest[o.kind, o.arm] == i]


@dataclass(frozen=True)
class ConsoleConfig:
    """``bases``: T_world_base of PSM1, PSM2 and ECM; ``max_joint_velocity``: per PSM joint
    (rad/s; m/s for the insertion); the rest as in ``config/ik_controller.yaml``."""
    bases: dict
    rate_hz: float = 1000.0
    scale: float = 0.2
    input_timeout_s: float = 0.1
    max_stamp_age_s: float = 0.5
    max_joint_velocity: tuple = (1.5, 1.5, 0.15, 3.0, 3.0, 3.0)
    hold_publish_rate_hz: float = 100.0
    mtmr_drives: str = 'PSM1'
    scope_angle_deg: int = 0
    workspace: WorkspaceLimits = field(default_factory=WorkspaceLimits)
    camera_gain: float = 0.5

    def __post_init__(self) -> None:
        if self.mtmr_drives not in PSMS:
            raise ValueError(f'mtmr_drives must be one of {PSMS}, got {self.mtmr_drives!r}')
        if self.scope_angle_deg not in ECM_SCOPE_TIPS:
            raise ValueError(f'scope_angle_deg must be one of {sorted(ECM_SCOPE_TIPS)}, '
                             f'got {self.scope_angle_deg}')
        if not (self.rate_hz > 0 and self.hold_publish_rate_hz > 0):
            raise ValueError('rate_hz and hold_publish_rate_hz must be > 0')
        if len(self.max_joint_velocity) != PSM_CHAIN.dof or \
                not all(v > 0 for v in self.max_joint_velocity):
            raise ValueError(f'max_joint_velocity needs {PSM_CHAIN.dof} values > 0')
        missing = {*PSMS, 'ECM'} - set(self.bases)
        if missing:
            raise ValueError(f'bases misses {sorted(missing)}')


def console_config(get, bases: dict) -> ConsoleConfig:
    """The console's configuration from parameters (``get(name, default)``: a node's
    ``declare_parameter`` or a parameter file read headless), defaults from
    :class:`ConsoleConfig`; ``ValueError`` names what is wrong."""
    d, w = ConsoleConfig, WorkspaceLimits
    preset = get('scale_preset', '')
    return ConsoleConfig(
        bases=bases, rate_hz=float(get('rate_hz', d.rate_hz)),
        scale=resolve_scale(preset if preset else get('scale', d.scale)),
        input_timeout_s=float(get('input_timeout_s', d.input_timeout_s)),
        max_stamp_age_s=float(get('max_stamp_age_s', d.max_stamp_age_s)),
        max_joint_velocity=tuple(get('max_joint_velocity', list(d.max_joint_velocity))),
        hold_publish_rate_hz=float(get('hold_publish_rate_hz', d.hold_publish_rate_hz)),
        mtmr_drives=get('mtmr_drives', d.mtmr_drives),
        scope_angle_deg=int(get('scope_angle_deg', d.scope_angle_deg)),
        workspace=WorkspaceLimits(tuple(get('workspace_lower_m', list(w.lower_m))),
                                  tuple(get('workspace_upper_m', list(w.upper_m)))),
        camera_gain=float(get('camera_gain', d.camera_gain)))


class _Latest:
    """The last valid value of an input, when (ns) it arrived and a sequence number."""
    __slots__ = ('value', 'stamp_ns', 'seq')

    def __init__(self):
        self.value, self.stamp_ns, self.seq = None, None, 0

    def set(self, value, now_ns):
        self.value, self.stamp_ns, self.seq = value, now_ns, self.seq + 1

    def fresh(self, now_ns, timeout_ns):
        return self.value is not None and now_ns - self.stamp_ns <= timeout_ns


class Console:
    """The console's state and its control law; see the module docstring."""

    def __init__(self, config: ConsoleConfig) -> None:
        self.config = config
        self.period_ns = int(round(1e9 / config.rate_hz))
        self.timeout_ns = int(config.input_timeout_s * 1e9)
        self.max_age_ns = int(config.max_stamp_age_s * 1e9)
        self.hold_period_ns = int(1e9 / config.hold_publish_rate_hz)
        self.max_step = np.asarray(config.max_joint_velocity, dtype=float) / config.rate_hz
        self.bases = config.bases
        self.mtmr_drives = config.mtmr_drives
        self.scope_deg = config.scope_angle_deg
        self.solver = IKSolver(PSM_CHAIN, max_iterations=20, position_tolerance_m=1e-5,
                               orientation_tolerance_rad=1e-4)
        ecm_solver = IKSolver(ECM_CHAIN)
        self.camera = CameraControl(ECM_CHAIN, ecm_solver.lower, ecm_solver.upper,
                                    config.camera_gain)
        self.pairs = {psm: TeleopPair(TeleopConfig(scale=config.scale)) for psm in PSMS}
        self.masters = {m: _Latest() for m in MASTERS}
        self.grippers = {m: _Latest() for m in MASTERS}
        self.limited = {m: False for m in MASTERS}
        self.measured = {a: _Latest() for a in (*PSMS, 'ECM')}
        self.external = {a: _Latest() for a in PSMS}
        self.commanded = {a: None for a in PSMS}
        self.solved = {a: (None, True) for a in PSMS}    # (input seq, converged)
        self.last_command_ns = {a: None for a in PSMS}
        self.jaws = {a: (None, None) for a in PSMS}       # (last jaw sent, gripper seq)
        self.states = {}
        self.pedals = {name: 0 for name in PEDALS}
        self.ecm_tip = None                               # T_world_ECMtip
        self.ecm_sent = None        # (q, ns): the last camera command, until the ECM took it
        self.view_key, self.world_view = None, None
        self.solves = 0

    def announcements(self) -> list[Output]:
        """What front ends should know from the start: the scope and the motion scale."""
        return [Output('scope', None, self.scope_deg), Output('scale', None, self.config.scale)]

    # -- inputs -------------------------------------------------------------------------
    def master(self, mtm: str, T: np.ndarray, stamp_ns: int, now_ns: int) -> list[Output]:
        """A master pose (4×4, HRSV) stamped ``stamp_ns`` (0: unstamped)."""
        refusal = self._too_old(f'/{mtm}/measured_cp', stamp_ns, now_ns)
        if refusal:
            return refusal
        self.masters[mtm].set(T, now_ns)
        return []

    def gripper(self, mtm: str, opening_rad: float, now_ns: int) -> None:
        self.grippers[mtm].set(float(opening_rad), now_ns)

    def measured_joints(self, arm: str, q: np.ndarray, now_ns: int, stamp_ns: int = 0,
                        what: str = 'joints') -> list[Output]:
        """Where an arm stands: its setpoint joints, the last command it took. For PSM1/PSM2
        commanding starts there (a controller started again mid-session goes on from the
        last command the arm took, as the dVRK's teleop anchors on the PSM setpoint); for
        the ECM they place the view the masters map into and camera control starts there
        (the measured view lags while the arm settles: mapping into it would move an
        instrument with the settling camera, a held ring with it). Refused (a warning
        naming ``what``) when
        stamped more than ``max_stamp_age_s`` before ``now_ns``."""
        refusal = self._too_old(what, stamp_ns, now_ns)
        if refusal:
            return refusal
        self.measured[arm].set(np.asarray(q, dtype=float), now_ns)
        if arm == 'ECM':
            self.ecm_tip = self.bases['ECM'] @ forward_kinematics(ECM_CHAIN, q)
        return []

    def needs_measured(self, psm: str) -> bool:
        """Whether commanding ``psm`` still waits for its measured joints."""
        return self.commanded[psm] is None

    def servo_cp(self, psm: str, T: np.ndarray, frame: str, stamp_ns: int,
                 now_ns: int) -> list[Output]:
        """An external Cartesian command: the tip pose ``T`` in ``frame`` (ECM_tip, world
        or the PSM's base), which takes precedence over the master while fresh."""
        refusal = self._too_old(f'/{psm}/servo_cp', stamp_ns, now_ns)
        if refusal:
            return refusal
        if frame == ECM_TIP and self.ecm_tip is not None:
            T = inverse(self.bases[psm]) @ self.ecm_tip @ T
        elif frame == WORLD:
            T = inverse(self.bases[psm]) @ T
        elif frame != base_frame(psm):
            return [Output('warning', psm, f'/{psm}/servo_cp ignored: frame {frame!r} is not '
                           f'{ECM_TIP}, {WORLD} or {base_frame(psm)} (or the ECM pose is not '
                           'known yet)')]
        self.external[psm].set(T, now_ns)
        return []

    def after_gap(self, gap_ns: int) -> list[Output]:
        """The loop ran nothing for ``gap_ns`` (the process stalled): longer than
        ``input_timeout_s`` and the pairs that followed hold, to re-anchor at the next
        period, as after a silent master; the arm goes on from where it is, not to where
        the master went meanwhile."""
        if gap_ns <= self.timeout_ns:
            return []
        out: list[Output] = []
        for mtm, psm in self.assignment():
            if self.pairs[psm].state == FOLLOWING:
                self.pairs[psm].set_clutch(True, None)
                out += self._state(mtm, psm, self.pairs[psm].state)
        return out

    def set_scale(self, scale: float) -> list[Output]:
        """A new motion scale (already validated): following re-anchors at it."""
        for mtm, psm in self.assignment():
            self.pairs[psm].set_scale(scale, self.masters[mtm].value)
        return [Output('scale', None, scale)]

    def pedal(self, name: str, value: int) -> list[Output]:
        """A pedal's state (1 pressed); scope toggle and arm switch act on a press."""
        before, self.pedals[name] = self.pedals[name], value
        if not value or before:
            return []
        if name == 'cam_minus':
            self.scope_deg = 30 if self.scope_deg == 0 else 0
            return [Output('scope', None, self.scope_deg),
                    Output('info', None, f'scope switched to {self.scope_deg}°')]
        if name == 'arm_switch':
            self.mtmr_drives = PSMS[1] if self.mtmr_drives == PSMS[0] else PSMS[0]
            out = [o for mtm in MASTERS for psm in PSMS for o in self._state(mtm, psm, DISABLED)]
            for pair in self.pairs.values():
                pair.disable()
            return out + [Output('info', None, f'MTMR now drives {self.mtmr_drives}')]
        return []

    def assignment(self) -> tuple[tuple[str, str], tuple[str, str]]:
        other = PSMS[1] if self.mtmr_drives == PSMS[0] else PSMS[0]
        return (('MTMR', self.mtmr_drives), ('MTML', other))

    def _too_old(self, what: str, stamp_ns: int, now_ns: int) -> list[Output]:
        if stamp_ns and now_ns - stamp_ns > self.max_age_ns:
            return [Output('warning', None, f'{what} ignored: stamped '
                           f'{(now_ns - stamp_ns) / 1e6:.0f} ms ago (max_stamp_age_s '
                           f'{self.max_age_ns / 1e9:g})')]
        return []

    # -- one control period -------------------------------------------------------------
    def cycle(self, now_ns: int) -> list[Output]:
        """Run one control period at ``now_ns``; the outputs it produced."""
        out: list[Output] = []
        if self.ecm_tip is None:
            return out
        key = (self.measured['ECM'].seq, self.scope_deg)
        if self.view_key != key:
            self.view_key = key
            self.world_view = self.ecm_tip @ ECM_SCOPE_TIPS[self.scope_deg] @ T_TIP_VIEW
        camera = self.pedals['camera'] == 1
        self._cycle_camera(camera, now_ns, out)
        hold = camera or self.pedals['clutch'] == 1 or self._camera_settling(now_ns)
        for mtm, psm in self.assignment():
            self._cycle_arm(mtm, psm, hold, now_ns, out)
        return out

    def _master_pose(self, mtm: str, out: list[Output]) -> np.ndarray:
        T, limited = self.config.workspace.clamp(self.masters[mtm].value)
        if limited != self.limited[mtm]:
            self.limited[mtm] = limited
            out.append(Output('workspace_limited', mtm, limited))
        if limited:
            out.append(Output('warning', mtm, f'{mtm} is outside the console workspace: the '
                              'instrument stops at its edge'))
        return T

    def _cycle_camera(self, pressed: bool, now_ns: int, out: list[Output]) -> None:
        fresh = all(self.masters[m].fresh(now_ns, self.timeout_ns) for m in MASTERS)
        if not (pressed and fresh and self.measured['ECM'].value is not None):
            self.camera.release()
            return
        right, left = (self._master_pose(m, out)[:3, 3] for m in MASTERS)
        if not self.camera.engaged:
            q = self.measured['ECM'].value
            R_b_view = (forward_kinematics(ECM_CHAIN, q) @ ECM_SCOPE_TIPS[self.scope_deg]
                        @ T_TIP_VIEW)[:3, :3]
            self.camera.engage((right + left) / 2, right - left, q, R_b_view)
        q = self.camera.update((right + left) / 2, right - left)
        self.ecm_sent = (q, now_ns)
        out.append(Output('ecm_servo_jp', 'ECM', q))

    def _camera_settling(self, now_ns: int) -> bool:
        """After a camera move, until the ECM reports it took the last command (or for
        ``CAMERA_SETTLE_S`` at most): the view still changes meanwhile, and an instrument
        engaged in it would be dragged along (a held ring pulled off its wire)."""
        if self.ecm_sent is None or self.pedals['camera'] == 1:
            return False
        q, sent_ns = self.ecm_sent
        taken = self.measured['ECM'].value
        if (taken is not None and np.max(np.abs(taken - q)) <= CAMERA_TAKEN_RAD) or \
                now_ns - sent_ns > CAMERA_SETTLE_S * 1e9:
            self.ecm_sent = None
            return False
        return True

    def _instrument_in_view(self, psm: str) -> np.ndarray:
        return inverse(self.world_view) @ self.bases[psm] @ forward_kinematics(
            PSM_CHAIN, self.commanded[psm])

    def _cycle_arm(self, mtm: str, psm: str, hold: bool, now_ns: int,
                   out: list[Output]) -> None:
        pair, master, external = self.pairs[psm], self.masters[mtm], self.external[psm]
        if self.commanded[psm] is None:
            if self.measured[psm].value is None:
                return
            self.commanded[psm] = self.measured[psm].value.copy()
        changed = False
        if external.fresh(now_ns, self.timeout_ns):
            if pair.state != DISABLED:
                pair.disable()
                out += self._state(mtm, psm, DISABLED)
            changed = self._solve(psm, external.value, external.seq, out, hold_unreachable=True)
        elif master.fresh(now_ns, self.timeout_ns):
            seq = (master.seq, self.view_key)
            if pair.state == DISABLED or (pair.state == CLUTCHED and not hold):
                pair.engage(self._master_pose(mtm, out), self._instrument_in_view(psm))
                self.solved[psm] = (None, True)
            if hold:
                pair.set_clutch(True, None)
            out += self._state(mtm, psm, pair.state)
            if pair.state == FOLLOWING and self.solved[psm] != (seq, True):
                desired = pair.update(self._master_pose(mtm, out))
                target = inverse(self.bases[psm]) @ self.world_view @ desired
                changed = self._solve(psm, target, seq, out)
        elif pair.state == FOLLOWING:
            pair.set_clutch(True, None)          # a silent master: hold
            out += self._state(mtm, psm, pair.state)
        last = self.last_command_ns[psm]
        if changed or last is None or now_ns - last >= self.hold_period_ns:
            self.last_command_ns[psm] = now_ns
            out.append(Output('servo_jp', psm, self.commanded[psm].copy()))
        self._cycle_jaw(mtm, psm, out)

    def tip_in_ecm(self, psm: str, q: np.ndarray) -> np.ndarray | None:
        """The tip pose (4×4, ECM_tip) of ``psm`` at joints ``q``; None before the ECM pose
        is known. Asked for only the commands that are sent, not every catch-up period."""
        if self.ecm_tip is None:
            return None
        return inverse(self.ecm_tip) @ self.bases[psm] @ forward_kinematics(PSM_CHAIN, q)

    def _solve(self, psm: str, target: np.ndarray, seq, out: list[Output],
               hold_unreachable: bool = False) -> bool:
        """IK toward ``target`` (4×4 in the PSM base) unless this input was already solved
        and reached; True when the command changed."""
        last_seq, converged = self.solved[psm]
        if seq == last_seq and converged:
            return False
        result = self.solver.solve(target, self.commanded[psm], max_joint_step=self.max_step)
        self.solves += 1
        if not result.reachable:
            out.append(Output('warning', psm, f'{psm}: target out of reach, '
                              + ('holding' if hold_unreachable else 'holding the closest pose')
                              + f' ({result.position_error_m * 1000:.1f} mm off)'))
            self.solved[psm] = (seq, True)
            if hold_unreachable:
                return False
        else:
            self.solved[psm] = (seq, result.success)
        changed = not np.array_equal(result.q, self.commanded[psm])
        self.commanded[psm] = result.q
        return changed

    def _cycle_jaw(self, mtm: str, psm: str, out: list[Output]) -> None:
        gripper = self.grippers[mtm]
        if gripper.value is None:
            return
        before, seq = self.jaws[psm]
        jaw = self.pairs[psm].jaw(gripper.value, self.period_ns / 1e9)
        if before is None or jaw != before or gripper.seq != seq:
            self.jaws[psm] = (jaw, gripper.seq)
            out.append(Output('jaw', psm, jaw))

    def _state(self, mtm: str, psm: str, state: str) -> list[Output]:
        if self.states.get((mtm, psm)) == state:
            return []
        self.states[mtm, psm] = state
        return [Output('state', (mtm, psm), state)]
