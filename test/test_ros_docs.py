"""docs/ros.md documents every topic, service and node parameter the node really has."""

from __future__ import annotations

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
NAMES = ['cloud_in', 'rooms/cloud', 'rooms/pf_map', 'rooms/room_map', 'rooms/markers',
         'rooms/list', 'rooms/get_room_id', 'rooms/get_room_map']


def test_topics_and_services_are_documented_and_real():
    doc = (ROOT / 'docs' / 'ros.md').read_text()
    source = (ROOT / 'room_segmentation' / 'ros' / 'node.py').read_text()
    in_source = set(re.findall(r"'((?:rooms/)?[a-z_]+)'", source))
    for name in NAMES:
        assert f'`{name}`' in doc, name
        assert name in in_source, name
    assert {n for n in in_source if n.startswith('rooms/')} == {
        n for n in NAMES if n.startswith('rooms/')}


def test_node_parameters_are_documented_with_their_defaults():
    from room_segmentation.ros.parameters import NODE_PARAMETERS

    doc = (ROOT / 'docs' / 'ros.md').read_text()
    for name, spec in NODE_PARAMETERS.items():
        (row,) = [line for line in doc.splitlines() if line.startswith(f'| `{name}` |')]
        default = str(spec.default).lower() if isinstance(spec.default, bool) else spec.default
        assert f'`{default}`' in row, name
