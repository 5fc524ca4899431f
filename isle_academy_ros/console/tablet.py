"""The console tablet's settings, without rclpy: the head (viewer) height, the pedal block
position and the floor recalibration, as a person sets them from the page.

A browser sends one command line on ``/console/tablet/command``; ``parse_command`` turns
it into a typed command or refuses it. ``Tablet`` decides whether the command may run now
and which node it is carried out by, and keeps what the nodes last confirmed:

- ``viewer_height <m>``: the height of ``HRSV`` (the eyes at the viewer) above the
  ``vr_world`` floor, master_input's ``viewer_position_m`` z. The masters' frame moves with
  it, so it is refused while a master drives its arm (``ENABLED``): with the clutch held or
  the arms holding, the next clutch release re-anchors and nothing jumps.
- ``pedal_block <x> <y>``: pedal_detector's ``pedal_block_offset`` (console frame, m; z kept).
- ``calibrate_floor``: pedal_detector's ``~/calibrate_floor`` (both feet flat on the floor).

The pedal commands need the pedals to come from tracked feet (pedal_detector); when the
page itself is the pedal box they are refused with that reason.
"""
from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

from isle_academy_ros.interfaces.events import FOLLOWING
from isle_academy_ros.pedals.detection import MAX_BLOCK_OFFSET_M

__all__ = ['ViewerHeight', 'PedalBlock', 'CalibrateFloor', 'TabletCommand', 'TabletRefused',
           'parse_command', 'SetParameter', 'CallTrigger', 'Tablet', 'VIEWER_HEIGHT_RANGE_M',
           'TABLET_COMMAND_TOPIC', 'TABLET_STATE_TOPIC', 'MAX_COMMAND_CHARS']

TABLET_COMMAND_TOPIC = '/console/tablet/command'
TABLET_STATE_TOPIC = '/console/tablet/state'
#: A seated or standing trainee's eye height above the floor (m).
VIEWER_HEIGHT_RANGE_M = (0.8, 2.0)
MAX_COMMAND_CHARS = 64


class TabletRefused(ValueError):
    """A tablet command that is not carried out; ``str()`` is the reason."""


@dataclass(frozen=True)
class ViewerHeight:
    height_m: float


@dataclass(frozen=True)
class PedalBlock:
    x_m: float
    y_m: float


@dataclass(frozen=True)
class CalibrateFloor:
    pass


TabletCommand = ViewerHeight | PedalBlock | CalibrateFloor


def _numbers(words: list[str], count: int, verb: str) -> list[float]:
    if len(words) != count:
        raise TabletRefused(f'{verb} takes {count} number(s), got {len(words)}')
    try:
        values = [float(w) for w in words]
    except ValueError as err:
        raise TabletRefused(f'{verb}: not a number ({err})') from err
    if not all(math.isfinite(v) for v in values):
        raise TabletRefused(f'{verb}: not finite')
    return values


def parse_command(text: object) -> TabletCommand:
    """``viewer_height <m>``, ``pedal_block <x m> <y m>`` or ``calibrate_floor``."""
    if not isinstance(text, str):
        raise TabletRefused('a tablet command is a string')
    if len(text) > MAX_COMMAND_CHARS:
        raise TabletRefused(f'a tablet command has at most {MAX_COMMAND_CHARS} characters')
    verb, *words = text.split() or ['']
    if verb == 'viewer_height':
        (height,) = _numbers(words, 1, verb)
        low, high = VIEWER_HEIGHT_RANGE_M
        if not low <= height <= high:
            raise TabletRefused(f'viewer height {height:g} m is outside {low}..{high} m')
        return ViewerHeight(height)
    if verb == 'pedal_block':
        x, y = _numbers(words, 2, verb)
        if max(abs(x), abs(y)) > MAX_BLOCK_OFFSET_M:
            raise TabletRefused(f'pedal block offset ({x:g}, {y:g}) m is beyond '
                                f'±{MAX_BLOCK_OFFSET_M} m')
        return PedalBlock(x, y)
    if verb == 'calibrate_floor' and not words:
        return CalibrateFloor()
    raise TabletRefused(f'unknown tablet command {text[:40]!r} (viewer_height <m>, '
                        'pedal_block <x> <y>, calibrate_floor)')


@dataclass(frozen=True)
class SetParameter:
    """Set ``name`` of node ``node`` to ``value`` (a list of floats)."""
    node: str
    name: str
    value: tuple[float, ...]


@dataclass(frozen=True)
class CallTrigger:
    """Call the std_srvs/Trigger service ``service``."""
    service: str


VIEWER_NODE, VIEWER_PARAMETER = 'master_input', 'viewer_position_m'
PEDAL_NODE, BLOCK_PARAMETER = 'pedal_detector', 'pedal_block_offset'
FLOOR_SERVICE = '/pedal_detector/calibrate_floor'


@dataclass(frozen=True)
class Outcome:
    command: str
    ok: bool
    message: str
    number: int = 0      # answers given so far, this one included (the same answer twice
    #                      is two documents, so a page tells a new answer from a repeat)


@dataclass(frozen=True)
class Tablet:
    """What the tablet shows: the settings as the nodes last confirmed them (None until
    read from the node), whether the pedals come from tracked feet, the last outcome."""
    pedals_from_feet: bool
    viewer_position_m: tuple[float, float, float] | None = None
    pedal_block_m: tuple[float, float, float] | None = None
    last: Outcome | None = None
    following: tuple[str, ...] = ()      # the master-arm pairs driving now (sorted)

    def request(self, command: TabletCommand,
                teleop_states: Mapping[str, str]) -> SetParameter | CallTrigger:
        """What carries ``command`` out, or TabletRefused (with the reason) when it may not
        run now. ``teleop_states``: each master-arm pair's last ``current_state``."""
        if isinstance(command, ViewerHeight):
            driving = sorted(pair for pair, state in teleop_states.items()
                             if state == FOLLOWING)
            if driving:
                raise TabletRefused(f'{", ".join(driving)} following: hold the clutch to '
                                    'change the head height (the masters move with it)')
            if self.viewer_position_m is None:
                raise TabletRefused(f'{VIEWER_NODE} has not reported its viewer position')
            x, y, _ = self.viewer_position_m
            return SetParameter(VIEWER_NODE, VIEWER_PARAMETER, (x, y, command.height_m))
        if not self.pedals_from_feet:
            raise TabletRefused('the page is the pedal box (no tracked feet): there is no '
                                'pedal block to move or floor to calibrate')
        if isinstance(command, PedalBlock):
            if self.pedal_block_m is None:
                raise TabletRefused(f'{PEDAL_NODE} has not reported its pedal block offset')
            return SetParameter(PEDAL_NODE, BLOCK_PARAMETER,
                                (command.x_m, command.y_m, self.pedal_block_m[2]))
        return CallTrigger(FLOOR_SERVICE)

    def confirmed(self, request: SetParameter | CallTrigger, ok: bool, message: str,
                  command: str) -> 'Tablet':
        """The tablet after ``request`` (made for ``command``) succeeded or failed."""
        changed = self
        if ok and isinstance(request, SetParameter):
            changed = self.reported(request.node, request.name, request.value)
        return replace(changed, last=Outcome(command, ok, message, self._answers() + 1))

    def reported(self, node: str, name: str, value) -> 'Tablet':
        """The tablet once ``node`` has said its parameter ``name`` is ``value``."""
        vector = tuple(float(v) for v in value)
        if (node, name) == (VIEWER_NODE, VIEWER_PARAMETER) and len(vector) == 3:
            return replace(self, viewer_position_m=vector)
        if (node, name) == (PEDAL_NODE, BLOCK_PARAMETER) and len(vector) == 3:
            return replace(self, pedal_block_m=vector)
        return self

    def teleop(self, teleop_states: Mapping[str, str]) -> 'Tablet':
        """The tablet knowing which pairs follow their masters now."""
        return replace(self, following=tuple(sorted(
            pair for pair, state in teleop_states.items() if state == FOLLOWING)))

    def refused(self, command: str, reason: str) -> 'Tablet':
        return replace(self, last=Outcome(command, False, reason, self._answers() + 1))

    def _answers(self) -> int:
        return 0 if self.last is None else self.last.number

    def to_json(self) -> str:
        """The ``/console/tablet/state`` document (docs/interfaces.md)."""
        return json.dumps({
            'pedals_from_feet': self.pedals_from_feet,
            'viewer_position_m': self.viewer_position_m,
            'pedal_block_m': self.pedal_block_m,
            'following': list(self.following),
            'last': None if self.last is None else {
                'command': self.last.command, 'ok': self.last.ok, 'message': self.last.message,
                'number': self.last.number},
        })
