// The debrief view: the sessions, one session's timeline and its CSV / JSON export, the
// trainee's NIHSS scored against the case, the checklist, the debrief's exports, and
// deleting a session.

import { $, el, num, duration, clock, dateTime, say, mmss } from './dom.js';
import { api, explain } from './api.js';
import { NIHSS, REGION_NAMES, TOUCH_REASONS, regionName, findingsSummary, commandText } from './vocabulary.js';

// --- debrief ---------------------------------------------------------------------------

let debriefId = null;

// `open`: a session to open at once (from the case view's "Debrief this session").
export async function enterDebrief(open) {
  const list = $('session-list');
  let sessions = [];
  try {
    sessions = (await api('GET', '/api/sessions')) || [];
  } catch (e) {
    list.replaceChildren(el('li', { class: 'error', text: explain(e) }));
    return;
  }
  list.replaceChildren(...sessions.map((s) => el('li', {},
    el('button', {
      type: 'button', class: s.id === debriefId ? 'session selected' : 'session', id: `session-${s.id}`, 'data-testid': `session-${s.id}`,
      dataset: { session: s.id }, onclick: () => openSession(s),
    },
    el('strong', { text: `Session #${s.id}` }),
    el('span', { text: ` ${dateTime(s.started_s)}` }),
    el('span', { class: 'muted', text: ` — ${s.events !== undefined ? `${s.events} events, ` : ''}${s.ended_s ? duration(s.ended_s - s.started_s) : 'ongoing'}${s.shell ? `, ${s.shell}` : ''}` })))));
  if (!sessions.length) list.append(el('li', { class: 'muted', text: 'No sessions yet.' }));
  const wanted = sessions.find((s) => String(s.id) === String(open));
  if (wanted) openSession(wanted);
}

const TIMELINE_KINDS = {
  touch: 'Touch', touched: 'Named the spot', response_started: 'Patient says', response_finished: 'Finished speaking',
  mode_change: 'Findings set', mode_changed: 'Mode changed', manual: 'Manual response', response: 'Patient says', command: 'Exam command',
  case: 'Case', say: 'Said for the patient', nihss: "Trainee's NIHSS",
};

function timelineKind(e) {
  const d = e.detail || {};
  if (e.kind === 'touch' && d.phase) return `Touch ${d.phase}`;
  return TIMELINE_KINDS[e.kind] || e.kind.replace(/_/g, ' ');
}

// The region an event is about: a response names it in its reason.
function timelineRegion(e) {
  const d = e.detail || {};
  if (e.region && e.region !== 'none') return e.region;
  if (typeof d.reason === 'string' && d.reason in REGION_NAMES && d.reason !== 'none') return d.reason;
  return '';
}

function detailText(e) {
  const d = e.detail || {};
  if (typeof d !== 'object') return String(d);
  if (d.findings) return `${d.findings.mode === 'neurological' ? 'Neurological' : 'Normal'}: ${findingsSummary(d.findings)}`;
  if (e.kind === 'command') return commandText(d);
  if (e.kind === 'case') {
    if (d.event === 'step') return `step ${d.step + 1}: ${d.label}${d.note ? ` — note: ${d.note}` : ''}`;
    return `${d.event}${d.title ? `: ${d.title}` : ''}${d.event === 'started' && d.speed !== 1 ? ` (×${d.speed})` : ''}`;
  }
  if (e.kind === 'say') return `${d.by === 'case' ? "the case's line" : "the instructor's words"}: “${d.text}”`;
  if (e.kind === 'nihss') return `${d.trainee || 'the trainee'}: ${Object.entries(d.items || {}).map(([k, v]) => `${k}=${v}`).join(', ')}`;
  if (e.kind === 'touched') {
    const why = d.reason && d.reason !== 'named' ? TOUCH_REASONS[d.reason] || d.reason : '';
    const side = d.side && d.side !== 'midline' ? `${d.side} side` : '';
    return [d.text ? `“${d.text}”` : '', why, side, d.stimulus ? `stimulus ${d.stimulus}` : ''].filter(Boolean).join(' — ');
  }
  if (d.text) return `“${d.text}”${d.reason && !(d.reason in REGION_NAMES) ? ` (${d.reason})` : ''}`;
  if (e.kind === 'touch') {
    const at = Array.isArray(d.pro2) ? ` at (${num(d.pro2[0], 0)}, ${num(d.pro2[1], 0)}) px` : '';
    return `finger ${d.id ?? ''}${at}`;
  }
  if (d.action || d.line) return d.action ? `action: ${d.action}` : `line: ${d.line}`;
  return Object.entries(d).filter(([, v]) => v !== null && v !== '' && typeof v !== 'object')
    .map(([k, v]) => `${k}: ${typeof v === 'number' && !Number.isInteger(v) ? v.toFixed(1) : v}`).join(', ');
}

async function openSession(s) {
  debriefId = s.id;
  for (const b of document.querySelectorAll('#session-list button')) b.classList.toggle('selected', b.dataset.session === String(s.id));
  $('debrief-title').textContent = `Session #${s.id}`;
  const csv = $('debrief-export');
  csv.href = `/api/sessions/${encodeURIComponent(s.id)}/export?format=csv`;
  csv.setAttribute('download', `session-${s.id}.csv`);
  csv.hidden = false;
  const json = $('debrief-export-json');
  json.href = `/api/sessions/${encodeURIComponent(s.id)}/export?format=json`;
  json.setAttribute('download', `session-${s.id}.json`);
  json.hidden = false;
  const body = $('debrief-timeline').tBodies[0];
  body.replaceChildren(el('tr', {}, el('td', { colspan: 5, class: 'muted', text: 'Loading…' })));
  let evs = [];
  try {
    evs = (await api('GET', `/api/sessions/${encodeURIComponent(s.id)}/events`)) || [];
  } catch (e) {
    body.replaceChildren(el('tr', {}, el('td', { colspan: 5, class: 'error', text: explain(e) })));
    return;
  }
  if (debriefId !== s.id) return;
  const t0 = Math.min(s.started_s || Infinity, ...evs.map((e) => e.t_s || Infinity));
  body.replaceChildren(...evs.map((e) => {
    const rel = Math.max(0, (e.t_s || t0) - t0);
    return el('tr', { class: `ev-${e.kind}`, dataset: { kind: e.kind, region: e.region || '' } },
      el('td', { title: dateTime(e.t_s) }, clock(e.t_s), el('span', { class: 'muted rel', text: ` +${Math.floor(rel / 60)}:${(rel % 60).toFixed(1).padStart(4, '0')}` })),
      el('td', { class: 'kind', title: e.kind, text: timelineKind(e) }),
      el('td', { class: 'region-cell' }, timelineRegion(e) ? el('span', { text: regionName(timelineRegion(e)) }) : '–', timelineRegion(e) ? el('code', { class: 'region', text: timelineRegion(e) }) : ''),
      el('td', { text: e.mode || '' }),
      el('td', { text: detailText(e) }));
  }));
  if (!evs.length) body.append(el('tr', {}, el('td', { colspan: 5, class: 'muted', text: 'No events in this session.' })));
  const touchesN = evs.filter((e) => e.kind === 'touch' && (!e.detail || !e.detail.phase || e.detail.phase === 'down')).length;
  const answers = evs.filter((e) => (e.kind === 'response_started' || e.kind === 'response') && e.detail && e.detail.text).length;
  const regions = [...new Set(evs.filter((e) => e.kind === 'touch').map(timelineRegion).filter(Boolean))].map(regionName);
  const modes = [...new Set(evs.map((e) => e.mode).filter(Boolean))];
  $('debrief-summary').textContent = `${evs.length} events: ${touchesN} touches, ${answers} answers. Touched: ${regions.join(', ') || 'nothing'}. Modes: ${modes.join(', ') || '–'}.`;
  showScoring(s.id, await api('GET', `/api/sessions/${encodeURIComponent(s.id)}/debrief`).catch((e) => ({ error: explain(e) })));
}

// --- the trainee's score ---------------------------------------------------------------


// The form: one choice per item the head shows, blank for "not entered".
function buildNihssForm(items, entered) {
  const byItem = Object.fromEntries(NIHSS.map((it) => [String(it.item), it]));
  $('nihss-items').replaceChildren(...items.map((item) => {
    const words = byItem[item.id] ? byItem[item.id].scores : [];
    const select = el('select', { id: `nihss-${item.id}`, 'data-testid': `nihss-${item.id}`, dataset: { item: item.id } },
      el('option', { value: '', text: '–' }),
      ...Array.from({ length: item.top + 1 }, (_, k) => el('option', { value: String(k), text: words[k] ? `${k}: ${words[k]}` : String(k) })));
    if (entered && entered[item.id] !== undefined && entered[item.id] !== null) select.value = String(entered[item.id]);
    return el('label', { class: 'nihss-item', for: `nihss-${item.id}` }, el('span', { text: `${item.id} ${item.name}` }), select);
  }));
}

function showScoring(id, d) {
  const box = $('debrief-score-box');
  box.hidden = false;
  box.dataset.session = String(id);
  if (d.error) {
    $('debrief-result').replaceChildren(el('p', { class: 'error', text: d.error }));
    return;
  }
  // A session may hold several cases: each has its own debrief.
  box.dataset.run = d.run === null || d.run === undefined ? '' : String(d.run);
  const runs = d.runs || [];
  const pick = $('debrief-run');
  pick.hidden = runs.length < 2;
  pick.replaceChildren(...runs.map((r) => el('option', { value: String(r.run), text: `Case ${r.run + 1}: ${r.title} (${clock(r.started_s)})` })));
  pick.value = box.dataset.run;
  $('debrief-case').textContent = d.case_title ? `Case: ${d.case_title}` : 'No case was run in this session: a NIHSS entered here is scored against the findings set by hand.';
  // Open for a case's session or one already scored; folded away otherwise.
  $('nihss-details').open = !!(d.case_title || d.score);
  $('nihss-trainee').value = d.trainee || $('nihss-trainee').value;
  const entered = d.score ? Object.fromEntries(d.score.items.map((i) => [i.id, i.entered])) : null;
  buildNihssForm(d.items, entered);
  const result = $('debrief-result');
  if (!d.score) {
    result.replaceChildren(el('p', { class: 'muted', text: 'No NIHSS entered yet for this session.' }));
  } else {
    const sc = d.score;
    result.replaceChildren(
      el('p', { class: 'big', id: 'debrief-total', 'data-testid': 'debrief-total' }, `Entered ${sc.entered_total}, the case's ${sc.expected_total}. `,
        el('span', { 'data-testid': 'debrief-missed', text: sc.missed.length ? `Items missed: ${sc.missed.join(', ')}` : 'Every item right.' })),
      el('table', { class: 'score-table' }, el('thead', {}, el('tr', {}, el('th', { text: 'Item' }), el('th', { text: 'Entered' }), el('th', { text: "The case's" }))),
        el('tbody', {}, ...sc.items.map((i) => el('tr', { class: i.correct ? 'right' : 'wrong', 'data-testid': `score-${i.id}`, dataset: { correct: String(i.correct) } },
          el('td', { text: `${i.id} ${i.name}` }), el('td', { text: i.entered === null ? '–' : String(i.entered) }), el('td', { text: String(i.expected) }))))),
      el('p', { class: 'muted', text: `Scored against the findings in force at ${mmss(sc.at_s)} from the case's start${d.first_correct_s !== null ? `; the first correct abnormal finding at ${mmss(d.first_correct_s)}` : ''}.` }));
  }
  $('debrief-checklist').replaceChildren(...d.checklist.map((c) => el('li', { class: c.done ? 'done' : 'missing', 'data-testid': `check-${c.id}` },
    c.done ? `✓ ${c.text} (at ${mmss(c.at_s)})` : `✗ ${c.text}`)));
  const query = box.dataset.run ? `?run=${box.dataset.run}` : '';
  for (const [link, format] of [['debrief-csv', 'csv'], ['debrief-print', 'html']]) {
    const a = $(link);
    a.href = `/api/sessions/${encodeURIComponent(id)}/debrief.${format}${query}`;
    a.setAttribute('download', `debrief-${id}.${format}`);
    a.hidden = false;
  }
}

async function submitNihss(ev) {
  ev.preventDefault();
  const id = $('debrief-score-box').dataset.session;
  const items = {};
  for (const select of document.querySelectorAll('#nihss-items select')) {
    if (select.value !== '') items[select.dataset.item] = Number(select.value);
  }
  const msg = $('nihss-message');
  const body = { trainee: $('nihss-trainee').value, items };
  if ($('debrief-score-box').dataset.run) body.run = Number($('debrief-score-box').dataset.run);
  try {
    const d = await api('PUT', `/api/sessions/${encodeURIComponent(id)}/nihss`, body);
    say(msg, 'Scored.', 'ok');
    showScoring(id, d);
  } catch (e) {
    say(msg, explain(e), 'error');
  }
}

async function deleteSession() {
  const id = $('debrief-score-box').dataset.session;
  if (!id || !window.confirm(`Delete session #${id} and everything recorded in it, the trainee's name and score too?`)) return;
  try {
    await api('DELETE', `/api/sessions/${encodeURIComponent(id)}`);
    say($('nihss-message'), `Session #${id} deleted.`, 'ok');
    $('debrief-score-box').hidden = true;
    debriefId = null;
    $('debrief-title').textContent = 'Choose a session';
    $('debrief-timeline').tBodies[0].replaceChildren();
    for (const a of ['debrief-export', 'debrief-export-json']) $(a).hidden = true;
    $('debrief-summary').textContent = '';
    enterDebrief();
  } catch (e) {
    say($('nihss-message'), explain(e), 'error');
  }
}

async function chooseRun() {
  const id = $('debrief-score-box').dataset.session;
  const d = await api('GET', `/api/sessions/${encodeURIComponent(id)}/debrief?run=${encodeURIComponent($('debrief-run').value)}`).catch((e) => ({ error: explain(e) }));
  showScoring(id, d);
}

export function wireDebrief() {
  $('sessions-refresh').addEventListener('click', () => enterDebrief());
  $('debrief-run').addEventListener('change', chooseRun);
  $('nihss-form').addEventListener('submit', submitNihss);
  $('session-delete').addEventListener('click', deleteSession);
}
