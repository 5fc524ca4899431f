"""A browser's message (JSON in the shape of the ROS message) → a typed input, or
``InputRefused`` with the reason.

Nothing a browser sends is trusted: stamps and frames are the bridge's own (the input is
stamped when it arrives), numbers must be finite and in range, quaternions unit, lists
short, and the scenario command only ``start <name>``.
"""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass

from isle_academy_ros.console.policy import MAX_MESSAGE_BYTES, InputKind, InputTopic
from isle_academy_ros.console.tablet import TabletCommand, TabletRefused, parse_command

__all__ = ['InputRefused', 'PoseInput', 'JoyInput', 'GripperInput', 'PedalInput',
           'CommandInput', 'ScaleInput', 'TabletInput', 'parse_input', 'UNIT_QUATERNION_TOLERANCE', 'MAX_POSITION_M']

#: | |q| − 1 | above this is a non-unit quaternion.
UNIT_QUATERNION_TOLERANCE = 1e-3
#: A position further than this from its frame's origin is refused (m).
MAX_POSITION_M = 3.0
#: Gripper opening range (rad): 0 closed .. 60° (with a margin).
GRIPPER_RANGE_RAD = (0.0, 1.6)
MAX_JOY_AXES = 8
MAX_JOY_BUTTONS = 16
_SCENARIO_NAME = re.compile(r'^[a-z0-9_]{1,64}$')


class InputRefused(ValueError):
    """A browser message the bridge does not pass on; ``str()`` is the reason."""


@dataclass(frozen=True)
class PoseInput:
    position_m: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]


@dataclass(frozen=True)
class JoyInput:
    axes: tuple[float, ...]
    buttons: tuple[int, ...]


@dataclass(frozen=True)
class GripperInput:
    opening_rad: float


@dataclass(frozen=True)
class PedalInput:
    value: int   # 0 released, 1 pressed, 2 quick tap


@dataclass(frozen=True)
class ScaleInput:
    scale: float    # motion scale α


#: The motion scales the tablet may set (ik_controller takes α in (0, 1]).
SCALE_RANGE = (0.05, 1.0)


@dataclass(frozen=True)
class CommandInput:
    scenario: str   # the command is 'start <scenario>'


@dataclass(frozen=True)
class TabletInput:
    text: str                  # the command line as sent
    command: TabletCommand


Input = PoseInput | JoyInput | GripperInput | PedalInput | CommandInput | ScaleInput | \
    TabletInput


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputRefused(f'{what} is not a number')
    number = float(value)
    if not math.isfinite(number):
        raise InputRefused(f'{what} is not finite')
    return number


def _field(obj, name: str, what: str):
    if not isinstance(obj, dict) or name not in obj:
        raise InputRefused(f'{what}.{name} is missing')
    return obj[name]


def _list(obj, name: str, what: str, max_len: int) -> list:
    value = obj.get(name, []) if isinstance(obj, dict) else None
    if not isinstance(value, list):
        raise InputRefused(f'{what}.{name} is not a list')
    if len(value) > max_len:
        raise InputRefused(f'{what}.{name} has {len(value)} entries (at most {max_len})')
    return value


def _pose(msg: dict) -> PoseInput:
    pose = _field(msg, 'pose', 'message')
    position = _field(pose, 'position', 'pose')
    p = tuple(_number(_field(position, k, 'position'), f'position.{k}') for k in 'xyz')
    orientation = _field(pose, 'orientation', 'pose')
    q = tuple(_number(_field(orientation, k, 'orientation'), f'orientation.{k}')
              for k in 'xyzw')
    if max(abs(v) for v in p) > MAX_POSITION_M:
        raise InputRefused(f'position {p} is more than {MAX_POSITION_M} m from the origin')
    norm = math.sqrt(sum(v * v for v in q))
    if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise InputRefused(f'orientation is not a unit quaternion (|q| = {norm:.6g})')
    return PoseInput(p, q)


def _joy(msg: dict) -> JoyInput:
    axes = tuple(_number(v, 'axes[]') for v in _list(msg, 'axes', 'message', MAX_JOY_AXES))
    if any(abs(v) > 1.0 for v in axes):
        raise InputRefused('an axis is outside -1..1')
    buttons = _list(msg, 'buttons', 'message', MAX_JOY_BUTTONS)
    if any(isinstance(b, bool) or not isinstance(b, int) or not 0 <= b <= 2 for b in buttons):
        raise InputRefused('a button is not 0, 1 or 2')
    return JoyInput(axes, tuple(buttons))


def _gripper(msg: dict) -> GripperInput:
    names = _list(msg, 'name', 'message', 1)
    positions = _list(msg, 'position', 'message', 1)
    if names != ['gripper'] or len(positions) != 1:
        raise InputRefused("expected name ['gripper'] and one position")
    opening = _number(positions[0], 'position[0]')
    low, high = GRIPPER_RANGE_RAD
    if not low <= opening <= high:
        raise InputRefused(f'gripper opening {opening:.3f} rad is outside {low}..{high}')
    return GripperInput(opening)


def _pedal(msg: dict) -> PedalInput:
    joy = _joy(msg)
    if joy.axes or len(joy.buttons) != 1:
        raise InputRefused('a pedal message has no axes and exactly one button')
    return PedalInput(joy.buttons[0])


def _command(msg: dict) -> CommandInput:
    data = _field(msg, 'data', 'message')
    if not isinstance(data, str):
        raise InputRefused('data is not a string')
    verb, _, name = data.partition(' ')
    if verb != 'start' or not _SCENARIO_NAME.match(name):
        raise InputRefused(f"only 'start <scenario>' is accepted, not {data[:80]!r}")
    return CommandInput(name)


def _scale(msg: dict) -> ScaleInput:
    value = _number(_field(msg, 'data', 'message'), 'data')
    low, high = SCALE_RANGE
    if not low <= value <= high:
        raise InputRefused(f'motion scale {value:g} is outside {low}..{high}')
    return ScaleInput(value)


def _tablet(msg: dict) -> TabletInput:
    data = _field(msg, 'data', 'message')
    try:
        return TabletInput(data, parse_command(data))
    except TabletRefused as err:
        raise InputRefused(str(err)) from err


_PARSERS = {
    InputKind.VR_POSE: _pose, InputKind.MASTER_POSE: _pose, InputKind.VR_JOY: _joy,
    InputKind.GRIPPER: _gripper, InputKind.PEDAL: _pedal, InputKind.COMMAND: _command,
    InputKind.SCALE: _scale, InputKind.TRACKER_POSE: _pose, InputKind.TABLET: _tablet,
}


def parse_input(entry: InputTopic, payload: bytes) -> Input:
    """The typed input of a browser's JSON ``payload`` on the allow-listed ``entry``;
    InputRefused (with the reason) for anything oversized, malformed or out of range."""
    if len(payload) > MAX_MESSAGE_BYTES:
        raise InputRefused(f'message of {len(payload)} bytes (at most {MAX_MESSAGE_BYTES})')
    try:
        msg = json.loads(payload.decode('utf-8'))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputRefused(f'not JSON ({err.__class__.__name__})') from err
    if not isinstance(msg, dict):
        raise InputRefused('not a JSON object')
    return _PARSERS[entry.kind](msg)
