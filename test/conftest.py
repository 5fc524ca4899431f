"""Fixtures shared by the whole suite (see ros_harness for the pieces)."""
import pytest
from ros_harness import DomainLease, NodeLauncher, Observer

from isle_academy_ros.environment import prepare_ros_environment

prepare_ros_environment()  # the suite runs as the executables do, with or without make


@pytest.fixture
def ros_domain():
    """A ROS_DOMAIN_ID reserved for this test alone."""
    lease = DomainLease()
    yield lease.domain_id
    lease.release()


@pytest.fixture
def launcher(ros_domain, tmp_path, request):
    """Starts node processes on the test's domain; stops them all (SIGINT first) after."""
    nodes = NodeLauncher(ros_domain, tmp_path)
    yield nodes
    results = nodes.stop_all()
    failed = request.node.rep_call.failed if hasattr(request.node, 'rep_call') else False
    if failed:
        for process in nodes.processes:
            print(f'----- {process.name} (last lines) -----\n{process.log_tail()}')
    unclean = [r for r in results if r[2] not in ('SIGINT', 'exited')]
    assert not unclean, f'processes that ignored SIGINT: {unclean}'


@pytest.fixture(scope='session')
def wall_demo(tmp_path_factory):
    """The demo on wall time, run once for every test that reads it (see demo_run)."""
    from demo_run import run_wall_demo
    return run_wall_demo(tmp_path_factory)


@pytest.fixture
def observer(ros_domain):
    """An outside rclpy node on the test's domain."""
    obs = Observer(ros_domain)
    yield obs
    obs.close()


@pytest.hookimpl(hookwrapper=True, tryfirst=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    setattr(item, f'rep_{report.when}', report)


#: Fixtures that mean a test talks over DDS or starts node processes.
GRAPH_FIXTURES = {'ros_domain', 'launcher', 'observer', 'wall_demo'}


def pytest_collection_modifyitems(config, items):
    """A test that takes a DDS fixture must be marked ``graph`` (so ``make check``, the
    fast loop, leaves it out); an unmarked one is a collection error, not a slow surprise."""
    unmarked = [item.nodeid for item in items
                if GRAPH_FIXTURES & set(getattr(item, 'fixturenames', ()))
                and item.get_closest_marker('graph') is None]
    if unmarked:
        raise pytest.UsageError('tests using DDS fixtures without @pytest.mark.graph: '
                                + ', '.join(unmarked))
