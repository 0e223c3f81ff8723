"""Room segmentation of indoor 3D point clouds with anisotropic potential fields.

Bobkov, Kiechle, Hilsenbeck, Steinbach, "Room segmentation in 3D point clouds using
anisotropic potential fields", ICME 2017.  ``room_segmentation.core`` holds the algorithm
(numpy/scipy/PyMaxflow/hdbscan, never rclpy); the other sub-packages are adapters.
"""

__version__ = '0.1.0'
