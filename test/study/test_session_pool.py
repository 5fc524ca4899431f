"""Where a study's sessions run: here, on a local process pool, or on a Dask distributed
cluster (the engine's own local cluster, two worker processes on localhost); the results
are the same and in the order given."""
import pytest
from distributed import LocalCluster

from isle_academy_ros.study.session_pool import SessionPoolError, run_all


def tasks_run(cluster, function):
    """How many tasks of ``function`` the cluster's scheduler saw computed."""
    prefix = cluster.scheduler.task_prefixes.get(function.__name__)
    return 0 if prefix is None else prefix.state_counts['memory']


@pytest.fixture(scope='module')
def cluster():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host='127.0.0.1',
                      dashboard_address=None) as cluster:
        yield cluster


def test_here_on_a_pool_and_on_a_cluster_the_results_come_back_alike_and_in_order(cluster):
    bases, powers = [2, 3, 4, 5, 6, 2], [5, 6, 7, 1, 0, 5]
    expected = [pow(b, p) for b, p in zip(bases, powers)]
    assert list(run_all(pow, bases, powers)) == expected
    assert list(run_all(pow, bases, powers, jobs=2)) == expected
    # the two equal rows are two tasks: both come back
    assert list(run_all(pow, bases, powers, scheduler=cluster.scheduler_address)) == expected
    assert tasks_run(cluster, pow) == len(bases)      # computed there, not here


def test_an_error_in_a_session_reaches_the_caller_from_a_cluster(cluster):
    with pytest.raises(ZeroDivisionError):
        list(run_all(divmod, [1, 2], [1, 0], scheduler=cluster.scheduler_address))


def test_a_scheduler_that_cannot_be_reached_is_a_clear_error():
    with pytest.raises(SessionPoolError, match='cannot reach the Dask scheduler at '
                                               'tcp://127.0.0.1:9'):
        list(run_all(pow, [2], [3], scheduler='tcp://127.0.0.1:9', connect_timeout_s=1.0))
