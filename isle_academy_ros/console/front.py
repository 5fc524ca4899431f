"""The console's front door: one HTTP(S) port on 127.0.0.1 that serves the page and its
files and passes WebSocket connections on to the Foxglove server, all after a token check.

foxglove-sdk's server has no hook to check a connecting client, so it listens on a
loopback port of its own and browsers reach it only through ``/ws?token=...`` here: the
upgrade request is checked, then its bytes and everything after are copied both ways
unchanged (the Foxglove protocol, subprotocol ``foxglove.sdk.v1``, end to end). Without
the token: 403 for the page, every file and the WebSocket. No rclpy here.
"""
from __future__ import annotations

import asyncio
import mimetypes
import ssl
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote, urlsplit

from isle_academy_ros.console.access import TOKEN_COOKIE, token_matches, token_of_target

__all__ = ['FrontDoor', 'FrontConfig', 'MAX_HEAD_BYTES']

MAX_HEAD_BYTES = 16384
mimetypes.add_type('text/javascript', '.js')
mimetypes.add_type('text/javascript', '.mjs')
mimetypes.add_type('application/xml', '.urdf')
mimetypes.add_type('model/obj', '.obj')


@dataclass(frozen=True)
class FrontConfig:
    host: str
    port: int
    token: str
    upstream_port: int                   # the Foxglove server on 127.0.0.1
    index_html: Path
    roots: Mapping[str, Path]            # URL prefix ('/static/') → directory
    documents: Mapping[str, Callable[[], bytes]]  # exact path → JSON bytes
    tls: ssl.SSLContext | None = None


class FrontDoor:
    """The HTTP server, run on an asyncio loop in a thread of its own."""

    def __init__(self, config: FrontConfig, log: Callable[[str], None] = print) -> None:
        self.config = config
        self.log = log
        self.port = config.port
        self._loop = asyncio.new_event_loop()
        self._started = threading.Event()
        self._server: asyncio.base_events.Server | None = None
        self._thread = threading.Thread(target=self._run, name='console-front', daemon=True)
        self._error: BaseException | None = None

    def start(self) -> None:
        self._thread.start()
        self._started.wait(10.0)
        if self._error is not None:
            raise self._error

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._server = self._loop.run_until_complete(asyncio.start_server(
                self._handle, self.config.host, self.config.port, ssl=self.config.tls,
                limit=MAX_HEAD_BYTES))
            self.port = self._server.sockets[0].getsockname()[1]
        except OSError as err:
            self._error = err
            self._started.set()
            return
        self._started.set()
        self._loop.run_forever()

    def stop(self) -> None:
        if self._server is None:
            return

        async def _close():
            # Cancelled connections get to run their cleanup before the loop stops (a
            # loop stopped at once leaves pending tasks that fail when collected).
            self._server.close()
            tasks = [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            self._loop.stop()
        asyncio.run_coroutine_threadsafe(_close(), self._loop)
        self._thread.join(5.0)

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        try:
            head = await asyncio.wait_for(reader.readuntil(b'\r\n\r\n'), 10.0)
        except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, asyncio.TimeoutError,
                ConnectionError, ssl.SSLError):
            writer.close()
            return
        try:
            await self._answer(head, reader, writer)
        except (ConnectionError, asyncio.CancelledError, ssl.SSLError):
            pass
        finally:
            if not writer.is_closing():
                writer.close()

    async def _answer(self, head: bytes, reader, writer) -> None:
        lines = head.decode('latin-1').split('\r\n')
        parts = lines[0].split(' ')
        if len(parts) != 3:
            return await self._reply(writer, 400, b'bad request\n')
        method, target, _ = parts
        headers = {}
        for line in lines[1:]:
            name, sep, value = line.partition(':')
            if sep:
                headers[name.strip().lower()] = value.strip()
        path = unquote(urlsplit(target).path)
        offered = token_of_target(target, headers.get('cookie'))
        if not token_matches(self.config.token, offered):
            self.log(f'refused {method} {path}: no valid access token')
            return await self._reply(writer, 403, b'403: this console needs its access token '
                                     b'(the URL printed when it started)\n')
        if path == '/ws' and headers.get('upgrade', '').lower() == 'websocket':
            return await self._proxy(head, target, reader, writer)
        if method not in ('GET', 'HEAD'):
            return await self._reply(writer, 405, b'method not allowed\n')
        if path in ('/', '/index.html'):
            cookie = (f'{TOKEN_COOKIE}={offered}; Path=/; HttpOnly; SameSite=Strict'
                      + ('; Secure' if self.config.tls else ''))
            return await self._reply(writer, 200, self.config.index_html.read_bytes(),
                                     'text/html; charset=utf-8', {'Set-Cookie': cookie},
                                     head_only=method == 'HEAD')
        if path in self.config.documents:
            return await self._reply(writer, 200, self.config.documents[path](),
                                     'application/json', head_only=method == 'HEAD')
        for prefix, root in self.config.roots.items():
            if path.startswith(prefix):
                file = (root / path[len(prefix):]).resolve()
                if file.is_file() and file.is_relative_to(root.resolve()):
                    kind = mimetypes.guess_type(file.name)[0] or 'application/octet-stream'
                    return await self._reply(writer, 200, file.read_bytes(), kind,
                                             head_only=method == 'HEAD')
        return await self._reply(writer, 404, b'not found\n')

    async def _reply(self, writer, status: int, body: bytes, kind: str = 'text/plain',
                     extra: Mapping[str, str] | None = None, head_only: bool = False) -> None:
        reason = {200: 'OK', 400: 'Bad Request', 403: 'Forbidden', 404: 'Not Found',
                  405: 'Method Not Allowed', 502: 'Bad Gateway'}[status]
        head = [f'HTTP/1.1 {status} {reason}', f'Content-Type: {kind}',
                f'Content-Length: {len(body)}', 'Cache-Control: no-store',
                'X-Content-Type-Options: nosniff', 'Connection: close']
        head += [f'{k}: {v}' for k, v in (extra or {}).items()]
        writer.write(('\r\n'.join(head) + '\r\n\r\n').encode('latin-1'))
        if not head_only:
            writer.write(body)
        await writer.drain()

    async def _proxy(self, head: bytes, target: str, reader, writer) -> None:
        try:
            up_reader, up_writer = await asyncio.open_connection('127.0.0.1',
                                                                 self.config.upstream_port)
        except OSError:
            return await self._reply(writer, 502, b'the Foxglove server is not up\n')
        # The upstream sees the request line with its own path; headers unchanged.
        first, rest = head.split(b'\r\n', 1)
        up_writer.write(first.replace(target.encode('latin-1'), b'/', 1) + b'\r\n' + rest)

        async def pipe(source, sink):
            try:
                while True:
                    data = await source.read(65536)
                    if not data:
                        break
                    sink.write(data)
                    await sink.drain()
            except (ConnectionError, asyncio.CancelledError, ssl.SSLError):
                pass
            finally:
                if not sink.is_closing():
                    sink.close()
        await asyncio.gather(pipe(reader, up_writer), pipe(up_reader, writer))
