"""`room-segmentation evaluate` and `benchmark` as subprocesses: outputs, numbers, errors."""

import json
from pathlib import Path
import subprocess
import sys

import numpy as np
from PIL import Image
import pytest

from room_segmentation.io import write_labelled_ply

REPO = Path(__file__).resolve().parents[1]


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, '-m', 'room_segmentation.cli', *map(str, args)],
                          capture_output=True, text=True, cwd=cwd or REPO, timeout=600)


def _two_room_cloud():
    rng = np.random.default_rng(0)
    xy = rng.random((30000, 2)) * [4.0, 2.0]
    pts = np.column_stack([xy, rng.random(len(xy)) * 2.5])
    gt = (xy[:, 0] >= 2.0).astype(np.int32)
    return pts, gt


def test_evaluate_labelled_ply_against_per_point_ground_truth(tmp_path):
    pts, gt = _two_room_cloud()
    merged = np.zeros_like(gt)
    write_labelled_ply(tmp_path / 'pred.ply', pts, merged)
    np.save(tmp_path / 'gt.npy', gt)
    r = _cli('evaluate', tmp_path / 'pred.ply', tmp_path / 'gt.npy', '--json',
             tmp_path / 'm.json')
    assert r.returncode == 0, r.stderr
    assert 'room errors: 2' in r.stdout and 'precision micro %: 50.00' in r.stdout
    m = json.loads((tmp_path / 'm.json').read_text())
    assert m['n_gt_rooms'] == 2 and m['n_pred_rooms'] == 1
    assert m['recall_micro'] == pytest.approx(100.0) and m['ari'] == pytest.approx(0.0)


def test_evaluate_reports_what_a_perfect_merge_would_reach(tmp_path):
    pts, gt = _two_room_cloud()
    split = np.where(pts[:, 0] >= 3.0, 2, gt)            # the second room in two pieces
    write_labelled_ply(tmp_path / 'pred.ply', pts, split)
    np.save(tmp_path / 'gt.npy', gt)
    r = _cli('evaluate', tmp_path / 'pred.ply', tmp_path / 'gt.npy', '--json',
             tmp_path / 'm.json')
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / 'm.json').read_text())
    assert m['recall_micro'] < 90 and m['n_pred_rooms'] == 3
    assert m['ceilings']['merge_recall'] == pytest.approx(100.0)
    assert m['ceilings']['merge_iou'] == pytest.approx(100.0)
    assert 'recall / IoU % if merged by the ground truth: 100.00 / 100.00' in r.stdout


def test_evaluate_labels_npy_with_points_against_a_gt_image(tmp_path):
    pts, gt = _two_room_cloud()
    np.save(tmp_path / 'labels.npy', gt)
    np.save(tmp_path / 'points.npy', pts)
    img = np.zeros((40, 80), np.uint8)                  # rows = y from the top, 0.05 m pixels
    img[:, :39] = 255
    img[:, 41:] = 255
    Image.fromarray(img).save(tmp_path / 'gt.png')
    r = _cli('evaluate', tmp_path / 'labels.npy', tmp_path / 'gt.png', '--points',
             tmp_path / 'points.npy', '--gt-format', 'ipa')
    assert r.returncode == 0, r.stderr
    assert 'room errors: 0' in r.stdout and 'IoU mean gt %: 100.00' in r.stdout


@pytest.mark.parametrize('case', ['missing', 'no_points', 'length', 'bad_gt'])
def test_evaluate_errors_are_one_line(tmp_path, case):
    pts, gt = _two_room_cloud()
    np.save(tmp_path / 'labels.npy', gt)
    np.save(tmp_path / 'points.npy', pts)
    np.save(tmp_path / 'gt.npy', gt)
    args = {
        'missing': ['evaluate', tmp_path / 'nope.ply', tmp_path / 'gt.npy'],
        'no_points': ['evaluate', tmp_path / 'labels.npy', tmp_path / 'gt.npy'],
        'length': ['evaluate', tmp_path / 'labels.npy', tmp_path / 'gt.npy', '--points',
                   tmp_path / 'short.npy'],
        'bad_gt': ['evaluate', tmp_path / 'labels.npy', tmp_path / 'gt.txt', '--points',
                   tmp_path / 'points.npy'],
    }[case]
    np.save(tmp_path / 'short.npy', pts[:10])
    (tmp_path / 'gt.txt').write_text('0 1\n')
    r = _cli(*args, '--json', tmp_path / 'out.json')
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('room-segmentation: error:')
    assert 'Traceback' not in r.stderr
    assert not (tmp_path / 'out.json').exists()


def test_benchmark_bad_arguments(tmp_path):
    r = _cli('benchmark', 'synthetic', '--maps', 'nothing_like_this', '--output', tmp_path)
    assert r.returncode == 1 and 'no case matches' in r.stderr
    r = _cli('benchmark', 'synthetic', '--param', 'voxel_size=-3', '--output', tmp_path)
    assert r.returncode == 1 and 'voxel_size' in r.stderr
    r = _cli('benchmark', 'galaxy')
    assert r.returncode == 2
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_benchmark_writes_tables_and_pictures(tmp_path):
    r = _cli('benchmark', 'synthetic', '--maps', 'synthetic_04,synthetic_01', '--points',
             '120000', '--jobs', '2', '--output', tmp_path / 'bench', '--pictures',
             tmp_path / 'img', '--shift', '0.06,0,0', '--scan-seed', '2', '-q')
    assert r.returncode == 0, r.stderr
    text = (tmp_path / 'bench' / 'synthetic.md').read_text()
    assert '| synthetic_04' in text or '[synthetic_04]' in text
    assert 'room_error_rate_pooled' in text
    data = json.loads((tmp_path / 'bench' / 'synthetic.json').read_text())
    assert [r['name'] for r in data['results']] == ['synthetic_01', 'synthetic_04']
    # the command that reproduces the run, shift and scan draw included
    assert '--shift 0.06,0,0' in data['command'] and data['shift'] == [0.06, 0.0, 0.0]
    assert '--scan-seed 2' in data['command'] and data['scan_seed'] == 2
    assert data['command'] in text
    result = data['results'][1]
    assert result['metrics']['n_gt_rooms'] == 4 and result['n_points'] > 100_000
    # the ceilings: perfect merging can only add recall, filling the floor only more
    d, m = result['diagnosis'], result['metrics']
    assert m['recall_micro'] <= d['merge_recall'] <= d['fill_recall'] <= 100.0
    assert '| **mean** |' in text and data['summary']['fill_iou'] >= data['summary']['merge_iou']
    # the 2D room map scored on its own, and the room areas it reports
    assert 0.0 < d['map_recall'] <= 100.0 and 0 <= d['map_errors'] <= m['n_gt_rooms']
    assert 0.8 < d['area_ratio'] < 1.2 and d['area_error_pct'] < 20.0
    assert 'room map errors, R / IoU' in text and d['query_recall'] >= d['map_recall']
    assert result['seconds'] > 0 and result['peak_rss_bytes'] > 0
    png = tmp_path / 'img' / 'synthetic' / 'synthetic_04.png'
    with Image.open(png) as im:
        assert im.size[0] >= 1000 and len(np.unique(np.asarray(im.convert('L')))) > 10


@pytest.mark.parametrize('value', ['-1', '1.5', 'two'])
def test_benchmark_scan_seed_must_be_a_whole_number(tmp_path, value):
    r = _cli('benchmark', 'synthetic', '--scan-seed', value, '--output', tmp_path)
    assert r.returncode == 2 and 'expected a whole number >= 0' in r.stderr
    assert 'Traceback' not in r.stderr and not list(tmp_path.iterdir())


@pytest.mark.parametrize('value', ['0', '-5', 'dense', 'nan'])
def test_benchmark_map_density_must_be_positive(tmp_path, value):
    r = _cli('benchmark', 'rose2', '--map-density', value, '--output', tmp_path)
    assert r.returncode == 2 and 'expected a number of points per m2 > 0' in r.stderr
    assert 'Traceback' not in r.stderr and not list(tmp_path.iterdir())


def test_benchmark_map_density_is_for_the_map_suites(tmp_path):
    r = _cli('benchmark', 'synthetic', '--map-density', '2400', '--output', tmp_path)
    assert r.returncode == 1 and '--map-density sets the scans of the ipa and rose2' in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not list(tmp_path.iterdir())


def test_scan_seed_draws_another_scan_of_the_same_building():
    from room_segmentation.evaluation.suites import build_suite

    def load(seed):
        cases = build_suite('synthetic', n_points=40_000, scan_seed=seed)
        return [c for c in cases if c.name == 'synthetic_01'][0].load()

    first, again, other = load(0), load(0), load(1)
    np.testing.assert_array_equal(first.points, again.points)      # reproducible
    # the same building and ground truth, another draw of the scan
    np.testing.assert_array_equal(first.gt_raster, other.gt_raster)
    assert np.array_equal(first.origin, other.origin)
    assert len(other.points) == pytest.approx(len(first.points), rel=0.01)
    assert not np.allclose(first.points[:1000], other.points[:1000])
    with pytest.raises(ValueError, match='scan_seed must be >= 0'):
        build_suite('synthetic', scan_seed=-2)


def test_benchmark_shift_must_be_three_numbers(tmp_path):
    r = _cli('benchmark', 'synthetic', '--shift', '0.1,0.2', '--output', tmp_path)
    assert r.returncode == 2 and 'expected three numbers DX,DY,DZ' in r.stderr
    assert 'Traceback' not in r.stderr and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_whole_voxel_shift_changes_nothing_and_sub_voxel_shift_is_scored():
    from room_segmentation.core import SegmentationParams
    from room_segmentation.evaluation.benchmark import run_case
    from room_segmentation.evaluation.suites import build_suite

    case = [c for c in build_suite('synthetic', n_points=120_000) if c.name == 'synthetic_04'][0]
    params = SegmentationParams(voxel_size=0.25)
    base = run_case(case, params).to_dict()['metrics']
    whole = run_case(case, params, shift=(2.0, -1.5, 0.75)).to_dict()['metrics']
    # the grid is anchored at multiples of the voxel size: a whole-voxel shift is invisible
    for key in ('room_errors', 'n_pred_rooms', 'n_gt_rooms'):
        assert whole[key] == base[key]
    for key in ('precision_micro', 'recall_micro', 'iou_mean_gt'):
        assert whole[key] == pytest.approx(base[key], abs=0.2)
    half = run_case(case, params, shift=(0.125, 0.0625, 0.0)).to_dict()['metrics']
    assert half['n_gt_rooms'] == base['n_gt_rooms'] and half['iou_mean_gt'] > 70


def test_quality_bars_compare_the_unrounded_mean():
    from room_segmentation.evaluation.benchmark import check_bars, summarize

    def result(iou):
        metrics = {key: 90.0 for key in ('precision_micro', 'precision_macro', 'recall_micro',
                                         'recall_macro', 'room_error_rate')}
        metrics.update(iou_mean_gt=iou, ari=None, n_gt_rooms=10, n_pred_rooms=10,
                       room_errors=1)
        return {'metrics': metrics, 'seconds': 1.0, 'peak_rss_bytes': 2 ** 20}

    # per-map IoU whose mean is 77.995: shown as 78.0 to one decimal, still under the bar
    summary = summarize([result(77.99), result(78.0)])
    assert summary['iou_mean_gt'] == pytest.approx(77.995)
    verdict = {key: ok for key, _, _, _, ok in check_bars('rose2', summary)}
    assert verdict == {'precision_micro': True, 'recall_micro': False, 'iou_mean_gt': False}
    summary = summarize([result(78.0), result(78.0)])
    assert {key: ok for key, _, _, _, ok in check_bars('rose2', summary)}['iou_mean_gt']


def test_ipa_trashbin_suite_scans_every_map_as_the_ipa_suite_does():
    from room_segmentation.evaluation.suites import IPA_MAPS, IPA_VARIANTS_LEFT_OUT, build_suite

    ipa = {c.name: c for c in build_suite('ipa', data='/nonexistent')}
    bins = {c.name: c for c in build_suite('ipa_trashbins', data='/nonexistent')}
    assert len(ipa) == 2 * len(IPA_MAPS) and len(bins) == 2 * len(IPA_MAPS) - 2
    assert not set(bins) & set(IPA_VARIANTS_LEFT_OUT)
    for name, case in bins.items():
        base = name.replace('_trashbins', '')
        assert case.suite == 'ipa_trashbins' and 'trashbins' in case.tags
        assert case.load.map_path.name == f'{name}.png'
        # the same ground truth and scan draw as the map without bins
        assert case.load.gt_path == ipa[base].load.gt_path
        assert case.load.seed == ipa[base].load.seed
        assert ('furnished' in case.tags) == ('furnished' in ipa[base].tags)
