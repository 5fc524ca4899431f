"""make bench, "console latency": the web console's round trip in headless Chromium.

A key event in the page moves the right master 2 mm; the time until the page sees
(a) that master pose come back from the graph (`/MTMR/measured_cp`, published by the
bridge and forwarded back by it: the bare WebSocket + bridge echo floor) and (b) PSM1's
tool tip move (`/PSM1/measured_cp`: ik_controller → arm_sim → bridge → page); p50 / p99 of
both in the same run, and the goal p99(b) ≤ 2 × p99(a) + one control period (1 ms). Also
the page's frame and render times (SwiftShader) and the CPU the bridge and Chromium use.
"""
from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

STEPS_JS = """async (steps) => {
  const app = consoleApp; const c = app.connection;
  const psm = () => { const m = app.latest['/PSM1/measured_cp']; return m && m.pose.position; };
  const mtm = () => { const m = app.latest['/MTMR/measured_cp']; return m && m.pose.position; };
  const wait = (ms) => new Promise((r) => setTimeout(r, ms));
  const echo = []; const full = [];
  for (let i = 0; i < steps; i++) {
    const key = i % 2 === 0 ? 'ArrowLeft' : 'ArrowRight';
    const tip0 = psm(); const y0 = app.masters.masters.MTMR.position[1];
    const target = y0 + (key === 'ArrowLeft' ? 0.005 : -0.005);
    let tEcho = null; let tTip = null;
    const t0 = performance.now();
    window.dispatchEvent(new KeyboardEvent('keydown', { code: key, key }));
    window.dispatchEvent(new KeyboardEvent('keyup', { code: key, key }));
    while (performance.now() - t0 < 1500 && (tEcho === null || tTip === null)) {
      await new Promise((r) => setTimeout(r, 0));
      const m = mtm(); const p = psm();
      if (tEcho === null && m && Math.abs(m.y - target) < 1e-6) tEcho = performance.now() - t0;
      // the tip moves α × 5 mm = 1 mm; seen once it is half way in ECM_tip (any axis)
      if (tTip === null && p && tip0 && Math.hypot(p.x - tip0.x, p.y - tip0.y, p.z - tip0.z) > 0.0005) {
        tTip = performance.now() - t0;
      }
    }
    if (tEcho !== null) echo.push(tEcho);
    if (tTip !== null) full.push(tTip);
    await wait(250);
  }
  return { echo, full };
}"""


def _percentile(values, fraction):
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(fraction * (len(ordered) - 1))))]


def _cpu_s(pids) -> float:
    tick = os.sysconf('SC_CLK_TCK')
    total = 0.0
    for pid in pids:
        try:
            fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
        except (OSError, IndexError, ValueError):
            pass
    return total


def _descendants(root: int) -> list[int]:
    parents = {}
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                parents[int(entry.name)] = int(
                    (entry / 'stat').read_text().rsplit(')', 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    found, frontier = [], [root]
    while frontier:
        pid = frontier.pop()
        children = [c for c, p in parents.items() if p == pid]
        found += children
        frontier += children
    return found


def console_latency(steps: int = 40) -> dict:
    sys.path.insert(0, str(REPO / 'test'))
    sys.path.insert(0, str(REPO / 'test' / 'console'))
    from browser import Browser, browser_available
    from ros_harness import CONFIG, DomainLease, NodeLauncher, wait_until
    why = browser_available()
    if why:
        print(f'  console latency skipped: {why}')
        return {}
    lease = DomainLease()
    root = Path(tempfile.mkdtemp(prefix='bench_console_'))
    launcher = NodeLauncher(lease.domain_id, root)
    browser = None
    try:
        launcher.start('arm_sim', param_files=[CONFIG / 'arm_sim.yaml', CONFIG / 'cart.yaml'])
        launcher.start('ik_controller', param_files=[CONFIG / 'ik_controller.yaml',
                                                     CONFIG / 'cart.yaml'])
        bridge = launcher.start('bridge', params=['port:=0', f'url_file:={root / "url"}'])
        if not wait_until((root / 'url').is_file, 60.0):
            raise RuntimeError('the bridge did not start')
        browser = Browser()
        browser.goto((root / 'url').read_text().strip() + '&width=320&height=240')
        browser.wait_for("window.consoleApp && consoleApp.ready && "
                         "consoleApp.connection.state === 'ready' && "
                         "consoleApp.latest['/PSM1/measured_cp'] !== undefined", 60.0)
        browser.call('press', key='h')     # the first input: the page starts streaming
        time.sleep(2.0)
        chromium = _descendants(browser.process.pid)
        cpu0 = (_cpu_s([bridge.pid]), _cpu_s(chromium), time.monotonic())
        samples = browser.evaluate(f'({STEPS_JS})({steps})')
        cpu1 = (_cpu_s([bridge.pid]), _cpu_s(_descendants(browser.process.pid)),
                time.monotonic())
        frames = browser.evaluate('consoleApp.scene.frameTimes')
        renders = browser.evaluate('consoleApp.scene.renderTimes')
    finally:
        if browser is not None:
            browser.close()
        launcher.stop_all()
        lease.release()
    echo, full = samples['echo'], samples['full']
    if len(echo) < steps // 2 or len(full) < steps // 2:
        raise RuntimeError(f'too few round trips seen: echo {len(echo)}, PSM1 {len(full)} '
                           f'of {steps}')
    wall = cpu1[2] - cpu0[2]
    control_period_ms = 1.0
    result = {
        'steps': float(steps),
        'echo floor p50 ms': statistics.median(echo),
        'echo floor p99 ms': _percentile(echo, 0.99),
        'key → PSM1 pose in page p50 ms': statistics.median(full),
        'key → PSM1 pose in page p99 ms': _percentile(full, 0.99),
        'ratio p50 (PSM1 / echo)': statistics.median(full) / statistics.median(echo),
        'ratio p99 (PSM1 / echo)': _percentile(full, 0.99) / _percentile(echo, 0.99),
        'goal p99 ≤ 2×echo p99 + 1 ms (1 = met)': float(
            _percentile(full, 0.99) <= 2 * _percentile(echo, 0.99) + control_period_ms),
        'page frame interval p50 ms': statistics.median(frames),
        'page render p50 ms (SwiftShader 320×240)': statistics.median(renders),
        'bridge CPU (fraction of a core)': (cpu1[0] - cpu0[0]) / wall,
        'chromium CPU (fraction of a core)': (cpu1[1] - cpu0[1]) / wall,
    }
    return result


if __name__ == '__main__':
    for key, value in console_latency().items():
        print(f'  {key:<44} {value:12.3f}')
