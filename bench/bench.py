"""make bench: the hot paths of the graph, each as a ratio to a baseline timed in the
same run on the same machine (absolute numbers drift with load; ratios much less).

- physics: stepping the busiest scene (both arms, Wrist Articulation props, contact
  monitoring) against stepping the bare arms with PyBullet alone; and the real-time
  factor at 1 kHz.
- IK: one warm-started Newton-Raphson solve against one FK + Jacobian evaluation.
- scoring: the final recompute per joint sample against one link-frames evaluation.
"""
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)

from isle_academy_ros.analytics.scoring import SessionScorer  # noqa: E402
from isle_academy_ros.control.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters  # noqa: E402
from isle_academy_ros.control.ik import IKSolver  # noqa: E402
from isle_academy_ros.control.kinematics import PSM_CHAIN, forward_kinematics, \
    forward_kinematics_and_body_jacobian, link_frames  # noqa: E402
from isle_academy_ros.scenarios.definition import load_scenario, scene_for_repetition  # noqa: E402
from isle_academy_ros.simulation.world import World, WorldConfig  # noqa: E402

SCENARIO = REPO / 'config' / 'scenarios' / 'wrist_articulation_1.yaml'


def best_of(function, repeats=5):
    """The fastest of ``repeats`` timings (s) of ``function()``."""
    timings = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        timings.append(time.perf_counter() - start)
    return min(timings)


def physics(steps=3000):
    cart = cart_from_parameters(CART_PARAMETER_DEFAULTS.__getitem__)
    config = WorldConfig(REPO / 'urdf' / 'psm.urdf', REPO / 'urdf' / 'ecm.urdf', cart.bases)
    busy = World(config)
    busy.set_scene(scene_for_repetition(load_scenario(SCENARIO), 0))
    bare = World(config)
    contacts = []

    def run_busy():
        for k in range(steps):
            t = k / 1000.0
            for arm, sign in (('PSM1', 1.0), ('PSM2', -1.0)):
                if k % 5 == 0:  # 200 Hz commands, as ik_controller sends them
                    busy.set_joint_setpoint(arm, [0.15 * math.sin(t) * sign,
                                                  0.1 * math.sin(2 * t), 0.16 + 0.03 *
                                                  math.sin(3 * t), 0.5 * t, 0.2, -0.2])
            contacts.extend(busy.step())

    def run_bare():
        for _ in range(steps):
            bare.client.stepSimulation()
    busy_s, bare_s = best_of(run_busy, 3), best_of(run_bare, 3)
    busy.close()
    bare.close()
    return {'busy scene steps/s': steps / busy_s, 'bare arms steps/s': steps / bare_s,
            'ratio busy/bare time': busy_s / bare_s,
            'real-time factor at 1 kHz': steps / busy_s / 1000.0,
            'contact events seen': len(contacts)}


def inverse_kinematics(cycles=1000, rate_hz=200.0):
    solver = IKSolver(PSM_CHAIN, max_iterations=20, position_tolerance_m=1e-5,
                      orientation_tolerance_rad=1e-4)
    times = np.arange(cycles) / rate_hz
    path = np.array([[0.3 * math.sin(0.5 * t), 0.2 * math.sin(0.3 * t),
                      0.15 + 0.05 * math.sin(0.7 * t), math.sin(0.2 * t),
                      0.4 * math.sin(0.9 * t), 0.3 * math.sin(1.1 * t)] for t in times])
    targets = [forward_kinematics(PSM_CHAIN, q) for q in path]
    step = np.array([1.5, 1.5, 0.15, 3.0, 3.0, 3.0]) / rate_hz
    durations = []
    q = path[0]
    for target in targets:
        start = time.perf_counter()
        q = solver.solve(target, q, max_joint_step=step).q
        durations.append(time.perf_counter() - start)
    baseline = best_of(lambda: [forward_kinematics_and_body_jacobian(PSM_CHAIN, p)
                                for p in path]) / cycles
    mean = statistics.fmean(durations)
    return {'IK solve µs (mean)': mean * 1e6,
            'IK solve µs (p99)': float(np.percentile(durations, 99)) * 1e6,
            'FK+Jacobian µs (baseline)': baseline * 1e6, 'ratio IK/FK+J': mean / baseline,
            'share of a 200 Hz cycle': mean * rate_hz}


def scoring(samples=2000):
    definition = load_scenario(SCENARIO)
    rng = np.random.default_rng(0)
    qs = [np.array([0.1, 0.1, 0.15, 0.0, 0.0, 0.0]) + rng.normal(0, 0.01, 6)
          for _ in range(samples)]

    def final():
        scorer = SessionScorer(definition, lambda q: link_frames(PSM_CHAIN, q))
        scorer.on_scenario_event({'type': 'started', 'stamp_ns': 0})
        for k, q in enumerate(qs):
            scorer.on_joint_positions('PSM1', q, k * 10_000_000)
        scorer.on_scenario_event({'type': 'passed', 'stamp_ns': samples * 10_000_000})
    total = best_of(final, 3)
    baseline = best_of(lambda: [link_frames(PSM_CHAIN, q) for q in qs], 3)
    return {'score µs per sample (live + final)': total / samples * 1e6,
            'link frames µs (baseline)': baseline / samples * 1e6,
            'ratio score/link frames': total / baseline}


def main():
    for name, bench in (('physics', physics), ('inverse kinematics', inverse_kinematics),
                        ('scoring', scoring)):
        print(f'== {name}')
        for key, value in bench().items():
            print(f'  {key:<36} {value:12.3f}')


if __name__ == '__main__':
    main()
