"""The launch file: launch is not installable from wheels, so compile and cross-check it."""

from __future__ import annotations

import ast
from pathlib import Path
import py_compile

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch' / 'room_segmentation.launch.py'


def _calls(tree: ast.AST, name: str) -> list[ast.Call]:
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, 'id', getattr(n.func, 'attr', None)) == name]


def _keywords(call: ast.Call) -> dict:
    return {k.arg: k.value for k in call.keywords}


def test_launch_file_compiles_and_matches_the_package(tmp_path):
    py_compile.compile(str(LAUNCH), cfile=str(tmp_path / 'launch.pyc'), doraise=True)
    tree = ast.parse(LAUNCH.read_text())
    functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert functions == ['generate_launch_description']
    (node,) = _calls(tree, 'Node')
    kw = _keywords(node)
    assert ast.literal_eval(kw['package']) == 'room_segmentation'
    executable = ast.literal_eval(kw['executable'])
    assert f"'{executable} = room_segmentation.ros.node:main'" in (ROOT / 'setup.py').read_text()
    from room_segmentation.ros.node import NODE_NAME

    assert ast.literal_eval(kw['name']) == NODE_NAME
    (remap,) = kw['remappings'].elts
    assert ast.literal_eval(remap.elts[0]) == 'cloud_in'
    # the default params file is the shipped config, keyed by the node's name
    share = _calls(tree, 'join')[0]
    parts = [ast.literal_eval(a) for a in share.args[1:]]
    config = ROOT.joinpath(*parts)
    assert config.is_file()
    assert config.read_text().splitlines().count(f'{NODE_NAME}:') == 1
    arguments = {ast.literal_eval(c.args[0]) for c in _calls(tree, 'DeclareLaunchArgument')}
    used = {ast.literal_eval(c.args[0]) for c in _calls(tree, 'LaunchConfiguration')}
    assert arguments == used == {'params_file', 'cloud_topic'}
