"""isle_academy_ros: a surgical-robot training digital twin as a ROS 2 node graph.

Subsystems, one package each, in the order data flows through the graph:

- ``input``       the trainee (person and VR devices) and the master input mapping
- ``pedals``      foot trackers and pedal detection
- ``control``     kinematics, Newton-Raphson IK and teleoperation
- ``simulation``  the PyBullet world
- ``scenarios``   training scenarios as data and their judging
- ``analytics``   metrics and scoring
- ``recording``   rosbag2-compatible MCAP recording and replay

Each holds plain-Python cores (no rclpy) and ``*_node.py`` files that wire a core to
topics, parameters and timers.
"""

__version__ = '0.1.0'
