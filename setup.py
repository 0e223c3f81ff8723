"""ament_python package: room_segmentation (library, CLI and ROS 2 node)."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'room_segmentation'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'docs']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
    ],
    install_requires=[
        'setuptools',
        'numpy>=1.24',
        'scipy>=1.10',
        'PyMaxflow>=1.3',
        'hdbscan>=0.8.33',
        'scikit-learn>=1.3',
        'open3d>=0.18',
        'laspy[lazrs]>=2.4',
        'pye57>=0.4',
        'rosbags>=0.10',
        'PyYAML>=6',
        'matplotlib>=3.7',
        'Pillow>=10',
    ],
    zip_safe=True,
    maintainer='room_segmentation developers',
    maintainer_email='dev@room-segmentation.invalid',
    description='Room segmentation of indoor 3D point clouds with anisotropic potential fields',
    license='BSD-3-Clause',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'room-segmentation = room_segmentation.cli:main',
            'room_segmentation_node = room_segmentation.ros.node:main',
        ],
    },
)
