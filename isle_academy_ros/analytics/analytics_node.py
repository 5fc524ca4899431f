"""analytics: scores the session live from the graph's topics.

Publishes ``/score/total`` (Vector3Stamped: x = total, y = Σ efficiency points,
z = Σ penalty points; plots in any tool without plugins) at ``live_rate_hz``,
``/score/breakdown`` (JointState: one name per metric or penalty, position = points,
velocity = the measured value in the metric's SI unit) at ``breakdown_rate_hz``,
``/score/penalty_events`` (String, JSON per penalty) and, once the run ends,
``/score/final`` (String, JSON breakdown, transient-local) and a JSON summary file.
"""
import json
import sys
from pathlib import Path

from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from isle_academy_ros.analytics.scoring import SessionScorer
from isle_academy_ros.control.kinematics import PSM_CHAIN, link_frames
from isle_academy_ros.scenarios.definition import definition_from_json
from isle_academy_ros.shell.messages import joint_positions, joint_state, stamp_to_ns
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.qos import EVENTS, EVENT_LOG, LATCHED, STREAM

INSTRUMENTS = ('PSM1', 'PSM2')


def psm_frames(q):
    return link_frames(PSM_CHAIN, q)


class Analytics(Node):
    def __init__(self):
        super().__init__('analytics')
        self.summary_path = self.declare_parameter('summary_path', '').value
        live_hz = self.declare_parameter('live_rate_hz', 10.0).value
        breakdown_hz = self.declare_parameter('breakdown_rate_hz', 2.0).value
        self.scorer = None
        self.pending_events = []
        self.total_pub = self.create_publisher(Vector3Stamped, '/score/total', STREAM)
        self.breakdown_pub = self.create_publisher(JointState, '/score/breakdown', STREAM)
        self.penalty_pub = self.create_publisher(String, '/score/penalty_events', EVENTS)
        self.final_pub = self.create_publisher(String, '/score/final', LATCHED)
        self.create_subscription(String, '/scenario/definition', self.on_definition, LATCHED)
        self.create_subscription(String, '/scenario/events', self.on_scenario_event, EVENT_LOG)
        self.create_subscription(String, '/sim/events', self.on_sim_event, EVENTS)
        for arm in INSTRUMENTS:
            self.create_subscription(JointState, f'/{arm}/measured_js',
                                     lambda m, a=arm: self.on_joints(a, m), STREAM)
        self.create_timer(1.0 / live_hz, self.publish_total)
        self.create_timer(1.0 / breakdown_hz, self.publish_breakdown)

    def on_definition(self, msg):
        definition = definition_from_json(json.loads(msg.data))
        if self.scorer is None or self.scorer.outcome is not None or \
                self.scorer.definition.name != definition.name:
            self.scorer = SessionScorer(definition, psm_frames)
            pending, self.pending_events = self.pending_events, []
            for event in pending:
                self.apply_scenario_event(event)

    def on_scenario_event(self, msg):
        event = json.loads(msg.data)
        if self.scorer is None or (self.scorer.outcome is not None and
                                   event.get('type') == 'started'):
            self.pending_events.append(event)  # the (new) definition is still on its way
            return
        self.apply_scenario_event(event)

    def apply_scenario_event(self, event):
        final = self.scorer.on_scenario_event(event)
        if final is None:
            return
        self.final_pub.publish(String(data=json.dumps(final)))
        self.get_logger().info(f"final score {final['total']:.2f} ({final['state']})")
        if self.summary_path:
            path = Path(self.summary_path)
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(json.dumps(final, indent=2))
            except OSError as err:
                self.get_logger().error(f'cannot write the summary {path}: {err}')

    def on_sim_event(self, msg):
        if self.scorer is None:
            return
        penalty = self.scorer.on_sim_event(json.loads(msg.data))
        if penalty is not None:
            self.penalty_pub.publish(String(data=json.dumps(penalty)))

    def on_joints(self, arm, msg):
        if self.scorer is None:
            return
        try:
            q = joint_positions(msg, PSM_CHAIN.dof)
        except ValueError as err:
            self.get_logger().warn(f'/{arm}/measured_js ignored: {err}', throttle_duration_sec=1.0)
            return
        self.scorer.on_joint_positions(arm, q, stamp_to_ns(msg.header.stamp))

    def current(self):
        if self.scorer is None:
            return None
        return self.scorer.breakdown(self.get_clock().now().nanoseconds)

    def publish_total(self):
        breakdown = self.current()
        if breakdown is None:
            return
        msg = Vector3Stamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = breakdown['scenario']
        msg.vector.x = float(breakdown['total'])
        msg.vector.y = float(breakdown['efficiency_points'])
        msg.vector.z = float(breakdown['penalty_points'])
        self.total_pub.publish(msg)

    def publish_breakdown(self):
        breakdown = self.current()
        if breakdown is None:
            return
        names = [m['name'] for m in breakdown['metrics']] + \
            [f"penalty_{p['name']}" for p in breakdown['penalties']] + ['total']
        points = [m['points'] for m in breakdown['metrics']] + \
            [-p['points'] for p in breakdown['penalties']] + [breakdown['total']]
        values = [m['value'] for m in breakdown['metrics']] + \
            [float(p['count']) for p in breakdown['penalties']] + [breakdown['total']]
        self.breakdown_pub.publish(joint_state(names, self.get_clock().now().to_msg(),
                                               points, values))


def main(args=None):
    sys.exit(run_node(Analytics, args))
