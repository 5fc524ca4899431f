"""One training session run headless and in lockstep: the graph's cores in one process.

The same pure modules the nodes wrap — the trainee (:mod:`isle_academy_ros.input`), the
pedal detector, the console control law, the PyBullet world, the scenario session and
the score keeper — are stepped on one simulated clock, so a session takes as long as
its computation, not as long as its simulated time: a cohort study (many trainees ×
runs × scenarios) runs several times faster than real time on a laptop.

What the graph does over topics is done here by direct calls, at the graph's rates:
physics and console at the world's ``physics_rate_hz`` (1 kHz), arm state to the console
and the score at arm_sim's ``publish_rate_hz``, the trainee and its devices at its ``rate_hz``
(90 Hz), the scene-rate checks (instruments in view) at arm_sim's ``scene_rate_hz`` and
the scenario's camera check at its ``camera_check_rate_hz``. Two shortcuts, both exact
inverses in the graph: the hands go to the console in ``HRSV`` (the graph maps them to
``vr_world`` and back), and the soles go to the pedal detector in the ``console`` frame
(the graph maps them through the foot trackers and back). Every core is built from the
same parameter files as its node (:class:`~isle_academy_ros.bringup.composition.Composition`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

from isle_academy_ros.analytics.score_keeper import ScoreKeeper
from isle_academy_ros.bringup.composition import Composition
from isle_academy_ros.config import share_path
from isle_academy_ros.control.console import PEDALS, Console, console_config
from isle_academy_ros.geometry import inverse
from isle_academy_ros.input.observation import SceneView
from isle_academy_ros.input.skill import TRAIT_LEVEL_PREFIX, skill_from_parameters
from isle_academy_ros.input.trainee import DEVICE_RATE_HZ, Trainee, hand_homes_from_parameters
from isle_academy_ros.input.vr_mapping import gripper_from_trigger
from isle_academy_ros.interfaces.events import FOLLOWING, ScenarioEvent
from isle_academy_ros.pedals.detection import PedalDetector, detector_config
from isle_academy_ros.pedals.layout import load_pedal_layout
from isle_academy_ros.robot.arms import PSM_ARMS
from isle_academy_ros.robot.kinematics import ECM_SCOPE_TIPS
from isle_academy_ros.scenarios.definition import definition_to_json, load_scenario, \
    scenario_path
from isle_academy_ros.scenarios.session import CAMERA_CHECK_RATE_HZ, RESETTING, \
    STATUS_RATE_HZ, TERMINAL_STATES, ScenarioSession
from isle_academy_ros.simulation.camera import camera_from_parameters
from isle_academy_ros.simulation.world import SCENE_RATE_HZ, World, world_config
from isle_academy_ros.simulation.world_config import STATE_RATE_HZ

__all__ = ['SessionSetup', 'run_session']

#: The scenario starts after the arms have settled on their home poses (s).
START_AFTER_S = 0.5


@dataclass(frozen=True)
class SessionSetup:
    """One session: ``scenario`` (a file name under the configuration's ``scenarios/``);
    the trainee's ``level`` (0 novice .. 1 expert), ``run`` (1-based, of this scenario),
    the practice model's ``learning_rate`` and the person's ``seed`` (None: as in
    ``trainee.yaml``, like ``bringup --trainee-param``); ``trait_levels``: (trait, level)
    pairs, each trait's own level (``trait_level.<trait>``); ``time_limit_s`` (None: the
    scenario's own; like ``bringup --time-limit-s``); ``config_dir``: the parameter files
    (empty: the package's ``config/``)."""
    scenario: str
    level: float | None = None
    run: int | None = None
    learning_rate: float | None = None
    seed: int | None = None
    trait_levels: tuple[tuple[str, float], ...] = ()
    time_limit_s: float | None = None
    config_dir: str = ''

    def composition(self) -> Composition:
        trainee = {name: value for name, value in (
            ('skill.level', self.level), ('practice.run', self.run),
            ('practice.learning_rate', self.learning_rate), ('skill.seed', self.seed))
            if value is not None}
        trainee.update((f'{TRAIT_LEVEL_PREFIX}{name}', float(level))
                       for name, level in self.trait_levels)
        manager = {} if self.time_limit_s is None else {'time_limit_s': self.time_limit_s}
        directory = Path(self.config_dir) if self.config_dir else share_path('config')
        return Composition(directory, {'trainee': trainee, 'scenario_manager': manager})


class _Every:
    """True once every ``period_ns`` of simulated time."""

    def __init__(self, period_s: float) -> None:
        self.period_ns, self.next_ns = int(round(period_s * 1e9)), 0

    def due(self, now_ns: int) -> bool:
        if now_ns < self.next_ns:
            return False
        self.next_ns = max(self.next_ns + self.period_ns, now_ns)
        return True


def run_session(setup: SessionSetup, on_joints=None) -> dict:
    """Run ``setup`` to its end; the final breakdown (as on ``/score/final``), with the
    session's simulated length in ``session_s``. ``on_joints(arm, q, time_ns)``, if
    given, sees every instrument's joint positions at the state rate (what arm_sim
    publishes on ``/<PSM>/measured_js``)."""
    lockstep = _Lockstep(setup.scenario, setup.composition(), on_joints)
    try:
        return lockstep.run()
    finally:
        lockstep.world.close()


class _Lockstep:
    """The cores of one session, each built as its node builds it."""

    def __init__(self, scenario: str, composition: Composition, on_joints=None) -> None:
        sim = composition.parameters('arm_sim')
        control = composition.parameters('ik_controller')
        person = composition.parameters('trainee')
        pedals = composition.parameters('pedal_detector')
        manager = composition.parameters('scenario_manager')
        directory = manager('scenario_dir', '') or composition.path('scenarios')
        definition = load_scenario(scenario_path(scenario, directory))
        if manager('time_limit_s', 0.0) > 0:
            definition = replace(definition, time_limit_s=float(manager('time_limit_s')))
        cart = composition.cart()
        self.world = World(world_config(
            sim, psm_urdf=share_path('urdf', 'psm.urdf'), ecm_urdf=share_path('urdf', 'ecm.urdf'),
            bases=cart.bases, ecm_joint_positions=cart.ecm_joint_positions))
        self.rates_hz = {'physics': self.world.config.physics_rate_hz,
                         'state': float(sim('publish_rate_hz', STATE_RATE_HZ)),
                         'trainee': float(person('rate_hz', DEVICE_RATE_HZ)),
                         'scene': float(sim('scene_rate_hz', SCENE_RATE_HZ)),
                         'camera': float(manager('camera_check_rate_hz', CAMERA_CHECK_RATE_HZ)),
                         'judge': float(manager('status_rate_hz', STATUS_RATE_HZ))}
        self.session = ScenarioSession(definition)
        self.console = Console(console_config(control, cart.bases))
        self.keeper = ScoreKeeper()
        self.keeper.on_definition(json.dumps(definition_to_json(definition)))
        layout = load_pedal_layout(pedals('layout_file', '') or composition.path('pedals.yaml'))
        self.detector = PedalDetector(layout, detector_config(pedals.values, source=str(
            composition.path('pedal_detector.yaml'))))
        skill, _ = skill_from_parameters(person)
        homes = hand_homes_from_parameters(person)
        self.trainee = Trainee(skill, layout, homes['right'], homes['left'])
        self.view = SceneView()
        self.camera = camera_from_parameters(sim)
        self.pedals_shown: set[str] = set()
        self.drives: str | None = None    # the PSM the right master was last seen following
        self.scope_deg = self.console.scope_deg
        self.scene = None
        self.ended_ns = None
        self.on_joints = on_joints

    # -- the graph's edges, as calls --------------------------------------------------
    def _scenario_events(self, events: list[ScenarioEvent]) -> None:
        for event in events:
            self.keeper.on_scenario_event(event)
        scene = self.session.scene()
        if events and scene != self.scene:            # as scenario_manager: on change only
            self.scene = scene
            self.world.set_scene(scene)
            self.view.set_scene(scene)
        if self.session.state in TERMINAL_STATES and self.ended_ns is None:
            self.ended_ns = self.world.time_ns

    def _console_outputs(self, outputs) -> None:
        now = self.world.time_ns
        for out in outputs:
            if out.kind == 'servo_jp':
                self.world.set_joint_setpoint(out.arm, out.value)
            elif out.kind == 'jaw':
                self.world.set_jaw_setpoint(out.arm, out.value)
            elif out.kind == 'ecm_servo_jp':
                self.world.set_joint_setpoint('ECM', out.value)
            elif out.kind == 'state' and out.arm[0] == 'MTMR' and out.value == FOLLOWING:
                self.drives = out.arm[1]           # as /MTMR_<PSM>/following shows it
            elif out.kind == 'scope':
                self.scope_deg = int(out.value)
                self._scenario_events(self.session.on_scope(self.scope_deg, now))

    def _pedal_events(self, events) -> None:
        now = self.world.time_ns
        for event in events:
            value = int(event.value)
            if event.pedal in PEDALS:             # the ones ik_controller subscribes to
                self._console_outputs(self.console.pedal(event.pedal, value))
            if value == 1:
                self.pedals_shown.add(event.pedal)
            else:
                self.pedals_shown.discard(event.pedal)
            self._scenario_events(self.session.on_pedal(event.pedal, value == 1, now))
            self.keeper.on_pedal(event.pedal, [value], now)

    def _trainee_tick(self, dt: float) -> None:
        now, t_s = self.world.time_ns, self.world.time_ns / 1e9
        for name, T in self.world.prop_poses().items():
            self.view.move_prop(name, T[:3, 3], T[:3, :3])
        ecm = self.world.arm_state('ECM').tip_world
        tip = self.world.arm_state(self.session.instrument).tip_world
        obs = self.view.observe(self.session.status(now), ecm, inverse(ecm) @ tip,
                                self.scope_deg, self.pedals_shown, self.drives)
        devices = self.trainee.step(dt, obs)
        for mtm, hand, trigger in (('MTMR', devices.right_hand, devices.right_trigger),
                                   ('MTML', devices.left_hand, devices.left_trigger)):
            self._console_outputs(self.console.master(mtm, hand, now, now))
            self.console.gripper(mtm, gripper_from_trigger(trigger), now)
            self.keeper.on_master(mtm, hand[:3, 3], now)
        for foot, sole in (('left', devices.left_sole), ('right', devices.right_sole)):
            self._pedal_events(self.detector.update_foot(foot, t_s, *sole[:3, 3]))
        self._pedal_events(self.detector.tick(t_s))

    def _state_tick(self) -> None:
        now = self.world.time_ns
        for arm in (*PSM_ARMS, 'ECM'):
            state = self.world.arm_state(arm)
            q = state.position
            if arm == 'ECM' or self.console.needs_measured(arm):    # as ik_controller
                self.console.measured_joints(arm, state.setpoint, now)
            if arm in PSM_ARMS:
                self.keeper.on_joints(arm, q, now)
                if self.on_joints is not None:
                    self.on_joints(arm, q, now)
        if self.session.needs_tip:
            tip = self.world.arm_state(self.session.instrument).tip_world
            self._scenario_events(self.session.on_tip_pose(tip, now))

    def _scene_tick(self) -> None:
        now = self.world.time_ns
        ecm = self.world.arm_state('ECM').tip_world
        for arm in PSM_ARMS:
            tip = self.world.arm_state(arm).tip_world
            seen = self.camera.in_view(ecm @ ECM_SCOPE_TIPS[self.scope_deg], tip[:3, 3])
            self.keeper.on_in_view(arm, seen, now)

    # -- the clock ------------------------------------------------------------------------
    def run(self) -> dict:
        world, rates = self.world, self.rates_hz
        state, trainee, scene = _Every(1.0 / rates['state']), \
            _Every(1.0 / rates['trainee']), _Every(1.0 / rates['scene'])
        camera, judge = _Every(1.0 / rates['camera']), _Every(1.0 / rates['judge'])
        limit_ns = int((START_AFTER_S + self.session.definition.time_limit_s + 5.0) * 1e9)
        started = False
        for out in self.console.announcements():
            self._console_outputs([out])
        while world.time_ns < limit_ns:
            now = world.time_ns
            if not started and now >= START_AFTER_S * 1e9:
                started = True
                self._scenario_events(self.session.start(now))
            if state.due(now):
                self._state_tick()
            if trainee.due(now):
                self._trainee_tick(1.0 / rates['trainee'])
            if scene.due(now):
                self._scene_tick()
            if camera.due(now) and self.session.step is not None:
                self._scenario_events(self.session.on_camera_pose(
                    world.arm_state('ECM').tip_world, now))
            if judge.due(now):
                self._scenario_events(self.session.tick(now))
            self._console_outputs(self.console.cycle(now))
            for event in world.step():
                self.keeper.on_sim_event(event)
                self._scenario_events(self.session.on_contact(event, world.time_ns))
            if self.ended_ns is not None and world.time_ns > self.ended_ns + \
                    2 * state.period_ns:
                break
        self._state_tick()                   # samples stamped at/after the end
        final = self.keeper.finish() or self.keeper.final
        if final is None:                    # never started or never ended
            self._scenario_events(self.session.abort(world.time_ns, 'session time cap'))
            self._state_tick()
            final = self.keeper.finish() or self.keeper.final
        return {**final, 'session_s': round(self.session.elapsed_s(world.time_ns), 3)}
