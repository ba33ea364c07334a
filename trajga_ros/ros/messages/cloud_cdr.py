"""
A ``sensor_msgs/PointCloud2`` read straight from its CDR bytes, its data never copied.

rclpy's deserialisation of a 300,000-point cloud (9.6 MB) builds the ``data`` array anew: 3 to
40 ms a message on a loaded machine, more than the conversion and reduction together. A raw
subscription hands over the serialised bytes instead; :func:`read_point_cloud` reads the
layout fields from them and leaves ``data`` a view into the bytes, which
:func:`trajga_ros.ros.messages.scene.point_cloud_points` reads like a message's.

The encoding is the standard CDR of :mod:`~trajga_ros.ros.messages.cdr` (OMG DDS-XTypes 1.3,
section 7.4.3, XCDR version 1 behind the 4-byte encapsulation header; little endian ``00 01``
or big endian ``00 00``), primitives aligned to their size from the first byte after the
header, strings as their length (NUL included), bytes and NUL, sequences as their length and
elements. The fields, in order: ``header`` (``stamp`` int32 + uint32, ``frame_id``), ``height``,
``width``, ``fields`` (``name``, ``offset``, ``datatype`` uint8, ``count``), ``is_bigendian``,
``point_step``, ``row_step``, ``data``, ``is_dense``. Tested against rclpy's serialisation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import struct

#: Encapsulation headers: representation identifier CDR_BE (0x0000) or CDR_LE (0x0001).
_ORDERS = {b'\x00\x00': '>', b'\x00\x01': '<'}


@dataclass(frozen=True)
class CloudField:
    """One ``sensor_msgs/PointField``: ``name``, ``offset`` (bytes), ``datatype``, ``count``."""

    name: str
    offset: int
    datatype: int
    count: int


@dataclass(frozen=True)
class CloudHeader:
    """The ``std_msgs/Header`` of a cloud: the frame (the stamp is not needed here)."""

    frame_id: str


@dataclass(frozen=True)
class CloudLayout:
    """
    A PointCloud2's fields under the message's names; ``data`` is a memoryview of the bytes.

    Duck-types the message for :func:`trajga_ros.ros.messages.scene.point_cloud_points`.
    """

    header: CloudHeader
    height: int
    width: int
    fields: tuple[CloudField, ...]
    is_bigendian: bool
    point_step: int
    row_step: int
    data: memoryview = field(repr=False)
    is_dense: bool


class _Reader:
    """Read CDR primitives in order from ``buffer``, aligned from the body's start."""

    def __init__(self, buffer: bytes | memoryview) -> None:
        self.buffer = memoryview(buffer)
        order = _ORDERS.get(bytes(self.buffer[:2]))
        if len(self.buffer) < 4 or order is None:
            raise ValueError(f'not a CDR encapsulation header: {bytes(self.buffer[:4])!r}')
        self.order = order
        self.at = 4

    def _take(self, size: int, align: int) -> memoryview:
        self.at += -(self.at - 4) % align
        end = self.at + size
        if end > len(self.buffer):
            raise ValueError(f'the serialised cloud ends at byte {len(self.buffer)}, a field '
                             f'needs bytes {self.at} to {end}')
        chunk, self.at = self.buffer[self.at:end], end
        return chunk

    def uint32(self) -> int:
        return struct.unpack(self.order + 'I', self._take(4, 4))[0]

    def int32(self) -> int:
        return struct.unpack(self.order + 'i', self._take(4, 4))[0]

    def uint8(self) -> int:
        return self._take(1, 1)[0]

    def string(self) -> str:
        length = self.uint32()
        raw = bytes(self._take(length, 1))
        return raw[:-1].decode('utf-8', errors='replace') if length else ''


def read_point_cloud(buffer: bytes | memoryview) -> CloudLayout:
    """
    Read a serialised ``sensor_msgs/PointCloud2`` (see the module docstring).

    :param buffer: the CDR bytes, as a raw subscription receives them.
    :return: the layout and a view of ``data`` (no copy).
    :raises ValueError: for an unknown encapsulation or bytes that end too early.
    """
    reader = _Reader(buffer)
    reader.int32(), reader.uint32()  # stamp
    frame_id = reader.string()
    height, width = reader.uint32(), reader.uint32()
    fields = []
    for _ in range(reader.uint32()):
        name = reader.string()
        offset = reader.uint32()
        datatype = reader.uint8()
        fields.append(CloudField(name, offset, datatype, reader.uint32()))
    is_bigendian = bool(reader.uint8())
    point_step, row_step = reader.uint32(), reader.uint32()
    data = reader._take(reader.uint32(), 1)
    is_dense = bool(reader.uint8())
    return CloudLayout(CloudHeader(frame_id), height, width, tuple(fields), is_bigendian,
                       point_step, row_step, data, is_dense)
