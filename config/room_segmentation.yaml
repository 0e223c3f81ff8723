# Parameters of room_segmentation: the paper's defaults (Bobkov et al., ICME 2017).
# ROS 2 params-file layout; `room-segmentation segment --config` reads the same file.
# Lengths in metres, angles in degrees. Section numbers refer to the paper.
room_segmentation_node:
  ros__parameters:
    # --- node (not used by the library) ---
    input_qos_reliability: 'reliable'  # QoS of cloud_in: 'reliable' or 'best_effort'
    input_qos_durability: 'transient_local'  # QoS of cloud_in: 'volatile' or 'transient_local' (latched maps)
    input_qos_depth: 1  # QoS history depth of cloud_in
    min_interval_s: 5.0  # Least time between two segmentations of a growing map [s]
    publish_markers: true  # Publish rooms/markers (room ids and outlines for RViz)
    up_axis: 'z'  # Which input axis points up: 'z' or 'y'
    # --- algorithm ---
    voxel_size: 0.18  # Voxel edge length [m] (§3.1: "a side length of 18cm").
    min_points: 100  # Fewest finite input points accepted.
    max_voxels: 200000000  # Largest voxel grid accepted (a guard against a stray far-away point) [voxels].
    morphology_max_run: 0  # Longest busy run [voxels] freed by the busy-free-busy-free-busy pattern; 0 = any.
    normal_radius: 0.5  # Neighbourhood radius for normal estimation [m].
    normal_max_nn: 30  # Most neighbours used per normal.
    direction_clusters: 8  # Axes fitted by spherical k-means on the normals (more than three are allowed).
    direction_min_separation_deg: 20.0  # dom2 must differ from dom1 by at least this angle [deg].
    direction_max_samples: 200000  # Normals sampled for the direction estimate.
    horizontal_max_tilt_deg: 20.0  # A direction is horizontal when within this angle of the horizontal plane [deg].
    w_below: 0.43  # w1 of Eq. (1): busy voxels below along z.
    w_above: 0.1425  # w2 of Eq. (1): busy voxels above along z.
    w_both_z: 0.1425  # w3 of Eq. (1): busy voxels both above and below.
    w_dom1: 0.1425  # w4 of Eq. (1): busy voxels both ways along dom1.
    w_dom2: 0.1425  # w5 of Eq. (1): busy voxels both ways along dom2.
    mrf_smoothness: 0.6  # Potts smoothness term E(l) of the MRF over the 6-neighbourhood (§3.1).
    hole_closing_radius: 0.54  # Holes in floor/ceiling narrower than ~2x this are closed before Eq. (1) [m]; 0 = paper.
    anisotropic: true  # Nearest busy voxel searched in the half-space z' >= z (§3.2); False = isotropic PF.
    use_visibility: true  # Include D_vis of Eq. (3) in the clustering distance.
    visibility_targets: 512  # Number of target stacks the visibility vectors are measured against (see docs).
    visibility_range: 20.0  # Targets farther than this are counted as not visible [m].
    superpixel_size: 0.54  # Edge of the square superpixels that share one visibility vector [m].
    w_vis: 0.3  # w_vis of Eq. (2).
    w_eucl: 0.6  # w_eucl of Eq. (2).
    w_pf: 0.1  # w_PF of Eq. (2).
    clustering: 'paper'  # 'paper': §3.3 as written; 'persistence': PF merge tree (our extension, see docs).
    histogram_bins: 64  # Bins of the PF-value histogram whose density peaks give the thresholds (§3.3).
    hdbscan_min_cluster_area: 1.0  # HDBSCAN min_cluster_size expressed as a floor area [m2].
    hdbscan_min_samples: 8  # HDBSCAN min_samples.
    neighbourhood_radius: 0.75  # Radius of the sparse neighbourhood graph on which Eq. (2) is evaluated [m].
    merge_distance: 3.0  # Leftover cells farther than this Eq. (2) path length from every cluster start a new one.
    min_room_area: 1.0  # Rooms smaller than this floor area are merged into their neighbour [m2].
    saddle_ratio: 0.75  # 'persistence' only: two PF peaks are separate rooms when saddle < ratio * lower peak.
    min_persistence: 0.25  # 'persistence' only: and when lower peak - saddle exceeds this [m].
    busy_neighbours: 10  # Each busy voxel takes the majority label of this many nearest labelled free voxels.
    busy_max_distance: 0.6  # A busy voxel farther than this from every labelled free voxel stays unlabelled [m].
    random_seed: 0  # Seed for every random choice (direction sampling, k-means initialisation).
