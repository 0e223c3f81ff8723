"""ROS parameter declarations built from the constraints of :class:`SegmentationParams`.

Every algorithm parameter is declared once, with its description (the field's docstring in
``core/params.py``) and its range (``SegmentationParams.constraint``), so ``ros2 param describe``
shows what the library checks. The node-only keys (QoS, scheduling, visualisation) are declared
here with the same constraint objects.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
import inspect
import sys
from typing import Any

from room_segmentation.core import SegmentationParams
from room_segmentation.core.params import Boolean, Interval, Options
from room_segmentation.core.result import OUTLINE_TOLERANCE, QUERY_TOLERANCE

INT64_MIN, INT64_MAX = -2**63, 2**63 - 1


@dataclass(frozen=True)
class NodeParameter:
    """A node-only parameter: default, constraint, description, whether it is read-only."""

    default: Any
    constraint: Interval | Options | Boolean
    description: str
    read_only: bool = False


NODE_PARAMETERS: dict[str, NodeParameter] = {
    'input_qos_reliability': NodeParameter(
        'reliable', Options(('reliable', 'best_effort')),
        'Reliability of the cloud_in subscription.', read_only=True),
    'input_qos_durability': NodeParameter(
        'volatile', Options(('volatile', 'transient_local')),
        'Durability of the cloud_in subscription; transient_local receives a latched map.',
        read_only=True),
    'input_qos_depth': NodeParameter(
        1, Interval(int, 1, 1000), 'History depth of the cloud_in subscription.',
        read_only=True),
    'min_interval_s': NodeParameter(
        5.0, Interval(float, 0.0, 86400.0),
        'Least time between the starts of two segmentations [s]; a cloud arriving sooner waits'
        ' (only the newest waiting cloud is kept).'),
    'publish_markers': NodeParameter(
        True, Boolean(), 'Publish rooms/markers (room ids and outlines for RViz).'),
    'up_axis': NodeParameter(
        'z', Options(('z', 'y')), 'Axis of the input frame that points up.'),
    'map_storey': NodeParameter(
        0, Interval(int, 0, 1000),
        'When the cloud holds several storeys: the storey (0 = lowest) whose maps'
        ' rooms/pf_map, rooms/room_map and rooms/get_room_map carry (the nearest segmented one'
        ' when it is not there); rooms/cloud, rooms/list, rooms/markers and rooms/get_room_id'
        ' cover every storey. Setting it publishes the maps of that storey of the last result.'),
    'query_tolerance': NodeParameter(
        QUERY_TOLERANCE, Interval(float, 0.0, 5.0),
        'A rooms/get_room_id point whose room-map cell is in no room gets the room of the'
        ' nearest room cell within this distance [m]: the room map stops about a voxel short'
        ' of walls and of furniture up to the ceiling; 0 = the cell only.'),
    'stable_room_ids': NodeParameter(
        True, Boolean(),
        'Carry the room ids of the last result over to the next (a growing map segmented'
        " again): a room keeps its id when it overlaps the last result's room of that id on"
        " at least half of the smaller one's floor; new rooms take ids no room had"
        ' (core.room_ids). False: every result numbers its rooms 0, 1, ... afresh.'),
    'outline_tolerance': NodeParameter(
        0.0, OUTLINE_TOLERANCE,
        'Room outlines in rooms/list, rooms/get_room_id and rooms/markers: 0 = the cell edges'
        ' of the room map exactly; above 0 [m], each stretch of boundary between two rooms is'
        ' simplified within this distance, both rooms sharing its edges. Setting it'
        ' republishes rooms/list and rooms/markers of the last result.'),
}
"""Node-only parameters (they are listed in ``core.params.NODE_ONLY_KEYS`` for the YAML loader)."""


def field_descriptions() -> dict[str, str]:
    """The docstring under each field of :class:`SegmentationParams`, by field name."""
    try:
        tree = ast.parse(inspect.getsource(SegmentationParams))
    except (OSError, TypeError, SyntaxError):
        return {}
    body = tree.body[0].body
    out = {}
    for stmt, after in zip(body, body[1:]):
        if (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            out[stmt.target.id] = ' '.join(after.value.value.split())
    return out


def check(constraint: Interval | Options | Boolean, name: str, value: Any) -> str | None:
    """``None`` when ``value`` satisfies ``constraint``, else the one-line reason."""
    if constraint.contains(value):
        return None
    return f'{name} must be {constraint.describe()}, got {value!r}'


def descriptor(name: str, constraint: Interval | Options | Boolean, description: str,
               read_only: bool = False) -> Any:
    """An rcl_interfaces/ParameterDescriptor with the range of ``constraint``.

    ROS ranges are closed, so an open end (e.g. ``voxel_size`` in (0.01, 5]) is declared as its
    closed hull and the exact check is left to the node's set-parameters callback; unbounded ends
    use the largest double / int64.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    text = f'{description} Allowed: {constraint.describe()}.'
    if read_only:
        text += ' Read-only (set it in the params file).'
    desc = ParameterDescriptor(name=name, description=text, read_only=read_only)
    if isinstance(constraint, Interval) and constraint.kind is int:
        low = INT64_MIN if constraint.low is None else int(constraint.low)
        high = INT64_MAX if constraint.high is None else int(constraint.high)
        desc.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
    elif isinstance(constraint, Interval):
        low = -sys.float_info.max if constraint.low is None else float(constraint.low)
        high = sys.float_info.max if constraint.high is None else float(constraint.high)
        desc.floating_point_range = [FloatingPointRange(from_value=low, to_value=high,
                                                        step=0.0)]
    return desc


def declarations() -> list[tuple[str, Any, Any]]:
    """``(name, default, descriptor)`` for every algorithm and node parameter."""
    docs = field_descriptions()
    defaults = SegmentationParams()
    out = []
    for name in SegmentationParams.names():
        constraint = SegmentationParams.constraint(name)
        out.append((name, getattr(defaults, name),
                    descriptor(name, constraint, docs.get(name, name))))
    for name, spec in NODE_PARAMETERS.items():
        out.append((name, spec.default,
                    descriptor(name, spec.constraint, spec.description, spec.read_only)))
    return out
