"""The QoS profiles of the graph, named for what they carry."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['STREAM', 'LATEST', 'SCORED_STREAM', 'EVENTS', 'EVENT_LOG', 'LATCHED']

#: Streamed state and commands (poses, joint states): latest wins, reliable on loopback.
STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

#: Subscribing to a stream of which only the newest sample matters (device poses,
#: commands, the arms' state for control): best effort, so it matches any publisher and
#: a lost sample is just gone. A reliable reader hands samples over in order: one lost
#: while its process was stopped holds every later one until the writer repairs it, which
#: takes until the writer's next heartbeat (seconds) when the writer has gone quiet, as a
#: graph on simulated time does while it waits for that very reader.
LATEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                    reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)

#: A stream whose every sample counts (the arm and master states the score follows): its
#: publisher keeps 4 s of a 250 Hz stream, so a reader that lost a sample on a busy machine
#: gets it again, and a subscriber that takes it in batches keeps as many in its queue: a
#: busy machine delays the score but never thins it (STREAM's 10 would lose samples one
#: reader got and another did not: the live score and the bag's would differ).
SCORED_STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE)

#: Discrete events (contacts, penalties, pedal changes): none may be lost.
EVENTS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

#: The events of a run (few, each one decisive for scoring): kept for subscribers that
#: match late, so a node that joins after the start still sees the whole run.
EVENT_LOG = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: State a late joiner must still get (scenario definition, final score).
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
