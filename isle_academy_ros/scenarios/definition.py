"""Scenario files: loading, validation, and the props of each repetition in the world.

A façade over the three modules that hold these concerns, so that every name stays
importable from here:

- :mod:`isle_academy_ros.scenarios.model`: the frozen dataclasses and the constants;
- :mod:`isle_academy_ros.scenarios.loader`: YAML parsing and validation (errors name file
  and field), the scenario files of a directory and their menu;
- :mod:`isle_academy_ros.scenarios.placement`: the props of a repetition in the world,
  the empty scene, and the definition as JSON and back.
"""
from __future__ import annotations

from isle_academy_ros.scenarios.loader import MESH_DIRECTORY, MIN_WIRE_SEGMENT_M, \
    list_scenarios, load_scenario, scenario_menu, scenario_path
from isle_academy_ros.scenarios.model import FAILURE_EVENTS, PENALTY_METRICS, ROLES, SHAPES, \
    STEP_KINDS, EconomyScoring, MetricRule, Penalty, Prop, ScenarioDefinition, Step, TimeScoring
from isle_academy_ros.scenarios.placement import definition_from_json, definition_to_json, \
    empty_scene, scene_for_repetition

__all__ = ['Prop', 'Step', 'Penalty', 'MetricRule', 'TimeScoring', 'EconomyScoring',
           'ScenarioDefinition', 'load_scenario', 'scenario_path', 'list_scenarios',
           'scenario_menu',
           'scene_for_repetition', 'empty_scene', 'definition_to_json', 'definition_from_json', 'SHAPES',
           'ROLES', 'STEP_KINDS', 'FAILURE_EVENTS', 'PENALTY_METRICS',
           'MESH_DIRECTORY', 'MIN_WIRE_SEGMENT_M']
