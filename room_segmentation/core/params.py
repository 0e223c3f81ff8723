"""One parameters object for the whole pipeline, with its constraints declared in one place.

Every constant of Bobkov et al. (ICME 2017) is a field here with the paper's default.  The
constraints live in ``_PARAMETER_CONSTRAINTS`` (in the spirit of scikit-learn's
``_parameter_constraints``), so a bad value names itself::

    >>> SegmentationParams(voxel_size=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: voxel_size must be in (0.01, 5.0], got -1.0
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
import math
import numbers
from pathlib import Path
from typing import Any, Mapping

import numpy as np


@dataclass(frozen=True)
class Interval:
    """A closed/open numeric range used as a parameter constraint."""

    kind: type
    low: float | None
    high: float | None
    closed_low: bool = True
    closed_high: bool = True

    def contains(self, value: Any) -> bool:
        if isinstance(value, (bool, np.bool_)):
            return False
        if not isinstance(value, numbers.Real) or not math.isfinite(value):
            return False
        if self.kind is int and not float(value).is_integer():
            return False
        if self.low is not None:
            if value < self.low or (value == self.low and not self.closed_low):
                return False
        if self.high is not None:
            if value > self.high or (value == self.high and not self.closed_high):
                return False
        return True

    def describe(self) -> str:
        lo = '-inf' if self.low is None else f'{self.low:g}'
        hi = 'inf' if self.high is None else f'{self.high:g}'
        left = '[' if self.closed_low and self.low is not None else '('
        right = ']' if self.closed_high and self.high is not None else ')'
        prefix = 'an integer' if self.kind is int else 'a number'
        return f'{prefix} in {left}{lo}, {hi}{right}'


@dataclass(frozen=True)
class Options:
    """A parameter constrained to a fixed set of values."""

    values: tuple

    def contains(self, value: Any) -> bool:
        return value in self.values

    def describe(self) -> str:
        return 'one of ' + ', '.join(repr(v) for v in self.values)


@dataclass(frozen=True)
class Boolean:
    """A parameter that must be ``True`` or ``False``."""

    def contains(self, value: Any) -> bool:
        return isinstance(value, bool)

    def describe(self) -> str:
        return 'true or false'


_PARAMETER_CONSTRAINTS: dict[str, Interval | Options | Boolean] = {
    # 3.1 voxelization
    'voxel_size': Interval(float, 0.01, 5.0, closed_low=False),
    'grid_phase': Options(('walls', 'origin')),
    'min_points': Interval(int, 1, None),
    'max_voxels': Interval(int, 1000, None),
    'outlier_gap': Interval(float, 0.0, None),
    'outlier_min_fraction': Interval(float, 0.0, 1.0, closed_high=False),
    'noise_lone_share': Interval(float, 0.0, 1.0),
    'noise_min_density': Interval(float, 1.0, None),
    'storey': Interval(int, -1, 1000),
    'storey_min_height': Interval(float, 0.5, 20.0),
    'storey_min_share': Interval(float, 0.0, 1.0, closed_low=False),
    # 3.1 vertical morphology
    'morphology_max_run': Interval(int, 0, None),
    'open_wall_min_height': Interval(float, 0.0, None),
    'open_wall_min_share': Interval(float, 0.0, 1.0),
    'open_wall_min_length': Interval(float, 0.0, None),
    # 3.1 dominant directions (Mixture of Manhattan Frames)
    'normal_radius': Interval(float, 0.0, 10.0, closed_low=False),
    'normal_max_nn': Interval(int, 3, 200),
    'direction_clusters': Interval(int, 2, 32),
    'direction_min_separation_deg': Interval(float, 1.0, 90.0),
    'direction_max_samples': Interval(int, 100, None),
    'direction_mode_cone_deg': Interval(float, 0.0, 45.0),
    'horizontal_max_tilt_deg': Interval(float, 0.0, 90.0),
    # 3.1 interior evidence, Eq. (1), and MRF
    'w_below': Interval(float, 0.0, None),
    'w_above': Interval(float, 0.0, None),
    'w_both_z': Interval(float, 0.0, None),
    'w_dom1': Interval(float, 0.0, None),
    'w_dom2': Interval(float, 0.0, None),
    'mrf_smoothness': Interval(float, 0.0, None),
    'hole_closing_radius': Interval(float, 0.0, 10.0),
    'hole_fill_area': Interval(float, 0.0, None),
    'missing_floor_min_height': Interval(float, 0.0, None),
    'missing_floor_min_share': Interval(float, 0.0, 1.0),
    'missing_floor_reach': Interval(float, 0.0, None),
    'walls_only_min_share': Interval(float, 0.0, 1.0),
    # 3.2 potential field and visibility
    'anisotropic': Boolean(),
    'use_visibility': Boolean(),
    'visibility_targets': Interval(int, 1, 100000),
    'visibility_range': Interval(float, 0.0, None, closed_low=False),
    'superpixel_size': Interval(float, 0.0, 10.0, closed_low=False),
    'wall_stack_height': Interval(float, 0.0, None),
    # 3.3 clustering, Eq. (2)
    'w_vis': Interval(float, 0.0, None),
    'w_eucl': Interval(float, 0.0, None),
    'w_pf': Interval(float, 0.0, None),
    'clustering': Options(('paper', 'persistence')),
    'histogram_bins': Interval(int, 8, 4096),
    'hdbscan_min_cluster_area': Interval(float, 0.0, None, closed_low=False),
    'hdbscan_min_samples': Interval(int, 1, 200),
    'neighbourhood_radius': Interval(float, 0.0, None, closed_low=False),
    'merge_distance': Interval(float, 0.0, None, closed_low=False),
    'min_room_area': Interval(float, 0.0, None),
    'saddle_ratio': Interval(float, 0.0, 1.0),
    'min_persistence': Interval(float, 0.0, None),
    'vis_merge_threshold': Interval(float, 0.0, 1.0),
    'sight_test': Boolean(),
    'sight_peak_ratio': Interval(float, 0.0, 1.0),
    'sight_narrowing_ratio': Interval(float, 0.0, 1.0),
    'pf_cap': Interval(float, 0.0, None),
    'clearance_saddle_ratio': Interval(float, 0.0, 1.0),
    'fragment_max_area': Interval(float, 0.0, None),
    'fragment_open_share': Interval(float, 0.0, 1.0),
    'passage_width': Interval(float, 0.0, 10.0),
    'passage_min_length': Interval(float, 0.0, None),
    'remote_distance': Interval(float, 0.0, None),
    'remote_min_area': Interval(float, 0.0, None),
    'vis_split_threshold': Interval(float, 0.0, 1.0),
    'wall_line_share': Interval(float, 0.0, 1.0),
    'wall_line_min_length': Interval(float, 0.0, None),
    'wall_line_max_gap': Interval(float, 0.0, None),
    'wall_max_thickness': Interval(float, 0.0, None, closed_low=False),
    # 3.4 back to 3D
    'busy_neighbours': Interval(int, 1, 100),
    'busy_max_distance': Interval(float, 0.0, None, closed_low=False),
    'roofed_reach': Interval(float, 0.0, None),
    'roofed_min_headroom': Interval(float, 0.0, None, closed_low=False),
    'roofed_neighbourhood': Interval(float, 0.0, 2.0),
    # reproducibility
    'random_seed': Interval(int, 0, 2**32 - 1),
}


@dataclass(frozen=True)
class SegmentationParams:
    """All parameters of the pipeline, each with the paper's default where the paper gives one.

    Attributes are grouped by the paper's sections; lengths are in metres, angles in degrees.
    Construction validates every field against ``_PARAMETER_CONSTRAINTS`` and raises
    ``ValueError`` naming the parameter and its allowed range.
    """

    # --- §3.1 voxelization ------------------------------------------------------------------
    voxel_size: float = 0.18
    """Voxel edge length [m] (§3.1: "a side length of 18cm")."""
    grid_phase: str = 'walls'
    """Where the x/y voxel boundaries lie: 'walls' = at the offset that packs the walls into
    the fewest columns (the same voxels however the cloud is translated); 'origin' = at
    multiples of voxel_size in the cloud's coordinates."""
    min_points: int = 100
    """Fewest finite input points accepted."""
    max_voxels: int = 200_000_000
    """Largest voxel grid accepted (a guard against a stray far-away point) [voxels]."""
    outlier_gap: float = 2.0
    """Point clusters separated from the rest by at least this much empty space and holding
    fewer than outlier_min_fraction of the points are outliers (label -1) [m]; 0 = keep all."""
    outlier_min_fraction: float = 0.01
    """Smallest share of the points a cluster needs to be kept (see outlier_gap)."""
    noise_lone_share: float = 0.02
    """The cloud holds uniform noise when at least this share of its busy voxels are lone (one
    point, at most one busy voxel among the 26 around) and noise_min_density holds (looked at
    again on cells of half and a quarter of a voxel when it does not); the points
    of its sparse cells in mid-air are then left out of the occupancy (core/noise.py; not in
    the paper); 0 = off."""
    noise_min_density: float = 5.0
    """Least mean number of points per busy voxel of a cloud treated as noisy: sparser clouds
    have lone voxels on their surfaces [points per voxel]."""
    storey: int = -1
    """Storey to segment, 0 = lowest; -1 = every storey, each alone (segment_storeys: the CLI,
    the node, the bag tool), since §3.1 would join the storeys; segment_rooms refuses a
    multi-storey cloud with its floor heights."""
    storey_min_height: float = 1.8
    """Least floor-to-ceiling clear height of a storey [m]."""
    storey_min_share: float = 0.2
    """A level is another storey's floor when room-high free space stacked over room-high
    free space starts there in at least this share of the footprint's stacks."""

    # --- §3.1 vertical morphology -----------------------------------------------------------
    morphology_max_run: int = 0
    """Longest busy run [voxels] freed by the busy-free-busy-free-busy pattern; 0 = any."""
    open_wall_min_height: float = 1.0
    """Busy runs at least this tall [m] whose top meets no scanned ceiling are carried up to the
    top of the grid (walls seen by a narrow-field lidar; not in the paper); 0 = off."""
    open_wall_min_share: float = 0.1
    """Walls are carried up only when at least this share of the wall stacks have open tops (a
    narrow-field scan; a terrestrial scan has about 1 %)."""
    open_wall_min_length: float = 2.5
    """Once walls are carried up, a line of wall stacks at least this long [m] is carried up
    wherever its top is uncovered, even next to a few stray points at its top's height (the far
    face of a thin wall); 0 = only open tops (not in the paper)."""

    # --- §3.1 dominant directions (Mixture of Manhattan Frames, ref. [13]) -------------------
    normal_radius: float = 0.5
    """Neighbourhood radius for normal estimation [m]."""
    normal_max_nn: int = 30
    """Most neighbours used per normal."""
    direction_clusters: int = 8
    """Axes fitted by spherical k-means on the normals (more than three are allowed)."""
    direction_min_separation_deg: float = 20.0
    """dom2 must differ from dom1 by at least this angle [deg]."""
    direction_max_samples: int = 200_000
    """Normals sampled for the direction estimate."""
    direction_mode_cone_deg: float = 5.0
    """Each k-means axis is moved to the mode of the normals within this angle of it (mean
    shift), so furniture and noise in its cluster do not pull it off the walls [deg]; 0 = the
    k-means centres."""
    horizontal_max_tilt_deg: float = 20.0
    """A direction is horizontal when within this angle of the horizontal plane [deg]."""

    # --- §3.1 interior evidence, Eq. (1), and MRF -------------------------------------------
    w_below: float = 0.43
    """w1 of Eq. (1): busy voxels below along z."""
    w_above: float = 0.1425
    """w2 of Eq. (1): busy voxels above along z."""
    w_both_z: float = 0.1425
    """w3 of Eq. (1): busy voxels both above and below."""
    w_dom1: float = 0.1425
    """w4 of Eq. (1): busy voxels both ways along dom1."""
    w_dom2: float = 0.1425
    """w5 of Eq. (1): busy voxels both ways along dom2."""
    mrf_smoothness: float = 0.6
    """Potts smoothness term E(l) of the MRF over the 6-neighbourhood (§3.1)."""
    hole_closing_radius: float = 0.18
    """Holes in floor/ceiling narrower than ~2x this are closed before Eq. (1) [m]; 0 = paper."""
    hole_fill_area: float = 4.0
    """Floor/ceiling holes enclosed all round and at most this large are filled [m2]; 0 = paper."""
    missing_floor_min_height: float = 1.0
    """A stack whose lowest point lies at least this high [m] above the foot of the nearest wall
    has no floor under it; in a cloud whose floor was left out, such stacks get a floor at the
    walls' feet (not in the paper); 0 = off."""
    missing_floor_min_share: float = 0.5
    """The floor is laid only when at least this share of the non-empty stacks have none (a
    cloud without its floor: 62-84 %; a scan with its floor: at most 35 %, thinned to 1/20)."""
    missing_floor_reach: float = 3.0
    """A wall's foot lies within missing_floor_min_height of the lowest point within this
    distance [m] (so a lintel or beam is not taken for a wall standing on the floor)."""
    walls_only_min_share: float = 0.5
    """In a cloud with almost nothing facing up (under 12 % of the normals, walls alone), a
    floor is laid at the walls' feet under every stack the walls enclose when at least this
    share of those stacks are empty (walls alone: 0.65-1.00; docs/method.md, "Walls alone")
    (not in the paper); uses missing_floor_min_height for the walls, whose 0 = off."""

    # --- §3.2 anisotropic potential field and visibility ------------------------------------
    anisotropic: bool = True
    """Nearest busy voxel searched in the half-space z' >= z (§3.2); False = isotropic PF."""
    use_visibility: bool = True
    """Include D_vis of Eq. (3) in the clustering distance."""
    visibility_targets: int = 512
    """Number of target stacks the visibility vectors are measured against (see docs)."""
    visibility_range: float = 20.0
    """Targets farther than this are counted as not visible [m]."""
    superpixel_size: float = 0.54
    """Edge of the square superpixels that share one visibility vector [m]."""
    wall_stack_height: float = 1.8
    """A stack busy from its lowest busy voxel up to at least this height is a wall, not floor:
    it is no cell of the 2D map even where interior space continues above it (a neighbouring
    room's higher ceiling) [m]; 0 = off (every stack with interior voxels is a cell)."""

    # --- §3.3 clustering, Eq. (2) -----------------------------------------------------------
    w_vis: float = 0.3
    """w_vis of Eq. (2)."""
    w_eucl: float = 0.6
    """w_eucl of Eq. (2)."""
    w_pf: float = 0.1
    """w_PF of Eq. (2)."""
    clustering: str = 'persistence'
    """'paper': §3.3 as written; 'persistence': PF merge tree (our extension, see docs)."""
    histogram_bins: int = 64
    """Bins of the PF-value histogram whose density peaks give the thresholds (§3.3)."""
    hdbscan_min_cluster_area: float = 1.0
    """HDBSCAN min_cluster_size expressed as a floor area [m2]."""
    hdbscan_min_samples: int = 8
    """HDBSCAN min_samples."""
    neighbourhood_radius: float = 0.75
    """Radius of the sparse neighbourhood graph on which Eq. (2) is evaluated [m]."""
    merge_distance: float = 3.0
    """Leftover cells farther than this Eq. (2) path length from every cluster start a new one."""
    min_room_area: float = 0.75
    """Rooms smaller than this floor area are merged into their neighbour [m2]. The area is that
    of the interior cells, which stop about a voxel short of the walls: a closet of 1.4 x 1.4 m
    (2 m2) has about 1.1 m2 of them, so 1 m2 lost the closets of some scan draws."""
    saddle_ratio: float = 0.8
    """'persistence' only: two PF peaks are separate rooms when saddle < ratio * lower peak."""
    min_persistence: float = 0.25
    """'persistence' only: and when lower peak - saddle exceeds this [m]."""
    vis_merge_threshold: float = 0.0
    """'persistence' only: peaks whose D_vis (Eq. (3)) is below this are one room; 0 = off."""
    sight_test: bool = True
    """'persistence' only: peaks whose most open cells see each other under the ceiling are one
    space (see sight_peak_ratio), and a shallow peak in sight of another is no room."""
    sight_peak_ratio: float = 0.8
    """'persistence' only: two peaks in sight are one room when lower / higher >= this."""
    sight_narrowing_ratio: float = 0.3
    """'persistence' only: two peaks in sight stay two rooms when the line between them narrows
    below this fraction of the lower peak (wide spaces joined by a door-wide gap); 0 = off."""
    vis_split_threshold: float = 0.8
    """'persistence' only: a shallow peak whose D_vis to its neighbours exceeds this is a room."""
    pf_cap: float = 1.5
    """'persistence' only: PF above this counts as this (large rooms, clutter) [m]; 0 = off."""
    clearance_saddle_ratio: float = 0.6
    """'persistence' only: a room whose wall clearance (distance to the nearest wall stack)
    peaks above pf_cap in two places is split where the clearance between them falls to at
    most this share of the lower peak (wide rooms joined by an opening the capped PF cannot
    see, core/clearance.py); 0 = off."""
    fragment_max_area: float = 6.0
    """'persistence' only: a segment smaller than this that touches at least two other
    segments, with at least fragment_open_share of its edge next to them, is a junction
    fragment (where rooms meet) and its cells go to the nearest of them (core/fragments.py)
    [m2]; 0 = off."""
    fragment_open_share: float = 0.45
    """'persistence' only: least share of a junction fragment's edge cells next to other
    segments (a closet's edge is mostly wall and one door)."""
    passage_width: float = 1.2
    """'persistence' only: a dead-end passage narrower than this leading off a wider room is a
    room of its own (see passage_min_length) [m]; 0 = off."""
    passage_min_length: float = 2.0
    """'persistence' only: and when it reaches at least this far from the wider room [m]."""
    remote_distance: float = 1.0
    """'persistence' only: free space farther than this from every room seed that sees no
    seed's space is a room of its own (a corridor born with a room) [m]; 0 = off."""
    remote_min_area: float = 4.0
    """'persistence' only: least floor area of such a new room's remote space [m2]."""
    wall_line_min_length: float = 1.0
    """'persistence' only: wall runs this long (of stacks with a busy run this tall) make wall
    lines along dom1 and dom2, and a room is split along a line only where it holds this much
    wall (see wall_line_share) [m]; 0 = off."""
    wall_line_max_gap: float = 3.0
    """'persistence' only: wall runs on one line at most this far apart form one chain [m]."""
    wall_line_share: float = 0.5
    """'persistence' only: a room is split along a wall chain when, where it lies on both sides
    of the chain, at least this share of the chain is wall, with an opening of at least half of
    passage_width, into parts of at least remote_min_area."""
    wall_max_thickness: float = 0.6
    """'persistence' only: a room lies on both sides of a wall when it is met within this
    distance on either side [m]."""

    # --- §3.4 back to 3D --------------------------------------------------------------------
    busy_neighbours: int = 10
    """Each busy voxel takes the majority label of this many nearest labelled free voxels."""
    busy_max_distance: float = 0.6
    """A busy voxel farther than this from every labelled free voxel stays unlabelled [m]."""
    roofed_reach: float = 1.0
    """A room's label spreads this far beyond its interior over roofed floor, without crossing
    a wall (floor in a furniture shadow, a niche) [m]; 0 = off (the paper's §3.4)."""
    roofed_min_headroom: float = 1.0
    """A column is roofed when its free voxels between the lowest and highest busy voxel
    add up to at least this [m]."""
    roofed_neighbourhood: float = 0.0
    """The lowest and highest busy voxel of a column are taken over the columns within this
    distance, so a floor and a ceiling the scan sampled sparsely (far from the tripods) still
    roof it [m]; 0 = the column's own."""

    random_seed: int = 0
    """Seed for every random choice (direction sampling, k-means initialisation)."""

    extra: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == 'extra':
                continue
            value = getattr(self, f.name)
            constraint = _PARAMETER_CONSTRAINTS[f.name]
            if not constraint.contains(value):
                raise ValueError(f'{f.name} must be {constraint.describe()}, got {value!r}')
            if isinstance(constraint, Interval):
                coerced = constraint.kind(value)
                object.__setattr__(self, f.name, coerced)
        if self.w_eucl + self.w_pf + self.w_vis <= 0.0:
            raise ValueError('w_vis + w_eucl + w_pf must be > 0, got 0')
        if self.superpixel_size < self.voxel_size:
            object.__setattr__(self, 'superpixel_size', self.voxel_size)

    # ----------------------------------------------------------------------------------------
    @classmethod
    def names(cls) -> list[str]:
        """Names of all user-settable parameters, in declaration order."""
        return [f.name for f in fields(cls) if f.name != 'extra']

    @classmethod
    def describe(cls, name: str) -> str:
        """The allowed range of parameter ``name`` in words."""
        return _PARAMETER_CONSTRAINTS[name].describe()

    @classmethod
    def constraint(cls, name: str) -> Interval | Options | Boolean:
        """The constraint object of parameter ``name``."""
        return _PARAMETER_CONSTRAINTS[name]

    def replace(self, **changes: Any) -> 'SegmentationParams':
        """A copy with ``changes`` applied (validated); unknown names raise ``ValueError``."""
        unknown = sorted(set(changes) - set(self.names()))
        if unknown:
            raise ValueError(f'unknown parameter(s): {", ".join(unknown)}')
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain ``{name: value}`` of every parameter (JSON/YAML friendly)."""
        return {name: getattr(self, name) for name in self.names()}

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> 'SegmentationParams':
        """Build from a flat mapping, rejecting unknown keys by name."""
        if not isinstance(values, Mapping):
            raise ValueError('parameters must be a mapping of name: value')
        return cls().replace(**dict(values))

    @classmethod
    def from_yaml(cls, path: str | Path) -> 'SegmentationParams':
        """Load ``config/room_segmentation.yaml``-style files.

        Both a flat ``name: value`` file and the ROS 2 params-file layout
        (``<node>: {ros__parameters: {...}}``) are accepted; ROS-only keys listed in
        ``NODE_ONLY_KEYS`` are ignored here.
        """
        import yaml

        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise ValueError(f'cannot read parameter file {path}: {exc.strerror}') from None
        try:
            data = yaml.safe_load(text) or {}
        except yaml.YAMLError as exc:
            mark = getattr(exc, 'problem_mark', None)
            where = f' (line {mark.line + 1}, column {mark.column + 1})' if mark else ''
            problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
            raise ValueError(f'parameter file {path} is not valid YAML{where}: {problem}'
                             ) from None
        return cls.from_mapping(_flatten_ros_params(data, path))


NODE_ONLY_KEYS = frozenset({
    'input_qos_reliability', 'input_qos_durability', 'input_qos_depth', 'min_interval_s',
    'use_sim_time', 'publish_markers', 'up_axis', 'query_tolerance', 'map_storey',
    'outline_tolerance', 'stable_room_ids',
})
"""Keys of config/room_segmentation.yaml that belong to the ROS node, not to the algorithm."""


def _flatten_ros_params(data: Any, path: Path) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise ValueError(f'parameter file {path} must hold a mapping')
    # ROS 2 layout: {node_name or '/**': {'ros__parameters': {...}}}
    for value in data.values():
        if isinstance(value, dict) and 'ros__parameters' in value:
            data = value['ros__parameters'] or {}
            break
    return {k: v for k, v in data.items() if k not in NODE_ONLY_KEYS}
