"""docs/interfaces.md stays true: every topic the running graph creates and every
parameter its nodes declare is documented there."""
import re
import time

import pytest
from rcl_interfaces.srv import ListParameters

from isle_academy_ros.bringup.graph import GRAPH
from interface_doc import documented_subscriptions
from ros_harness import CONFIG, REPO

pytestmark = pytest.mark.graph

DOC = (REPO / 'docs' / 'interfaces.md').read_text()
#: Present on every rclpy node, not ours to document.
ROS_BUILTIN_TOPICS = {'/rosout', '/parameter_events'}
ROS_BUILTIN_PARAMETER_PREFIXES = ('qos_overrides.', 'start_type_description_service')


def documented_topic_patterns():
    names = set(re.findall(r'`(/[A-Za-z0-9_/<>]+)`', DOC))
    return [re.compile(re.sub(r'<[^>]+>', '[A-Za-z0-9_]+', name) + r'\Z') for name in names]


def undocumented(topics):
    patterns = documented_topic_patterns()
    return sorted(t for t in topics if t not in ROS_BUILTIN_TOPICS and
                  not any(p.match(t) for p in patterns) and not t.startswith('/test_'))


def test_the_pattern_check_catches_an_undocumented_topic():
    assert undocumented(['/PSM1/servo_jp', '/footpedals/clutch', '/vr/trackers/abc/pose']) == []
    assert undocumented(['/PSM1/secret_topic']) == ['/PSM1/secret_topic']


def stable_topics(observer, timeout_s=30.0, quiet_s=1.5):
    """The graph's topic names once no new one has appeared for ``quiet_s``."""
    deadline = time.monotonic() + timeout_s
    last, since = set(), time.monotonic()
    while time.monotonic() < deadline:
        now = {name for name, _ in observer.node.get_topic_names_and_types()}
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return last
        time.sleep(0.1)
    return last


def test_every_topic_and_parameter_of_the_running_graph_is_documented(launcher, observer,
                                                                       tmp_path):
    for node in GRAPH:
        params = [f'bag_root:={tmp_path}'] if node.executable == 'recorder' else []
        launcher.start(node.executable, param_files=[CONFIG / f for f in node.param_files],
                       params=params)
    wanted = {node.executable for node in GRAPH}
    assert observer.wait_for(lambda: wanted <= set(observer.node_names()), 60.0)
    topics = stable_topics(observer)
    assert '/score/final' in topics and '/PSM1/servo_jp' in topics
    assert undocumented(topics) == []

    # every subscription of every node is one the doc lists (the flood tests of
    # test/faults take their topics from the doc, so a new one cannot be missed there); the
    # recorder subscribes to whatever its `topics` parameter lists
    subscribed = {(topic, name) for name in wanted if name != 'recorder'
                  for topic, _ in observer.node.get_subscriber_names_and_types_by_node(name, '/')
                  if topic not in ROS_BUILTIN_TOPICS}
    documented = {(s.topic, s.node) for s in documented_subscriptions()}
    assert sorted(subscribed - documented) == [], 'subscribed, not in docs/interfaces.md'

    missing = {}
    for name in sorted(wanted):
        client = observer.node.create_client(ListParameters, f'/{name}/list_parameters')
        assert client.wait_for_service(timeout_sec=20.0), name
        future = client.call_async(ListParameters.Request())
        assert observer.wait_for(future.done, 20.0), name
        for parameter in future.result().result.names:
            if parameter.startswith(ROS_BUILTIN_PARAMETER_PREFIXES):
                continue
            if f'`{parameter}`' not in DOC:
                missing.setdefault(name, []).append(parameter)
    assert missing == {}
