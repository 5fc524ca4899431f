"""One encode/decode pair for every typed corridor: frozen dataclasses to JSON-ready data
and back, driven by the fields' annotations.

A corridor type is a frozen dataclass whose fields are ``int``, ``float``, ``str``,
``bool``, a string :class:`enum.Enum`, another corridor type, ``X | None``,
``tuple[X, ...]``, a fixed ``tuple[X, Y, ...]`` or ``dict[str, X]``. Fields are written in declaration order
(so the JSON text of a message is stable); a field declared with :data:`OMIT_NONE` is left
out while it is None (the optional extras of an event). Decoding checks every field and
raises :class:`CorridorError` naming the type and the dotted field.
"""
from __future__ import annotations

import dataclasses
import enum
import json
import math
import types
import typing
from functools import cache
from typing import Any, TypeVar

from isle_academy_ros.errors import IsleError

__all__ = ['CorridorError', 'OMIT_NONE', 'encode', 'decode', 'to_text', 'from_text',
           'field_names']

T = TypeVar('T')

#: ``dataclasses.field(metadata=OMIT_NONE)``: the field is not written while it is None.
OMIT_NONE = {'omit_none': True}


class CorridorError(IsleError, ValueError):
    """A JSON payload does not match its corridor type; the message names the field."""


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def field_names(cls: type) -> tuple[str, ...]:
    """The JSON keys of ``cls``, in the order they are written (documented fields)."""
    return tuple(f.name for f in dataclasses.fields(cls))


def encode(value: Any) -> Any:
    """``value`` (a corridor dataclass, or anything it holds) as JSON-ready data."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out = {}
        for f in dataclasses.fields(value):
            item = getattr(value, f.name)
            if item is None and f.metadata.get('omit_none'):
                continue
            out[f.name] = encode(item)
        return out
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, (tuple, list)):
        return [encode(v) for v in value]
    if isinstance(value, dict):
        return {k: encode(v) for k, v in value.items()}
    return value


def to_text(value: Any) -> str:
    """``value`` as the JSON text published on its topic."""
    return json.dumps(encode(value))


def decode(cls: type[T], data: Any, *, where: str = '') -> T:
    """The ``cls`` that :func:`encode` made ``data`` from."""
    return _decode(cls, data, where or cls.__name__)


def from_text(cls: type[T], text: str | bytes) -> T:
    """Parse one message's JSON text as ``cls``."""
    try:
        data = json.loads(text)
    except (TypeError, ValueError) as err:
        raise CorridorError(f'{cls.__name__}: not JSON: {err}') from err
    return decode(cls, data)


def _decode(kind: Any, data: Any, where: str) -> Any:
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(kind) if a is not type(None)]
        if data is None:
            if len(options) != len(typing.get_args(kind)):
                return None
            raise CorridorError(f"{where}: missing (null)")
        return _decode(options[0], data, where)
    if origin is tuple:
        args = typing.get_args(kind)
        if not isinstance(data, (list, tuple)):
            raise CorridorError(f'{where}: expected a list, got {type(data).__name__}')
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_decode(args[0], v, f'{where}[{i}]') for i, v in enumerate(data))
        if len(data) != len(args):
            raise CorridorError(f'{where}: expected {len(args)} items, got {len(data)}')
        return tuple(_decode(a, v, f'{where}[{i}]') for i, (a, v) in enumerate(zip(args, data)))
    if origin is dict:
        key, item = typing.get_args(kind)
        if not isinstance(data, dict):
            raise CorridorError(f'{where}: expected an object, got {type(data).__name__}')
        return {_decode(key, k, f'{where}.<key>'): _decode(item, v, f'{where}.{k}')
                for k, v in data.items()}
    if dataclasses.is_dataclass(kind):
        if not isinstance(data, dict):
            raise CorridorError(f'{where}: expected an object, got {type(data).__name__}')
        hints, values = _hints(kind), {}
        for f in dataclasses.fields(kind):
            if f.name not in data:
                if f.default is not dataclasses.MISSING or \
                        f.default_factory is not dataclasses.MISSING:
                    continue
                raise CorridorError(f"{where}.{f.name}: missing")
            values[f.name] = _decode(hints[f.name], data[f.name], f'{where}.{f.name}')
        return kind(**values)
    if isinstance(kind, type) and issubclass(kind, enum.Enum):
        try:
            return kind(data)
        except ValueError:
            known = ', '.join(str(m.value) for m in kind)
            raise CorridorError(f'{where}: {data!r} is not one of {known}') from None
    if kind is float:
        if isinstance(data, bool) or not isinstance(data, (int, float)) \
                or not math.isfinite(data):
            raise CorridorError(f'{where}: expected a finite number, got {data!r}')
        return float(data)
    if kind is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise CorridorError(f'{where}: expected an integer, got {data!r}')
        return data
    if kind is bool or kind is str:
        if not isinstance(data, kind):
            raise CorridorError(f'{where}: expected {kind.__name__}, got {data!r}')
        return data
    if kind is Any:
        return data
    raise TypeError(f'{where}: no decoder for {kind!r}')
