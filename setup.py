"""ament_python build of isle_academy_ros (colcon build / pip install)."""
import runpy
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = 'isle_academy_ros'

# One entry per executable of the package: `ros2 run isle_academy_ros <name>`. The table
# lives in the package (one home, also read by `composed`); read as a file, not imported.
EXECUTABLES = runpy.run_path(str(Path(__file__).resolve().parent / PACKAGE /
                                 'executables.py'))['EXECUTABLES']

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
        (f'share/{PACKAGE}/config/scenarios', glob('config/scenarios/*.yaml')),
        (f'share/{PACKAGE}/config/scenarios/meshes', glob('config/scenarios/meshes/*.obj')),
        (f'share/{PACKAGE}/urdf', glob('urdf/*.urdf')),
        (f'share/{PACKAGE}/launch', glob('launch/*.py')),
        (f'share/{PACKAGE}/sounds', glob('sounds/*.wav')),
        (f'share/{PACKAGE}/web', ['isle_academy_ros/console/web/index.html']),
        (f'share/{PACKAGE}/web/dist', glob('isle_academy_ros/console/web/dist/*')),
    ],
    package_data={PACKAGE: ['store/migrations/*.py', 'store/migrations/*.mako',
                            'store/migrations/versions/*.py', 'portal/templates/*.html',
                            'portal/static/*']},
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Isle Academy ROS team',
    maintainer_email='team@isle-academy-ros.invalid',
    description='Surgical-robot training digital twin on ROS 2 and PyBullet',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            f'{name} = {PACKAGE}.{module}:main' for name, module in EXECUTABLES.items()
        ],
    },
)
