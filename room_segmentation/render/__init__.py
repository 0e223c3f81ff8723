"""PF-map and room-map pictures, and the room colour palette shared with the ROS node.

``room_colours`` is light (numpy only); the picture functions import matplotlib on first use.
"""

from .palette import UNLABELLED_GREY, room_colours

__all__ = ['MapPicture', 'UNLABELLED_GREY', 'render_pf_map', 'render_room_map', 'room_colours',
           'room_label_cells']

_LAZY = {'MapPicture', 'render_pf_map', 'render_room_map', 'room_label_cells'}


def __getattr__(name):
    if name in _LAZY:
        from . import maps

        return getattr(maps, name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
