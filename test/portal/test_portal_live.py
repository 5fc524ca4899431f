"""Live sessions on /live: the board's rules, and the live /score topics of a graph on
the same domain shown on the page."""
import json

import pytest
from portal_client import PortalClient
from starlette.testclient import TestClient

from isle_academy_ros.portal.app import PortalConfig, create_app
from isle_academy_ros.portal.live import LiveBoard
from isle_academy_ros.portal.live_node import LiveScores


def test_the_board_keeps_the_latest_total_and_freezes_it_at_the_final():
    board = LiveBoard(clock=lambda: 'now')
    board.on_status({'scenario': 'wrist_articulation_1', 'state': 'running',
                     'label': 'repetition 1 of 3'})
    board.on_total('wrist_articulation_1', 41.5)
    assert board.snapshot()[0].total == 41.5 and board.snapshot()[0].state == 'repetition 1 of 3'
    board.on_final({'scenario': 'wrist_articulation_1', 'state': 'passed', 'total': 88.0})
    board.on_total('wrist_articulation_1', 12.0)      # late stream sample: ignored
    live = board.snapshot()[0]
    assert (live.total, live.state, live.final) == (88.0, 'passed (final)', True)


@pytest.mark.graph
def test_the_live_page_shows_the_score_topics_of_a_graph_on_the_domain(ros_domain, observer,
                                                                       centre_store):
    from geometry_msgs.msg import Vector3Stamped
    from std_msgs.msg import String

    from isle_academy_ros.shell.qos import LATCHED, STREAM
    store, _ = centre_store
    live = LiveScores(domain_id=ros_domain)
    try:
        status = observer.publisher(String, '/scenario/status', LATCHED)
        total = observer.publisher(Vector3Stamped, '/score/total', STREAM)
        status.publish(String(data=json.dumps({'scenario': 'peg_transfer', 'state': 'running',
                                               'label': 'repetition 2 of 3'})))

        def sent():
            msg = Vector3Stamped()
            msg.header.frame_id = 'peg_transfer'
            msg.vector.x = 63.25
            total.publish(msg)
            rows = live.snapshot()
            return bool(rows) and rows[0].total == 63.25
        assert observer.wait_for(sent, 30.0), live.snapshot()
        with TestClient(create_app(PortalConfig(store, 'k', live=live)),
                        base_url='http://127.0.0.1') as http:
            client = PortalClient(http)
            client.login('ines')
            page = http.get('/live').text
            table = page.split('id="live"')[1]
            assert 'peg_transfer' in table and '63.25' in table and 'repetition 2 of 3' in table
            group = http.get('/groups/1').text.split('Live sessions now')[1]
            assert '63.25' in group and 'peg_transfer' in group
            PortalClient(http).login('alice')
            assert http.get('/live').status_code == 403
    finally:
        live.close()
