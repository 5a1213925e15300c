// The case view: the case library, a running case's clocks (since last known well, the
// thrombolysis window, the case's own), its timeline and notes, its controls, and the
// instructor's voice through the patient.

import { $, el, say, mmss } from './dom.js';
import { api, explain } from './api.js';
import { session } from './state.js';

let library = [];
let shown = { running: false };  // the last case state from the box
let shownAt = 0;                 // when it came (performance.now(), ms)
let ticker = 0;
let previewTimer = 0;

// h:mm:ss, with a sign for the window once it has passed.
function hms(s) {
  const neg = s < 0;
  const t = Math.floor(Math.abs(s));
  const h = Math.floor(t / 3600);
  const m = Math.floor((t % 3600) / 60);
  const sec = t % 60;
  return `${neg ? '−' : ''}${h}:${String(m).padStart(2, '0')}:${String(sec).padStart(2, '0')}`;
}


function stepWhen(s) {
  if (s.when === 'time') return s.after_s !== undefined ? `${mmss(s.after_s)} after the step before` : `at ${mmss(s.at_s)}`;
  if (s.when === 'touch') return `on a touch: ${s.on_touch.replace(/_/g, ' ')}`;
  if (s.when === 'command') return `on the command: ${s.on_command.replace(/_/g, ' ')}`;
  return `on “${s.on_next}”`;
}

// The clocks move between the box's updates at the case's speed.
function tick() {
  const c = shown;
  if (!c.running) return;
  const dt = c.paused ? 0 : ((performance.now() - shownAt) / 1000) * (c.speed || 1);
  $('case-clock').textContent = hms(c.clock_s + dt);
  $('case-lkw').textContent = hms(c.since_last_known_well_s + dt);
  const left = c.window_left_s - dt;
  const w = $('case-window');
  w.textContent = left >= 0 ? hms(left) : `passed ${hms(-left)} ago`;
  w.dataset.left = left < 0 ? 'passed' : left < 3600 ? 'short' : 'ok';
}

export function showCase(c) {
  shown = c || { running: false };
  shownAt = performance.now();
  const running = !!shown.running;
  const view = running ? shown : shown.last;
  $('case-start').disabled = running;
  $('case-choice').disabled = running;
  $('case-pause').disabled = !running;
  $('case-pause').textContent = running && shown.paused ? 'Resume' : 'Pause';
  $('case-end').disabled = !running;
  const waiting = running && !shown.finished ? shown.steps[shown.steps_done] : null;
  $('case-next').disabled = !running || shown.finished;
  $('case-next').textContent = waiting && waiting.when === 'next' ? waiting.on_next : 'Next step';
  $('case-running').dataset.running = running ? 'true' : 'false';
  $('case-title').textContent = view ? `${view.title}${running ? (shown.paused ? ' (paused)' : '') : ' (ended)'}` : 'No case is running';
  const p = view && view.patient;
  $('case-patient').textContent = p ? `${p.name}, ${p.age}. ${(p.history || []).join('; ')}` : '';
  $('case-goals').replaceChildren(...(view ? view.goals : []).map((g) => el('li', { text: g })));
  $('case-steps').replaceChildren(...(view ? view.steps : []).map((s, i) => el('li', {
    class: s.came_at_s !== null ? 'done' : i === view.steps_done ? 'waiting' : '', id: `case-step-${i}`, 'data-testid': `case-step-${i}`, dataset: { came: s.came_at_s !== null ? 'true' : 'false' },
  }, el('strong', { text: s.label }), el('span', { class: 'muted', text: s.came_at_s !== null ? ` — came at ${mmss(s.came_at_s)}` : ` — ${stepWhen(s)}` }))));
  $('case-notes').replaceChildren(...(view && view.notes ? view.notes : []).map((n) => el('li', {}, el('span', { class: 'muted', text: `${mmss(n.clock_s)} ` }), n.text)));
  const debrief = $('case-debrief');
  debrief.hidden = !view || !view.session;
  if (view && view.session) debrief.href = `#debrief/${view.session}`;
  if (!running) {
    for (const id of ['case-clock', 'case-lkw', 'case-window']) $(id).textContent = '–';
  }
  tick();
}

function showAbout() {
  const c = library.find((x) => x.id === $('case-choice').value);
  $('case-about').textContent = c ? `${c.patient.name}, ${c.patient.age}; last known well ${c.last_known_well_min} min before the start; ${c.steps} steps. Goals: ${c.goals.join(' ')}` : '';
}

// The face as the trainee sees it, once a second while the view is shown.
function refreshPreview() {
  $('case-preview').src = `/api/projector/preview.jpg?t=${Date.now()}`;
}

export function leaveCase() {
  clearInterval(previewTimer);
  previewTimer = 0;
}

export async function enterCase() {
  leaveCase();
  refreshPreview();
  previewTimer = setInterval(refreshPreview, 1000);
  try {
    const lib = await api('GET', '/api/cases');
    library = lib.cases || [];
    const choice = $('case-choice');
    const keep = choice.value;
    choice.replaceChildren(...library.map((c) => el('option', { value: c.id, text: c.title })));
    if (keep && library.some((c) => c.id === keep)) choice.value = keep;
    else if (library.some((c) => c.id === 'worsening')) choice.value = 'worsening';
    showAbout();
    if ((lib.problems || []).length) say($('case-message'), `Some case files do not read: ${lib.problems.join('; ')}`, 'error');
    showCase(await api('GET', '/api/case'));
  } catch (e) {
    say($('case-message'), explain(e), 'error');
  }
}

async function control(action, body = {}) {
  const msg = $('case-message');
  try {
    showCase(await api('POST', `/api/case/${action}`, body));
    say(msg, '', '');
  } catch (e) {
    say(msg, explain(e), 'error');
  }
}

export function wireCase() {
  $('case-choice').addEventListener('change', showAbout);
  $('case-start').addEventListener('click', () => control('start', { id: $('case-choice').value, speed: Number($('case-speed').value) }));
  $('case-pause').addEventListener('click', () => control(shown.paused ? 'resume' : 'pause'));
  $('case-next').addEventListener('click', () => control('next'));
  $('case-end').addEventListener('click', () => control('end'));
  $('say-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const msg = $('say-message');
    const text = $('say-text').value;
    try {
      await api('POST', '/api/say', { text });
      say(msg, `Said: “${text}”`, 'ok');
      $('say-text').value = '';
    } catch (e) {
      say(msg, explain(e), 'error');
    }
  });
  clearInterval(ticker);
  ticker = setInterval(() => { if (session.loggedIn) tick(); }, 500);
}
