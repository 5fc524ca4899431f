"""Headless Chromium (Debian's /usr/bin/chromium) for the console's browser tests, driven
by playwright-core through test/console/browser_driver.mjs (one JSON command a line)."""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
WEB = REPO / 'isle_academy_ros' / 'console' / 'web'
DRIVER = Path(__file__).with_name('browser_driver.mjs')
CHROMIUM = Path('/usr/bin/chromium')

__all__ = ['Browser', 'BrowserError', 'browser_available', 'WEB']


class BrowserError(RuntimeError):
    pass


def browser_available() -> str | None:
    """None when the browser tests can run, else why not (`make console-web chromium`)."""
    if not CHROMIUM.exists():
        return f'{CHROMIUM} is missing (make chromium installs it)'
    if not (WEB / 'node_modules' / 'playwright-core').is_dir():
        return 'web node_modules are missing (make console-web)'
    if not (WEB / 'dist' / 'app.js').is_file():
        return 'the page is not built (make console-web)'
    return None


class Browser:
    def __init__(self, viewport: tuple[int, int] = (960, 640),
                 ignore_https_errors: bool = False) -> None:
        """``ignore_https_errors``: accept a self-signed certificate (the bridge's)."""
        env = dict(os.environ, ISLE_CONSOLE_WEB=str(WEB),
                   ISLE_VIEWPORT=f'{viewport[0]}x{viewport[1]}',
                   ISLE_IGNORE_HTTPS_ERRORS='1' if ignore_https_errors else '0')
        self.process = subprocess.Popen(['node', str(DRIVER)], stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, text=True, env=env)

    def call(self, op: str, **fields):
        self.process.stdin.write(json.dumps({'op': op, **fields}) + '\n')
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise BrowserError(f'the browser driver exited (code {self.process.poll()})')
        answer = json.loads(line)
        if not answer['ok']:
            raise BrowserError(f'{op}: {answer["error"]}')
        return answer.get('value')

    def goto(self, url: str) -> dict:
        return self.call('goto', url=url)

    def evaluate(self, expression: str):
        return self.call('evaluate', expression=expression)

    def click(self, selector: str, timeout_s: float = 60.0) -> None:
        """Click ``selector`` as a person would (playwright's checks that it is visible,
        stable and hit). A page slow to answer (a software renderer on a loaded machine) is
        given ``timeout_s``; a click that times out says what the page was doing."""
        try:
            self.call('click', selector=selector, timeout_ms=int(timeout_s * 1000))
        except BrowserError as err:
            raise BrowserError(f'{err}\nthe page then: {self.health()}') from err

    def health(self, timeout_s: float = 5.0):
        """What the console page is doing (its clock, frames and their cost, messages in, its
        two connections), or that its main thread did not answer within ``timeout_s``."""
        try:
            return self.call('evaluateWithin', timeout_ms=int(timeout_s * 1000), expression=(
                "(() => { const a = window.consoleApp; if (!a || !a.scene) return 'no console app';"
                " return {now_ms: performance.now(), frames: a.scene.frames,"
                " last_frames: a.scene.frameLog.slice(-4), received: a.connection.received,"
                " connection: a.connection.state, outbox: a.outbox.state}; })()"))
        except (BrowserError, BrokenPipeError) as err:
            return f'unknown ({err})'

    def wait_for(self, expression: str, timeout_s: float = 20.0) -> None:
        try:
            self.call('waitFor', expression=expression, timeout_ms=int(timeout_s * 1000))
        except BrowserError as err:
            raise BrowserError(f'{err}\nthe page then: {self.health()}') from err

    def close(self) -> None:
        try:
            if self.process.poll() is None:
                self.call('quit')
        except (BrokenPipeError, BrowserError):
            pass
        finally:
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(5)
