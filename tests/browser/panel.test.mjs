// The instructor's control panel in a real browser against touchshelld on the sim board:
// first visit, training after the first-boot calibration, a stroke patient, the virtual
// finger on the left cheek, a calibration from the wizard, an accuracy test, the debrief
// with its CSV, a case run end to end with its scored debrief (case_steps.mjs), the
// settings, the shell picker. The steps run in order and each needs the
// ones before it.
//
// Environment: TOUCHSHELLD (the daemon binary), TOUCHSHELL_SOURCE_DIR (the source tree,
// for board/sim), optional TOUCHSHELL_CHROMIUM (default /usr/bin/chromium) and
// TOUCHSHELL_SCREENSHOT_DIR (default: a fresh temporary folder).

import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

import { caseSteps } from './case_steps.mjs';
import { CHROMIUM, DAEMON, PASSWORD, SECOND, SOURCE, freePort } from './common.mjs';

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'touchshell-panel-'));
const stateDir = path.join(work, 'state');
const shots = process.env.TOUCHSHELL_SCREENSHOT_DIR || path.join(work, 'screenshots');
fs.mkdirSync(shots, { recursive: true });
const daemonLogPath = path.join(work, 'touchshelld.log');

let daemon = null;       // the child process
let daemonExit = null;   // {code, signal} once it ended
let base = '';           // http://127.0.0.1:PORT
let browser = null;
let page = null;
const pageErrors = [];
const consoleErrors = [];
let failedStep = '';     // the first step that failed; later steps say so and fail too
const found = {};        // what earlier steps learnt (the cheek's projector pixel, …)

// --- helpers -------------------------------------------------------------------------

function daemonLogTail(lines = 40) {
  try {
    return fs.readFileSync(daemonLogPath, 'utf8').split('\n').slice(-lines).join('\n');
  } catch {
    return '(no daemon log)';
  }
}

function daemonGone() {
  return daemonExit ? `touchshelld exited (code ${daemonExit.code}, signal ${daemonExit.signal}); its log ends:\n${daemonLogTail()}` : '';
}

// Polls `probe` until it returns a truthy value; fails after `timeoutMs` saying what it waited for.
async function waitFor(what, probe, { timeoutMs = 30 * SECOND, intervalMs = 250 } = {}) {
  const start = Date.now();
  let last;
  let lastError;
  for (;;) {
    if (daemonExit) throw new Error(`while waiting for ${what}: ${daemonGone()}`);
    try {
      last = await probe();
      if (last) return last;
    } catch (e) {
      lastError = e;
    }
    if (Date.now() - start > timeoutMs) {
      const detail = lastError ? `; last error: ${lastError.message}` : `; last value: ${JSON.stringify(last)}`;
      throw new Error(`timed out after ${(timeoutMs / SECOND).toFixed(0)} s waiting for ${what}${detail}`);
    }
    await new Promise((r) => setTimeout(r, intervalMs));
  }
}

// A page element's text (or '' when it is not there).
async function text(selector) {
  const loc = page.locator(selector);
  return (await loc.count()) ? (await loc.first().textContent()) || '' : '';
}

async function visible(selector) {
  const loc = page.locator(selector);
  return (await loc.count()) > 0 && loc.first().isVisible();
}

async function shot(name) {
  const file = path.join(shots, `panel-${name}.png`);
  await page.screenshot({ path: file });
  return file;
}

// Each step: fails at once when an earlier one did, and records its own failure.
function step(name, fn, timeoutMs, { always = false } = {}) {
  test(name, { timeout: timeoutMs }, async (t) => {
    if (failedStep && !always) {
      const e = new Error(`not run: the earlier step "${failedStep}" failed`);
      e.stack = e.message;
      throw e;
    }
    const errorsBefore = pageErrors.length;
    try {
      await fn(t);
      assert.deepEqual(pageErrors.slice(errorsBefore), [], 'the panel threw JavaScript errors');
      const csp = consoleErrors.filter((m) => /Content Security Policy|Refused to/i.test(m));
      assert.deepEqual(csp, [], 'the panel broke the Content-Security-Policy');
    } catch (e) {
      failedStep = failedStep || name;
      if (page) {
        try { t.diagnostic(`screenshot of the failure: ${await shot(`failure-${name.replace(/[^a-z0-9]+/gi, '-').toLowerCase()}`)}`); } catch { /* none */ }
      }
      if (consoleErrors.length) t.diagnostic(`browser console errors: ${consoleErrors.slice(-10).join(' | ')}`);
      t.diagnostic(`daemon log tail:\n${daemonLogTail(25)}`);
      throw e;
    }
  });
}

// The API from inside the page (its cookie, same origin).
function pageApi(method, url, body) {
  return page.evaluate(async ([m, u, b]) => {
    const r = await fetch(u, { method: m, headers: b ? { 'Content-Type': 'application/json' } : {}, body: b ? JSON.stringify(b) : undefined });
    const t = await r.text();
    let data = null;
    try { data = JSON.parse(t); } catch { data = t; }
    return { status: r.status, data };
  }, [method, url, body]);
}

// Fetches the projector preview in the page and keeps its decoded pixels under `name`.
async function grabPreview(name) {
  return page.evaluate(async (key) => {
    const r = await fetch(`/api/projector/preview.jpg?grab=${Date.now()}`);
    if (!r.ok) throw new Error(`GET /api/projector/preview.jpg: ${r.status}`);
    const blob = await r.blob();
    const bytes = new Uint8Array(await blob.arrayBuffer());
    const bitmap = await createImageBitmap(blob);
    const c = new OffscreenCanvas(bitmap.width, bitmap.height);
    const ctx = c.getContext('2d');
    ctx.drawImage(bitmap, 0, 0);
    window.__grabs = window.__grabs || {};
    window.__grabs[key] = { bytes, pixels: ctx.getImageData(0, 0, bitmap.width, bitmap.height).data, width: bitmap.width, height: bitmap.height };
    return { size: bytes.length, width: bitmap.width, height: bitmap.height };
  }, name);
}

// Whether two grabbed previews' bytes differ, their mean absolute pixel difference (0-255),
// how many pixels changed by more than 30 levels, and the box around those.
async function comparePreviews(a, b) {
  return page.evaluate(([ka, kb]) => {
    const A = window.__grabs[ka];
    const B = window.__grabs[kb];
    let same = A.bytes.length === B.bytes.length;
    for (let i = 0; same && i < A.bytes.length; ++i) same = A.bytes[i] === B.bytes[i];
    let sum = 0;
    let n = 0;
    let changed = 0;
    const box = [Infinity, Infinity, -1, -1];
    if (A.width === B.width && A.height === B.height) {
      for (let i = 0; i < A.pixels.length; i += 4) {
        const d = [0, 1, 2].map((c) => Math.abs(A.pixels[i + c] - B.pixels[i + c]));
        sum += d[0] + d[1] + d[2];
        n += 3;
        if (Math.max(...d) > 30) {
          ++changed;
          const x = (i / 4) % A.width;
          const y = Math.floor(i / 4 / A.width);
          box[0] = Math.min(box[0], x); box[1] = Math.min(box[1], y); box[2] = Math.max(box[2], x); box[3] = Math.max(box[3], y);
        }
      }
    }
    return { bytesDiffer: !same, meanDiff: n ? sum / n : null, changed, box: changed ? box : null };
  }, [a, b]);
}

async function goto(view) {
  // The settings view rebuilds its fields when it loads: wait for this visit's, or a value
  // typed into the last visit's fields is lost when they are replaced.
  const loads = async () => Number((await page.getAttribute('#settings-form', 'data-loads')) || 0);
  const entering = view === 'settings' && !(await visible('#view-settings'));  // shown already: no new load
  const before = entering ? await loads() : 0;
  await page.click(`#tab-${view}`);
  await waitFor(`the ${view} view to show`, () => visible(`#view-${view}`), { timeoutMs: 5 * SECOND });
  if (entering) await waitFor('the settings to load', async () => (await loads()) > before, { timeoutMs: 10 * SECOND });
}

// The idle_life setting, through the settings view (a change needs the panel's CSRF token).
async function setIdleLife(on) {
  await goto('settings');
  await waitFor('the idle_life field', () => visible('#setting-idle_life'));
  if ((await page.inputValue('#setting-idle_life')) === String(on)) return;
  await page.fill('#setting-idle_life', String(on));
  await page.click('#settings-save');
  await waitFor(`"Saved ... idle_life" (${on})`, async () => /Saved .*idle_life/.test(await text('#settings-message')), { timeoutMs: 10 * SECOND });
}

async function status() {
  const r = await pageApi('GET', '/api/status');
  assert.equal(r.status, 200, `GET /api/status: ${JSON.stringify(r.data)}`);
  return r.data;
}

after(async () => {
  if (browser) await browser.close().catch(() => {});
  if (daemon && !daemonExit) {
    daemon.kill('SIGKILL');
  }
  if (!process.env.TOUCHSHELL_KEEP_STATE) fs.rmSync(stateDir, { recursive: true, force: true });
  process.stdout.write(`# screenshots: ${shots}\n# daemon log: ${daemonLogPath}\n`);
});

// --- the steps -----------------------------------------------------------------------

step('touchshelld starts on the sim board and answers GET /api/setup', async () => {
  assert.ok(DAEMON, 'TOUCHSHELLD is not set: it must name the touchshelld binary (build/firmware/app/touchshelld)');
  assert.ok(fs.existsSync(DAEMON), `TOUCHSHELLD=${DAEMON}: no such file; build the daemon first`);
  fs.accessSync(DAEMON, fs.constants.X_OK);
  assert.ok(SOURCE, 'TOUCHSHELL_SOURCE_DIR is not set: it must name the source tree (for board/sim)');
  const board = path.join(SOURCE, 'board', 'sim');
  assert.ok(fs.existsSync(path.join(board, 'board.json')), `${board}/board.json: missing; is TOUCHSHELL_SOURCE_DIR right?`);
  assert.ok(fs.existsSync(CHROMIUM), `${CHROMIUM}: missing; install Debian's chromium package (apt-get install chromium) or set TOUCHSHELL_CHROMIUM`);
  let chromium;
  try {
    ({ chromium } = await import('playwright-core'));
  } catch (e) {
    assert.fail(`playwright-core is not installed (run tests/browser/run.sh, or npm ci in tests/browser): ${e.message}`);
  }

  const port = await freePort();
  base = `http://127.0.0.1:${port}`;
  fs.mkdirSync(stateDir, { recursive: true });
  const log = fs.openSync(daemonLogPath, 'w');
  daemon = spawn(DAEMON, ['--board', board, '--state-dir', stateDir, '--web-port', String(port)], { stdio: ['ignore', log, log] });
  daemon.on('exit', (code, signal) => { daemonExit = { code, signal }; });
  daemon.on('error', (e) => { daemonExit = { code: null, signal: `spawn error: ${e.message}` }; });
  const setup = await waitFor(`GET ${base}/api/setup to answer`, async () => {
    const r = await fetch(`${base}/api/setup`);
    return r.ok ? r.json() : null;
  }, { timeoutMs: 60 * SECOND });
  assert.equal(setup.password_set, false, 'a fresh store has no instructor password');

  browser = await chromium.launch({ executablePath: CHROMIUM, args: ['--no-sandbox', '--headless=new', '--autoplay-policy=no-user-gesture-required'] });
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  page = await context.newPage();
  page.setDefaultTimeout(15 * SECOND);
  page.on('pageerror', (e) => pageErrors.push(String(e && e.stack ? e.stack : e)));
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
}, 90 * SECOND);

step('first visit: set the password; log out; a wrong password is refused; log in again', async () => {
  await page.goto(`${base}/`);
  await waitFor('the "set the instructor password" form', () => visible('#setup-form'));
  // Too short first: the panel says so and sends nothing.
  await page.fill('#setup-password', 'short');
  await page.fill('#setup-password2', 'short');
  await page.click('#setup-submit');
  await waitFor('the panel to refuse a short password', async () => /8 to 256/.test(await text('#setup-error')));
  await page.fill('#setup-password', PASSWORD);
  await page.fill('#setup-password2', PASSWORD);
  await page.click('#setup-submit');
  await waitFor('the panel after setting the password', () => visible('#app'));
  await waitFor('the event stream to connect', async () => (await page.getAttribute('#stream-status', 'data-connected')) === 'true', { timeoutMs: 15 * SECOND });

  await page.click('#logout');
  await waitFor('the login form after logging out', () => visible('#login-form'));
  assert.equal((await pageApi('GET', '/api/session')).data.logged_in, false, 'GET /api/session says logged out');

  await page.fill('#login-password', 'not the password');
  await page.click('#login-submit');
  await waitFor('"wrong password" after a wrong password', async () => /wrong password/i.test(await text('#login-error')));

  await page.fill('#login-password', PASSWORD);
  await page.click('#login-submit');
  await waitFor('the panel after logging in', () => visible('#app'));

  // After a reload the session (and its CSRF token, from GET /api/session) carries on.
  await page.reload();
  await waitFor('the panel after a reload, still logged in', () => visible('#app'));
  await waitFor('the event stream to connect after the reload', async () => (await page.getAttribute('#stream-status', 'data-connected')) === 'true', { timeoutMs: 15 * SECOND });
}, 90 * SECOND);

step('the first boot calibrates, then the dashboard shows training', async (t) => {
  await goto('dashboard');
  const seen = new Set();
  await waitFor('the dashboard to show state "training" (after the first-boot calibration)', async () => {
    const s = await page.getAttribute('#dash-state', 'data-state');
    if (s) seen.add(s);
    return s === 'training';
  }, { timeoutMs: 240 * SECOND, intervalMs: 500 });
  t.diagnostic(`states seen on the dashboard: ${[...seen].join(', ')}`);
  assert.equal(await page.getAttribute('#state-pill', 'data-state'), 'training');
  const s = await status();
  assert.ok(s.calibration && s.calibration.id, `status.calibration names the first calibration: ${JSON.stringify(s.calibration)}`);
  await waitFor('the dashboard to list every camera', async () => (await page.locator('#dash-cameras li').count()) === s.cameras.length);
  await waitFor('the projector size on the dashboard', async () => (await text('#dash-projector')).includes(String(s.projector.width)), { timeoutMs: 5 * SECOND });
  await waitFor(`calibration #${s.calibration.id} on the dashboard`, async () => (await text('#dash-calibration')).includes(`#${s.calibration.id}`), { timeoutMs: 5 * SECOND });
  await waitFor('the frame sets counter on the dashboard', async () => Number(await text('#dash-frame-sets')) > 0, { timeoutMs: 10 * SECOND });
  t.diagnostic(`dashboard: latency p99 "${await text('#dash-latency')}" (status.training: ${JSON.stringify(s.training)})`);
  // The cameras' rates need a few seconds of training to show (and may dip under load).
  const healthy = await waitFor('every camera healthy on the dashboard', async () => (await page.locator('#dash-cameras li.ok').count()) === s.cameras.length, { timeoutMs: 30 * SECOND })
    .then(() => true, () => false);
  t.diagnostic(`cameras on the dashboard: ${(await page.locator('#dash-cameras').innerText()).replace(/\s+/g, ' ')}${healthy ? '' : ' (not all healthy within 30 s)'}`);
  t.diagnostic(`dashboard screenshot: ${await shot('dashboard')}`);
}, 260 * SECOND);

step('neurological mode with a left facial palsy changes the findings shown and the projected face', async (t) => {
  // A still face (no blinks, eye movements or breathing) for the comparison below; on again
  // after it. The preview shows the face up to half a second late, so it waits that out.
  await setIdleLife(0);
  await new Promise((r) => setTimeout(r, 1500));
  await goto('live');
  await grabPreview('before');
  await new Promise((r) => setTimeout(r, 1500));
  await grabPreview('before2');
  const still = await comparePreviews('before', 'before2');
  t.diagnostic(`two previews 1.5 s apart before the change: ${still.changed} pixels changed`);
  await goto('patient');
  await page.check('#mode-neurological');
  await page.check('#affected-left');
  await page.check('#finding-facial_palsy-2');
  await page.click('#findings-apply');
  await waitFor('"Applied" after applying the findings', async () => /Applied/.test(await text('#findings-message')));
  // GET /api/status catches up with the PUT within moments (not at once).
  const f = await waitFor('GET /api/status to report the new findings', async () => {
    const now = (await status()).findings;
    return now.mode === 'neurological' ? now : null;
  }, { timeoutMs: 5 * SECOND });
  assert.equal(f.affected, 'left');
  assert.equal(f.facial_palsy, 2);
  await goto('dashboard');
  await waitFor('the dashboard to show neurological mode', async () => (await page.getAttribute('#dash-mode', 'data-mode')) === 'neurological', { timeoutMs: 5 * SECOND });
  assert.match(await text('#dash-findings'), /left/);
  assert.match(await text('#dash-findings'), /facial palsy 2/);
  // The face blends into the palsy over blend_s (0.5 s by default); the preview follows.
  await goto('live');
  let cmp;
  // The palsy moves the lower face: thousands of pixels change (a 1920x1080 preview); JPEG
  // noise alone changes next to none (the check above).
  const needed = Math.max(1000, 10 * still.changed);
  await waitFor(`the projector preview to change after the palsy (at least ${needed} pixels by more than 30 levels)`, async () => {
    await grabPreview('after');
    cmp = await comparePreviews('before', 'after');
    return cmp.bytesDiffer && cmp.changed >= needed;
  }, { timeoutMs: 15 * SECOND, intervalMs: 1000 });
  t.diagnostic(`preview before/after the palsy: ${cmp.changed} pixels changed, within [${cmp.box}] (x0, y0, x1, y1), mean difference ${cmp.meanDiff.toFixed(2)} of 255`);
  await setIdleLife(1);
  // A manual line: the patient says it (a response_started event with its text). After the
  // comparison above, as speaking moves the lips.
  await goto('patient');
  await page.click('#line-greeting');
  await waitFor('"Sent" after the greeting line', async () => /Sent/.test(await text('#responses-message')), { timeoutMs: 10 * SECOND });
  const greeting = await waitFor('the greeting as a response_started event', async () => {
    const li = page.locator('#event-list li[data-kind="response_started"]');
    return (await li.count()) ? li.first().locator('.text').textContent() : null;
  }, { timeoutMs: 10 * SECOND });
  t.diagnostic(`the greeting line: ${greeting}`);
  await waitFor('the patient to finish the greeting (response_finished)', async () => (await page.locator('#event-list li[data-kind="response_finished"]').count()) > 0, { timeoutMs: 20 * SECOND });
}, 90 * SECOND);

step('the virtual finger on the left cheek: the touch, its region and the patient\'s answer', async (t) => {
  await goto('live');
  await waitFor('the live preview image to load', () => page.evaluate(() => document.getElementById('preview').naturalWidth > 0), { timeoutMs: 15 * SECOND });
  await waitFor('the virtual finger controls (status.sim)', () => visible('#finger-controls'));
  const s = await status();
  const W = s.projector.width;
  const H = s.projector.height;
  // Over the API there is no region map, so try points where a face in the projector's
  // middle has its cheeks, and keep the first whose touch is the left cheek. The
  // projector looks at the face from inside the shell, so the patient's left can be on
  // either side of its picture; both sides are tried.
  const candidates = [
    [830 / 1920, 600 / 1080],   // where the lead found the left cheek on the sim board
    [0.40, 0.51], [0.60, 0.51], [0.38, 0.56], [0.62, 0.56], [0.42, 0.47], [0.58, 0.47],
    [0.36, 0.50], [0.64, 0.50], [0.40, 0.60], [0.60, 0.60],
  ].map(([x, y]) => [Math.round(x * W), Math.round(y * H)]);
  await page.click('#sound-toggle');
  assert.equal(await page.getAttribute('#sound-toggle', 'aria-pressed'), 'true', 'the sound is on');
  const overlay = page.locator('#overlay');
  const tried = [];
  for (const [u, v] of candidates) {
    await page.click('#events-clear');
    const box = await overlay.boundingBox();
    await page.mouse.click(box.x + (u / W) * box.width, box.y + (v / H) * box.height);
    await waitFor('the panel to send the tap', async () => /Sent a tap/.test(await text('#finger-status')), { timeoutMs: 5 * SECOND });
    let region = null;
    try {
      region = await waitFor(`a touch event in the event list after a tap at (${u}, ${v})`, async () => {
        const li = page.locator('#event-list li[data-kind="touch"][data-region]');
        return (await li.count()) ? li.last().getAttribute('data-region') : null;
      }, { timeoutMs: 6 * SECOND });
    } catch {
      region = '(no touch)';
    }
    tried.push(`(${u}, ${v}) → ${region}`);
    if (region && region.includes('cheek_left')) {
      found.cheek = [u, v];
      break;
    }
    await new Promise((r) => setTimeout(r, 800));   // let the finger lift
  }
  t.diagnostic(`taps tried: ${tried.join('; ')}`);
  assert.ok(found.cheek, `no candidate point touched the left cheek: ${tried.join('; ')}`);
  const answer = await waitFor('the patient\'s answer (response_started with text) in the event list', async () => {
    const li = page.locator('#event-list li[data-kind="response_started"]');
    if (!(await li.count())) return null;
    const said = (await li.first().locator('.text').textContent()) || '';
    return /“.+”/.test(said) ? said : null;
  }, { timeoutMs: 15 * SECOND });
  t.diagnostic(`the patient said: ${answer}`);
  // Its voice: the <audio> element loads /api/speech/latest.wav?<speech_id>.
  const audioSrc = await waitFor('the answer\'s speech in the <audio> element', async () => {
    const src = await page.getAttribute('#speech-audio', 'src');
    return src && /\/api\/speech\/latest\.wav\?\w+/.test(src) ? src : null;
  }, { timeoutMs: 5 * SECOND });
  const wav = await page.evaluate(async (src) => {
    const r = await fetch(src);
    const b = new Uint8Array(await r.arrayBuffer());
    return { status: r.status, type: r.headers.get('Content-Type'), riff: String.fromCharCode(...b.slice(0, 4)), size: b.length };
  }, audioSrc);
  assert.equal(wav.status, 200, `GET ${audioSrc}`);
  assert.equal(wav.riff, 'RIFF', `GET ${audioSrc} is a WAV (${wav.type}, ${wav.size} bytes)`);
  t.diagnostic(`speech: ${audioSrc}, ${wav.size} bytes of ${wav.type}`);
  assert.ok(await page.locator('#event-list li[data-kind="touch"][data-region="cheek_left"]').count(), 'the touch names cheek_left');
  await page.locator('#camera-views img').first().waitFor({ state: 'visible' });
  await waitFor('the camera views to load', () => page.evaluate(() => [...document.querySelectorAll('#camera-views img')].every((i) => i.naturalWidth > 0)), { timeoutMs: 10 * SECOND });
  // Touch again for the screenshot, so that the overlay shows the touch with its region.
  const box = await overlay.boundingBox();
  await page.mouse.move(box.x + (found.cheek[0] / W) * box.width, box.y + (found.cheek[1] / H) * box.height);
  await page.mouse.down();
  await page.mouse.move(box.x + ((found.cheek[0] + 30) / W) * box.width, box.y + ((found.cheek[1] + 10) / H) * box.height, { steps: 12 });
  await page.mouse.up();
  await waitFor('the drag to be sent', async () => /Sent a drag/.test(await text('#finger-status')), { timeoutMs: 5 * SECOND });
  await new Promise((r) => setTimeout(r, 600));
  t.diagnostic(`live view screenshot: ${await shot('live')}`);
}, 120 * SECOND);

step('sensory loss on the left: a tap on the left cheek is not felt, and the log says so, unlike a held-back touch', async (t) => {
  assert.ok(found.cheek, 'the step before found the left cheek');
  const setSensory = async (grade) => {
    await goto('patient');
    await page.check(`#finding-sensory-${grade}`);
    await page.click('#findings-apply');
    await waitFor(`"Applied" after sensory ${grade}`, async () => /Applied/.test(await text('#findings-message')));
    await waitFor(`GET /api/status to report sensory ${grade}`, async () => (await status()).findings.sensory === grade, { timeoutMs: 5 * SECOND });
  };
  await setSensory(2);
  await goto('live');
  await page.click('#events-clear');
  const s = await status();
  const box = await page.locator('#overlay').boundingBox();
  await page.mouse.click(box.x + (found.cheek[0] / s.projector.width) * box.width, box.y + (found.cheek[1] / s.projector.height) * box.height);
  const silent = await waitFor('a touched event marked as a sign of the findings', async () => {
    const li = page.locator('#event-list li.ev-finding[data-kind="touched"]');
    return (await li.count()) ? li.first().locator('.text').textContent() : null;
  }, { timeoutMs: 10 * SECOND });
  t.diagnostic(`the log: ${silent}`);
  assert.match(silent, /not felt: sensory loss/);
  assert.doesNotMatch(silent, /“/, 'nothing is said');
  await setSensory(0);
}, 60 * SECOND);

step('the exam: findings that do not fit one lesion are warned, and an exam command is obeyed as logged', async (t) => {
  await goto('patient');
  await page.check('#finding-best_gaze-1');
  await page.check('#gaze_to-left');   // toward the weak (left) side
  await page.click('#findings-apply');
  await waitFor('"Applied" after the gaze to the left', async () => /Applied/.test(await text('#findings-message')));
  const warning = await waitFor('a consistency warning under the findings', async () => {
    const w = page.locator('[data-testid="consistency-warning"]');
    return (await w.count()) ? w.first().textContent() : null;
  }, { timeoutMs: 10 * SECOND });
  t.diagnostic(`the panel: ${await text('#findings-consistency')}`);
  assert.match(warning, /toward the weak/);
  assert.match(await text('#findings-consistency'), /right hemisphere/);
  await page.check('#finding-best_gaze-0');
  await page.check('#gaze_to-lesion');
  await page.click('#findings-apply');
  await waitFor('the warning to go', async () => (await page.locator('[data-testid="consistency-warning"]').count()) === 0, { timeoutMs: 10 * SECOND });
  await goto('live');
  await page.click('#events-clear');
  await goto('patient');
  await page.click('#command-show_teeth');
  const logged = await waitFor('the command in the event log', async () => {
    const li = page.locator('#event-list li[data-kind="command"]');
    return (await li.count()) ? li.first().locator('.text').textContent() : null;
  }, { timeoutMs: 10 * SECOND });
  t.diagnostic(`the log: ${logged}`);
  assert.match(logged, /show teeth: obeyed/);
  // Follow my finger: the pointer over the live view is sent as the eyes' target.
  await goto('live');
  await page.check('#follow-finger');
  const box = await page.locator('#overlay').boundingBox();
  for (let k = 0; k <= 10; ++k) {
    await page.mouse.move(box.x + box.width * (0.4 + 0.02 * k), box.y + box.height * 0.5);
    await new Promise((r) => setTimeout(r, 60));
  }
  await waitFor('"The eyes follow" after moving over the picture', async () => /The eyes follow/.test(await text('#follow-status')), { timeoutMs: 5 * SECOND });
  t.diagnostic(`follow: ${await text('#follow-status')}`);
  await page.uncheck('#follow-finger');
  await waitFor('"Stopped" after unticking', async () => /Stopped/.test(await text('#follow-status')), { timeoutMs: 5 * SECOND });
}, 60 * SECOND);

step('a calibration from the wizard: progress to 100 %, the result pictures, accept', async (t) => {
  await goto('calibration');
  await waitFor('the state "training" before calibrating', async () => (await status()).state === 'training', { timeoutMs: 30 * SECOND });
  // A calibration that ran while the panel was open (the first boot's) leaves its result shown.
  if (await visible('#calib-again')) await page.click('#calib-again');
  await waitFor('the wizard\'s first step', () => visible('#calib-start'));
  await page.click('#calib-start');
  await waitFor('the wizard\'s "running" step', () => visible('#calib-step-2'), { timeoutMs: 10 * SECOND });
  const values = new Set();
  await waitFor('the calibration result step', async () => {
    values.add(Number(await page.getAttribute('#calib-progress', 'value')));
    return visible('#calib-step-3');
  }, { timeoutMs: 240 * SECOND, intervalMs: 300 });
  values.add(Number(await page.getAttribute('#calib-progress', 'value')));
  const seen = [...values].sort((a, b) => a - b);
  t.diagnostic(`progress values seen: ${seen.join(', ')}`);
  await waitFor('the result to say the calibration finished', async () => /finished/.test(await text('#calib-result')),
    { timeoutMs: 10 * SECOND }).catch(async () => assert.fail(`the calibration succeeded: ${await text('#calib-result')}`));
  assert.equal(Number(await page.getAttribute('#calib-progress', 'value')), 100, 'the progress bar ends at 100');
  assert.ok(seen.some((v) => v > 0 && v < 100), `the progress bar moved through values between 0 and 100 (seen: ${seen.join(', ')})`);
  await waitFor('the result pictures to load', () => page.evaluate(() => {
    const imgs = [...document.querySelectorAll('#calib-pictures img')];
    return imgs.length > 0 && imgs.every((i) => i.complete && i.naturalWidth > 0) ? imgs.length : 0;
  }), { timeoutMs: 20 * SECOND });
  await waitFor('training again after the calibration', async () => (await page.getAttribute('#state-pill', 'data-state')) === 'training', { timeoutMs: 60 * SECOND });
  await page.evaluate(() => window.scrollTo(0, 0));
  t.diagnostic(`calibration result screenshot: ${await shot('calibration')}`);
  await page.click('#calib-accept');
  await waitFor('"is active" after accepting', async () => /is active/.test(await text('#calib-message')), { timeoutMs: 20 * SECOND });
  await waitFor('the history to list the new calibration as active', async () => (await page.locator('#calib-history tbody tr.active').count()) === 1);
  await waitFor('training after accepting', async () => (await page.getAttribute('#state-pill', 'data-state')) === 'training', { timeoutMs: 60 * SECOND });
}, 300 * SECOND);

step('the camera step, live: the live view shows every camera, views come in as the scripted person holds the board still, done, then the rest of the calibration', async (t) => {
  await goto('calibration');
  await waitFor('the state "training" before calibrating', async () => (await status()).state === 'training', { timeoutMs: 60 * SECOND });
  if (await visible('#calib-again')) await page.click('#calib-again');
  await waitFor('the wizard\'s first step', () => visible('#calib-start'));
  await page.check('#calib-live-cameras');
  await page.click('#calib-start');
  await waitFor('the wizard\'s "running" step', () => visible('#calib-step-2'), { timeoutMs: 10 * SECOND });
  assert.match(await text('#calib-running-text'), /hold the checkerboard/, 'the wizard tells the person what to do');
  await waitFor('the live view of the four cameras', () => page.evaluate(() => {
    const img = document.querySelector('#calib-live');
    return !document.querySelector('#calib-live-box').hidden && img.complete && img.naturalWidth === 1280 && img.naturalHeight > 960;
  }), { timeoutMs: 60 * SECOND });
  const kept = new Set();
  await waitFor('views kept as the board is held still', async () => {
    const m = /(\d+) views kept|view (\d+) kept/.exec(await text('#calib-step'));
    if (m) kept.add(Number(m[1] || m[2]));
    return Math.max(0, ...kept) >= 3;
  }, { timeoutMs: 120 * SECOND, intervalMs: 300 });
  t.diagnostic(`live camera calibration screenshot: ${await shot('calibration-live')}`);
  await waitFor('the calibration result step', () => visible('#calib-step-3'), { timeoutMs: 400 * SECOND, intervalMs: 500 });
  await waitFor('the result to say the calibration finished', async () => /finished/.test(await text('#calib-result')),
    { timeoutMs: 10 * SECOND }).catch(async () => assert.fail(`the live calibration succeeded: ${await text('#calib-result')}`));
  assert.ok(await page.locator('#calib-live-box').isHidden(), 'the live view goes once the calibration ends');
  const s = await status();
  assert.ok(s.camera_calibration && s.camera_calibration.stored, `the new camera calibration is stored: ${JSON.stringify(s.camera_calibration)}`);
  // The pictures come after the result line (one more request): wait for them.
  const pictures = () => page.evaluate(() => [...document.querySelectorAll('#calib-pictures figure')].map((f) => f.dataset.picture));
  await waitFor('the result pictures', async () => (await pictures()).length > 0, { timeoutMs: 20 * SECOND });
  assert.ok((await pictures()).includes('live_view.png'), `the result shows the guided capture's last view (pictures: ${(await pictures()).join(', ')})`);
  await waitFor('training again after the live calibration', async () => (await page.getAttribute('#state-pill', 'data-state')) === 'training', { timeoutMs: 60 * SECOND });
}, 600 * SECOND);

step('a short accuracy test: 6 targets, its plot and its statistics', async (t) => {
  await goto('accuracy');
  await page.fill('#acc-targets', '6');
  await page.fill('#acc-noise', '0');
  await page.click('#acc-start');
  await waitFor('"Started" after starting the accuracy test', async () => /Started/.test(await text('#acc-message')), { timeoutMs: 10 * SECOND });
  await waitFor('the accuracy test to finish 6 of 6 targets', async () => /Finished: 6 of 6/.test(await text('#acc-progress-text')), { timeoutMs: 180 * SECOND, intervalMs: 500 });
  await waitFor('the final statistics', async () => (await page.getAttribute('#acc-stats', 'data-final')) === 'true', { timeoutMs: 10 * SECOND });
  assert.equal(await page.locator('#acc-plot svg .target-mark').count(), 6, 'the plot marks 6 targets');
  const stats = await page.locator('#acc-stats').innerText();
  assert.match(stats, /Mean\s*\d+\.\d+ mm/, `the mean error is shown: ${stats}`);
  assert.match(stats, /p95\s*\d+\.\d+ mm/, `the p95 error is shown: ${stats}`);
  assert.match(stats, /Max\s*\d+\.\d+ mm/, `the max error is shown: ${stats}`);
  assert.match(stats, /Missed\s*\d+/, `the missed count is shown: ${stats}`);
  t.diagnostic(`accuracy statistics: ${stats.replace(/\s+/g, ' ')}`);
  await waitFor('the run in the list of previous runs', async () => (await page.locator('#acc-runs tbody tr[data-run]').count()) >= 1, { timeoutMs: 10 * SECOND });
  await waitFor('training after the accuracy test', async () => (await page.getAttribute('#state-pill', 'data-state')) === 'training', { timeoutMs: 30 * SECOND });
  await page.evaluate(() => document.getElementById('acc-plot').closest('.card').scrollIntoView());
  t.diagnostic(`accuracy screenshot: ${await shot('accuracy')}`);
}, 200 * SECOND);

step('the debrief: the session\'s timeline with the cheek touch and the answer, and its CSV', async (t) => {
  await goto('debrief');
  await waitFor('the session list', async () => (await page.locator('#session-list button[data-session]').count()) > 0, { timeoutMs: 10 * SECOND });
  const ids = await page.locator('#session-list button[data-session]').evaluateAll((bs) => bs.map((b) => b.dataset.session));
  let chosen = null;
  for (const id of ids) {
    await page.click(`#session-${id}`);
    await waitFor(`session ${id}'s timeline`, async () => /Session #/.test(await text('#debrief-title')) && !(/Loading/.test(await text('#debrief-timeline tbody'))));
    if (await page.locator('#debrief-timeline tbody tr[data-kind="touch"][data-region="cheek_left"]').count()) {
      chosen = id;
      break;
    }
  }
  assert.ok(chosen, `no session (of ${ids.join(', ')}) shows a touch on cheek_left`);
  const rows = await page.locator('#debrief-timeline tbody tr').count();
  t.diagnostic(`session ${chosen}: ${rows} events; ${await text('#debrief-summary')}`);
  assert.ok(await page.locator('#debrief-timeline tbody tr[data-region="cheek_left"] td:nth-child(5)').evaluateAll((tds) => tds.some((td) => /“.+”/.test(td.textContent))),
    'the timeline shows the patient\'s answer to the cheek touch');
  assert.ok(await page.locator('#debrief-timeline tbody tr td:nth-child(4)').evaluateAll((tds) => tds.some((td) => td.textContent === 'neurological')),
    'the timeline shows the mode (neurological)');
  t.diagnostic(`debrief screenshot: ${await shot('debrief')}`);
  const [download] = await Promise.all([page.waitForEvent('download', { timeout: 15 * SECOND }), page.click('#debrief-export')]);
  const file = await download.path();
  assert.ok(file, `the CSV download failed: ${await download.failure()}`);
  const csv = fs.readFileSync(file, 'utf8');
  const lines = csv.split(/\r?\n/);
  assert.equal(lines[0], 'time,kind,region,mode,detail', `the CSV's header: ${lines[0]}`);
  assert.ok(lines.some((l) => /^[^,]+,"?touch"?,"?cheek_left"?,/.test(l)), `the CSV has a touch on cheek_left:\n${lines.slice(0, 12).join('\n')}`);
  assert.equal(download.suggestedFilename(), `session-${chosen}.csv`);
  t.diagnostic(`CSV: ${lines.length - 1} lines, saved as ${download.suggestedFilename()}`);
}, 60 * SECOND);

caseSteps(step, { page: () => page, goto, waitFor, text, pageApi, status, shot });

step('settings: a value out of range is adjusted and reported', async () => {
  await goto('settings');
  await waitFor('the preview_fps field', () => visible('#setting-preview_fps'));
  await page.fill('#setting-preview_fps', '40');
  await page.click('#settings-save');
  await waitFor('the adjusted list', async () => /preview_fps was 40, set to 10/.test(await text('#settings-adjusted')), { timeoutMs: 10 * SECOND });
  assert.equal(await page.inputValue('#setting-preview_fps'), '10');
}, 30 * SECOND);

step('settings: the password changed, given the one in use; a wrong one changes nothing', async () => {
  await goto('settings');
  await waitFor('the password form', () => visible('#password-form'));
  const change = async (old, fresh) => {
    await page.evaluate(() => { document.getElementById('password-message').textContent = ''; });
    await page.fill('#password-old', old);
    await page.fill('#password-new', fresh);
    await page.fill('#password-new2', fresh);
    await page.click('#password-submit');
    return waitFor('the password form\'s answer', async () => (await text('#password-message')) || null, { timeoutMs: 10 * SECOND });
  };
  assert.match(await change('not the password', 'a new one for ward 7'), /not changed\. The password in use is not that one/);
  assert.match(await change(PASSWORD, 'password1'), /not changed.*commonest/);
  assert.match(await change(PASSWORD, 'a new one for ward 7'), /Password changed/);
  assert.equal(await page.inputValue('#password-old'), '', 'the form is emptied');
  assert.equal((await pageApi('GET', '/api/session')).data.logged_in, true, 'this browser stays logged in');
}, 30 * SECOND);

step('the dashboard\'s shell picker: mount cartoon (calibration needed), then human again', async (t) => {
  await goto('dashboard');
  const listed = async () => (await page.locator('#dash-shells li[data-shell]').evaluateAll((ls) => ls.map((l) => `${l.dataset.shell}${l.dataset.mounted === 'true' ? '*' : ''}`))).join(',');
  await waitFor('the picker to list human (mounted), cartoon and plane', async () => (await listed()) === 'human*,cartoon,plane', { timeoutMs: 10 * SECOND });
  assert.match(await text('#dash-shells li[data-shell="human"] .cal'), /^calibrated/, 'human has an active calibration');
  assert.equal(await text('#dash-shells li[data-shell="cartoon"] .cal'), 'needs calibration');
  const mount = async (name) => {
    const dialog = new Promise((resolve) => page.once('dialog', (d) => { resolve(d.message()); d.accept(); }));
    await page.click(`#shell-mount-${name}`);
    t.diagnostic(`confirmation: ${await dialog}`);
    const said = await waitFor(`the panel to say it mounts ${name}`, async () => {
      const m = await text('#shell-message');
      return /Mounting|is mounted/.test(m) ? m : null;
    }, { timeoutMs: 60 * SECOND });
    t.diagnostic(`while mounting ${name}: ${said}`);
  };
  // A dismissed confirmation changes nothing.
  page.once('dialog', (d) => d.dismiss());
  await page.click('#shell-mount-cartoon');
  assert.equal((await status()).shell, 'human', 'a dismissed confirmation mounts nothing');

  await mount('cartoon');
  await waitFor('the cartoon shell on the dashboard', async () => (await text('#dash-shell')) === 'cartoon', { timeoutMs: 60 * SECOND });
  // It has no calibration: the state is calibration_needed (after a moment's booting, maybe).
  const needed = await waitFor('"calibration needed" on the dashboard', async () => (await page.getAttribute('#dash-state', 'data-state')) === 'calibration_needed', { timeoutMs: 30 * SECOND })
    .then(() => true, () => false);
  if (!needed) {
    const s = await status();
    assert.fail(`after mounting cartoon the dashboard says "${await text('#dash-state')}"; GET /api/status: state ${s.state}, reason "${s.reason}", shell ${s.shell}`);
  }
  assert.equal(await text('#dash-state'), 'Calibration needed');
  await waitFor('the picker to mark cartoon mounted', async () => (await listed()) === 'human,cartoon*,plane', { timeoutMs: 10 * SECOND });
  t.diagnostic(`after mounting cartoon: ${await text('#shell-message')}`);
  assert.equal((await status()).shell, 'cartoon');

  await mount('human');
  const seen = new Set();
  await waitFor('human mounted and training (or degraded) again', async () => {
    const st = await page.getAttribute('#dash-state', 'data-state');
    seen.add(st);
    return (await text('#dash-shell')) === 'human' && (st === 'training' || st === 'degraded');
  }, { timeoutMs: 120 * SECOND, intervalMs: 500 });
  t.diagnostic(`states seen after mounting human: ${[...seen].join(', ')}`);
  await waitFor('the picker to mark human mounted', async () => (await listed()) === 'human*,cartoon,plane', { timeoutMs: 10 * SECOND });
  assert.doesNotMatch(await text('#shell-message'), /error|refused|not possible/i, 'no error after mounting human');
}, 260 * SECOND);

step('wrong passwords: 401 each, then 429 with the wait from Retry-After', async (t) => {
  // Last, because it locks logins from this address for a minute.
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const p2 = await context.newPage();
  p2.on('pageerror', (e) => pageErrors.push(String(e && e.stack ? e.stack : e)));
  try {
    await p2.goto(`${base}/`);
    await waitFor('the login form in a fresh browser', async () => p2.locator('#login-form').isVisible());
    let message = '';
    for (let k = 1; k <= 6 && !/Too many attempts/.test(message); ++k) {
      await p2.fill('#login-password', `wrong password ${k}`);
      await waitFor('the login button to be enabled', async () => p2.locator('#login-submit').isEnabled(), { timeoutMs: 5 * SECOND });
      await p2.evaluate(() => { document.getElementById('login-error').textContent = ''; });
      await p2.click('#login-submit');
      message = await waitFor(`an answer to wrong login ${k}`, async () => {
        const m = (await p2.locator('#login-error').textContent()) || '';
        return /wrong password|Too many attempts/i.test(m) ? m : null;
      }, { timeoutMs: 10 * SECOND });
      t.diagnostic(`wrong login ${k}: ${message}`);
    }
    assert.match(message, /Too many attempts, wait \d+ s/, 'the panel says how long to wait');
    assert.equal(await p2.locator('#login-submit').isDisabled(), true, 'the login button waits');
  } finally {
    await context.close();
  }
}, 60 * SECOND);

step('touchshelld exits 0 on SIGTERM', async () => {
  if (browser) {
    await browser.close();
    browser = null;
  }
  assert.ok(daemon && !daemonExit, daemonGone() || 'the daemon is not running');
  daemon.kill('SIGTERM');
  await waitFor('touchshelld to exit after SIGTERM', async () => daemonExit, { timeoutMs: 30 * SECOND }).catch((e) => {
    if (!daemonExit) throw e;
  });
  assert.deepEqual(daemonExit, { code: 0, signal: null }, `touchshelld's exit after SIGTERM; its log ends:\n${daemonLogTail()}`);
}, 40 * SECOND, { always: true });
