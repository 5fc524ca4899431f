"""``portal``: serve the training portal (Starlette on uvicorn).

    portal [--db URL] [--host 127.0.0.1] [--port 8080] [--secret-file PATH] [--https-only]
           [--live]

Binds 127.0.0.1 unless told otherwise (a reverse proxy with TLS in front for a hospital
network; then ``--https-only`` marks the cookie Secure). The cookie-signing key comes from
``$ISLE_PORTAL_SECRET`` or ``--secret-file`` (created with a random key, mode 0600, if
missing; default ``data/portal_secret``). ``--live`` also subscribes to the live ``/score``
topics of a graph on this ROS domain and shows them on /live.
"""
from __future__ import annotations

import argparse
import logging
import os
import secrets
import sys
from pathlib import Path

from isle_academy_ros.files import write_atomically
from isle_academy_ros.store import StoreError

__all__ = ['main', 'load_secret']


def load_secret(path: Path) -> str:
    """The key in ``path``, or a new random one written there (0600)."""
    if os.environ.get('ISLE_PORTAL_SECRET'):
        return os.environ['ISLE_PORTAL_SECRET']
    if path.is_file():
        return path.read_text(encoding='utf-8').strip()
    path.parent.mkdir(parents=True, exist_ok=True)
    key = secrets.token_hex(32)
    try:   # whole or not at all; another portal starting at once keeps its key
        write_atomically(path, key + '\n', mode=0o600, exclusive=True)
    except FileExistsError:
        return path.read_text(encoding='utf-8').strip()
    return key


def main(argv: list[str] | None = None) -> None:
    import uvicorn

    from isle_academy_ros.portal.app import PortalConfig, create_app
    from isle_academy_ros.store.database import default_url, open_store
    parser = argparse.ArgumentParser(prog='portal', description=__doc__.split('\n')[0])
    parser.add_argument('--db', default=None, help='database URL (default $ISLE_PORTAL_DB or '
                        'sqlite:///data/portal.db)')
    parser.add_argument('--host', default='127.0.0.1', help='address to bind (127.0.0.1)')
    parser.add_argument('--port', type=int, default=8080)
    parser.add_argument('--secret-file', type=Path, default=Path('data/portal_secret'))
    parser.add_argument('--https-only', action='store_true',
                        help='send the session cookie over HTTPS only (behind a TLS proxy)')
    parser.add_argument('--live', action='store_true',
                        help='show the live /score topics of a graph on this ROS domain')
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format='%(asctime)s %(name)s %(levelname)s '
                        '%(message)s', stream=sys.stderr)
    try:
        store = open_store(args.db or default_url())
    except StoreError as err:
        print(f'portal: {err}', file=sys.stderr)
        sys.exit(2)
    live = None
    if args.live:
        from isle_academy_ros.environment import prepare_ros_environment
        from isle_academy_ros.portal.live_node import LiveScores
        prepare_ros_environment()
        live = LiveScores()
    if args.host not in ('127.0.0.1', 'localhost', '::1'):
        print(f'portal: warning: serving on {args.host}, not only this machine; put TLS in '
              'front and use --https-only', file=sys.stderr)
    app = create_app(PortalConfig(store, load_secret(args.secret_file), args.https_only,
                                  live=live))
    print(f'portal: store {store.url}; http://{args.host}:{args.port}/', file=sys.stderr,
          flush=True)
    try:
        uvicorn.run(app, host=args.host, port=args.port, log_level='info',
                    server_header=False)
    finally:
        if live is not None:
            live.close()
        store.close()


if __name__ == '__main__':
    main()
