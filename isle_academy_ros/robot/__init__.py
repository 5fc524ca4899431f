"""The robot model: the arms by name, their DH chains (forward kinematics, Jacobians,
scope tips), the URDFs generated from them and the cart that mounts them.

Everything that needs to know what the robot is imports it from here; ``control``
(teleoperation, the console control law, IK) is one user among others.
"""
__all__ = ['arms', 'cart', 'kinematics', 'urdf_model']
