"""The fuzz suite's own machinery: the per-parse time limit catches a hang and gives
pytest-timeout its alarm back; a refusal must name the file."""
import signal
import time

import pytest
from fault_inputs import Hang, parsed_or_refused, time_limit

from isle_academy_ros.config import ConfigError


def test_a_parse_that_does_not_come_back_is_a_hang():
    before = signal.getsignal(signal.SIGALRM)
    started = time.monotonic()
    with pytest.raises(Hang):
        with time_limit(0.2):
            while True:
                pass
    assert time.monotonic() - started < 2.0
    assert signal.getsignal(signal.SIGALRM) is before


def test_an_outer_alarm_is_re_armed_with_the_time_it_had_left():
    fired = []
    previous = signal.signal(signal.SIGALRM, lambda *_: fired.append(True))
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.5)
        with time_limit(5.0):
            pass
        assert 0.0 < signal.getitimer(signal.ITIMER_REAL)[0] <= 0.5
        time.sleep(0.7)
        assert fired == [True]
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def test_a_refusal_must_name_the_file_and_the_place():
    def refuse(message):
        raise ConfigError(message)
    assert parsed_or_refused(lambda: refuse("a.yaml: field 'x': bad"), 'a.yaml') is None
    with pytest.raises(AssertionError, match='does not name the file'):
        parsed_or_refused(lambda: refuse("field 'x': bad"), 'a.yaml')
    with pytest.raises(AssertionError, match='does not say where'):
        parsed_or_refused(lambda: refuse('a.yaml: bad'), 'a.yaml')
    with pytest.raises(KeyError):
        parsed_or_refused(lambda: {}['x'], 'a.yaml')
