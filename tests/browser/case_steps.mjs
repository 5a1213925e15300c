// The browser test's steps for a case run end to end (panel.test.mjs registers them in its
// order, with its helpers): the worsening case at 30 times real time, its findings changing
// at their times, a line typed for the patient reaching the event stream and the WAV, and
// the debrief scoring a trainee's NIHSS with one item wrong, with its exports downloaded.

import assert from 'node:assert/strict';
import fs from 'node:fs';

import { SECOND } from './common.mjs';

// The NIHSS items the head shows, as the findings hold them.
const ITEMS = { '1a': 'consciousness', '1b': 'questions', '1c': 'commands', 2: 'best_gaze', 3: 'visual_fields', 4: 'facial_palsy', 8: 'sensory', 9: 'language', 10: 'dysarthria', 11: 'extinction' };

// `h`: the harness's page (a getter), goto, waitFor, text, pageApi, status and shot.
export function caseSteps(step, h) {
  const found = {};

  step('a case: the worsening case at 30 times real time; its findings change at their times', async (t) => {
    const page = h.page();
    await h.goto('case');
    await h.waitFor('the six shipped cases in the library', async () => (await page.locator('#case-choice option').count()) >= 6, { timeoutMs: 10 * SECOND });
    await page.selectOption('#case-choice', 'worsening');
    await page.selectOption('#case-speed', '30');
    await page.click('#case-start');
    await h.waitFor('the first step marked as come', async () => (await page.getAttribute('#case-step-0', 'data-came')) === 'true', { timeoutMs: 10 * SECOND });
    assert.match(await h.text('#case-notes'), /Wife called 999/, 'the first step\'s note for the instructor');
    assert.match(await h.text('#case-lkw'), /^0:4\d:\d\d$/, 'since last known well: the case starts 40 min after it');
    const first = (await h.status()).findings;
    assert.equal(first.mode, 'neurological');
    assert.equal(first.facial_palsy, 1, 'the case starts at grade 1');
    // 300 s on the case's clock is 10 s of real time.
    const second = await h.waitFor('facial palsy 2 (the second step, at 5:00)', async () => {
      const f = (await h.status()).findings;
      return f.facial_palsy === 2 ? f : null;
    }, { timeoutMs: 30 * SECOND });
    assert.equal(second.sensory, 1);
    assert.equal(second.language, 1);
    let c = (await h.pageApi('GET', '/api/case')).data;
    assert.ok(c.steps[1].came_at_s >= 300 && c.steps[1].came_at_s < 320, `the second step came at ${c.steps[1].came_at_s} s on the case's clock`);
    await h.waitFor('the panel marks the second step', async () => (await page.getAttribute('#case-step-1', 'data-came')) === 'true', { timeoutMs: 5 * SECOND });
    await h.waitFor('facial palsy 3 (the third step, at 10:00)', async () => (await h.status()).findings.facial_palsy === 3, { timeoutMs: 30 * SECOND });
    c = (await h.pageApi('GET', '/api/case')).data;
    assert.ok(c.steps[2].came_at_s >= 600 && c.steps[2].came_at_s < 620, `the third step came at ${c.steps[2].came_at_s} s on the case's clock`);
    assert.ok(c.since_last_known_well_s >= 40 * 60 + 600, `since last known well: ${c.since_last_known_well_s} s`);
    assert.match(await h.text('#case-notes'), /escalate to the stroke team/, 'the third step\'s note');
    assert.equal(await h.text('#case-next'), 'CT result', 'the waiting step\'s button says what the instructor does');
    found.session = c.session;
    t.diagnostic(`case clock ${c.clock_s.toFixed(0)} s, session ${c.session}; screenshot: ${await h.shot('case')}`);
  }, 90 * SECOND);

  step('the instructor\'s voice: a typed line is said by the patient, on the event stream and in the WAV', async (t) => {
    const page = h.page();
    const wav = async () => page.evaluate(async () => {
      const r = await fetch(`/api/speech/latest.wav?t=${Date.now()}`);
      if (!r.ok) return { status: r.status, size: 0, riff: false, sum: 0 };
      const b = new Uint8Array(await r.arrayBuffer());
      let sum = 0;
      for (let i = 0; i < b.length; i += 97) sum = (sum * 31 + b[i]) % 1000003;
      return { status: r.status, size: b.length, riff: String.fromCharCode(...b.slice(0, 4)) === 'RIFF', sum };
    });
    const said = () => page.locator('#event-list li[data-kind="response_started"]', { hasText: "(the instructor's words)" }).count();
    const before = await wav();
    await page.evaluate(() => document.getElementById('event-list').replaceChildren());  // the live log, fed by the stream
    await page.fill('#say-text', 'Can you tell me where you are right now?');
    await page.click('#say-submit');
    await h.waitFor('"Said: …" under the box', async () => /^Said: /.test(await h.text('#say-message')), { timeoutMs: 10 * SECOND });
    await h.waitFor('the patient saying it on the event stream (the live log)', async () => (await said()) > 0, { timeoutMs: 10 * SECOND });
    const line = await page.locator('#event-list li', { hasText: "(the instructor's words)" }).first().textContent();
    t.diagnostic(`on the stream: ${line}`);
    const after = await h.waitFor('a new WAV of the line', async () => {
      const w = await wav();
      return w.riff && w.size > 20000 && (w.size !== before.size || w.sum !== before.sum) ? w : null;
    }, { timeoutMs: 10 * SECOND });
    t.diagnostic(`WAV: ${after.size} bytes`);
  }, 40 * SECOND);

  step('the debrief: a trainee NIHSS with one item wrong is scored and the item flagged; the CSV and the printable page download', async (t) => {
    const page = h.page();
    const atEnd = (await h.status()).findings;
    await page.click('#case-end');
    await h.waitFor('the case to end', async () => /\(ended\)$/.test(await h.text('#case-title')), { timeoutMs: 10 * SECOND });
    await page.click('#case-debrief');
    await h.waitFor(`session ${found.session}'s scoring form`, async () => (await page.getAttribute('#debrief-score-box', 'data-session')) === String(found.session)
      && (await page.locator('#nihss-items select').count()) === 10, { timeoutMs: 15 * SECOND });
    assert.match(await h.text('#debrief-case'), /Worsening/);
    // Every item as the case had it at its end, but sensory (8) entered as normal.
    let expected = 0;
    await page.fill('#nihss-trainee', 'J. Nurse');
    for (const [item, key] of Object.entries(ITEMS)) {
      expected += atEnd[key];
      await page.selectOption(`#nihss-${item}`, String(item === '8' ? 0 : atEnd[key]));
    }
    assert.equal(atEnd.sensory, 1, 'the worsening case has sensory loss at its end');
    await page.click('#nihss-submit');
    const total = await h.waitFor('the score', async () => (await h.text('#debrief-total')) || null, { timeoutMs: 10 * SECOND });
    assert.match(total, new RegExp(`^Entered ${expected - 1}, the case's ${expected}\\. Items missed: 8$`));
    assert.equal(await page.getAttribute('#debrief-result [data-testid="score-8"]', 'data-correct'), 'false', 'item 8 is flagged');
    assert.equal(await page.getAttribute('#debrief-result [data-testid="score-4"]', 'data-correct'), 'true');
    assert.match(await h.text('[data-testid="check-sensation_both_sides"]'), /✗/, 'the trainee never touched both sides');
    await page.locator('#debrief-result').scrollIntoViewIfNeeded();
    t.diagnostic(`${total}; debrief screenshot: ${await h.shot('case-debrief')}`);
    const download = async (button) => {
      const [d] = await Promise.all([page.waitForEvent('download', { timeout: 15 * SECOND }), page.click(button)]);
      const file = await d.path();
      assert.ok(file, `the download from ${button} failed: ${await d.failure()}`);
      return { name: d.suggestedFilename(), body: fs.readFileSync(file, 'utf8') };
    };
    const csv = await download('#debrief-csv');
    assert.equal(csv.name, `debrief-${found.session}.csv`);
    assert.match(csv.body, /^nihss,8,Sensory,1,0,no,/m, 'the CSV flags item 8');
    assert.match(csv.body, new RegExp(`^nihss,total,Total,${expected},${expected - 1},`, 'm'));
    const html = await download('#debrief-print');
    assert.equal(html.name, `debrief-${found.session}.html`);
    assert.match(html.body, /items missed: <b>8<\/b>/);
    assert.match(html.body, /J\. Nurse/);
  }, 60 * SECOND);
}
