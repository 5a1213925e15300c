// The panel over HTTPS, as on a box on the network: touchshelld on the sim board's devices
// with a board file that binds 0.0.0.0 (so it makes its own certificate and speaks TLS).
// Chromium trusts that certificate's key for the test alone (a pin, as an instructor who
// checked the fingerprint once would accept it); without the pin it refuses the page. The
// instructor sets the password with the setup code the box shows, the daemon restarts, and
// the panel is still logged in.
//
// Environment: TOUCHSHELLD, TOUCHSHELL_SOURCE_DIR, optional TOUCHSHELL_CHROMIUM and
// TOUCHSHELL_SCREENSHOT_DIR (as panel.test.mjs).

import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

import { CHROMIUM, DAEMON, PASSWORD, SECOND, SOURCE, freePort } from './common.mjs';

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'touchshell-https-'));
const shots = process.env.TOUCHSHELL_SCREENSHOT_DIR || path.join(work, 'screenshots');
fs.mkdirSync(shots, { recursive: true });
let daemon = null;
let browser = null;

async function waitFor(what, probe, timeoutMs = 30 * SECOND) {
  const start = Date.now();
  let lastError;
  for (;;) {
    try {
      const v = await probe();
      if (v) return v;
    } catch (e) {
      lastError = e;
    }
    if (Date.now() - start > timeoutMs) throw new Error(`timed out waiting for ${what}${lastError ? `: ${lastError.message}` : ''}`);
    await new Promise((r) => setTimeout(r, 250));
  }
}

// Starts the daemon on `board` and waits for its HTTPS panel; resolves to the process.
async function startDaemon(board, stateDir, port, logName) {
  const logPath = path.join(work, logName);
  const log = fs.openSync(logPath, 'w');
  const child = spawn(DAEMON, ['--board', board, '--state-dir', stateDir, '--first-boot-calibration', 'false', '--web-port', String(port)],
                      { stdio: ['ignore', log, log] });
  child.exited = new Promise((resolve) => child.on('exit', (code, signal) => resolve({ code, signal })));
  await waitFor(`the HTTPS panel in ${logPath}`, () => fs.readFileSync(logPath, 'utf8').includes(`web panel: https://0.0.0.0:${port}/`), 60 * SECOND);
  return child;
}

// The base64 SHA-256 of the certificate's public key, as Chromium's pin list takes it.
function keyPin(certificateFile) {
  const key = execFileSync('openssl', ['x509', '-pubkey', '-noout', '-in', certificateFile]);
  const der = execFileSync('openssl', ['pkey', '-pubin', '-outform', 'der'], { input: key });
  return execFileSync('openssl', ['dgst', '-sha256', '-binary'], { input: der }).toString('base64');
}

after(async () => {
  if (browser) await browser.close().catch(() => {});
  if (daemon) daemon.kill('SIGKILL');
  process.stdout.write(`# https test folder: ${work}\n`);
});

test('the panel over HTTPS with the box\'s own certificate: refused untrusted, set up when trusted, and still logged in after a restart', { timeout: 180 * SECOND }, async () => {
  assert.ok(DAEMON && fs.existsSync(DAEMON), `TOUCHSHELLD=${DAEMON}: must name the touchshelld binary`);
  assert.ok(SOURCE && fs.existsSync(path.join(SOURCE, 'board/sim/board.json')), `TOUCHSHELL_SOURCE_DIR=${SOURCE}: must name the source tree`);
  assert.ok(fs.existsSync(CHROMIUM), `${CHROMIUM}: missing; install Debian's chromium package or set TOUCHSHELL_CHROMIUM`);
  const { chromium } = await import('playwright-core');

  // The sim board on every address, its relative paths made absolute.
  const board = JSON.parse(fs.readFileSync(path.join(SOURCE, 'board/sim/board.json'), 'utf8'));
  board.web = { bind: '0.0.0.0', port: 8080 };
  board.audio.device = path.join(work, 'audio');
  board.storage.directory = path.join(work, 'state');
  const boardFile = path.join(work, 'board.json');
  fs.writeFileSync(boardFile, JSON.stringify(board, null, 2));
  const stateDir = path.join(work, 'state');
  const port = await freePort();
  daemon = await startDaemon(boardFile, stateDir, port, 'first.log');
  const base = `https://127.0.0.1:${port}`;

  // Untrusted: the browser refuses the page.
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ['--no-sandbox', '--headless=new'] });
  const untrusted = await browser.newPage();
  await assert.rejects(untrusted.goto(`${base}/`), /ERR_CERT/, 'a browser that does not know the certificate refuses it');
  await browser.close();

  // Trusted by its key's pin.
  const pin = keyPin(path.join(stateDir, 'tls/certificate.pem'));
  browser = await chromium.launch({ executablePath: CHROMIUM, args: ['--no-sandbox', '--headless=new', `--ignore-certificate-errors-spki-list=${pin}`] });
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page = await context.newPage();
  page.setDefaultTimeout(15 * SECOND);
  await page.goto(`${base}/`);
  await waitFor('the "set the instructor password" form', () => page.locator('#setup-form').isVisible());
  // The box is on the network: the first password needs the code on its projector (read
  // here from its journal, where it is printed too).
  await waitFor('the setup code field', () => page.locator('#setup-code').isVisible());
  await waitFor('the projector to show the setup code', async () => (await page.evaluate(async () => (await fetch('/api/setup')).json())).code_shown, 60 * SECOND);
  const code = fs.readFileSync(path.join(work, 'first.log'), 'utf8').match(/setup code (\d{3} \d{3})/);
  assert.ok(code, 'the setup code in the journal');
  await page.fill('#setup-password', PASSWORD);
  await page.fill('#setup-password2', PASSWORD);
  await page.fill('#setup-code', '000 00');
  await page.click('#setup-submit');
  await waitFor('"wrong setup code"', async () => /wrong setup code/.test(await page.locator('#setup-error').textContent()));
  await page.fill('#setup-code', code[1]);
  await page.click('#setup-submit');
  await waitFor('the panel after setting the password', () => page.locator('#app').isVisible());
  await waitFor('the event stream', async () => (await page.getAttribute('#stream-status', 'data-connected')) === 'true');
  const cookie = (await context.cookies()).find((c) => c.name === 'ts_session');
  assert.ok(cookie, 'the session cookie');
  assert.equal(cookie.secure, true, 'the session cookie is Secure under TLS');
  assert.equal(cookie.httpOnly, true);

  // The daemon restarts (a power cut in the middle of a class): the panel carries on.
  daemon.kill('SIGTERM');
  assert.deepEqual(await daemon.exited, { code: 0, signal: null }, 'touchshelld exits 0 on SIGTERM');
  daemon = await startDaemon(boardFile, stateDir, port, 'second.log');
  await page.reload();
  await waitFor('the panel after the restart, logged in without the password', () => page.locator('#app').isVisible());
  assert.equal(await page.locator('#login-form').isVisible(), false, 'no login form');
  await waitFor('the event stream after the restart', async () => (await page.getAttribute('#stream-status', 'data-connected')) === 'true');
  const status = await page.evaluate(async () => (await fetch('/api/status')).json());
  assert.equal(status.web.tls, true);
  assert.match(status.web.certificate_sha256, /^([0-9A-F]{2}:){31}[0-9A-F]{2}$/);
  await waitFor('the dashboard showing the certificate\'s fingerprint',
                async () => (await page.locator('#dash-web').textContent()).includes(status.web.certificate_sha256));
  await page.screenshot({ path: path.join(shots, 'panel-https-after-restart.png') });
});
