// The debrief view: the sessions, one session's timeline and its CSV / JSON export.

import { $, el, num, duration, clock, dateTime } from './dom.js';
import { api, explain } from './api.js';
import { REGION_NAMES, TOUCH_REASONS, regionName, findingsSummary, commandText } from './vocabulary.js';

// --- debrief ---------------------------------------------------------------------------

let debriefId = null;

export async function enterDebrief() {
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
}

const TIMELINE_KINDS = {
  touch: 'Touch', touched: 'Named the spot', response_started: 'Patient says', response_finished: 'Finished speaking',
  mode_change: 'Findings set', mode_changed: 'Mode changed', manual: 'Manual response', response: 'Patient says', command: 'Exam command',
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
}

export function wireDebrief() {
  $('sessions-refresh').addEventListener('click', enterDebrief);
}
