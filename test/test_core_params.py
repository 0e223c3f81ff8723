"""SegmentationParams: the paper's defaults, validation messages and YAML loading (§3)."""

import math
from pathlib import Path

import pytest

from room_segmentation.core import SegmentationParams
from room_segmentation.core.params import NODE_ONLY_KEYS

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'room_segmentation.yaml'


def test_defaults_are_the_papers_values():
    p = SegmentationParams()
    assert p.voxel_size == 0.18                       # §3.1 "side length of 18cm"
    assert p.w_below == 0.43                          # w1 of Eq. (1)
    assert (p.w_above, p.w_both_z, p.w_dom1, p.w_dom2) == (0.1425,) * 4   # w2..w5
    assert math.isclose(p.w_below + p.w_above + p.w_both_z + p.w_dom1 + p.w_dom2, 1.0)
    assert p.mrf_smoothness == 0.6                    # E(l)
    assert (p.w_vis, p.w_eucl, p.w_pf) == (0.3, 0.6, 0.1)   # Eq. (2)
    assert p.busy_neighbours == 10                    # §3.4
    assert p.anisotropic is True and p.use_visibility is True


def test_to_dict_round_trips_and_lists_every_name():
    p = SegmentationParams(voxel_size=0.2, clustering='persistence')
    d = p.to_dict()
    assert list(d) == SegmentationParams.names()
    assert SegmentationParams.from_mapping(d) == p


@pytest.mark.parametrize('name, value, range_text', [
    ('voxel_size', 0.0, '(0.01, 5]'),
    ('voxel_size', -1.0, '(0.01, 5]'),
    ('voxel_size', 0.01, '(0.01, 5]'),
    ('voxel_size', 5.5, '(0.01, 5]'),
    ('voxel_size', float('nan'), '(0.01, 5]'),
    ('voxel_size', float('inf'), '(0.01, 5]'),
    ('voxel_size', 'big', '(0.01, 5]'),
    ('voxel_size', None, '(0.01, 5]'),
    ('w_below', -0.1, '[0, inf)'),
    ('w_above', -1e-9, '[0, inf)'),
    ('w_dom2', float('nan'), '[0, inf)'),
    ('mrf_smoothness', -0.6, '[0, inf)'),
    ('w_vis', -0.3, '[0, inf)'),
    ('min_points', 2.5, 'an integer in [1, inf)'),
    ('min_points', True, 'an integer in [1, inf)'),
    ('min_points', 0, 'an integer in [1, inf)'),
    ('busy_neighbours', '10', 'an integer in [1, 100]'),
    ('busy_neighbours', 101, 'an integer in [1, 100]'),
    ('saddle_ratio', 1.5, '[0, 1]'),
    ('clustering', 'kmeans', "one of 'paper', 'persistence'"),
    ('clustering', 1, "one of 'paper', 'persistence'"),
    ('anisotropic', 'yes', 'true or false'),
    ('anisotropic', 1, 'true or false'),
])
def test_bad_value_names_parameter_and_range(name, value, range_text):
    with pytest.raises(ValueError) as info:
        SegmentationParams(**{name: value})
    message = str(info.value)
    assert message.startswith(f'{name} must be ')
    assert range_text in message
    assert '\n' not in message


def test_replace_validates_and_rejects_unknown_names():
    p = SegmentationParams()
    assert p.replace(voxel_size=0.25).voxel_size == 0.25
    with pytest.raises(ValueError, match='voxel_size must be'):
        p.replace(voxel_size=-0.25)
    with pytest.raises(ValueError, match=r'unknown parameter\(s\): bogus, voxelsize'):
        p.replace(voxelsize=0.2, bogus=1)


def test_from_mapping_rejects_unknown_key_and_non_mapping():
    with pytest.raises(ValueError, match='unknown parameter.*w_visibility'):
        SegmentationParams.from_mapping({'w_visibility': 0.3})
    with pytest.raises(ValueError, match='mapping'):
        SegmentationParams.from_mapping([('voxel_size', 0.2)])


def test_integral_float_is_coerced_to_int_and_int_to_float():
    p = SegmentationParams(min_points=3.0, voxel_size=1)
    assert p.min_points == 3 and isinstance(p.min_points, int)
    assert p.voxel_size == 1.0 and isinstance(p.voxel_size, float)


def test_all_three_clustering_weights_zero_is_rejected():
    with pytest.raises(ValueError, match='w_vis \\+ w_eucl \\+ w_pf must be > 0'):
        SegmentationParams(w_vis=0.0, w_eucl=0.0, w_pf=0.0)


def test_superpixel_never_smaller_than_a_voxel():
    assert SegmentationParams(voxel_size=1.0, superpixel_size=0.5).superpixel_size == 1.0


def test_every_parameter_has_a_described_constraint():
    for name in SegmentationParams.names():
        text = SegmentationParams.describe(name)
        assert text and isinstance(text, str)
        assert SegmentationParams.constraint(name).contains(getattr(SegmentationParams(), name))


# --- YAML ------------------------------------------------------------------------------------

def test_flat_yaml(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('voxel_size: 0.2\nclustering: persistence\nanisotropic: false\n')
    p = SegmentationParams.from_yaml(path)
    assert p == SegmentationParams(voxel_size=0.2, clustering='persistence', anisotropic=False)


@pytest.mark.parametrize('node', ['room_segmentation', '/**'])
def test_ros_params_file_layout_ignores_node_only_keys(tmp_path, node):
    path = tmp_path / 'p.yaml'
    node_keys = ''.join(f'    {k}: 1\n' for k in ('min_interval_s', 'input_qos_depth'))
    path.write_text(f'"{node}":\n  ros__parameters:\n    w_vis: 0.5\n    busy_neighbours: 7\n'
                    + node_keys + '    use_sim_time: false\n    up_axis: z\n')
    p = SegmentationParams.from_yaml(path)
    assert p == SegmentationParams(w_vis=0.5, busy_neighbours=7)
    assert {'min_interval_s', 'input_qos_depth', 'use_sim_time', 'up_axis'} <= NODE_ONLY_KEYS


def test_empty_yaml_gives_defaults(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('')
    assert SegmentationParams.from_yaml(path) == SegmentationParams()


def test_yaml_with_bad_value_names_parameter(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('node:\n  ros__parameters:\n    voxel_size: -0.18\n')
    with pytest.raises(ValueError, match=r'voxel_size must be a number in \(0.01, 5\]'):
        SegmentationParams.from_yaml(path)


def test_yaml_with_unknown_key(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('voxel_sise: 0.2\n')
    with pytest.raises(ValueError, match='unknown parameter.*voxel_sise'):
        SegmentationParams.from_yaml(path)


def test_yaml_that_is_not_a_mapping(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('- 1\n- 2\n')
    with pytest.raises(ValueError, match='must hold a mapping') as info:
        SegmentationParams.from_yaml(path)
    assert '\n' not in str(info.value)


def test_missing_yaml_file(tmp_path):
    path = tmp_path / 'absent.yaml'
    with pytest.raises(ValueError) as info:
        SegmentationParams.from_yaml(path)
    message = str(info.value)
    assert 'cannot read parameter file' in message and 'absent.yaml' in message
    assert '\n' not in message


def test_invalid_yaml_is_a_value_error_naming_the_file(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('voxel_size: [0.2\nw_vis: : 1\n')
    with pytest.raises(ValueError, match='broken.yaml is not valid YAML'):
        SegmentationParams.from_yaml(path)


def test_invalid_yaml_message_is_one_line(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('voxel_size: [0.2\nw_vis: : 1\n')
    with pytest.raises(ValueError) as info:
        SegmentationParams.from_yaml(path)
    assert '\n' not in str(info.value)


def test_shipped_config_loads_to_exactly_the_defaults():
    if not CONFIG.exists():
        pytest.skip(f'{CONFIG} not written yet')
    assert SegmentationParams.from_yaml(CONFIG).to_dict() == SegmentationParams().to_dict()
