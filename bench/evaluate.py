#!/usr/bin/env python3
"""Run a benchmark suite from the repository: the same as ``room-segmentation benchmark``.

Examples
--------
    .venv/bin/python bench/evaluate.py rose2
    .venv/bin/python bench/evaluate.py synthetic --maps synthetic_00,synthetic_08 --jobs 2
    .venv/bin/python bench/evaluate.py ipa --param anisotropic=false --tag isotropic
"""

from __future__ import annotations

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from room_segmentation.cli import main  # noqa: E402

if __name__ == '__main__':
    sys.exit(main(['benchmark', *sys.argv[1:]]))
