// The dashboard view: the status polled every 2 s (and handed on to the other views), the
// state pill, the dashboard's figures and the shell picker.

import { $, el, num, duration, fillKv, say } from './dom.js';
import { api, explain, retryBusy, setStreamStatus } from './api.js';
import { STATE_LABELS, findingsSummary, calibrationMetrics } from './vocabulary.js';
import { session, sameFindings } from './state.js';
import { syncCameraViews, sizePreview } from './live.js';
import { fillFindings, showConsistency } from './patient.js';
import { calib, calibStep, calibRunning, showCalibProgress, showCameraCalibration } from './calibration.js';
import { acc, pollAccuracy } from './accuracy.js';

// --- status ----------------------------------------------------------------------------

let statusTimer = 0;

export async function pollStatus() {
  clearTimeout(statusTimer);
  if (!session.loggedIn) return;
  try {
    session.status = await api('GET', '/api/status');
    onStatus(session.status);
  } catch (e) {
    if (!session.loggedIn) return;
    if (e.network) setStreamStatus(false, 'Cannot reach the box; retrying…');
  }
  if (session.loggedIn) statusTimer = setTimeout(pollStatus, 2000);
}

// On logging out: no more polls.
export function stopStatus() {
  clearTimeout(statusTimer);
}

function onStatus(s) {
  if (session.findingsPinned) {
    if (sameFindings(s.findings, session.findingsPinned.findings) || performance.now() > session.findingsPinned.until) session.findingsPinned = null;
    else s.findings = session.findingsPinned.findings;
  }
  showState(s.state, s.reason);
  if (session.currentView === 'dashboard') renderDashboard(s);
  $('finger-controls').hidden = !s.sim;
  $('overlay').classList.toggle('finger', !!s.sim);
  $('acc-noise').hidden = !s.sim;
  $('acc-noise-label').hidden = !s.sim;
  syncCameraViews(s.cameras || []);
  if (s.projector) sizePreview(s.projector);
  showCameraCalibration(s.camera_calibration);
  if (s.calibrating && s.calibrating.running && calib.phase !== 'running') calibRunning();
  if (s.calibrating && s.calibrating.running) showCalibProgress(s.calibrating.percent, s.calibrating.step);
  if (s.accuracy && s.accuracy.running && !acc.polling) pollAccuracy();
  if (!session.findingsDirty && s.findings) fillFindings(s.findings);
  showConsistency(s.consistency);
}

export function showState(state, reason) {
  const pill = $('state-pill');
  pill.textContent = STATE_LABELS[state] || state || '…';
  pill.dataset.state = state || '';
  pill.title = reason || '';
  if (session.status) {
    session.status.state = state;
    session.status.reason = reason;
  }
}

export function renderDashboard(s) {
  const st = $('dash-state');
  st.textContent = STATE_LABELS[s.state] || s.state;
  st.dataset.state = s.state;
  $('dash-reason').textContent = s.reason || '';
  $('dash-reason').hidden = !s.reason;
  $('dash-board').textContent = `${s.board || '–'}${s.sim ? ' (simulated)' : ''}`;
  $('dash-shell').textContent = s.shell || '–';
  $('dash-uptime').textContent = duration(s.uptime_s);
  $('dash-speaking').textContent = s.speaking ? 'yes' : 'no';
  // Under TLS, the certificate's fingerprint, to check once against the browser's and the
  // projector's "calibration needed" screen.
  const web = s.web || {};
  $('dash-web').textContent = web.tls ? `HTTPS, certificate SHA-256 ${web.certificate_sha256}` : 'HTTP';
  $('dash-web').classList.toggle('fingerprint', Boolean(web.tls));

  const f = s.findings || {};
  const mode = $('dash-mode');
  mode.textContent = f.mode === 'neurological' ? 'Neurological (stroke)' : f.mode === 'normal' ? 'Normal (healthy)' : '–';
  mode.dataset.mode = f.mode || '';
  $('dash-findings').textContent = findingsSummary(f);

  const cams = $('dash-cameras');
  cams.replaceChildren(...(s.cameras || []).map((c, i) => el('li', { class: c.healthy ? 'ok' : 'bad', dataset: { camera: i } },
    el('span', { class: 'dot', 'aria-hidden': 'true' }),
    el('strong', { text: c.name || `camera ${i}` }), ` ${num(c.fps)}${c.nominal_fps ? ` of ${num(c.nominal_fps, 0)}` : ''} fps — ${c.healthy ? 'healthy' : 'NOT healthy'}`)));
  if (!(s.cameras || []).length) cams.append(el('li', { class: 'bad', text: 'no cameras' }));

  const p = s.projector;
  $('dash-projector').textContent = p ? `${p.name} — ${p.width} × ${p.height} px` : 'no projector';

  const c = s.calibration;
  $('dash-calibration').textContent = c && c.id !== undefined && c.id !== null
    ? `Calibration #${c.id}, made ${duration(c.age_s)} ago` : 'No calibration';
  fillKv($('dash-calibration-metrics'), c ? calibrationMetrics(c.metrics).slice(0, 8) : []);

  const t = s.training || {};
  $('dash-frame-sets').textContent = t.frame_sets ?? '–';
  $('dash-touches').textContent = t.touches ?? '–';
  $('dash-answers').textContent = t.answers ?? '–';
  $('dash-latency').textContent = t.latency_p99_ms !== undefined ? `${num(t.latency_p99_ms)} ms${t.latency_p50_ms !== undefined ? ` (median ${num(t.latency_p50_ms)} ms)` : ''}` : '–';
  $('dash-sensing').textContent = t.sensing_fps !== undefined ? `${num(t.sensing_fps)} frame sets/s` : '–';
  $('dash-frames-drawn').textContent = t.frames_drawn !== undefined ? `${t.frames_drawn}${t.late_frames !== undefined ? ` (${t.late_frames} late)` : ''}` : '–';

  const act = [];
  if (s.calibrating && s.calibrating.running) act.push(`Calibrating: ${s.calibrating.percent} % — ${s.calibrating.step}`);
  if (s.accuracy && s.accuracy.running) act.push(`Accuracy test: ${s.accuracy.done} of ${s.accuracy.total}`);
  $('dash-activity').textContent = act.join(' · ');

  // The shells' list changes with the mounted shell and its calibration.
  const key = `${s.shell}|${c ? c.id : ''}`;
  if (key !== shells.key && !shells.busy) {
    shells.key = key;
    loadShells();
  }
}

// --- shells: the shell picker on the dashboard -----------------------------------------

export const shells = { key: '', busy: false };

async function loadShells() {
  try {
    showShells(await api('GET', '/api/shells'));
  } catch (e) {
    if (e.status === 404) $('dash-shells-card').hidden = true;   // a daemon without shells
    else say($('shell-message'), explain(e), 'error');
  }
}

function showShells(r) {
  $('dash-shells-card').hidden = false;
  const list = $('dash-shells');
  list.replaceChildren(...((r && r.shells) || []).map((sh) => {
    const mounted = sh.name === r.mounted;
    const calibrated = sh.active_calibration !== null && sh.active_calibration !== undefined;
    return el('li', { class: mounted ? 'mounted' : '', dataset: { shell: sh.name, mounted: String(mounted), calibrated: String(calibrated) } },
      el('div', { class: 'shell-text' },
        el('strong', { text: sh.name }),
        mounted ? el('span', { class: 'tag', text: 'mounted' }) : null,
        sh.description ? el('p', { class: 'muted desc', text: sh.description }) : null,
        el('p', { class: calibrated ? 'cal ok' : 'cal needs', text: calibrated ? `calibrated (#${sh.active_calibration})` : 'needs calibration' })),
      mounted ? null : el('button', {
        type: 'button', class: 'small', id: `shell-mount-${sh.name}`, 'data-testid': `shell-mount-${sh.name}`, text: 'Mount',
        disabled: shells.busy, onclick: () => mountShell(sh.name, calibrated),
      }));
  }));
  if (!list.childElementCount) list.append(el('li', { class: 'muted', text: 'The board names no shells.' }));
}

async function mountShell(name, calibrated) {
  const then = calibrated ? 'training resumes on its calibration' : 'it has no calibration yet, so the box will need one';
  if (!window.confirm(`Mount the ${name} shell? This interrupts training; ${then}.`)) return;
  shells.busy = true;
  for (const b of $('dash-shells').querySelectorAll('button')) b.disabled = true;
  const button = $(`shell-mount-${name}`);
  if (button) button.textContent = 'Mounting…';
  say($('shell-message'), `Mounting the ${name} shell…`, 'info');
  try {
    const r = await retryBusy(() => api('PUT', '/api/shell', { name }), $('shell-message'));
    shells.busy = false;
    showShells(r);
    say($('shell-message'), `The ${r.mounted} shell is mounted.${calibrated ? '' : ' Calibrate it in the Calibration view.'}`, 'ok');
    // The calibration view showed the previous shell's calibration.
    if (calib.phase !== 'running') { calib.phase = 'idle'; calib.shownId = null; calibStep(1); }
  } catch (e) {
    shells.busy = false;
    say($('shell-message'), explain(e), 'error');
    loadShells();
  }
  pollStatus();
}
