"""Props on the web console in headless Chromium against real nodes on a domain of their
own: Sea Spikes 1's spike drawn from its OBJ file where PyBullet has it (served by the
bridge behind the token, no path out of the meshes folder), and a Ring Tower Transfer
tower, torn off its weld by an outside process driving PSM1, following its pose on the
page as it falls."""
import http.client
import json
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from browser import Browser, browser_available
from console_graph import WAIT_S, open_page
from isle_academy_ros.interfaces.codec import to_text
from isle_academy_ros.scenarios.definition import load_scenario, scene_for_repetition
from isle_academy_ros.shell.messages import joint_state, pose_to_matrix
from isle_academy_ros.shell.qos import EVENTS, LATCHED
from ros_harness import CONFIG, wait_until

pytestmark = [pytest.mark.graph, pytest.mark.browser]

MESH = CONFIG / 'scenarios' / 'meshes' / 'sea_spike.obj'
JOINTS = ('outer_yaw', 'outer_pitch', 'outer_insertion', 'outer_roll', 'outer_wrist_pitch',
          'outer_wrist_yaw')
PSM_HOME = np.array([0.0, 0.0, 0.12, 0.0, 0.0, 0.0])   # config/arm_sim.yaml
#: Straight in from home the jaws meet the top of Ring Tower Transfer 1's start tower
#: (repetition 1) near 0.18 m of insertion, tear it off its weld and by 0.21 m have laid
#: it down beside the ring (checked in PyBullet; the table is reached near 0.22 m).
TOPPLING_INSERTION_M = 0.212
#: How the tower falls depends on the insertion's speed (checked in PyBullet, one command
#: every 12-16 physics steps of 1 ms: laid down 22-26 mm from its place; 20-28 steps: it
#: mostly rolls 22-25 cm across the table, at 28-30 it stays leaning, and with a command every
#: 20 steps exactly it is pressed through the table): the test steps on 3 states of
#: STATE_RATE_HZ (12 ms and the observer's latency), and asserts the tower moved, not how
#: it lies.
STATES_PER_STEP = 3
#: arm_sim's state rate in these tests (its default is 100 Hz): the finer pacing above.
STATE_RATE_HZ = 250.0


def start_graph(launcher, tmp: Path, *, scenario: str | None) -> str:
    """arm_sim and the bridge, plus the scenario manager on ``scenario`` (started at
    once) when given; the console URL with its token."""
    why = browser_available()
    if why:
        pytest.skip(why)
    url_file = tmp / 'console_url.txt'
    launcher.start('arm_sim', param_files=[CONFIG / 'arm_sim.yaml', CONFIG / 'cart.yaml'],
                   params=[f'publish_rate_hz:={STATE_RATE_HZ}'])
    if scenario is not None:
        launcher.start('scenario_manager', params=[f'scenario:={scenario}', 'autostart:=true'])
    launcher.start('bridge', params=['port:=0', f'url_file:={url_file}'])
    assert wait_until(url_file.is_file, 60.0), 'the bridge did not start'
    return url_file.read_text().strip()


def obj_triangles(path: Path) -> tuple[np.ndarray, int]:
    """The file's vertices (m) and its number of triangles (each n-gon makes n − 2)."""
    vertices, triangles = [], 0
    for line in path.read_text().splitlines():
        words = line.split()
        if words[:1] == ['v']:
            vertices.append([float(w) for w in words[1:4]])
        elif words[:1] == ['f']:
            triangles += len(words) - 3
    return np.array(vertices), triangles


def get(base: str, path: str) -> tuple[int, bytes]:
    host, port = base.removeprefix('http://').split(':')
    connection = http.client.HTTPConnection(host, int(port), timeout=10)
    try:
        connection.request('GET', path)   # sent as written: no client-side normalising
        response = connection.getresponse()
        return response.status, response.read()
    finally:
        connection.close()


PROP_STATE = """((name) => {
  const o = consoleApp.scene.props.get(name);
  if (!o) return null;
  o.updateWorldMatrix(true, false);
  const g = o.geometry; const p = g.getAttribute('position'); const v = o.position.clone();
  const lo = [Infinity, Infinity, Infinity]; const hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < p.count; i++) {
    v.fromBufferAttribute(p, i).applyMatrix4(o.matrixWorld);
    [v.x, v.y, v.z].forEach((c, k) => { lo[k] = Math.min(lo[k], c); hi[k] = Math.max(hi[k], c); });
  }
  g.computeBoundingBox();
  const b = g.boundingBox;
  return { mesh: o.userData.mesh || null, vertices: p.count, world_min: lo, world_max: hi,
           local_min: [b.min.x, b.min.y, b.min.z], local_max: [b.max.x, b.max.y, b.max.z],
           position: o.position.toArray(), quaternion: o.quaternion.toArray(),
           scale: o.scale.toArray(), in_scene: o.parent === consoleApp.scene.propGroup };
})"""


def prop_state(page, name: str) -> dict | None:
    return page.evaluate(f'{PROP_STATE}({json.dumps(name)})')


def test_a_mesh_prop_is_drawn_from_its_obj_file_where_pybullet_has_it(launcher, observer,
                                                                     tmp_path):
    markers = observer.collect(MarkerArray, '/sim/scene_markers')
    url = start_graph(launcher, tmp_path, scenario='sea_spikes_1')
    base, token = url.split('/?token=')
    # The meshes folder, read-only behind the token, nothing outside it.
    status, body = get(base, f'/meshes/sea_spike.obj?token={token}')
    assert (status, body) == (200, MESH.read_bytes())
    assert get(base, '/meshes/sea_spike.obj')[0] == 403
    assert get(base, '/meshes/sea_spike.obj?token=wrong')[0] == 403
    for outside in ('/meshes/../sea_spikes_1.yaml', '/meshes/%2e%2e/sea_spikes_1.yaml',
                    '/meshes/..%2f..%2fbridge.yaml', '/meshes//etc/passwd', '/meshes/'):
        assert get(base, f'{outside}?token={token}')[0] == 404, outside

    def spike_marker():
        found = [m for m in (markers[-1][1].markers if markers else []) if m.text == 'spike']
        return found[0] if found else None
    assert wait_until(lambda: spike_marker() is not None, 30.0), 'PyBullet has no spike'
    marker = spike_marker()
    T_world_spike = pose_to_matrix(marker.pose)   # PyBullet's body pose
    scale = np.array([marker.scale.x, marker.scale.y, marker.scale.z])
    vertices, triangles = obj_triangles(MESH)
    world = (T_world_spike[:3, :3] @ (vertices * scale).T).T + T_world_spike[:3, 3]

    page = Browser()
    try:
        open_page(page, SimpleNamespace(url=url), drive=False)
        page.wait_for("consoleApp.scene.props.has('spike') && "
                      "consoleApp.scene.props.get('spike').userData.mesh === 'loaded'", WAIT_S)
        spike = prop_state(page, 'spike')
        print('page spike:', spike)
        assert spike['in_scene']
        assert spike['vertices'] == 3 * triangles       # the file's triangles, not a box (24)
        np.testing.assert_allclose(spike['local_min'], (vertices * scale).min(axis=0), atol=1e-7)
        np.testing.assert_allclose(spike['local_max'], (vertices * scale).max(axis=0), atol=1e-7)
        np.testing.assert_allclose(spike['scale'], scale)
        np.testing.assert_allclose(spike['world_min'], world.min(axis=0), atol=1e-5)
        np.testing.assert_allclose(spike['world_max'], world.max(axis=0), atol=1e-5)
        # A mesh the bridge cannot give stays the fallback box.
        page.evaluate("""consoleApp.scene.setScene({props: [{name: 'lost', role: 'target',
            shape: 'mesh', mesh_path: '/nowhere/meshes/missing.obj', size_m: [0.01, 0.02, 0.03],
            position_m: [0, 0, 0], orientation_xyzw: [0, 0, 0, 1]}]})""")
        page.wait_for("consoleApp.scene.props.get('lost').userData.mesh === 'failed'", WAIT_S)
        lost = prop_state(page, 'lost')
        assert lost['vertices'] == 24
        np.testing.assert_allclose(lost['local_max'], [0.005, 0.01, 0.015], atol=1e-9)
    finally:
        page.close()


def z_axis_up(pose) -> float:
    """The world z component of the prop's own z axis: 1 upright, 0 lying down."""
    return float(pose_to_matrix(pose)[2, 2])


def test_a_torn_off_tower_follows_its_simulated_pose_on_the_page(launcher, observer, tmp_path):
    # No scenario manager: its run would fail on tower_detached and empty the scene at
    # once; the test places repetition 1 of Ring Tower Transfer 1 itself.
    tower = observer.collect(PoseStamped, '/sim/props/start_tower/pose')
    events = observer.collect(String, '/sim/events', EVENTS)
    states = observer.collect(JointState, '/PSM1/measured_js')
    url = start_graph(launcher, tmp_path, scenario=None)
    scene = scene_for_repetition(
        load_scenario(CONFIG / 'scenarios' / 'ring_tower_transfer_1.yaml'), 0)
    observer.publisher(String, '/scenario/scene', LATCHED).publish(String(data=to_text(scene)))
    assert wait_until(lambda: tower and states, 30.0), 'arm_sim publishes no tower pose'
    assert z_axis_up(tower[-1][1].pose) > 0.999

    page = Browser()
    try:
        open_page(page, SimpleNamespace(url=url), drive=False)
        page.wait_for("consoleApp.latest['/sim/props/start_tower/pose'] !== undefined", WAIT_S)
        upright = prop_state(page, 'start_tower')
        np.testing.assert_allclose(upright['position'], scene.prop('start_tower').position_m,
                                   atol=5e-4)

        # Straight in, 0.4 mm a step paced on the simulation's state stream (STATE_RATE_HZ): one
        # step per STATES_PER_STEP states, about 3 cm/s.
        servo = observer.publisher(JointState, '/PSM1/servo_jp')
        steps = int((TOPPLING_INSERTION_M - PSM_HOME[2]) / 0.0004)
        for k in range(1, steps + 1):
            q = PSM_HOME.copy()
            q[2] += (TOPPLING_INSERTION_M - PSM_HOME[2]) * k / steps
            seen = len(states)
            servo.publish(joint_state(JOINTS, observer.node.get_clock().now().to_msg(), q))
            assert wait_until(lambda n=seen: len(states) >= n + STATES_PER_STEP, 5.0)
        detached = [json.loads(m.data) for _, m in list(events)]
        detached = [e for e in detached if e['type'] == 'tower_detached']
        assert detached and detached[0]['body'] == 'start_tower', 'the weld held'
        start = np.array(scene.prop('start_tower').position_m)
        assert wait_until(lambda: np.linalg.norm(
            pose_to_matrix(tower[-1][1].pose)[:3, 3] - start) > 5e-3, WAIT_S), \
            'the torn-off tower did not move'

        def settled():
            now = time.monotonic_ns()
            recent = [pose_to_matrix(m.pose)[:3, 3] for t, m in list(tower)[-400:]
                      if now - t < 0.5e9]
            return len(recent) > 20 and float(np.ptp(np.array(recent), axis=0).max()) < 1e-4
        assert wait_until(settled, WAIT_S), 'the tower did not come to rest'
        last = tower[-1][1].pose
        p, o = last.position, last.orientation
        expected_position = np.array([p.x, p.y, p.z])
        expected_quaternion = np.array([o.x, o.y, o.z, o.w])

        def page_matches():
            state = prop_state(page, 'start_tower')
            return (np.linalg.norm(np.array(state['position']) - expected_position) < 5e-4
                    and abs(float(np.dot(state['quaternion'], expected_quaternion))) > 0.9999)
        assert wait_until(page_matches, WAIT_S), (prop_state(page, 'start_tower'), last)
        fallen = prop_state(page, 'start_tower')
        print('tower on the page: upright', upright['position'], 'fallen', fallen['position'],
              'quaternion', fallen['quaternion'])
        assert np.linalg.norm(np.array(fallen['position']) - upright['position']) > 5e-3
    finally:
        page.close()
