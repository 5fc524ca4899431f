"""Launch the whole isle_academy_ros graph on a full ROS 2 install:

    ros2 launch isle_academy_ros isle_academy.launch.py scenario:=wrist_articulation_1

The node list and parameter files come from isle_academy_ros.bringup.graph, the same table the
`bringup` executable uses where `ros2 launch` is not available. This launch file does
not end the session by itself; `bringup` does (and prints the final breakdown).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from isle_academy_ros.bringup.graph import GRAPH


def generate_launch_description():
    config = os.path.join(get_package_share_directory('isle_academy_ros'), 'config')
    scenario = LaunchConfiguration('scenario')
    nodes = []
    for node in GRAPH:
        parameters = [os.path.join(config, name) for name in node.param_files]
        if node.executable == 'scenario_manager':
            parameters.append({'scenario': scenario})
        if node.executable == 'recorder':
            parameters.append({'session.scenario': scenario})
        nodes.append(Node(package='isle_academy_ros', executable=node.executable,
                          name=node.executable, parameters=parameters, output='screen'))
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='wrist_articulation_1',
                              description='scenario name under config/scenarios'),
        *nodes,
    ])
