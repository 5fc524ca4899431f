// Headless Debian Chromium driven by playwright-core for the console's browser tests:
// one JSON command per stdin line, one JSON answer per stdout line. The pytest side is
// test/console/browser.py. No browser download: executablePath is /usr/bin/chromium.
import { createInterface } from 'node:readline';
import { pathToFileURL } from 'node:url';
import { join } from 'node:path';

const web = process.env.ISLE_CONSOLE_WEB;
const { chromium } = await import(pathToFileURL(join(web, 'node_modules/playwright-core/index.mjs')).href);

const browser = await chromium.launch({
  executablePath: process.env.ISLE_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--autoplay-policy=no-user-gesture-required'],
});
const [width, height] = (process.env.ISLE_VIEWPORT || '960x640').split('x').map(Number);
// ISLE_IGNORE_HTTPS_ERRORS=1: accept the bridge's self-signed certificate (HTTPS tests).
const context = await browser.newContext({
  viewport: { width, height }, ignoreHTTPSErrors: process.env.ISLE_IGNORE_HTTPS_ERRORS === '1',
});
let page = null;
const logs = [];

async function newPage() {
  page = await context.newPage();
  page.on('console', (m) => logs.push(`${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => logs.push(`pageerror: ${e.message}`));
}

const ops = {
  async initScript({ path }) { if (!page) await newPage(); await page.addInitScript({ path }); return true; },
  async goto({ url }) {
    if (!page) await newPage();
    const response = await page.goto(url, { waitUntil: 'load' });
    return { status: response ? response.status() : 0, text: response ? (await response.text()).slice(0, 300) : '' };
  },
  async evaluate({ expression }) { return page.evaluate(expression); },
  async waitFor({ expression, timeout_ms }) {
    await page.waitForFunction(expression, null, { timeout: timeout_ms, polling: 100 });
    return true;
  },
  async keyDown({ key }) { await page.keyboard.down(key); return true; },
  async keyUp({ key }) { await page.keyboard.up(key); return true; },
  async press({ key }) { await page.keyboard.press(key); return true; },
  async mouse({ action, x, y, dx, dy }) {
    if (action === 'move') await page.mouse.move(x, y, { steps: 5 });
    else if (action === 'down') await page.mouse.down();
    else if (action === 'up') await page.mouse.up();
    else if (action === 'wheel') await page.mouse.wheel(dx || 0, dy || 0);
    return true;
  },
  async click({ selector, timeout_ms }) { await page.click(selector, { timeout: timeout_ms }); return true; },
  // An expression evaluated with a deadline (a page whose main thread is held never answers).
  async evaluateWithin({ expression, timeout_ms }) {
    let timer;
    const late = new Promise((resolve) => { timer = setTimeout(() => resolve(`no answer within ${timeout_ms} ms`), timeout_ms); });
    try { return await Promise.race([page.evaluate(expression), late]); } finally { clearTimeout(timer); }
  },
  async screenshot({ path }) { await page.screenshot({ path }); return true; },
  async closePage() { if (page) await page.close(); page = null; return true; },
  async logs() { return logs.splice(0); },
  async quit() { await browser.close(); return true; },
};

const rl = createInterface({ input: process.stdin });
for await (const line of rl) {
  const command = JSON.parse(line);
  let answer;
  try {
    answer = { ok: true, value: await ops[command.op](command) };
  } catch (error) {
    answer = { ok: false, error: String(error && error.message ? error.message : error) };
  }
  process.stdout.write(`${JSON.stringify(answer)}\n`);
  if (command.op === 'quit') break;
}
process.exit(0);
