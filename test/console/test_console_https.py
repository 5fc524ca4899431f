"""The bridge in HTTPS mode (``https:=true``, the LAN headset's way in): a self-signed
certificate made with openssl on first start in ``cert_dir`` and kept for the next, the
page over https and the Foxglove WebSocket over wss in headless Chromium, and 403 for the
page and the upgrade without the token; without openssl, an error that says what to
install."""
import base64
import http.client
import os
import shutil
import socket
import ssl
import stat
from pathlib import Path
from types import SimpleNamespace

import pytest

from browser import Browser, browser_available
from console_graph import WAIT_S, open_page
from isle_academy_ros.config import ConfigError
from ros_harness import wait_until


def start_bridge(launcher, cert_dir: Path, url_file: Path, name: str):
    process = launcher.start('bridge', params=['port:=0', 'https:=true',
                                               f'cert_dir:={cert_dir}',
                                               f'url_file:={url_file}'], name=name)
    assert wait_until(url_file.is_file, 60.0), f'the bridge did not start:\n{process.log_tail()}'
    return process, url_file.read_text().strip()


def host_port(url: str) -> tuple[str, int]:
    host, port = url.removeprefix('https://').split('/')[0].split(':')
    return host, int(port)


def unverified() -> ssl.SSLContext:
    """A client context that takes the self-signed certificate (it is compared below)."""
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
    context.check_hostname = False
    context.verify_mode = ssl.CERT_NONE
    return context


def served_certificate(url: str) -> bytes:
    host, port = host_port(url)
    with socket.create_connection((host, port), timeout=10) as raw, \
            unverified().wrap_socket(raw, server_hostname=host) as tls:
        return tls.getpeercert(binary_form=True)


def https_get(url: str, path: str) -> http.client.HTTPResponse:
    host, port = host_port(url)
    connection = http.client.HTTPSConnection(host, port, timeout=10, context=unverified())
    connection.request('GET', path)
    response = connection.getresponse()
    response.read()
    connection.close()
    return response


def upgrade_status(url: str, path: str) -> str:
    """The status line the front door answers a WebSocket upgrade on ``path`` with."""
    host, port = host_port(url)
    key = base64.b64encode(os.urandom(16)).decode()
    request = (f'GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n'
               f'Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n'
               f'Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n')
    with socket.create_connection((host, port), timeout=10) as raw, \
            unverified().wrap_socket(raw, server_hostname=host) as tls:
        tls.sendall(request.encode())
        return tls.recv(4096).split(b'\r\n', 1)[0].decode()


@pytest.mark.graph
@pytest.mark.browser
def test_https_mode_makes_its_certificate_once_and_serves_the_page_and_wss_behind_the_token(
        launcher, tmp_path):
    why = browser_available() or (None if shutil.which('openssl') else
                                  'openssl is missing (make system-deps installs it)')
    if why:
        pytest.skip(why)
    cert_dir = tmp_path / 'console_tls'
    launcher.start('scenario_manager', params=['scenario:=clutch_1', 'autostart:=false'])
    first, url = start_bridge(launcher, cert_dir, tmp_path / 'url_1.txt', 'bridge_1')
    assert url.startswith('https://')
    cert, key = cert_dir / 'cert.pem', cert_dir / 'key.pem'
    assert cert.is_file() and key.is_file(), 'no certificate made on first start'
    assert stat.S_IMODE(cert_dir.stat().st_mode) == 0o700
    assert stat.S_IMODE(key.stat().st_mode) & 0o077 == 0, 'the key is readable by others'
    made = (cert.read_bytes(), key.read_bytes(), cert.stat().st_mtime_ns)
    assert served_certificate(url) == ssl.PEM_cert_to_DER_cert(made[0].decode())

    token = url.split('?token=')[1]
    assert https_get(url, '/').status == 403
    assert https_get(url, '/static/app.js').status == 403
    page = https_get(url, f'/?token={token}')
    assert page.status == 200 and 'Secure' in page.getheader('Set-Cookie')
    assert upgrade_status(url, '/ws').endswith('403 Forbidden')
    assert upgrade_status(url, '/ws?token=wrong').endswith('403 Forbidden')
    assert upgrade_status(url, f'/ws?token={token}').endswith('101 Switching Protocols')

    browser = Browser(ignore_https_errors=True)
    try:
        base = url.split('/?')[0]
        assert browser.goto(base + '/')['status'] == 403
        outcome = browser.evaluate(f"""new Promise((done) => {{
            const ws = new WebSocket('{base.replace('https', 'wss')}/ws', ['foxglove.sdk.v1']);
            ws.onopen = () => done('open'); ws.onerror = () => done('refused');
            setTimeout(() => done('timeout'), 5000); }})""")
        assert outcome == 'refused'
        open_page(browser, SimpleNamespace(url=url), drive=False)
        assert browser.evaluate('location.protocol') == 'https:'
        assert browser.evaluate('consoleApp.connection.url').startswith('wss://')
        # /scenario/list came over wss: the menu lists the exercises
        browser.wait_for("document.querySelector('[data-scenario=clutch_1]') !== null", WAIT_S)
    finally:
        browser.close()

    assert first.stop()[1] in ('SIGINT', 'exited')
    second, url_again = start_bridge(launcher, cert_dir, tmp_path / 'url_2.txt', 'bridge_2')
    assert (cert.read_bytes(), key.read_bytes(), cert.stat().st_mtime_ns) == made, \
        'the certificate was made again'
    assert served_certificate(url_again) == ssl.PEM_cert_to_DER_cert(made[0].decode())
    assert https_get(url_again, f'/?token={url_again.split("?token=")[1]}').status == 200


def test_without_openssl_https_mode_says_what_to_install(tmp_path, monkeypatch):
    from isle_academy_ros.console.tls import ensure_self_signed
    monkeypatch.setenv('PATH', str(tmp_path / 'empty'))
    with pytest.raises(ConfigError, match='no openssl command .*make system-deps'):
        ensure_self_signed(tmp_path / 'tls')
    assert not (tmp_path / 'tls' / 'key.pem').exists()
