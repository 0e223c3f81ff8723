"""Point-cloud files in and out: PLY, PCD, XYZ/TXT/CSV/PTS, NPY, LAS/LAZ and E57 (in only).

:func:`read_points` picks the reader by extension and raises :class:`PointCloudFormatError`
with a one-line message; the writers write atomically (temporary file, then ``os.replace``).
"""

from .atomic import atomic_path
from .errors import PointCloudFormatError
from .ply import write_labelled_ply, write_ply
from .readers import SUPPORTED_EXTENSIONS, read_points
from .writers import write_labels_npy

__all__ = [
    'PointCloudFormatError', 'SUPPORTED_EXTENSIONS', 'atomic_path', 'read_points',
    'write_labelled_ply', 'write_labels_npy', 'write_ply',
]
