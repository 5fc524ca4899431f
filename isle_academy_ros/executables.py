"""Every executable of the package (``ros2 run isle_academy_ros <name>``): the module whose
``main`` it runs, and for the graph's nodes the node class in that module, which
``composed`` builds several of in one process. The one table setup.py's entry points and
:mod:`isle_academy_ros.bringup.composed` read. It imports nothing: setup.py reads this
file before the package is installed."""

__all__ = ['EXECUTABLES', 'NODE_CLASSES']

#: executable → module (under isle_academy_ros) with its ``main``.
EXECUTABLES: dict[str, str] = {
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
    'calibrate': 'bringup.calibrate_cli',
    'soak': 'bringup.soak_cli',
    'faults': 'bringup.faults_cli',
    'composed': 'bringup.composed',
    'ingest': 'store.ingest',
    'portal': 'portal.portal_cli',
    'admin': 'portal.admin_cli',
}

#: node executable → its node class in its module of :data:`EXECUTABLES`.
NODE_CLASSES: dict[str, str] = {
    'recorder': 'RecorderNode',
    'arm_sim': 'ArmSim',
    'scenario_manager': 'ScenarioManager',
    'analytics': 'Analytics',
    'ik_controller': 'IKController',
    'pedal_detector': 'PedalDetectorNode',
    'feet_trackers': 'FeetTrackersNode',
    'master_input': 'MasterInput',
    'trainee': 'TraineeNode',
    'bridge': 'BridgeNode',
}
