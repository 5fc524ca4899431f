"""docs/interfaces.md stays true for the bridge: every topic it creates and every parameter
it declares is documented there (the graph-wide check covers the nodes of GRAPH only)."""
import re
import time

import pytest
from rcl_interfaces.srv import ListParameters

from browser import WEB
from interface_doc import documented_subscriptions
from ros_harness import REPO

pytestmark = pytest.mark.graph

DOC = (REPO / 'docs' / 'interfaces.md').read_text()


def documented(topic: str) -> bool:
    names = set(re.findall(r'`(/[A-Za-z0-9_/<>]+)`', DOC))
    return any(re.fullmatch(re.sub(r'<[^>]+>', '[A-Za-z0-9_]+', n), topic) for n in names)


def test_every_topic_and_parameter_of_the_bridge_is_documented(launcher, observer, tmp_path):
    if not (WEB / 'dist' / 'app.js').is_file():
        pytest.skip('the page is not built (make console-web)')
    launcher.start('bridge', params=['port:=0', f'url_file:={tmp_path / "url"}'])
    assert observer.wait_for(lambda: 'bridge' in observer.node_names(), 60.0)
    time.sleep(2.0)
    topics = {name for name, _ in observer.node.get_topic_names_and_types()}
    ours = {t for t in topics if t not in ('/rosout', '/parameter_events')}
    assert '/console/bridge/refusals' in ours and '/MTMR/measured_cp' in ours
    assert sorted(t for t in ours if not documented(t)) == []
    # what it subscribes to is what docs/interfaces.md says (the flood tests read it there)
    subscribed = {t for t, _ in observer.node.get_subscriber_names_and_types_by_node(
        'bridge', '/') if t not in ('/rosout', '/parameter_events')}
    listed = {s.topic for s in documented_subscriptions() if s.node == 'bridge'}
    assert sorted(subscribed - listed) == [], 'subscribed, not in docs/interfaces.md'
    client = observer.node.create_client(ListParameters, '/bridge/list_parameters')
    assert client.wait_for_service(timeout_sec=20.0)
    future = client.call_async(ListParameters.Request())
    assert observer.wait_for(future.done, 20.0)
    names = [n for n in future.result().result.names
             if not n.startswith(('qos_overrides.', 'start_type_description_service',
                                  'use_sim_time'))]
    assert set(names) >= {'host', 'port', 'token', 'https', 'cert_dir', 'url_file'}
    assert [n for n in names if f'`{n}`' not in DOC] == []
