"""analytics: scores the session live from the graph's topics.

The rules live in :class:`~isle_academy_ros.analytics.score_keeper.ScoreKeeper` (shared
with offline re-scoring). Publishes ``/score/total`` (Vector3Stamped: x = total,
y = Σ efficiency points, z = Σ penalty points; plots in any tool without plugins) at
``live_rate_hz``, ``/score/breakdown`` (JointState: one name per metric or penalty,
position = points, velocity = the measured value in the metric's unit) at
``breakdown_rate_hz``, ``/score/penalty_events`` (String, JSON per penalty) and, once the
run ends, ``/score/final`` (String, JSON breakdown, transient-local) and a JSON summary
file. A run's end waits for the samples stamped before it (at most ``final_grace_s``).

The stamped streams that need no prompt reaction, the two ~90 Hz master poses and the
four energy pedals (10 Hz each), are taken in bulk at :data:`POLL_HZ` instead of
dispatched one by one (see :mod:`isle_academy_ros.shell.polled`).

``/analytics/status`` (String, JSON ``{"topics": {name: count}}``, latched, at
:data:`STATUS_HZ`) counts the messages taken per scored topic, so that a session starts
only once the analytics hear every stream (bringup waits for it, as for the recorder);
once a run has a final, ``"scored"`` gives, per arm, the count and the first and last
stamp (ns) of the joint samples it was scored from (what ``score`` on the bag must find).
"""
import json
import sys
from pathlib import Path

from geometry_msgs.msg import PoseStamped, Vector3Stamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool, String

from isle_academy_ros.files import write_atomically
from isle_academy_ros.interfaces import FinalBreakdown, PenaltyEvent, decode, to_text
from isle_academy_ros.analytics.score_keeper import IN_VIEW_TOPICS, INSTRUMENTS, \
    MASTER_TOPICS, PEDAL_TOPICS, ScoreKeeper
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import joint_state
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, declare_parameters, non_negative, \
    positive
from isle_academy_ros.shell.polled import Polled, never_called, take_all
from isle_academy_ros.shell.refusals import refusal_log
from isle_academy_ros.shell.qos import EVENT_LOG, EVENTS, LATCHED, SCORED_STREAM, STREAM

__all__ = ['Analytics', 'PARAMETERS', 'POLL_HZ', 'STATUS_HZ', 'main']

#: Polled streams are taken this often; the EVENTS depth (200) holds 2 s of a 90 Hz one.
POLL_HZ = 20.0
#: How often ``/analytics/status`` is published.
STATUS_HZ = 2.0

PARAMETERS = (
    Parameter('summary_path', ''),
    Parameter('live_rate_hz', 10.0, positive),
    Parameter('breakdown_rate_hz', 2.0, positive),
    Parameter('final_grace_s', 2.0, non_negative),
)


class Analytics(GraphNode):
    def __init__(self, **options):
        super().__init__('analytics', **options)
        params = declare_parameters(self, PARAMETERS)
        self.summary_path = params['summary_path']
        self.grace_ns = int(params['final_grace_s'] * 1e9)
        self.keeper = ScoreKeeper(live_tally=True)
        self.ending_since_ns = None
        self.heard: dict[str, int] = {}     # messages taken, by topic (/analytics/status)
        self._create_endpoints()
        self.create_timer(1.0 / POLL_HZ, self.poll)
        self.create_timer(1.0 / params['live_rate_hz'], self.publish_total)
        self.create_timer(1.0 / params['breakdown_rate_hz'], self.publish_breakdown)
        self.create_timer(1.0 / STATUS_HZ, self.publish_status)

    def _create_endpoints(self):
        self.total_pub = self.create_publisher(Vector3Stamped, '/score/total', STREAM)
        self.breakdown_pub = self.create_publisher(JointState, '/score/breakdown', STREAM)
        self.penalty_pub = self.create_publisher(String, '/score/penalty_events', EVENTS)
        self.final_pub = self.create_publisher(String, '/score/final', LATCHED)
        self.status_pub = self.create_publisher(String, '/analytics/status', LATCHED)
        for topic, kind, qos in (('/scenario/definition', String, LATCHED),
                                 ('/scenario/events', String, EVENT_LOG),
                                 ('/sim/events', String, EVENTS)):
            self.create_subscription(kind, topic,
                                     lambda m, t=topic: self.fed(self.keeper.feed, t, m), qos)
        for topic in IN_VIEW_TOPICS:
            self.create_subscription(Bool, topic, lambda m, info, t=topic: self.fed(
                self.keeper.feed, t, m, self.sent_ns(info)), EVENTS)
        polled = Polled()
        self.polled_subs = {topic: self.create_subscription(
            kind, topic, never_called, qos, callback_group=polled)
            for topic, kind, qos in (
                *((t, PoseStamped, EVENTS) for t in MASTER_TOPICS),
                *((t, Joy, EVENTS) for t in PEDAL_TOPICS),
                # every arm state counts: taken in batches from a deep queue
                *((f'/{arm}/measured_js', JointState, SCORED_STREAM) for arm in INSTRUMENTS))}

    def now_ns(self):
        return self.get_clock().now().nanoseconds

    def sent_ns(self, info):
        """When an unstamped message was sent, in ROS time: the publisher's source
        timestamp (what a bag records as its publish time), or the clock now on
        simulated time, where ROS time is not the system clock."""
        source = int(info.get('source_timestamp') or 0) if isinstance(info, dict) else 0
        return self.now_ns() if self.get_parameter('use_sim_time').value or not source \
            else source

    def fed(self, handler, *args):
        """Hand one input to the keeper, then publish the penalties and the final
        breakdown it produced."""
        finals = len(self.keeper.finals)
        self.heard[args[0]] = self.heard.get(args[0], 0) + 1
        try:
            handler(*args)
        except (ValueError, KeyError, TypeError) as err:  # malformed JSON or fields
            refusal_log(self).refused(args[0], str(err)[:300])
            return
        for topic, why in self.keeper.take_refusals():
            refusal_log(self).refused(topic, why)
        for penalty in self.keeper.take_penalty_events():
            self.penalty_pub.publish(String(data=to_text(decode(PenaltyEvent, penalty))))
        if self.keeper.ending and self.ending_since_ns is None:
            self.ending_since_ns = self.now_ns()
        if len(self.keeper.finals) > finals:
            self.publish_final(self.keeper.finals[-1])

    def poll(self):
        for topic, sub in self.polled_subs.items():
            for msg, _ in take_all(sub):
                self.fed(self.keeper.feed, topic, msg)

    def publish_status(self):
        scorer = self.keeper.scorer
        scored = {} if scorer is None else {arm: list(s) for arm, s in
                                            scorer.scored_samples.items()}
        self.status_pub.publish(String(data=json.dumps({'topics': self.heard,
                                                        'scored': scored})))

    def publish_final(self, final):
        self.ending_since_ns = None
        self.final_pub.publish(String(data=to_text(decode(FinalBreakdown, final))))
        self.get_logger().info(f"final score {final['total']:.2f} ({final['state']})")
        if self.summary_path:
            path = Path(self.summary_path)
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                write_atomically(path, json.dumps(final, indent=2))
            except OSError as err:
                self.get_logger().error(f'cannot write the summary {path}: {err}')

    def current(self):
        if self.ending_since_ns is not None and self.now_ns() - self.ending_since_ns > \
                self.grace_ns:
            final = self.keeper.finish()  # late samples never came (an arm went silent)
            if final is not None:
                self.get_logger().warning(
                    f'the run ended {self.grace_ns / 1e9:.1f} s ago and a stream has sent '
                    'nothing stamped after its end: scored without it')
                self.publish_final(final)
        scorer = self.keeper.scorer
        return None if scorer is None else scorer.breakdown(self.now_ns())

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
        penalties = breakdown['penalties']
        names = [m['name'] for m in breakdown['metrics']] + \
            [f"penalty_{p['name']}" for p in penalties] + ['total']
        points = [m['points'] for m in breakdown['metrics']] + \
            [-p['points'] for p in penalties] + [breakdown['total']]
        values = [m['value'] for m in breakdown['metrics']] + \
            [float(p.get('value', p['count'])) for p in penalties] + [breakdown['total']]
        self.breakdown_pub.publish(joint_state(names, self.get_clock().now().to_msg(),
                                               points, values))


def main(args=None):
    sys.exit(run_node(Analytics, args))
