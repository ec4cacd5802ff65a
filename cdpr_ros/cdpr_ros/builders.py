"""Building the per-tick messages without rosidl's ``__init__``: a third of its cost.

rosidl's generated ``__init__`` builds a default for every field whether given or not (a ``Header`` and
its ``Time`` included), then runs every property setter: 6-17 us an ``ActuatorState`` here. A builder is
a function generated for one message type, with its fields as keyword-only arguments, that stores each
value in the generated class's slot as the setter would (number sequences as ``array.array``, boolean
ones as lists, both copies; a nested message must be of its type). It checks types as the setters do
with ``ROS_PYTHON_CHECK_FIELDS=1``, not ranges: rclpy checks those when it serialises a message. The
result equals the message ``__init__`` builds (``tests/test_cdr.py``). A class whose slots do not follow
rosidl's layout is built by its ``__init__``.
"""

from __future__ import annotations

import array
import importlib
import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

from rosidl_parser.definition import BasicType, NamespacedType, UnboundedSequence, UnboundedString

# IDL basic type -> array.array typecode of its sequences in rosidl's Python messages
_TYPECODE = {'uint8': 'B', 'int8': 'b', 'uint16': 'H', 'int16': 'h', 'uint32': 'I', 'int32': 'i',
             'uint64': 'Q', 'int64': 'q', 'float': 'f', 'double': 'd'}
_SCALAR = {'boolean': bool, 'float': float, 'double': float,
           **{t: int for t in ('uint8', 'int8', 'uint16', 'int16', 'uint32', 'int32', 'uint64', 'int64')}}


def _nested(cls: type) -> Callable[[Any], Any]:
    def check(value: Any) -> Any:
        if type(value) is not cls:
            raise TypeError(f'a {cls.__name__} field got {type(value).__name__}')
        return value
    return check


def _scalar(kind: type) -> Callable[[Any], Any]:
    # rosidl's setters' own checks: isinstance of bool, int, float (np.float64 is one) or str
    def check(value: Any) -> Any:
        if not isinstance(value, kind):
            raise TypeError(f'a {kind.__name__} field got {type(value).__name__} {value!r}')
        return value
    return check


def _booleans(values: Any) -> list[bool]:
    out = list(values)
    if not all(type(v) is bool for v in out):
        raise TypeError(f'a boolean sequence got {out!r}')
    return out


def _converter(t: Any) -> Callable[[Any], Any] | None:
    """How a value of IDL type ``t`` is stored, or None for a type built by ``__init__`` only."""
    if isinstance(t, BasicType) and t.typename in _SCALAR:
        return _scalar(_SCALAR[t.typename])
    if isinstance(t, UnboundedString):
        return _scalar(str)
    if isinstance(t, UnboundedSequence) and isinstance(t.value_type, BasicType):
        if t.value_type.typename == 'boolean':
            return _booleans
        code = _TYPECODE.get(t.value_type.typename)
        return None if code is None else lambda values: array.array(code, values)   # TypeError: not numbers
    if isinstance(t, NamespacedType):
        return _nested(getattr(importlib.import_module('.'.join(t.namespaces)), t.name))
    return None


@dataclass(frozen=True)
class SlotLayout:
    """How rosidl's generated class stores a message: field f in slot ``_f``."""

    names: tuple[str, ...]          # the fields, in order
    check_fields: bool | None       # what __init__ stores in ``_check_fields``; None: no such slot


def slot_layout(msg_type: Any) -> SlotLayout | None:
    """``msg_type``'s slot layout, or None if its class is not laid out as rosidl generates it."""
    names = tuple(msg_type.get_fields_and_field_types())
    slots = ['_' + n for n in names]
    if list(msg_type.__slots__) == slots:
        return SlotLayout(names, None)
    if list(msg_type.__slots__) == [*slots, '_check_fields']:
        module = sys.modules[msg_type.__module__]   # it reads ROS_PYTHON_CHECK_FIELDS into this variable
        return SlotLayout(names, getattr(module, 'ros_python_check_fields', '') == '1')
    return None


@cache
def builder(msg_type: Any) -> Callable[..., Any]:
    """A function building ``msg_type`` messages from all their fields as keyword arguments.

    A field missing or unknown, or a value of the wrong type, is a ``TypeError``.
    """
    names = list(msg_type.get_fields_and_field_types())
    converters = [_converter(t) for t in msg_type.SLOT_TYPES]
    layout = slot_layout(msg_type)
    if layout is None or None in converters:
        def build(**values: Any) -> Any:
            if values.keys() != set(names):
                raise TypeError(f'{msg_type.__name__} needs the fields {names}, got {sorted(values)}')
            return msg_type(**values)
        return build
    # generated as dataclasses generate their __init__: the fields are the arguments
    scope: dict[str, Any] = {'cls': msg_type, 'new': msg_type.__new__,
                             **{f'c_{n}': c for n, c in zip(names, converters, strict=True)}}
    lines = [f'def build(*, {", ".join(names)}):', '    m = new(cls)']
    if layout.check_fields is not None:
        scope['check'] = layout.check_fields
        lines.append('    m._check_fields = check')
    lines += [f'    m._{n} = c_{n}({n})' for n in names]
    lines.append('    return m')
    exec('\n'.join(lines), scope)      # noqa: S102  # the source is built from the message's field names
    fast: Callable[..., Any] = scope['build']
    return fast
