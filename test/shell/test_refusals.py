"""Refused input is reported once a second per topic, however many topics flood at once."""
from isle_academy_ros.shell.refusals import RefusalLog


def test_each_topic_has_its_own_second_and_the_silent_ones_are_counted():
    said, now = [], [0.0]
    log = RefusalLog(said.append, period_s=1.0, clock=lambda: now[0])
    for step in range(250):                       # 2.5 s of two topics at 100 Hz
        now[0] = step * 0.01
        log.refused('/a', 'NaN')
        log.refused('/b', 'wrong frame')
    assert said == ['/a ignored: NaN', '/b ignored: wrong frame',
                    '/a ignored: NaN (99 more refused in the last 1.0 s)',
                    '/b ignored: wrong frame (99 more refused in the last 1.0 s)',
                    '/a ignored: NaN (99 more refused in the last 1.0 s)',
                    '/b ignored: wrong frame (99 more refused in the last 1.0 s)']
