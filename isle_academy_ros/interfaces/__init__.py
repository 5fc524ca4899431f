"""The typed corridors: the data the cores hand each other, as frozen dataclasses and
enums, with one encode/decode pair (:mod:`.codec`) used at the ROS edge, where they
travel as JSON in std_msgs/String. docs/interfaces.md documents their fields; a test
checks that the two agree.

- :mod:`.scene`: the props of a repetition in ``world`` (``/scenario/scene``);
- :mod:`.events`: simulator events (``/sim/events``), scenario events
  (``/scenario/events``) and the states of a run;
- :mod:`.breakdown`: the final score and the penalty events (``/score/*``).
"""
from isle_academy_ros.interfaces.breakdown import FinalBreakdown, MetricLine, PenaltyEvent, \
    PenaltyLine
from isle_academy_ros.interfaces.codec import CorridorError, decode, encode, from_text, to_text
from isle_academy_ros.interfaces.events import TERMINAL_STATES, RunState, ScenarioEvent, \
    ScenarioEventType, SimEvent, SimEventType
from isle_academy_ros.interfaces.scene import PlacedProp, PropRole, PropShape, Scene

__all__ = ['FinalBreakdown', 'MetricLine', 'PenaltyEvent', 'PenaltyLine', 'CorridorError',
           'decode', 'encode', 'from_text', 'to_text', 'TERMINAL_STATES', 'RunState',
           'ScenarioEvent', 'ScenarioEventType', 'SimEvent', 'SimEventType', 'PlacedProp',
           'PropRole', 'PropShape', 'Scene']
