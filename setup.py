"""ament_python build of isle_academy_ros (colcon build / pip install)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'isle_academy_ros'

# One entry per executable of the graph: `ros2 run isle_academy_ros <name>`.
EXECUTABLES = {
    'trainee': 'input.trainee_node',
    'master_input': 'input.master_input_node',
    'feet_trackers': 'pedals.feet_trackers_node',
    'pedal_detector': 'pedals.pedal_detector_node',
    'ik_controller': 'control.ik_controller_node',
    'arm_sim': 'simulation.arm_sim_node',
    'scenario_manager': 'scenarios.scenario_manager_node',
    'analytics': 'analytics.analytics_node',
    'recorder': 'recording.recorder_node',
    'replay': 'recording.replay_node',
    'bringup': 'bringup.cli',
    'bridge': 'console.bridge_node',
    'repair': 'recording.repair',
    'score': 'analytics.rescore',
    'report': 'reports.report_cli',
    'cohort': 'bringup.cohort_engines',
    'soak': 'bringup.soak_cli',
    'faults': 'bringup.faults_cli',
    'composed': 'bringup.composed',
    'ingest': 'store.ingest',
    'portal': 'portal.portal_cli',
    'admin': 'portal.admin_cli',
}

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
