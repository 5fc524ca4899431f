"""A loop thread asks for real-time scheduling: it gets it where Linux allows, or keeps the
normal scheduler and says why; never anything else."""
import os
import threading

import pytest

from isle_academy_ros.shell.realtime import schedule_this_thread


def in_a_thread(priority):
    """What schedule_this_thread says in a new thread, and the policy that thread has."""
    out = {}

    def run():
        out['said'] = schedule_this_thread(priority)
        out['policy'] = os.sched_getscheduler(0)
    thread = threading.Thread(target=run)
    thread.start()
    thread.join(10.0)
    return out['said'], out['policy']


def test_priority_0_keeps_the_normal_scheduler():
    assert in_a_thread(0) == ('normal', os.SCHED_OTHER)


def test_a_priority_is_granted_or_refused_with_the_reason_and_only_that_thread_changes():
    said, policy = in_a_thread(10)
    if said == 'SCHED_FIFO 10':
        assert policy == os.SCHED_FIFO
    else:
        assert said.startswith('normal (SCHED_FIFO 10 refused: ') and policy == os.SCHED_OTHER
    assert os.sched_getscheduler(0) == os.SCHED_OTHER, 'the calling thread changed'


@pytest.mark.parametrize('priority', [-1, 100, 2.5, True, '10'])
def test_a_priority_outside_0_to_99_is_refused(priority):
    with pytest.raises(ValueError, match='an integer in 0..99'):
        schedule_this_thread(priority)
