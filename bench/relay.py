"""A bare rclpy relay: /relay/in (PoseStamped) → /relay/out (JointState), republished at
once from the subscription callback. The latency floor for teleop measurements."""
import rclpy
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from isle_academy_ros.shell.qos import STREAM


def main():
    rclpy.init()
    node = rclpy.create_node('latency_relay')
    out = node.create_publisher(JointState, '/relay/out', STREAM)

    def relay(msg):
        reply = JointState()
        reply.header = msg.header
        reply.position = [msg.pose.position.x]
        out.publish(reply)
    node.create_subscription(PoseStamped, '/relay/in', relay, STREAM)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
