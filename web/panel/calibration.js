// The calibration view: the three-step wizard (hands off, progress, the result with its
// pictures, Accept / Roll back), the cameras' calibration and the history.

import { $, el, dateTime, fillKv, say } from './dom.js';
import { api, explain, retryBusy } from './api.js';
import { calibrationMetrics } from './vocabulary.js';
import { session } from './state.js';

// --- calibration wizard ----------------------------------------------------------------

export const calib = { phase: 'idle', timer: 0, shownId: null };

export function calibStep(n) {
  for (const k of [1, 2, 3]) $(`calib-step-${k}`).hidden = k !== n;
  $('calib-progress-box').hidden = n === 1;
  for (const li of document.querySelectorAll('#calib-steps li')) {
    const s = Number(li.dataset.step);
    li.className = s === n ? 'current' : s < n ? 'done' : '';
  }
}

export function showCalibProgress(percent, step) {
  const p = Math.max(0, Math.min(100, Number(percent) || 0));
  $('calib-progress').value = p;
  $('calib-percent').textContent = String(Math.round(p));
  $('calib-step').textContent = step || '';
}

// The live camera calibration's view, fetched again with each progress poll while it runs.
function showLiveView(live) {
  $('calib-live-box').hidden = !live;
  $('calib-running-text').textContent = live
    ? 'Calibrating the cameras: hold the checkerboard in front of them, move it slowly, and hold it still now and then.'
    : 'Calibrating — keep hands off.';
  if (live) $('calib-live').src = `/api/calibration/live.jpg?t=${Date.now()}`;
}

export function calibRunning() {
  calib.phase = 'running';
  calibStep(2);
  // The last run's result must not pass for this one's while this one's loads.
  $('calib-result').textContent = '';
  $('calib-pictures').replaceChildren();
  fillKv($('calib-result-metrics'), []);
  say($('calib-message'), '', 'info');
  clearTimeout(calib.timer);
  calib.timer = setTimeout(refreshCalibration, 1000);
}

export async function refreshCalibration() {
  clearTimeout(calib.timer);
  if (!session.loggedIn) return;
  try {
    const c = await api('GET', '/api/calibration');
    showLiveView(c.running && c.live);
    if (c.running) {
      if (calib.phase !== 'running') calibRunning();
      showCalibProgress(c.percent, c.step);
      calib.timer = setTimeout(refreshCalibration, 1000);
      return;
    }
    if (calib.phase === 'running') {
      calib.phase = 'result';
      await showCalibResult(c.result);
    }
  } catch (e) {
    say($('calib-message'), explain(e), 'error');
    if (calib.phase === 'running') calib.timer = setTimeout(refreshCalibration, 2000);
  }
}

async function showCalibResult(result) {
  calibStep(3);
  if (!result) {
    $('calib-result').textContent = 'The calibration ended without a result.';
    $('calib-accept').hidden = true;
    $('calib-pictures').replaceChildren();
    return;
  }
  if (result.ok) {
    showCalibProgress(100, 'done');
    $('calib-result').textContent = `Calibration #${result.id} finished and is now active.`;
    $('calib-result').dataset.ok = 'true';
  } else {
    $('calib-result').textContent = `Calibration failed: ${result.message || 'no reason given'}. The previous calibration stays active.`;
    $('calib-result').dataset.ok = 'false';
  }
  const list = await loadCalibrations();
  if (result.ok && result.id !== undefined) showCalibration(list.find((c) => c.id === result.id) || { id: result.id, pictures: [] });
  else {
    $('calib-accept').hidden = true;
    $('calib-pictures').replaceChildren();
    fillKv($('calib-result-metrics'), []);
  }
}

function showCalibration(c) {
  calib.shownId = c.id;
  calibStep(3);
  if (calib.phase !== 'result') {
    $('calib-result').textContent = `Calibration #${c.id} (${c.status || 'stored'}), made ${dateTime(c.created_s)}.`;
    $('calib-result').dataset.ok = '';
  }
  fillKv($('calib-result-metrics'), calibrationMetrics(c.metrics));
  $('calib-accept').hidden = false;
  $('calib-accept').textContent = c.status === 'active' ? `Accept #${c.id} (active)` : `Accept #${c.id}`;
  $('calib-pictures').replaceChildren(...(c.pictures || []).map((name) => {
    const url = `/api/calibrations/${encodeURIComponent(c.id)}/pictures/${encodeURIComponent(name)}`;
    return el('figure', { class: 'picture', dataset: { picture: name } },
      el('a', { href: url, target: '_blank', rel: 'noopener' }, el('img', { src: url, alt: name, loading: 'lazy' })),
      el('figcaption', { text: name.replace(/\.png$/, '').replace(/[_-]/g, ' ') }));
  }));
  if (!(c.pictures || []).length) $('calib-pictures').append(el('p', { class: 'muted', text: 'No pictures for this calibration.' }));
}

async function loadCalibrations() {
  let list = [];
  try {
    list = (await api('GET', '/api/calibrations')) || [];
  } catch (e) {
    say($('calib-message'), explain(e), 'error');
    return [];
  }
  const body = $('calib-history').tBodies[0];
  body.replaceChildren(...list.map((c) => el('tr', { dataset: { id: c.id, status: c.status || '' }, class: c.status === 'active' ? 'active' : '' },
    el('td', { text: `#${c.id}` }),
    el('td', { text: c.status || '' }),
    el('td', { text: dateTime(c.created_s) }),
    el('td', { class: 'metrics', text: calibrationMetrics(c.metrics).filter(([k]) => !k.startsWith(' ')).slice(0, 3).map(([k, v]) => `${k}: ${v}`).join(' · ') }),
    el('td', {},
      el('button', { type: 'button', class: 'small', text: 'View', onclick: () => { calib.phase = 'idle'; showCalibration(c); } }),
      c.status !== 'active' ? el('button', { type: 'button', class: 'small', text: 'Accept', onclick: () => acceptCalibration(c.id) }) : null))));
  if (!list.length) body.append(el('tr', {}, el('td', { colspan: 5, class: 'muted', text: 'No calibrations yet.' })));
  return list;
}


async function acceptCalibration(id) {
  try {
    const r = await retryBusy(() => api('POST', `/api/calibrations/${encodeURIComponent(id)}/accept`), $('calib-message'));
    say($('calib-message'), `Calibration #${(r && r.active) ?? id} is active.`, 'ok');
  } catch (e) {
    say($('calib-message'), e.status === 409 ? `Calibration #${id} cannot be made active: ${e.body.error || 'it did not pass its checks'} (409).` : explain(e), 'error');
  }
  loadCalibrations();
}

export function enterCalibration() {
  if (calib.phase === 'idle' && calib.shownId === null) calibStep(1);
  refreshCalibration();
  loadCalibrations();
}

// What a calibration keeps of the cameras, and what to do when there is nothing to keep.
export function showCameraCalibration(c) {
  if (!c) return;
  const text = c.stored
    ? 'Cameras: calibrated. Their calibration is kept: cameras do not move when a shell is swapped or bumped.'
    : c.jig
      ? 'Cameras: not calibrated yet. The checkerboard jig calibrates them first.'
      : 'Cameras: not calibrated. Tick "Calibrate the cameras live" and hold a printed checkerboard in front of them, ' +
        'or photograph one with every camera and run "touchshell calibrate cameras" on the box (see "Calibrating a rig ' +
        'you built" in the docs).';
  $('calib-cameras').textContent = text;
  $('calib-redo-cameras-label').hidden = !(c.stored && c.jig);
  if ($('calib-redo-cameras-label').hidden) $('calib-redo-cameras').checked = false;
}

export function wireCalibration() {
  $('calib-start').addEventListener('click', async () => {
    $('calib-start').disabled = true;
    try {
      const live = $('calib-live-cameras').checked;
      await api('POST', '/api/calibration', live ? { cameras: true, live: true } : $('calib-redo-cameras').checked ? { cameras: true } : undefined);
      showCalibProgress(0, 'starting');
      showLiveView(live);
      calibRunning();
    } catch (e) {
      say($('calib-message'), explain(e), 'error');
    } finally {
      $('calib-start').disabled = false;
    }
  });
  $('calib-accept').addEventListener('click', () => { if (calib.shownId !== null) acceptCalibration(calib.shownId); });
  $('calib-rollback').addEventListener('click', async () => {
    try {
      const r = await retryBusy(() => api('POST', '/api/calibrations/rollback'), $('calib-message'));
      say($('calib-message'), `Rolled back: calibration #${r && r.active} is active.`, 'ok');
    } catch (e) {
      say($('calib-message'), explain(e), 'error');
    }
    loadCalibrations();
  });
  $('calib-again').addEventListener('click', () => { calib.phase = 'idle'; calib.shownId = null; say($('calib-message'), '', 'info'); calibStep(1); });
}
