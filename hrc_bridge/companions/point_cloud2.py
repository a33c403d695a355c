"""``sensor_msgs.point_cloud2``: read and build ``sensor_msgs/PointCloud2`` messages.

The functions of ROS 1's ``sensor_msgs`` Python package, with its contracts:

- ``read_points(cloud, field_names=None, skip_nans=False, uvs=[])`` yields one tuple per point
  (the values of ``field_names``, default every field, in field order; a field with ``count`` > 1
  gives ``count`` values), row by row, or only the points at the ``(u, v)`` columns/rows of
  ``uvs``; ``skip_nans`` drops points with a NaN value;
- ``read_points_list`` returns them as ``Point`` namedtuples named by the fields;
- ``create_cloud(header, fields, points)`` packs an iterable of point tuples into an unordered
  cloud (``height`` 1, little-endian, ``is_dense`` False); ``create_cloud_xyz32`` the same for
  ``x``, ``y``, ``z`` as float32.

Gaps between the fields' offsets (and the end of ``point_step``) are padding bytes.
Errors: a field of an unknown datatype is reported on stderr and skipped, as the original does.
"""

from __future__ import annotations

import math
import struct
import sys
from collections import namedtuple
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

from hrc_bridge.msg import get_message_class

__all__ = ["create_cloud", "create_cloud_xyz32", "read_points", "read_points_list"]

PointCloud2 = get_message_class("sensor_msgs/PointCloud2")
PointField = get_message_class("sensor_msgs/PointField")

#: PointField datatype -> (struct code, size in bytes)
_DATATYPES = {
    PointField.INT8: ("b", 1), PointField.UINT8: ("B", 1),
    PointField.INT16: ("h", 2), PointField.UINT16: ("H", 2),
    PointField.INT32: ("i", 4), PointField.UINT32: ("I", 4),
    PointField.FLOAT32: ("f", 4), PointField.FLOAT64: ("d", 8),
}


def _get_struct_fmt(is_bigendian: bool, fields: Sequence[Any],
                    field_names: Sequence[str] | None = None) -> str:
    """The ``struct`` format of one point's selected fields (padding ``x`` for the rest)."""
    fmt = ">" if is_bigendian else "<"
    offset = 0
    for field in sorted(fields, key=lambda f: f.offset):
        if field_names is not None and field.name not in field_names:
            continue
        if offset < field.offset:
            fmt += "x" * (field.offset - offset)
            offset = field.offset
        if field.datatype not in _DATATYPES:
            print(f"Skipping unknown PointField datatype [{field.datatype}]", file=sys.stderr)
            continue
        code, size = _DATATYPES[field.datatype]
        fmt += field.count * code
        offset += field.count * size
    return fmt


def read_points(cloud: Any, field_names: Sequence[str] | None = None, skip_nans: bool = False,
                uvs: Sequence[tuple[int, int]] = ()) -> Iterator[tuple]:
    """The points of ``cloud`` as tuples (see the module docstring)."""
    if cloud._type != "sensor_msgs/PointCloud2":
        raise AssertionError("cloud is not a sensor_msgs.msg.PointCloud2")
    unpack = struct.Struct(_get_struct_fmt(cloud.is_bigendian, cloud.fields, field_names)).unpack_from
    data = bytes(cloud.data)
    point_step, row_step = cloud.point_step, cloud.row_step
    if uvs:
        offsets: Iterable[int] = (row_step * v + point_step * u for u, v in uvs)
    else:
        offsets = (row_step * v + point_step * u for v in range(cloud.height) for u in range(cloud.width))
    for offset in offsets:
        p = unpack(data, offset)
        if skip_nans and any(isinstance(x, float) and math.isnan(x) for x in p):
            continue
        yield p


def read_points_list(cloud: Any, field_names: Sequence[str] | None = None, skip_nans: bool = False,
                     uvs: Sequence[tuple[int, int]] = ()) -> list[Any]:
    """The points of ``cloud`` as a list of ``Point`` namedtuples named by the (selected) fields."""
    names = field_names if field_names is not None else [f.name for f in cloud.fields]
    point = namedtuple("Point", names)  # type: ignore[misc]  # field names known at run time only
    return [point._make(p) for p in read_points(cloud, field_names, skip_nans, uvs)]


def create_cloud(header: Any, fields: Sequence[Any], points: Iterable[Sequence[Any]]) -> Any:
    """An unordered ``PointCloud2`` of ``points`` laid out as ``fields`` (one row, little-endian)."""
    packer = struct.Struct(_get_struct_fmt(False, fields))
    points = list(points)
    buff = bytearray(packer.size * len(points))
    for i, p in enumerate(points):
        packer.pack_into(buff, i * packer.size, *p)
    return PointCloud2(header=header, height=1, width=len(points), is_dense=False, is_bigendian=False,
                       fields=list(fields), point_step=packer.size, row_step=packer.size * len(points),
                       data=bytes(buff))


def create_cloud_xyz32(header: Any, points: Iterable[Sequence[float]]) -> Any:
    """``create_cloud`` with float32 fields ``x``, ``y``, ``z`` at offsets 0, 4, 8."""
    fields = [PointField("x", 0, PointField.FLOAT32, 1), PointField("y", 4, PointField.FLOAT32, 1),
              PointField("z", 8, PointField.FLOAT32, 1)]
    return create_cloud(header, fields, points)
