// The patient view: the mode and NIHSS findings, the manual actions and lines, and the
// patient's speech played in the page.

import { $, el, say } from './dom.js';
import { api, explain } from './api.js';
import { STATE_LABELS, NIHSS, OTHER_FINDINGS, PUPIL_CHOICES, findingsSummary } from './vocabulary.js';
import { session } from './state.js';

// --- patient: findings, responses, speech ----------------------------------------------

let soundOn = false;

function buildPupils() {
  const box = $('finding-pupils');
  for (const eye of ['left', 'right']) {
    box.append(el('div', { class: 'pupil' }, el('strong', { text: `${eye[0].toUpperCase()}${eye.slice(1)} eye: ` }),
      ...Object.entries(PUPIL_CHOICES).map(([what, choices]) => el('span', { class: 'segmented', role: 'radiogroup', 'aria-label': `${eye} pupil ${what}` },
        ...choices.map((c) => el('label', {},
          el('input', { type: 'radio', name: `pupil_${eye}_${what}`, value: c, id: `pupil_${eye}_${what}-${c}`, 'data-testid': `pupil_${eye}_${what}-${c}`, checked: c === OTHER_FINDINGS[`pupil_${eye}`][what] }),
          ` ${c}`))))));
  }
}

function buildFindingItems() {
  const box = $('finding-items');
  box.replaceChildren(...NIHSS.map((it) => el('div', { class: 'finding', dataset: { finding: it.key } },
    el('h3', {}, `${it.name} `, el('span', { class: 'muted', text: `(NIHSS item ${it.item})` })),
    el('div', { class: 'choices', role: 'radiogroup', 'aria-label': it.name },
      ...it.scores.map((text, score) => el('label', { class: 'choice', for: `finding-${it.key}-${score}` },
        el('input', { type: 'radio', name: it.key, value: score, id: `finding-${it.key}-${score}`, 'data-testid': `finding-${it.key}-${score}`, checked: score === 0 }),
        el('span', { class: 'score', text: String(score) }),
        el('span', { class: 'desc', text })))))));
}

export function fillFindings(f) {
  const form = $('findings-form');
  const set = (name, value) => {
    const input = form.querySelector(`input[name="${name}"][value="${value}"]`);
    if (input) input.checked = true;
  };
  if (f.mode) set('mode', f.mode);
  if (f.affected) set('affected', f.affected);
  for (const it of NIHSS) if (f[it.key] !== undefined) set(it.key, f[it.key]);
  for (const key of ['palsy', 'gaze_to']) if (f[key] !== undefined) set(key, f[key]);
  for (const key of ['ptosis', 'tongue_deviation']) if (f[key] !== undefined) $(`finding-${key}`).checked = !!f[key];
  for (const eye of ['left', 'right']) {
    const p = f[`pupil_${eye}`];
    if (p) for (const what of Object.keys(PUPIL_CHOICES)) if (p[what]) set(`pupil_${eye}_${what}`, p[what]);
  }
  syncFindingsEnabled();
}

// The lesion the findings imply and what does not fit it (GET /api/status's consistency):
// shown, never enforced.
export function showConsistency(c) {
  const box = $('findings-consistency');
  if (!c) {
    box.replaceChildren();
    return;
  }
  box.replaceChildren(
    el('p', {}, el('strong', { text: 'Implied lesion: ' }), c.lesion || 'none (nothing lateralised)'),
    ...(c.warnings || []).map((w) => el('p', { class: 'warning', 'data-testid': 'consistency-warning', text: `Does not fit one lesion: ${w}` })));
}

function readFindings() {
  const form = $('findings-form');
  const val = (name) => (form.querySelector(`input[name="${name}"]:checked`) || {}).value;
  const f = { mode: val('mode'), affected: val('affected'), palsy: val('palsy') || OTHER_FINDINGS.palsy, gaze_to: val('gaze_to') || OTHER_FINDINGS.gaze_to,
    ptosis: $('finding-ptosis').checked, tongue_deviation: $('finding-tongue_deviation').checked };
  for (const eye of ['left', 'right']) {
    f[`pupil_${eye}`] = Object.fromEntries(Object.keys(PUPIL_CHOICES).map((what) => [what, val(`pupil_${eye}_${what}`) || OTHER_FINDINGS[`pupil_${eye}`][what]]));
  }
  for (const it of NIHSS) f[it.key] = Number(val(it.key) || 0);
  return f;
}

function syncFindingsEnabled() {
  $('findings-fields').classList.toggle('inactive', readFindings().mode !== 'neurological');
}

export function enterPatient() {
  if (!session.findingsDirty && session.status && session.status.findings) fillFindings(session.status.findings);
  if (!session.responsesLoaded) loadResponses();
}

function entries(list) {
  // Each action or line may be a string or an object naming it.
  return (list || []).map((x) => (typeof x === 'string' ? { id: x, label: x.replace(/_/g, ' ') }
    : { id: x.id ?? x.name ?? x.key, label: x.label ?? x.text ?? String(x.id ?? x.name ?? x.key).replace(/_/g, ' ') }));
}

async function loadResponses() {
  try {
    const r = await api('GET', '/api/responses');
    const actions = entries(r.actions);
    const lines = entries(r.lines);
    const commands = entries(r.commands);
    $('response-commands').replaceChildren(...commands.map((c) => el('button', {
      type: 'button', id: `command-${c.id}`, 'data-testid': `command-${c.id}`, title: c.id, text: c.label, onclick: () => respond({ command: c.id }),
    })));
    $('response-actions').replaceChildren(...actions.map((a) => el('button', {
      type: 'button', id: `action-${a.id}`, 'data-testid': `action-${a.id}`, text: a.label, onclick: () => respond({ action: a.id }),
    })));
    $('response-lines').replaceChildren(...lines.map((l) => el('button', {
      type: 'button', class: 'line', id: `line-${l.id}`, 'data-testid': `line-${l.id}`, title: l.id, onclick: () => respond({ line: l.id }),
    }, el('strong', { text: String(l.id).replace(/_/g, ' ') }), l.label !== String(l.id).replace(/_/g, ' ') ? el('span', { text: l.label }) : null)));
    session.responsesLoaded = true;
  } catch (e) {
    say($('responses-message'), `Cannot load the responses: ${explain(e)}`, 'error');
  }
}

let speechFallback = 0;
async function respond(body) {
  try {
    await api('POST', '/api/responses', body);
    say($('responses-message'), `Sent: ${body.action || body.line || body.command}`, 'ok');
    if (body.line || body.command) {
      // The response_started event plays it; if none comes, play the newest utterance anyway.
      clearTimeout(speechFallback);
      speechFallback = setTimeout(() => playSpeech(`t${Date.now()}`), 3000);
    }
  } catch (e) {
    say($('responses-message'), explain(e), 'error');
  }
}

export function onSpeech(d) {
  clearTimeout(speechFallback);
  $('speech-status').textContent = d.text ? `Said: “${d.text}”` : '';
  playSpeech(d.speech_id ?? `t${Date.now()}`);
}

function playSpeech(id) {
  const audio = $('speech-audio');
  audio.src = `/api/speech/latest.wav?${encodeURIComponent(id)}`;
  audio.dataset.speechId = String(id);
  if (!soundOn) return;
  audio.play().catch((e) => { $('speech-status').textContent = `Cannot play the sound: ${e.message}`; });
}

function setSound(on) {
  soundOn = on;
  const b = $('sound-toggle');
  b.setAttribute('aria-pressed', on ? 'true' : 'false');
  b.textContent = on ? 'Sound on' : 'Sound off';
  if (!on) $('speech-audio').pause();
}

export function wirePatient() {
  buildFindingItems();
  buildPupils();
  $('findings-form').addEventListener('change', () => { session.findingsDirty = true; syncFindingsEnabled(); say($('findings-message'), 'Not applied yet.', 'info'); });
  $('findings-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const f = readFindings();
    $('findings-apply').disabled = true;
    try {
      const r = await api('PUT', '/api/findings', f);
      session.findingsDirty = false;
      const now = (r && r.findings) || f;
      session.findingsPinned = { findings: now, until: performance.now() + 5000 };
      if (session.status) session.status.findings = now;
      fillFindings(now);
      say($('findings-message'), `Applied: ${now.mode === 'neurological' ? 'neurological' : 'normal'} — ${findingsSummary(now)}`, 'ok');
    } catch (e) {
      say($('findings-message'), e.status === 409 ? `The patient can be changed only in training mode (now: ${STATE_LABELS[session.status && session.status.state] || 'not training'}). ${e.body.error || ''}` : explain(e), 'error');
    } finally {
      $('findings-apply').disabled = false;
    }
  });
  $('sound-toggle').addEventListener('click', () => setSound(!soundOn));
}
