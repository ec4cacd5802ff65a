"""Taking the per-tick messages as bytes and decoding their CDR in Python: half the CPU of rclpy's take.

rclpy's take of an ``ActuatorState`` or a ``TorqueCommand`` costs 48-55 us a message here, most of it
building the Python message field by field (``deserialize_message`` alone 17-31 us); taking the same
message serialized and decoding it with :mod:`struct` into the same message costs 24-28 us
(``benchmarks/bench_take.py``). The hot path takes the per-tick messages that way
(:func:`take_decoded`). The result is the message class rclpy would give (float arrays as
``array.array``), equal field for field (``tests/test_cdr.py`` checks it against rclpy's serialisation),
its fields filled in the slots of rosidl's generated class (its ``__init__`` alone costs 6-17 us).

A :class:`Decoder` is built from the message class's own field list (``SLOT_TYPES``), so it follows the
``.msg`` file. It reads plain CDR (XCDR1) little endian, what rmw_fastrtps writes for ROS types; a
message in another encoding (its encapsulation header says which), and layouts it does not read
(sequences of messages, fixed-size arrays, wide strings), go to rclpy's own deserialisation.
"""

from __future__ import annotations

import array
import importlib
import struct
import sys
from collections.abc import Callable
from functools import cache
from typing import Any

from rclpy.serialization import deserialize_message
from rclpy.subscription import Subscription
from rosidl_parser.definition import BasicType, NamespacedType, UnboundedSequence, UnboundedString

from cdpr_ros.builders import slot_layout
from cdpr_ros.polling import take_waiting

# CDR encapsulation header of plain CDR, little endian (the first two bytes; options follow)
CDR_LE = b'\x00\x01'
_HEADER = 4                                    # alignment counts from after the encapsulation header
# IDL basic type -> struct code (little endian) and, for sequences of it, the array.array typecode
# rosidl's Python messages use (booleans are lists); octet and char (bytes and str there) are not read
_BASIC: dict[str, tuple[str, str | None]] = {
    'boolean': ('?', None), 'uint8': ('B', 'B'), 'int8': ('b', 'b'),
    'uint16': ('H', 'H'), 'int16': ('h', 'h'), 'uint32': ('I', 'I'), 'int32': ('i', 'i'),
    'uint64': ('Q', 'Q'), 'int64': ('q', 'q'), 'float': ('f', 'f'), 'double': ('d', 'd'),
}
_LITTLE = sys.byteorder == 'little'            # array.array's own byte order is the machine's

Step = Callable[[bytes, int], tuple[Any, int]]    # (buffer, offset) -> (value, next offset)


class UnsupportedLayout(ValueError):
    """A message layout this decoder does not read (rclpy's deserialisation does)."""


def _basic(name: str) -> Step:
    code, _ = _BASIC[name]
    fmt = struct.Struct('<' + code)
    size = fmt.size
    unpack, mask = fmt.unpack_from, size - 1

    def step(buf: bytes, off: int) -> tuple[Any, int]:
        off += -(off - _HEADER) & mask           # aligned, as every step below (inlined: hot)
        return unpack(buf, off)[0], off + size
    return step


_U32 = struct.Struct('<I').unpack_from


def _string(buf: bytes, off: int) -> tuple[str, int]:
    off += -off & 3                                      # _HEADER is a multiple of 4
    (length,) = _U32(buf, off)                           # bytes including the terminating NUL
    off += 4
    end = off + length
    if length == 0 or end > len(buf):
        raise ValueError(f'string of {length} bytes at offset {off} in a {len(buf)}-byte message')
    return buf[off:end - 1].decode(), end


def _sequence(name: str) -> Step:
    code, typecode = _BASIC[name]
    size = struct.calcsize(code)
    if name == 'boolean':
        def booleans(buf: bytes, off: int) -> tuple[list[bool], int]:
            off += -off & 3
            (count,) = _U32(buf, off)
            off += 4
            if off + count > len(buf):
                raise ValueError(f'{count} booleans at offset {off} in a {len(buf)}-byte message')
            return [b != 0 for b in buf[off:off + count]], off + count
        return booleans
    if typecode is None or not _LITTLE:
        raise UnsupportedLayout(f'sequence<{name}>')
    mask = size - 1

    def numbers(buf: bytes, off: int) -> tuple[array.array, int]:
        off += -off & 3
        (count,) = _U32(buf, off)
        off += 4
        if count:
            off += -(off - _HEADER) & mask
        end = off + count * size
        if end > len(buf):
            raise ValueError(f'{count} x {name} at offset {off} in a {len(buf)}-byte message')
        return array.array(typecode, buf[off:end]), end
    return numbers


def _message(msg_type: Any) -> Step:
    fields = list(msg_type.get_fields_and_field_types())
    steps = [_field(t) for t in msg_type.SLOT_TYPES]
    layout = slot_layout(msg_type)
    if layout is None:
        def construct(buf: bytes, off: int) -> tuple[Any, int]:
            values = {}
            for name, read in zip(fields, steps, strict=True):
                values[name], off = read(buf, off)
            return msg_type(**values), off
        return construct
    # filled slot by slot, the message costs about 1 us instead of 17 (its __init__ builds every
    # default and runs every setter), the same object
    check = layout.check_fields
    entries = [('_' + f, read) for f, read in zip(fields, steps, strict=True)]
    new = msg_type.__new__

    def fill(buf: bytes, off: int) -> tuple[Any, int]:
        msg = new(msg_type)
        if check is not None:
            msg._check_fields = check
        for slot, read in entries:
            value, off = read(buf, off)
            setattr(msg, slot, value)
        return msg, off
    return fill


def _field(t: Any) -> Step:
    if isinstance(t, BasicType) and t.typename in _BASIC:
        return _basic(t.typename)
    if isinstance(t, UnboundedString):
        return _string
    if isinstance(t, UnboundedSequence) and isinstance(t.value_type, BasicType) \
            and t.value_type.typename in _BASIC:
        return _sequence(t.value_type.typename)
    if isinstance(t, NamespacedType):
        module = importlib.import_module('.'.join(t.namespaces))
        return _message(getattr(module, t.name))
    raise UnsupportedLayout(f'field type {type(t).__name__} {getattr(t, "typename", "")}'.rstrip())


class Decoder:
    """Decodes the serialized form of one message type into that message (XCDR1 little endian)."""

    def __init__(self, msg_type: Any) -> None:
        """Build the field readers of ``msg_type``.

        Raises:
            UnsupportedLayout: a field this decoder does not read.
        """
        self.msg_type = msg_type
        self._read = _message(msg_type)

    def __call__(self, raw: bytes) -> Any:
        """The message ``raw`` holds; another encoding than XCDR1 little endian goes to rclpy's decoder.

        Raises:
            ValueError: ``raw`` ends before the message does, or a string is not UTF-8.
        """
        if raw[:2] != CDR_LE:
            try:
                return deserialize_message(raw, self.msg_type)
            except RuntimeError as exc:                 # rclpy's RMWError
                raise ValueError(f'{self.msg_type.__name__}: {len(raw)} bytes are not one ({exc})') from exc
        try:
            msg, _ = self._read(raw, _HEADER)
        except (struct.error, ValueError) as exc:      # a short buffer, or bytes not UTF-8 where a string is
            raise ValueError(f'{self.msg_type.__name__}: {len(raw)} bytes are not one ({exc})') from exc
        return msg


@cache
def decoder(msg_type: Any) -> Decoder | None:
    """The decoder of ``msg_type``, or None for a layout only rclpy decodes."""
    try:
        return Decoder(msg_type)
    except UnsupportedLayout:
        return None


def decode(raw: bytes, msg_type: Any) -> Any:
    """``raw`` as a ``msg_type`` message: with :class:`Decoder` if it reads the layout, else with rclpy."""
    read = decoder(msg_type)
    return read(raw) if read is not None else deserialize_message(raw, msg_type)


def take_decoded(sub: Subscription) -> list[Any]:
    """Every message waiting for ``sub``, oldest first, taken serialized and decoded (:func:`decode`)."""
    read = decoder(sub.msg_type)
    if read is None or sub.raw:
        return [msg for msg, _ in take_waiting(sub)]
    return [read(raw) for raw, _ in take_waiting(sub, raw=True)]
