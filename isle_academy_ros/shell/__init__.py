"""The thin ROS shell shared by every node: process entry, QoS profiles, message conversions."""
