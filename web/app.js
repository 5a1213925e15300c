// The instructor's control panel for touchshelld: the module that index.html loads. ES modules,
// no framework, no build step, nothing fetched from elsewhere: the server's
// Content-Security-Policy is default-src 'self', so there is no inline script or style and no
// eval; the DOM is built with textContent only. The API is docs/api.md.
//
// This module boots the panel, logs in (or sets the password on the first visit), routes
// between the views and hands each event from the stream to the views. The views, the API
// client and the small helpers are the modules in panel/.

import { $, num, sleep, say, banner } from './panel/dom.js';
import { api, explain, setCsrf, setHandlers, startEvents, stopEvents } from './panel/api.js';
import { STATE_LABELS, REGION_NAMES, FINDING_SILENCES, regionName, findingsSummary, touchedText, answerAbout, commandText } from './panel/vocabulary.js';
import { session } from './panel/state.js';
import { pollStatus, stopStatus, showState, renderDashboard, shells } from './panel/dashboard.js';
import { enterLive, leaveLive, wireFinger, onTouch, logEvent } from './panel/live.js';
import { enterPatient, wirePatient, fillFindings, onSpeech } from './panel/patient.js';
import { calib, calibStep, calibRunning, showCalibProgress, refreshCalibration, enterCalibration, wireCalibration } from './panel/calibration.js';
import { enterAccuracy, wireAccuracy, onAccuracyEvent } from './panel/accuracy.js';
import { enterDebrief, wireDebrief } from './panel/debrief.js';
import { enterCase, leaveCase, wireCase, showCase } from './panel/case.js';
import { loadSettings, wireSettings } from './panel/settings.js';

// --- logging in ------------------------------------------------------------------------

async function boot() {
  setHandlers({ loggedOut, event: onEvent });
  wireAuth();
  wireApp();
  try {
    const s = await api('GET', '/api/session', undefined, { auth: true });
    if (s && s.logged_in) {
      setCsrf(s.csrf || '');
      enterApp();
      return;
    }
  } catch (e) {
    if (e.status !== 401) say($('login-error'), explain(e), 'error');
  }
  showAuth();
}

async function showAuth(message = '') {
  $('app').hidden = true;
  $('auth').hidden = false;
  $('auth-loading').hidden = false;
  $('setup-form').hidden = true;
  $('login-form').hidden = true;
  for (let attempt = 0; ; ++attempt) {
    try {
      const s = await api('GET', '/api/setup', undefined, { auth: true });
      $('auth-loading').hidden = true;
      if (s.password_set) {
        $('login-form').hidden = false;
        say($('login-error'), message, 'info');
        $('login-password').value = '';
        $('login-password').focus();
      } else {
        $('setup-form').hidden = false;
        // A box on the network asks for the code its projector shows (whoever sets the
        // password must be at the box).
        $('setup-code-field').hidden = !s.code_needed;
        const wait = s.button_pressed ? 'The box\'s button was held: no code is needed for a minute.'
          : s.code_needed && !s.code_shown ? 'The box is starting or calibrating; its setup code shows on the projector when it is done.' : '';
        say($('setup-error'), message || wait, 'info');
        $('setup-password').focus();
      }
      return;
    } catch (e) {
      $('auth-loading').textContent = `${explain(e)} Trying again…`;
      await sleep(Math.min(5000, 1000 + attempt * 500));
    }
  }
}

let loginLockTimer = 0;
function lockLogin(seconds) {
  const button = $('login-submit');
  let left = Math.max(1, Math.ceil(seconds));
  clearInterval(loginLockTimer);
  button.disabled = true;
  const tick = () => {
    if (left <= 0) {
      clearInterval(loginLockTimer);
      button.disabled = false;
      say($('login-error'), 'You can try again now.', 'info');
      return;
    }
    say($('login-error'), `Too many attempts, wait ${left} s.`, 'error');
    left -= 1;
  };
  tick();
  loginLockTimer = setInterval(tick, 1000);
}

function wireAuth() {
  $('setup-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const p1 = $('setup-password').value;
    const p2 = $('setup-password2').value;
    if (p1.length < 8 || p1.length > 256) return say($('setup-error'), 'The password needs 8 to 256 characters.', 'error');
    if (p1 !== p2) return say($('setup-error'), 'The two passwords differ.', 'error');
    $('setup-submit').disabled = true;
    try {
      const body = { password: p1 };
      if (!$('setup-code-field').hidden) body.code = $('setup-code').value;
      const r = await api('POST', '/api/setup', body, { auth: true });
      setCsrf(r.csrf || '');
      $('setup-password').value = '';
      $('setup-password2').value = '';
      $('setup-code').value = '';
      say($('setup-error'), '', 'info');
      enterApp();
    } catch (e) {
      if (e.status === 409) {
        showAuth('A password is already set; log in with it.');
      } else {
        say($('setup-error'), explain(e), 'error');
      }
    } finally {
      $('setup-submit').disabled = false;
    }
  });

  $('login-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    if ($('login-submit').disabled) return;
    $('login-submit').disabled = true;
    say($('login-error'), '', 'info');
    try {
      const r = await api('POST', '/api/login', { password: $('login-password').value }, { auth: true });
      setCsrf(r.csrf || '');
      $('login-password').value = '';
      $('login-submit').disabled = false;
      enterApp();
    } catch (e) {
      $('login-submit').disabled = false;
      if (e.status === 429) lockLogin(Number(e.retryAfter) || 60);
      else if (e.status === 401) say($('login-error'), `Wrong password. (${e.body.error || '401'})`, 'error');
      else say($('login-error'), explain(e), 'error');
    }
  });
}

function enterApp() {
  session.loggedIn = true;
  $('auth').hidden = true;
  $('app').hidden = false;
  startEvents();
  pollStatus();
  route();
}

function loggedOut(message) {
  if (!session.loggedIn) return;
  session.loggedIn = false;
  setCsrf('');
  stopStatus();
  stopEvents();
  leaveView();
  session.currentView = '';
  session.responsesLoaded = false;
  showAuth(message);
}

// --- router ----------------------------------------------------------------------------

const VIEWS = {
  dashboard: { enter: () => { shells.key = ''; if (session.status) renderDashboard(session.status); } },
  live: { enter: enterLive, leave: leaveLive },
  patient: { enter: enterPatient },
  case: { enter: enterCase, leave: leaveCase },
  calibration: { enter: enterCalibration },
  accuracy: { enter: enterAccuracy },
  debrief: { enter: enterDebrief },
  settings: { enter: loadSettings },
};

function leaveView() {
  const v = VIEWS[session.currentView];
  if (v && v.leave) v.leave();
}

function route() {
  if (!session.loggedIn) return;
  // "#debrief/12": a view and what to open in it.
  const [first, arg] = location.hash.replace(/^#\/?/, '').split('/');
  let name = first || 'dashboard';
  if (!(name in VIEWS)) name = 'dashboard';
  if (name === session.currentView) {
    if (arg && VIEWS[name].enter) VIEWS[name].enter(arg);
    return;
  }
  leaveView();
  session.currentView = name;
  for (const key of Object.keys(VIEWS)) $(`view-${key}`).hidden = key !== name;
  for (const a of document.querySelectorAll('#nav a')) {
    if (a.dataset.view === name) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  }
  document.body.dataset.view = name;
  window.scrollTo(0, 0);
  const v = VIEWS[name];
  if (v.enter) v.enter(arg);
}

// --- the event stream: each event to the views it concerns -----------------------------

function onEvent(kind, d) {
  switch (kind) {
    case 'state':
      showState(d.state, d.reason);
      if (session.status && session.currentView === 'dashboard') renderDashboard(session.status);
      pollStatus();   // the rest of the status changes with the state
      logEvent(kind, `State: ${STATE_LABELS[d.state] || d.state}${d.reason ? ` — ${d.reason}` : ''}`);
      if (d.state === 'calibrating' && calib.phase !== 'running') calibRunning();
      break;
    case 'touch':
      onTouch(d);
      if (d.phase !== 'move') {
        logEvent(kind, `Touch ${d.id} ${d.phase}: ${regionName(d.region || '')} at (${num(d.u, 0)}, ${num(d.v, 0)})`, d.region);
      }
      break;
    case 'touched':
      logEvent(kind, touchedText(d), d.region, FINDING_SILENCES.includes(d.reason) ? 'finding' : undefined);
      break;
    case 'response_started':
      logEvent(kind, `Patient says: “${d.text || ''}”${d.reason ? ` (${answerAbout(d.reason)})` : ''}`, d.region && d.region !== 'none' ? d.region : d.reason in REGION_NAMES ? d.reason : undefined);
      onSpeech(d);
      break;
    case 'response_finished':
      logEvent(kind, `Patient finished${d.text ? `: “${d.text}”` : ''}`, d.region);
      break;
    case 'manual':
      logEvent(kind, `Manual ${d.action ? `action: ${d.action}` : d.line ? `line: ${d.line}` : JSON.stringify(d)}`);
      break;
    case 'command':
      logEvent(kind, commandText(d), undefined, d.reason && d.reason !== 'obeyed' ? 'finding' : undefined);
      break;
    case 'accuracy_done':
      logEvent(kind, `Accuracy test done${d.summary ? `: mean ${num(d.summary.mean_mm, 2)} mm, p95 ${num(d.summary.p95_mm, 2)} mm, missed ${d.summary.missed ?? 0}` : ''}`);
      onAccuracyEvent(d);
      break;
    case 'mode_change':
    case 'findings': {
      const f = d.findings || d;
      if (session.status) session.status.findings = f;
      if (!session.findingsDirty) fillFindings(f);
      if (session.status && session.currentView === 'dashboard') renderDashboard(session.status);
      logEvent(kind, `Findings: ${f.mode || ''} — ${findingsSummary(f)}`);
      break;
    }
    case 'progress':
      // The stream may deliver the end of a run after the poll has shown its result: those
      // late events are not a new run (a new run starts at 0 %).
      if (calib.phase === 'result' && Number(d.percent) > 0) break;
      if (calib.phase !== 'running') calibRunning();
      showCalibProgress(d.percent, d.step);
      break;
    case 'calibration_done':
      logEvent(kind, `Calibration done${d.ok === false ? `: failed — ${d.message || ''}` : d.id ? `: #${d.id}` : ''}`);
      refreshCalibration();
      break;
    case 'accuracy':
      logEvent(kind, `Accuracy target: ${d.missed ? 'missed' : `${num(d.error_mm, 2)} mm (${num(d.error_px, 1)} px)`}`);
      onAccuracyEvent(d);
      break;
    case 'case':
      showCase(d);
      session.responsesLoaded = false;  // a case brings its own lines: the patient view reloads them
      break;
    case 'say':
      logEvent(kind, `The instructor's words: “${d.text || ''}”`);
      break;
    case 'error':
      logEvent(kind, `Error: ${d.message || JSON.stringify(d)}`);
      banner(`The box reports: ${d.message || 'an error'}`);
      break;
    default:
      logEvent(kind, JSON.stringify(d));
  }
}

// --- wiring ----------------------------------------------------------------------------

function wireApp() {
  window.addEventListener('hashchange', route);
  $('logout').addEventListener('click', async () => {
    try {
      await api('POST', '/api/logout');
    } catch (e) {
      if (e.status !== 401) banner(explain(e));
    }
    loggedOut('Logged out.');
  });
  wireFinger();
  wirePatient();
  wireCalibration();
  wireAccuracy();
  wireDebrief();
  wireCase();
  wireSettings();
  calibStep(1);
}

boot();
