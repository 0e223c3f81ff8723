"""``room-segmentation`` on bad input: one stderr line, non-zero exit, no traceback, no files."""

import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from room_segmentation import __version__, cli
from room_segmentation.io import write_ply

PREFIX = 'room-segmentation: error: '


def _run(args, cwd):
    return subprocess.run([sys.executable, '-m', 'room_segmentation.cli', *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def _assert_one_error(result, code, fragment, quiet=True):
    """Exit ``code``, no traceback, no stdout and one error line containing ``fragment``.

    With ``quiet`` the error line must be all of stderr; otherwise progress lines
    (``[room-segmentation] ...``) may precede it.
    """
    lines = result.stderr.splitlines()
    assert result.returncode == code, result.stderr
    if not quiet:
        lines = [line for line in lines if not line.startswith('[room-segmentation] ')]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(PREFIX) and fragment in lines[0], lines[0]
    assert 'Traceback' not in result.stderr and result.stdout == ''


@pytest.fixture
def folder(tmp_path):
    """A work folder with a valid small cloud ``ok.ply`` (1000 points in a box)."""
    rng = np.random.default_rng(11)
    write_ply(tmp_path / 'ok.ply', rng.uniform(0, 4, size=(1000, 3)))
    return tmp_path


ALL_OUTPUTS = ['-o', 'out/r.ply', '--labels', 'out/l.npy', '--pf-map', 'out/pf.png',
               '--room-map', 'out/rooms.png', '--report', 'out/report.json']


def _check_no_outputs(folder: Path, inputs: set[str]):
    assert set(os.listdir(folder)) == inputs | {'out'}
    assert os.listdir(folder / 'out') == []


def _prepare(folder: Path, name: str, content) -> Path:
    path = folder / name
    if isinstance(content, np.ndarray):
        np.save(path, content)
    else:
        path.write_bytes(content)
    (folder / 'out').mkdir()
    return path


@pytest.mark.parametrize('name,content,fragment', [
    ('missing.ply', None, 'no such file'),
    ('cloud.obj', b'v 1 2 3\n', 'unknown point-cloud extension .obj'),
    ('empty.ply', b'ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n'
                  b'property float y\nproperty float z\nend_header\n', 'contains no points'),
    ('broken.ply', b'ply\nformat binary_little_endian 1.0\nelement vertex 99\n'
                   b'property float x\nproperty float y\nproperty float z\nend_header\n1234',
     'truncated'),
    ('scan.e57', b'not an e57 file', 'not an E57 file'),
    ('cut.e57', b'ASTM-E57' + bytes(1000), 'unreadable E57 file'),
    ('two.npy', np.zeros((50, 2)), 'got (50, 2)'),
    ('few.npy', np.random.default_rng(0).uniform(0, 3, (10, 3)), 'min_points'),
    ('nan.npy', np.full((500, 3), np.nan), 'no finite points'),
    ('flat.npy', np.column_stack([np.random.default_rng(1).uniform(0, 5, (3000, 2)),
                                  np.zeros(3000)]), 'flat'),
])
def test_bad_input_exit_1(folder, name, content, fragment):
    inputs = {'ok.ply'}
    if content is not None:
        _prepare(folder, name, content)
        inputs.add(name)
    else:
        (folder / 'out').mkdir()
    for quiet in (True, False):
        result = _run(['segment', name, *ALL_OUTPUTS] + (['--quiet'] if quiet else []), folder)
        _assert_one_error(result, 1, fragment, quiet=quiet)
        _check_no_outputs(folder, inputs)


@pytest.mark.parametrize('extra,config,fragment', [
    (['--voxel-size', '-1'], None, 'voxel_size must be a number in (0.01, 5]'),
    (['--voxel-size', 'abc'], None, "invalid float value: 'abc'"),
    (['--up', 'x'], None, "invalid choice: 'x'"),
    (['--storey', '-2'], None, 'storey must be an integer in [-1, 1000]'),
    (['--storey', 'one'], None, "invalid int value: 'one'"),
    (['--config', 'p.yaml'], 'voxel_size: [0.2,\n', 'is not valid YAML'),
    (['--config', 'p.yaml'], 'no_such_param: 3\n', 'unknown parameter(s): no_such_param'),
    (['--config', 'p.yaml'], 'room_segmentation:\n  ros__parameters:\n    w_pf: -2\n',
     'w_pf must be'),
    (['--config', 'missing.yaml'], None, 'cannot read parameter file'),
    (['--output', 'out/r.txt'], None, '--output out/r.txt: expected a .ply file'),
    (['--labels', 'out/r.ply'], None, '--labels out/r.ply: expected a .npy file'),
    (['--outlines', 'out/r.json'], None, '--outlines out/r.json: expected a .geojson file'),
    (['--outline-tolerance', '-0.1'], None,
     '--outline-tolerance must be a number in [0, 5], got -0.1'),
    (['--outline-tolerance', 'nan'], None, '--outline-tolerance must be a number in [0, 5]'),
    (['--room-map', 'out/pf.png'], None, 'same file as --pf-map'),
    (['--bogus'], None, 'unrecognized arguments: --bogus'),
])
def test_usage_errors_exit_2(folder, extra, config, fragment):
    (folder / 'out').mkdir()
    inputs = {'ok.ply'}
    if config is not None:
        (folder / 'p.yaml').write_text(config)
        inputs.add('p.yaml')
    args = ['segment', 'ok.ply', '--pf-map', 'out/pf.png', *extra]
    _assert_one_error(_run(args, folder), 2, fragment)
    _check_no_outputs(folder, inputs)


def test_output_folder_missing_exit_1(folder):
    (folder / 'out').mkdir()
    result = _run(['segment', 'ok.ply', '--labels', 'out/l.npy', '--report', 'nowhere/r.json'],
                  folder)
    _assert_one_error(result, 1, 'cannot write nowhere/r.json: folder nowhere does not exist')
    _check_no_outputs(folder, {'ok.ply'})


@pytest.mark.skipif(os.geteuid() == 0, reason='root ignores folder permissions')
def test_read_only_output_folder_exit_1(folder):
    (folder / 'out').mkdir()
    (folder / 'ro').mkdir(mode=0o555)
    result = _run(['segment', 'ok.ply', '--labels', 'out/l.npy', '-o', 'ro/r.ply'], folder)
    _assert_one_error(result, 1, 'is not writable')
    assert os.listdir(folder / 'out') == [] and os.listdir(folder / 'ro') == []


def test_output_is_input_exit_2(folder):
    _assert_one_error(_run(['segment', 'ok.ply', '-o', 'ok.ply'], folder), 2,
                      'same file as the input')


@pytest.mark.parametrize('args,fragment', [
    ([], 'a command is required'),
    (['explode'], "invalid choice: 'explode'"),
    (['segment'], 'the following arguments are required: INPUT'),
])
def test_command_line_usage_errors(tmp_path, args, fragment):
    _assert_one_error(_run(args, tmp_path), 2, fragment)


def test_version_and_help(tmp_path):
    result = _run(['--version'], tmp_path)
    assert result.returncode == 0 and result.stdout.strip() == f'room-segmentation {__version__}'
    result = _run(['segment', '--help'], tmp_path)
    assert result.returncode == 0
    for option in ('--output', '--labels', '--pf-map', '--room-map', '--report', '--config',
                   '--up', '--voxel-size', '--storey', '--quiet'):
        assert option in result.stdout
    result = _run(['--help'], tmp_path)
    for command in ('segment', 'bag', 'replay', 'evaluate', 'benchmark'):
        assert command in result.stdout


def test_segment_never_imports_the_lazy_subcommand_modules(tmp_path):
    code = ('import sys; from room_segmentation import cli; '
            "code = cli.main(['segment', 'missing.ply']); "
            "print(code, sorted(m for m in sys.modules if m.startswith(("
            "'room_segmentation.ros', 'room_segmentation.evaluation', 'rclpy'))))")
    result = subprocess.run([sys.executable, '-c', code], cwd=tmp_path, capture_output=True,
                            text=True, timeout=120)
    assert result.stdout.split()[0] == '1'
    assert result.stdout.strip().endswith('[]'), result.stdout


def test_unavailable_lazy_subcommand_is_one_line(monkeypatch, capsys):
    monkeypatch.setitem(cli.LAZY_COMMANDS, 'ghost',
                        ('room_segmentation.no_such_module', 'configure', 'run', 'a ghost'))
    assert cli.main(['ghost', '--any', 'thing']) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1
    assert err[0].startswith(PREFIX + "the 'ghost' subcommand is not available: "
                                      'ModuleNotFoundError')


def test_lazy_subcommand_is_configured_and_run(monkeypatch, capsys, tmp_path):
    module = tmp_path / 'fake_commands.py'
    module.write_text('def configure(parser):\n    parser.add_argument("--n", type=int)\n'
                      'def run(args):\n    print("ran", args.n)\n    return 3\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(cli.LAZY_COMMANDS, 'fake', ('fake_commands', 'configure', 'run', 'x'))
    assert cli.main(['fake', '--n', '7']) == 3
    assert capsys.readouterr().out == 'ran 7\n'
    assert cli.main(['fake', '--n', 'seven']) == 2


def test_write_outputs_is_all_or_nothing(tmp_path):
    (tmp_path / 'b.npy').write_bytes(b'previous')
    outputs = {'labels': tmp_path / 'a.npy', 'report': tmp_path / 'b.npy',
               'pf_map': tmp_path / 'c.png'}

    def fail(path):
        raise OSError(28, 'No space left on device')

    writers = {'labels': lambda p: p.write_bytes(b'1'), 'report': lambda p: p.write_bytes(b'2'),
               'pf_map': fail}
    with pytest.raises(cli.CliError, match=r'cannot write .*c\.png: No space left on device'):
        cli.write_outputs(outputs, writers)
    assert os.listdir(tmp_path) == ['b.npy'] and (tmp_path / 'b.npy').read_bytes() == b'previous'
    writers['pf_map'] = lambda p: p.write_bytes(b'3')
    assert cli.write_outputs(outputs, writers) == list(outputs.values())
    assert sorted(os.listdir(tmp_path)) == ['a.npy', 'b.npy', 'c.png']
    assert (tmp_path / 'b.npy').read_bytes() == b'2'
