"""Foot trackers and pedal detection.

Pure cores (no rclpy): :mod:`.layout` (the pedal block as data, ``config/pedals.yaml``),
:mod:`.trackers` (tracker health, vr_world → console sole poses), :mod:`.detection`
(press / release / quick tap with hysteresis and debounce), :mod:`.minimap` (the top-view
picture of the block and the feet, numpy only) and :mod:`.click_sound`. The nodes
``feet_trackers_node`` and ``pedal_detector_node`` wire them to topics.
"""
from isle_academy_ros.pedals.detection import (CalibrationError, DetectorConfig, PedalDetector,
                                               PedalEvent, PedalValue, detector_config)
from isle_academy_ros.pedals.layout import (CONSOLE_FRAME, FOOT_NAMES, REQUIRED_PEDALS, Pedal,
                                            PedalLayout, load_pedal_layout, parse_pedal_layout)
from isle_academy_ros.pedals.trackers import (VR_FRAME, ConsolePlacement, FeetTrackersConfig,
                                              FootFrames, Level, RejectedSample, SoleOffset,
                                              TrackerHealth, TrackerMonitor, TrackerState,
                                              feet_trackers_config, foot_topic,
                                              load_feet_trackers_config, status_name,
                                              tracker_topic)

__all__ = [
    'CalibrationError', 'DetectorConfig', 'PedalDetector', 'PedalEvent', 'PedalValue',
    'detector_config', 'CONSOLE_FRAME', 'FOOT_NAMES', 'REQUIRED_PEDALS', 'Pedal', 'PedalLayout',
    'load_pedal_layout', 'parse_pedal_layout', 'VR_FRAME', 'ConsolePlacement',
    'FeetTrackersConfig', 'FootFrames', 'Level', 'RejectedSample', 'SoleOffset',
    'TrackerHealth', 'TrackerMonitor', 'TrackerState', 'feet_trackers_config',
    'load_feet_trackers_config', 'foot_topic', 'status_name', 'tracker_topic',
]
