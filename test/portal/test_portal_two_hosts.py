"""DDS across hosts: two network namespaces joined by a veth pair stand for a console
machine and the portal's machine. The session's graph (bringup) runs in the first; the
portal's live /score subscriber and its ingest run in the second. Discovery: range SUBNET
with the other namespace as static peer, UDPv4 only (no shared memory, so every byte
crosses the link). Addresses are private ones inside the namespaces the test makes, all
deleted at the end. Needs root (ip netns)."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import ros_harness

pytestmark = [pytest.mark.graph, pytest.mark.slow, pytest.mark.timeout(900)]

BIN = Path(sys.prefix) / 'bin'


def ip(*argv: str) -> None:
    subprocess.run(['ip', *argv], check=True, capture_output=True, text=True, timeout=30)


@pytest.fixture
def two_hosts():
    if os.geteuid() != 0 or shutil.which('ip') is None:
        pytest.skip('network namespaces need root and iproute2')
    tag = os.getpid() % 100000
    subnet = f'10.231.{os.getpid() % 250}'
    hosts = {'console': (f'isle_c{tag}', f'ivc{tag}', f'{subnet}.1'),
             'portal': (f'isle_p{tag}', f'ivp{tag}', f'{subnet}.2')}
    made = []
    try:
        for ns, _, _ in hosts.values():
            ip('netns', 'add', ns)
            made.append(ns)
        ip('link', 'add', hosts['console'][1], 'type', 'veth', 'peer', 'name',
           hosts['portal'][1])
        for ns, dev, address in hosts.values():
            ip('link', 'set', dev, 'netns', ns)
            ip('-n', ns, 'addr', 'add', f'{address}/24', 'dev', dev)
            ip('-n', ns, 'link', 'set', 'lo', 'up')
            ip('-n', ns, 'link', 'set', dev, 'up')
            ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', dev)    # DDS multicast
        yield hosts
    finally:
        for ns in made:
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True, timeout=30)


def host_env(domain_id: int, peer: str) -> dict:
    env = ros_harness.ros_environment(domain_id)
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', ROS_STATIC_PEERS=peer,
               FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
    return env


def rx_bytes(ns: str, dev: str) -> int:
    out = subprocess.run(['ip', 'netns', 'exec', ns, 'cat',
                          f'/sys/class/net/{dev}/statistics/rx_bytes'],
                         capture_output=True, text=True, check=True, timeout=30).stdout
    return int(out)


def test_the_live_score_and_the_ingest_work_across_a_veth_link(two_hosts, tmp_path):
    console_ns, _, console_ip = two_hosts['console']
    portal_ns, portal_dev, portal_ip = two_hosts['portal']
    lease = ros_harness.DomainLease()
    try:
        listener = subprocess.Popen(
            ['ip', 'netns', 'exec', portal_ns, str(BIN / 'python'),
             str(Path(__file__).with_name('live_listener.py')), '780'],
            env=host_env(lease.domain_id, console_ip), stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, cwd=ros_harness.REPO)
        try:
            assert listener.stdout.readline().strip() == 'listening', listener.stderr.read()
            before = rx_bytes(portal_ns, portal_dev)
            session = subprocess.run(
                ['ip', 'netns', 'exec', console_ns, str(BIN / 'bringup'), '--domain-id',
                 str(lease.domain_id), '--bag-root', str(tmp_path / 'bags'), '--log-dir',
                 str(tmp_path / 'logs'), '--session-name', 'two_hosts', '--summary-json',
                 str(tmp_path / 'live_final.json')],
                env=host_env(lease.domain_id, portal_ip), capture_output=True, text=True,
                timeout=720, cwd=ros_harness.REPO)
            assert session.returncode == 0, session.stdout[-3000:] + session.stderr[-2000:]
            out, err = listener.communicate(timeout=60)
        finally:
            if listener.poll() is None:
                listener.kill()
                listener.communicate()
    finally:
        lease.release()
    assert listener.returncode == 0, err[-3000:]
    received = json.loads(out.strip().splitlines()[-1])
    live = json.loads((tmp_path / 'live_final.json').read_text())
    assert received['final']['total'] == live['total']            # across the link
    assert received['saw_running_total']                           # and the running total
    assert rx_bytes(portal_ns, portal_dev) - before > 100_000       # DDS crossed the veth
    ingest = subprocess.run(
        ['ip', 'netns', 'exec', portal_ns, str(BIN / 'ingest'), '--db',
         f'sqlite:///{tmp_path}/portal.db', '--trainee', 'alice', str(tmp_path / 'bags')],
        env=host_env(0, console_ip), capture_output=True, text=True, timeout=300)
    assert ingest.returncode == 0, ingest.stdout + ingest.stderr
    assert f'total {live["total"]:.2f}' in ingest.stdout and '1 imported' in ingest.stdout
