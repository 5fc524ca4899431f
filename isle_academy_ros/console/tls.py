"""The console's TLS certificate: self-signed for this machine, made once with openssl
and kept (a headset on the LAN needs HTTPS for WebXR)."""
from __future__ import annotations

import os
import ssl
import subprocess
from pathlib import Path

from isle_academy_ros.config import ConfigError

__all__ = ['DEFAULT_CERT_DIR', 'ensure_self_signed', 'server_context']

#: Where the certificate is kept when the bridge's ``cert_dir`` is empty.
DEFAULT_CERT_DIR = Path.home() / '.cache' / 'isle_academy_ros' / 'console_tls'


def ensure_self_signed(folder: Path) -> tuple[Path, Path]:
    """A self-signed certificate for this machine in ``folder`` (made with openssl on first
    use, kept after): ``(cert.pem, key.pem)``."""
    cert, key = folder / 'cert.pem', folder / 'key.pem'
    if cert.is_file() and key.is_file():
        return cert, key
    folder.mkdir(parents=True, exist_ok=True)
    os.chmod(folder, 0o700)
    try:
        subprocess.run(['openssl', 'req', '-x509', '-newkey', 'rsa:2048', '-nodes', '-days',
                        '825', '-subj', '/CN=isle-academy-console', '-addext',
                        'subjectAltName=DNS:localhost,IP:127.0.0.1', '-keyout', str(key),
                        '-out', str(cert)], check=True, capture_output=True)
    except FileNotFoundError as err:
        raise ConfigError(f'could not make a self-signed certificate in {folder}: no '
                          f'openssl command (Debian package openssl; `make system-deps`)') \
            from err
    except (OSError, subprocess.CalledProcessError) as err:
        raise ConfigError(f'could not make a self-signed certificate in {folder}: {err}') \
            from err
    return cert, key


def server_context(folder: Path) -> ssl.SSLContext:
    """A TLS server context with the certificate of ``folder`` (made if missing)."""
    cert, key = ensure_self_signed(folder)
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.load_cert_chain(cert, key)
    return context
