"""Loading and validating YAML configuration, with errors that name file and field."""
from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from isle_academy_ros.errors import IsleError

__all__ = ['ConfigError', 'ParameterError', 'load_yaml', 'finite_number', 'field', 'number',
           'vector', 'script_entries', 'package_share', 'share_path', 'node_parameters',
           'ParameterFiles']


class ConfigError(IsleError, ValueError):
    """A configuration file or value is unusable. The message names file and field."""


class ParameterError(ConfigError):
    """A node parameter is unusable, e.g.
    ``arm_sim: parameter 'physics_rate_hz': must be > 0, got 0.0``.

    ``node`` and ``parameter`` name it; ``reason`` says what is wrong with the value."""

    def __init__(self, node: str, parameter: str, reason: str) -> None:
        super().__init__(f"{node}: parameter '{parameter}': {reason}")
        self.node = node
        self.parameter = parameter
        self.reason = reason


def load_yaml(path: str | Path) -> Any:
    """Parse one YAML file; raise :class:`ConfigError` naming the file on any failure."""
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as err:
        raise ConfigError(f'{path}: cannot read: {err.strerror or err}') from err
    except UnicodeDecodeError as err:
        raise ConfigError(f'{path}: not UTF-8 text (byte {err.start})') from err
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        where = f' (line {mark.line + 1}, column {mark.column + 1})' if mark else ''
        problem = getattr(err, 'problem', None) or str(err)
        raise ConfigError(f'{path}: malformed YAML{where}: {problem}') from err
    except (ValueError, RecursionError) as err:
        # A scalar PyYAML resolves but cannot build (a date 2001-13-45, an integer of
        # more than 4300 digits), or nesting too deep for its recursive composer.
        problem = 'nested too deeply' if isinstance(err, RecursionError) else str(err)
        raise ConfigError(f'{path}: malformed YAML: {problem}') from err


def finite_number(value: Any) -> bool:
    """Whether ``value`` is an int or float (not a bool) that is finite as a float (an
    int beyond the float range is not)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def field(mapping: Any, name: str, kind: type | tuple[type, ...], *, source: str,
          prefix: str = '', default: Any = ...) -> Any:
    """Return ``mapping[name]`` checked against ``kind``.

    ``source`` (usually the file) and ``prefix`` (the dotted path of ``mapping``) make
    up the error message, e.g. ``wrist.yaml: field 'scoring.time.threshold_s': ...``.
    """
    dotted = f'{prefix}.{name}' if prefix else name
    if not isinstance(mapping, Mapping):
        raise ConfigError(f"{source}: field '{prefix or '<root>'}': expected a mapping, "
                          f'got {type(mapping).__name__}')
    if name not in mapping:
        if default is not ...:
            return default
        raise ConfigError(f"{source}: field '{dotted}': missing")
    value = mapping[name]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if float in kinds and isinstance(value, int) and not isinstance(value, bool):
        if not finite_number(value):
            raise ConfigError(f"{source}: field '{dotted}': must be finite, got an integer "
                              f'of {len(str(abs(value)))} digits')
        value = float(value)
    if bool not in kinds and isinstance(value, bool) or not isinstance(value, kinds):
        expected = ' or '.join(k.__name__ for k in kinds)
        raise ConfigError(f"{source}: field '{dotted}': expected {expected}, "
                          f'got {type(value).__name__} {value!r}')
    return value


def number(mapping: Any, name: str, *, source: str, prefix: str = '', default: Any = ...,
           minimum: float | None = None, maximum: float | None = None) -> float:
    """A finite float field, optionally within ``[minimum, maximum]``."""
    value = field(mapping, name, float, source=source, prefix=prefix, default=default)
    dotted = f'{prefix}.{name}' if prefix else name
    if not math.isfinite(value):
        raise ConfigError(f"{source}: field '{dotted}': must be finite, got {value}")
    if minimum is not None and value < minimum:
        raise ConfigError(f"{source}: field '{dotted}': must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"{source}: field '{dotted}': must be <= {maximum}, got {value}")
    return value


def vector(mapping: Any, name: str, length: int, *, source: str, prefix: str = '',
           default: Any = ..., positive: bool = False) -> tuple[float, ...]:
    """A list field of ``length`` finite numbers (all > 0 when ``positive``), as floats."""
    value = field(mapping, name, (list, tuple), source=source, prefix=prefix, default=default)
    dotted = f'{prefix}.{name}' if prefix else name
    if len(value) != length or not all(finite_number(v) for v in value):
        raise ConfigError(f"{source}: field '{dotted}': expected {length} finite numbers, "
                          f'got {list(value)!r}')
    if positive and min(value) <= 0:
        raise ConfigError(f"{source}: field '{dotted}': must be positive, got {list(value)!r}")
    return tuple(float(v) for v in value)


def script_entries(text: str, fields: tuple[str, ...], *, source: str, name: str):
    """Split a one-line script parameter (``'a 1 2; b 3 4'``: entries separated by ``;``,
    words by spaces) into ``(where, words)`` pairs, each entry with ``len(fields)`` words.
    ``where`` starts a :class:`ConfigError` message for that entry."""
    for index, item in enumerate(p for p in text.split(';') if p.strip()):
        words = item.split()
        where = f"{source}: field '{name}' entry {index} ({item.strip()!r})"
        if len(words) != len(fields):
            expected = ' '.join(f'<{f}>' for f in fields)
            raise ConfigError(f"{where}: expected '{expected}'")
        yield where, words


PACKAGE = 'isle_academy_ros'


def package_share() -> Path:
    """The installed share directory of this package (via the ament index)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        return Path(get_package_share_directory(PACKAGE))
    except PackageNotFoundError as err:
        raise ConfigError(f'{PACKAGE} is not in the ament index ({err}); '
                          'run `make venv` or source a colcon install') from err


def share_path(*parts: str) -> Path:
    """A file under the package's share directory, e.g. ``share_path('urdf', 'psm.urdf')``."""
    return package_share().joinpath(*parts)


def _flatten(mapping: Mapping, prefix: str = '', *, source: str = '', within: str = '',
             parents: tuple = ()) -> dict[str, Any]:
    """Nested parameter groups as ROS names them: ``{'skill': {'level': 1}}`` →
    ``{'skill.level': 1}``. A group that contains itself (a YAML alias of an enclosing
    group) is a ConfigError naming ``source`` and the field below ``within``."""
    out = {}
    parents = (*parents, mapping)
    for key, value in mapping.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            if any(value is p for p in parents):
                raise ConfigError(f"{source}: field '{within}.{name}': contains itself "
                                  '(an alias of an enclosing group)')
            out.update(_flatten(value, f'{name}.', source=source, within=within,
                                parents=parents))
        else:
            out[name] = value
    return out


def node_parameters(paths, node: str) -> dict[str, Any]:
    """The parameters a ROS 2 parameter file gives the node ``node`` (dotted names), as
    rcl reads ``--params-file``: each file's ``/**`` section and the node's own, later
    files and then the node's own section winning, in the order given."""
    values: dict[str, Any] = {}
    for path in paths:
        raw = load_yaml(path) or {}
        if not isinstance(raw, Mapping):
            raise ConfigError(f"{path}: field '<root>': expected a mapping of node names")
        for section in ('/**', node):
            entry = raw.get(section)
            if entry is None:
                continue
            params = field(entry, 'ros__parameters', dict, source=str(path), prefix=section)
            values.update(_flatten(params, source=str(path),
                                   within=f'{section}.ros__parameters'))
    return values


class ParameterFiles:
    """The parameters of one node read from its files, for a composition run without
    ROS (headless): called as ``get(name, default)`` like ``declare_parameter``, with
    ``overrides`` winning as ``-p`` does."""

    def __init__(self, paths, node: str, overrides: Mapping[str, Any] | None = None) -> None:
        self.node = node
        self.values = {**node_parameters(paths, node), **dict(overrides or {})}

    def __call__(self, name: str, default: Any = None) -> Any:
        return self.values.get(name, default)
