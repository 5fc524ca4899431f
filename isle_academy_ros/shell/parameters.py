"""A node's parameters, declared up front from their defaults and read checked.

Every node lists its parameters once, as a tuple of :class:`Parameter` (name, default,
check), and reads them all with :func:`declare_parameters` before it creates anything
else::

    PARAMETERS = (
        Parameter('rate_hz', 90.0, positive),
        Parameter('skill.level', 1.0, unit_interval),
        Parameter('layout_file', '', optional(existing_file)),
    )
    values = declare_parameters(node, PARAMETERS)   # {'rate_hz': 90.0, ...}

The default fixes the kind of value: a float default takes any finite number (an int
from ``-p rate_hz:=90`` too) and gives a float; an int default an integer; a bool, a
string or a list (numbers or strings, like its default's items; an empty default takes
strings) the same. The check then tests the value and may convert it. Parameters are
declared dynamically typed, so that a value of the wrong type reaches these checks
instead of ending in an rclpy exception. The first value that fails raises
:class:`~isle_academy_ros.config.ParameterError`, e.g.
``arm_sim: parameter 'physics_rate_hz': must be > 0, got 0.0``, which ``run_node``
prints as one line before exiting with code 2.

Run-time updates of writable parameters go through the same checks: a parameter
callback refuses a bad value with the same reason (``SetParametersResult``).

Checks are plain functions ``value -> value`` that raise ``ValueError(reason)``; the
ones here cover rates and periods (:func:`positive`), levels and fractions
(:func:`unit_interval`), ranges, enumerations, files and directories and vectors.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult

from isle_academy_ros.config import ParameterError

__all__ = ['Parameter', 'Check', 'declare_parameters', 'read_parameter', 'typed',
           'positive', 'non_negative', 'unit_interval', 'in_range', 'at_least', 'one_of',
           'existing_file', 'existing_directory', 'optional', 'required', 'length',
           'each', 'all_of']

#: A check: returns the (possibly converted) value or raises ValueError(reason).
Check = Callable[[Any], Any]


@dataclass(frozen=True)
class Parameter:
    """One parameter of a node: its ``name``, ``default`` (which also fixes the kind of
    value, see the module docstring), an optional ``check`` and whether it is
    ``read_only`` once declared."""
    name: str
    default: Any
    check: Check | None = None
    read_only: bool = False


# ----- kinds ------------------------------------------------------------------------
def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number(value: Any) -> float:
    if not _is_number(value):
        raise ValueError(f'expected a number, got {_shown(value)}')
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'must be a finite number, got {value}')
    return value


def _integer(value: Any) -> int:
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return int(value)
    if not isinstance(value, int) or isinstance(value, bool):
        raise ValueError(f'expected an integer, got {_shown(value)}')
    return value


def _shown(value: Any) -> str:
    if isinstance(value, Sequence) and not isinstance(value, str):
        value = list(value)
    return f'{type(value).__name__} {value!r}'


def typed(value: Any, default: Any) -> Any:
    """``value`` as the kind of value ``default`` is (see the module docstring), or
    ValueError naming what was expected. Lists come back as tuples."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f'expected true or false, got {_shown(value)}')
        return value
    if isinstance(default, float):
        return _number(value)
    if isinstance(default, int):
        return _integer(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ValueError(f'expected a string, got {_shown(value)}')
        return value
    if isinstance(default, (list, tuple)):
        if value is None:          # rclpy reads an empty list from YAML or -p as unset
            return ()
        if isinstance(value, str) or not isinstance(value, Iterable):
            raise ValueError(f'expected a list, got {_shown(value)}')
        items = list(value)
        numbers = bool(default) and all(_is_number(d) for d in default)
        try:
            if numbers:
                return tuple(_number(v) for v in items)
            if not all(isinstance(v, str) for v in items):
                raise ValueError
        except ValueError:
            what = 'finite numbers' if numbers else 'strings'
            raise ValueError(f'expected a list of {what}, got {items!r}') from None
        return tuple(items)
    raise TypeError(f'no parameter kind for a default of type {type(default).__name__}')


def _declared(default: Any) -> Any:
    """The value to declare: rclpy infers no type from an empty list."""
    if isinstance(default, (list, tuple)):
        return list(default) if default else None
    return default


# ----- reading ----------------------------------------------------------------------
def read_parameter(node_name: str, parameter: Parameter, value: Any) -> Any:
    """``value`` of ``parameter`` typed and checked; ParameterError naming both."""
    try:
        value = typed(value, parameter.default)
        return parameter.check(value) if parameter.check is not None else value
    except ValueError as err:
        raise ParameterError(node_name, parameter.name, str(err)) from None


def declare_parameters(node, parameters: Sequence[Parameter], *,
                       checked_updates: bool = True) -> dict[str, Any]:
    """Declare every one of ``parameters`` on ``node`` (dynamically typed, so any value
    reaches the checks), then read each; return ``{name: value}``. Raises
    ParameterError for the first bad value. With ``checked_updates``, run-time updates
    of these parameters are refused (with the reason) unless they pass the same checks.
    """
    for parameter in parameters:
        node.declare_parameter(parameter.name, _declared(parameter.default),
                               ParameterDescriptor(dynamic_typing=True,
                                                   read_only=parameter.read_only))
    name = node.get_name()
    values = {p.name: read_parameter(name, p, node.get_parameter(p.name).value)
              for p in parameters}
    if checked_updates:
        by_name = {p.name: p for p in parameters}

        def check_updates(updates) -> SetParametersResult:
            try:
                for update in updates:
                    if update.name in by_name:
                        read_parameter(name, by_name[update.name], update.value)
            except ParameterError as err:
                return SetParametersResult(successful=False, reason=str(err))
            return SetParametersResult(successful=True)
        node.add_on_set_parameters_callback(check_updates)
    return values


# ----- checks -----------------------------------------------------------------------
def positive(value: float) -> float:
    """A rate, period, timeout or size: > 0."""
    if not value > 0:
        raise ValueError(f'must be > 0, got {value}')
    return value


def non_negative(value: float) -> float:
    """>= 0 (where 0 means "none" or "off")."""
    if not value >= 0:
        raise ValueError(f'must be >= 0, got {value}')
    return value


def unit_interval(value: float) -> float:
    """A level, probability or fraction: in [0, 1]."""
    if not 0.0 <= value <= 1.0:
        raise ValueError(f'must be in [0, 1], got {value}')
    return value


def in_range(low: float, high: float, *, low_open: bool = False,
             high_open: bool = False) -> Check:
    """Within ``low``..``high``; ``*_open`` excludes that end."""
    text = f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"

    def check(value):
        above = value > low if low_open else value >= low
        below = value < high if high_open else value <= high
        if not (above and below):
            raise ValueError(f'must be in {text}, got {value}')
        return value
    return check


def at_least(minimum: float) -> Check:
    def check(value):
        if not value >= minimum:
            raise ValueError(f'must be >= {minimum}, got {value}')
        return value
    return check


def one_of(*choices: Any) -> Check:
    """An enumeration: one of ``choices``."""
    def check(value):
        if value not in choices:
            raise ValueError(f"must be one of {', '.join(repr(c) for c in choices)}, "
                             f'got {value!r}')
        return value
    return check


def required(value: str) -> str:
    """A string that may not be empty."""
    if not value.strip():
        raise ValueError('required, got an empty string')
    return value.strip()


def existing_file(value: str) -> str:
    """The path of an existing file (``~`` expanded)."""
    path = Path(value).expanduser()
    if not path.is_file():
        raise ValueError(f'no such file: {value}' if not path.exists()
                         else f'not a file: {value}')
    return str(path)


def existing_directory(value: str) -> str:
    """The path of an existing directory (``~`` expanded)."""
    path = Path(value).expanduser()
    if not path.is_dir():
        raise ValueError(f'no such directory: {value}' if not path.exists()
                         else f'not a directory: {value}')
    return str(path)


def optional(check: Check) -> Check:
    """``check``, except that the empty string (the "use the default" value) passes."""
    def optional_check(value):
        return value if value == '' else check(value)
    return optional_check


def length(n: int) -> Check:
    """A list of exactly ``n`` items."""
    def check(value):
        if len(value) != n:
            raise ValueError(f'expected {n} values, got {list(value)!r}')
        return value
    return check


def each(check: Check) -> Check:
    """``check`` applied to every item of a list."""
    def check_each(value):
        try:
            return tuple(check(v) for v in value)
        except ValueError as err:
            raise ValueError(f'{err} (in {list(value)!r})') from None
    return check_each


def all_of(*checks: Check) -> Check:
    """Every one of ``checks``, in order."""
    def check_all(value):
        for check in checks:
            value = check(value)
        return value
    return check_all
