"""``python -m room_segmentation.demo``: files written, summary consistent with ground truth."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from sklearn.metrics import adjusted_rand_score

from room_segmentation import demo
from room_segmentation.io import read_points
from room_segmentation.simulation import make_demo_building

N_POINTS = 100_000


@pytest.mark.slow
def test_demo_writes_everything_and_scores_against_ground_truth(tmp_path, capsys):
    folder = tmp_path / 'demo'
    assert demo.main(['--output', str(folder), '--points', str(N_POINTS), '--quiet']) == 0
    out = capsys.readouterr().out
    assert sorted(p.name for p in folder.iterdir()) == [
        'demo_building.ply', 'labels.npy', 'pf_map.png', 'report.json', 'room_map.png',
        'rooms.geojson', 'rooms.ply']
    match = re.fullmatch(r'demo: (\d+) rooms found, (\d+) true; adjusted Rand index '
                         r'(-?\d\.\d{3}); (\d+\.\d) s; files in (.+)/\n', out)
    assert match, out
    points, gt = make_demo_building(seed=0, n_points=N_POINTS)
    np.testing.assert_array_equal(read_points(folder / 'demo_building.ply'),
                                  points.astype(np.float32).astype(np.float64))
    labels = np.load(folder / 'labels.npy')
    assert labels.shape == gt.shape
    report = json.loads((folder / 'report.json').read_text())
    assert int(match[1]) == report['n_rooms']
    outlines = json.loads((folder / 'rooms.geojson').read_text())
    assert [f['id'] for f in outlines['features']] == [r['id'] for r in report['rooms']]
    assert int(match[2]) == len(np.unique(gt[gt >= 0]))
    keep = gt >= 0
    assert float(match[3]) == pytest.approx(adjusted_rand_score(gt[keep], labels[keep]),
                                            abs=5e-4)
    assert match[5] == str(folder)
    # quality floor on the demo building (7 rooms vs 6 true, ARI 0.94 when written)
    assert float(match[3]) > 0.8 and abs(int(match[1]) - int(match[2])) <= 2


def test_demo_bad_output_folder_is_one_line(tmp_path):
    (tmp_path / 'file').write_text('not a folder')
    result = subprocess.run([sys.executable, '-m', 'room_segmentation.demo', '--output',
                             str(tmp_path / 'file' / 'demo')], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 1
    assert result.stderr.splitlines() == [
        f'room-segmentation: error: cannot create {tmp_path / "file" / "demo"}: Not a directory']
