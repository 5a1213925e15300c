// The instructor's control panel for touchshelld. One ES module, no framework, nothing
// fetched from elsewhere: the server's Content-Security-Policy is default-src 'self', so
// there is no inline script or style and no eval; the DOM is built with textContent only.
// The API is docs/api.md.

const $ = (id) => document.getElementById(id);

// --- small helpers ------------------------------------------------------------------

function el(tag, props = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (v === true) e.setAttribute(k, '');
    else e.setAttribute(k, String(v));
  }
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

const SVG_NS = 'http://www.w3.org/2000/svg';
function svg(tag, attrs = {}, ...children) {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null) continue;
    if (k === 'text') e.textContent = v;
    else e.setAttribute(k, String(v));
  }
  for (const c of children) if (c) e.append(c);
  return e;
}

function num(x, digits = 1) {
  if (x === null || x === undefined || Number.isNaN(Number(x))) return '–';
  return Number(x).toFixed(digits);
}

function duration(s) {
  if (s === null || s === undefined) return '–';
  s = Number(s);
  if (s < 60) return `${s.toFixed(0)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${Math.floor(s % 60)} s`;
  if (s < 86400) return `${Math.floor(s / 3600)} h ${Math.floor((s % 3600) / 60)} min`;
  return `${Math.floor(s / 86400)} d ${Math.floor((s % 86400) / 3600)} h`;
}

function clock(epochS) {
  if (!epochS) return '–';
  return new Date(epochS * 1000).toLocaleTimeString([], { hour12: false });
}

function dateTime(epochS) {
  if (!epochS) return '–';
  return new Date(epochS * 1000).toLocaleString([], { hour12: false });
}

function nowClock() {
  return new Date().toLocaleTimeString([], { hour12: false });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Flattens a metrics object one or two levels deep into [label, text] pairs.
function flattenMetrics(metrics, limit = 14) {
  const out = [];
  const walk = (obj, prefix) => {
    for (const [k, v] of Object.entries(obj || {})) {
      if (out.length >= limit) return;
      const key = prefix ? `${prefix}.${k}` : k;
      if (v === null || v === undefined) out.push([key, '–']);
      else if (typeof v === 'number') out.push([key, Number.isInteger(v) ? String(v) : v.toFixed(3)]);
      else if (typeof v === 'boolean') out.push([key, v ? 'yes' : 'no']);
      else if (typeof v === 'string') out.push([key, v]);
      else if (Array.isArray(v)) out.push([key, v.every((x) => typeof x === 'number') ? v.map((x) => (Number.isInteger(x) ? x : x.toFixed(2))).join(', ') : `${v.length} items`]);
      else if (typeof v === 'object' && prefix.split('.').length < 2) walk(v, key);
      else out.push([key, JSON.stringify(v)]);
    }
  };
  walk(metrics, '');
  return out;
}

// The calibration metrics that matter to a technician, in words; anything unknown generically.
function calibrationMetrics(m) {
  if (!m || typeof m !== 'object') return [];
  const known = m.cameras || m.projector || m.scan || m.lut || 'joint_rms_px' in m || 'ok' in m;
  if (!known) return flattenMetrics(m);
  const px = (x) => (typeof x === 'number' ? `${x.toFixed(3)} px` : '–');
  const pct = (x) => (typeof x === 'number' ? `${(100 * x).toFixed(0)} %` : '–');
  const out = [];
  if ('ok' in m) out.push(['Passed its checks', m.ok ? 'yes' : 'NO']);
  if (Array.isArray(m.failures) && m.failures.length) out.push(['Failures', m.failures.map((f) => (typeof f === 'string' ? f : f.message || JSON.stringify(f))).join('; ')]);
  if ('joint_rms_px' in m) out.push(['Cameras, joint RMS', px(m.joint_rms_px)]);
  for (const c of Array.isArray(m.cameras) ? m.cameras : []) {
    out.push([`  ${c.name || 'camera'}`, `${px(c.rms_px)}${c.views_used !== undefined ? `, ${c.views_used} views` : ''}`]);
  }
  if (m.projector) {
    const p = m.projector;
    out.push(['Projector RMS', `${px(p.rms_px)}${p.points_used !== undefined ? ` (${p.points_used} of ${p.points} points)` : ''}`]);
  }
  if (m.scan) {
    const sc = m.scan;
    if (sc.circles_projected !== undefined) out.push(['Scan', `${sc.circles_reliable ?? '–'} reliable of ${sc.circles_projected} circles, RMS ${px(sc.triangulation_rms_px)}`]);
    if (sc.surface_vertices !== undefined) out.push(['Surface', `${sc.surface_vertices} vertices`]);
  }
  if (m.lut) {
    if (Array.isArray(m.lut.camera_coverage)) out.push(['Table coverage per camera', m.lut.camera_coverage.map(pct).join(', ')]);
    if ('hole_fraction' in m.lut) out.push(['Holes', pct(m.lut.hole_fraction)]);
  }
  if (m.timings_s && typeof m.timings_s === 'object') {
    const total = Object.values(m.timings_s).reduce((a, x) => a + (Number(x) || 0), 0);
    out.push(['Time taken', `${total.toFixed(1)} s`]);
  }
  return out;
}

function fillKv(dl, pairs, grouped = false) {
  dl.replaceChildren();
  for (const [k, v] of pairs) {
    if (grouped) dl.append(el('div', { dataset: { stat: k } }, el('dt', { text: k }), el('dd', { text: v })));
    else dl.append(el('dt', { text: k }), el('dd', { text: v }));
  }
}

// --- the API ---------------------------------------------------------------------------

class ApiError extends Error {
  constructor(status, body, retryAfter) {
    super((body && body.error) || `HTTP ${status}`);
    this.status = status;
    this.body = body || {};
    this.field = this.body.field || '';
    this.retryAfter = retryAfter;
  }
}

let csrf = '';

async function api(method, path, body, { auth = false } = {}) {
  const headers = { Accept: 'application/json' };
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  if (method !== 'GET' && csrf) headers['X-CSRF-Token'] = csrf;
  let r;
  try {
    r = await fetch(path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
      credentials: 'same-origin',
      cache: 'no-store',
    });
  } catch (e) {
    const err = new ApiError(0, { error: 'cannot reach the box' });
    err.network = true;
    throw err;
  }
  const text = await r.text();
  let data = null;
  if (text) {
    try {
      data = JSON.parse(text);
    } catch {
      data = r.ok ? text : { error: text.slice(0, 200) };
    }
  }
  if (!r.ok) {
    const err = new ApiError(r.status, data, r.headers.get('Retry-After'));
    if (r.status === 401 && !auth && loggedIn) loggedOut('Your session has ended. Please log in again.');
    throw err;
  }
  return data;
}

// Says what went wrong in words for the instructor.
function explain(err) {
  if (!(err instanceof ApiError)) return String(err && err.message ? err.message : err);
  const msg = err.body.error || err.message;
  switch (err.status) {
    case 0: return 'Cannot reach the box. Is it on and on the network?';
    case 401: return `Not logged in (401): ${msg}`;
    case 403: return `Refused (403): ${msg}. The page's security token may be stale; reload the page.`;
    case 404: return `Not found (404): ${msg}`;
    case 409: return `Not possible now (409): ${msg}`;
    case 413: return 'The request was too large (413).';
    case 422: return err.field ? `${err.field}: ${msg} (422)` : `Invalid value (422): ${msg}`;
    case 429: return `Too many attempts, wait ${err.retryAfter || 'a few'} s (429).`;
    case 503: return `The box is busy (503): ${msg}`;
    default: return `Error ${err.status}: ${msg}`;
  }
}

function say(node, text, kind = 'ok') {
  node.textContent = text;
  node.dataset.kind = kind;
}

let bannerTimer = 0;
function banner(text, kind = 'error') {
  const b = $('banner');
  b.textContent = text;
  b.dataset.kind = kind;
  b.hidden = false;
  clearTimeout(bannerTimer);
  bannerTimer = setTimeout(() => { b.hidden = true; }, 8000);
}

// --- vocabulary ------------------------------------------------------------------------

const STATE_LABELS = {
  booting: 'Booting',
  training: 'Training',
  calibrating: 'Calibrating',
  accuracy_test: 'Accuracy test',
  calibration_needed: 'Calibration needed',
  degraded: 'Degraded',
};

const REGION_NAMES = {
  forehead: 'forehead', chin: 'chin', eye_left: 'left eye', eye_right: 'right eye',
  cheek_left: 'left cheek', cheek_right: 'right cheek', nose: 'nose',
  lip_upper: 'upper lip', lip_lower: 'lower lip', none: 'off the face', '': 'off the face',
};
const regionName = (r) => (r in REGION_NAMES ? REGION_NAMES[r] : String(r).replace(/_/g, ' '));

// NIHSS items the patient simulates, with the scale's wording, shortened.
const NIHSS = [
  {
    key: 'facial_palsy', item: 4, name: 'Facial palsy',
    scores: [
      'Normal symmetrical movements',
      'Minor paralysis: flattened nasolabial fold, asymmetry on smiling',
      'Partial paralysis: total or near-total paralysis of the lower face',
      'Complete paralysis: no movement in the upper and lower face',
    ],
  },
  {
    key: 'best_gaze', item: 2, name: 'Best gaze',
    scores: [
      'Normal',
      'Partial gaze palsy: gaze abnormal in one or both eyes, no forced deviation',
      'Forced deviation or total gaze paresis',
    ],
  },
  {
    key: 'sensory', item: 8, name: 'Sensory',
    scores: [
      'Normal, no sensory loss',
      'Mild to moderate loss: touch feels less sharp or dull on the affected side',
      'Severe to total loss: not aware of being touched on the affected side',
    ],
  },
  {
    key: 'dysarthria', item: 10, name: 'Dysarthria',
    scores: [
      'Normal articulation',
      'Mild to moderate: slurs some words, understood with some difficulty',
      'Severe: so slurred as to be unintelligible, or mute',
    ],
  },
];

function findingsSummary(f) {
  if (!f) return '';
  const parts = [];
  for (const it of NIHSS) {
    const v = f[it.key];
    if (v) parts.push(`${it.name.toLowerCase()} ${v}`);
  }
  if (f.ptosis) parts.push('ptosis');
  const side = f.affected ? `affected side ${f.affected}` : '';
  if (f.mode === 'neurological') {
    return parts.length ? `${side}: ${parts.join(', ')}` : `${side}: no findings set`;
  }
  return parts.length ? `Healthy now; set for neurological mode: ${side}, ${parts.join(', ')}` : 'Healthy patient';
}

// --- application state -----------------------------------------------------------------

let loggedIn = false;
let status = null;            // the last GET /api/status
let statusTimer = 0;
let events = null;            // EventSource
let eventsRetry = 0;
let currentView = '';
let soundOn = false;
let responsesLoaded = false;
let findingsDirty = false;
// The findings just applied: GET /api/status may report the old ones for a moment after the
// PUT, so until it catches up (or 5 s pass) the panel keeps showing what was applied.
let findingsPinned = null;

function sameFindings(a, b) {
  return !!a && !!b && ['mode', 'affected', 'ptosis', ...NIHSS.map((it) => it.key)].every((k) => a[k] === b[k]);
}

// --- logging in ------------------------------------------------------------------------

async function boot() {
  wireAuth();
  wireApp();
  try {
    const s = await api('GET', '/api/session', undefined, { auth: true });
    if (s && s.logged_in) {
      csrf = s.csrf || '';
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
        say($('setup-error'), message, 'info');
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
      const r = await api('POST', '/api/setup', { password: p1 }, { auth: true });
      csrf = r.csrf || '';
      $('setup-password').value = '';
      $('setup-password2').value = '';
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
      csrf = r.csrf || '';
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
  loggedIn = true;
  $('auth').hidden = true;
  $('app').hidden = false;
  startEvents();
  pollStatus();
  route();
}

function loggedOut(message) {
  if (!loggedIn) return;
  loggedIn = false;
  csrf = '';
  clearTimeout(statusTimer);
  stopEvents();
  leaveView();
  currentView = '';
  responsesLoaded = false;
  showAuth(message);
}

// --- router ----------------------------------------------------------------------------

const VIEWS = {
  dashboard: { enter: () => { shells.key = ''; if (status) renderDashboard(status); } },
  live: { enter: enterLive, leave: leaveLive },
  patient: { enter: enterPatient },
  calibration: { enter: enterCalibration },
  accuracy: { enter: enterAccuracy },
  debrief: { enter: enterDebrief },
  settings: { enter: loadSettings },
};

function leaveView() {
  const v = VIEWS[currentView];
  if (v && v.leave) v.leave();
}

function route() {
  if (!loggedIn) return;
  let name = location.hash.replace(/^#\/?/, '') || 'dashboard';
  if (!(name in VIEWS)) name = 'dashboard';
  if (name === currentView) return;
  leaveView();
  currentView = name;
  for (const key of Object.keys(VIEWS)) $(`view-${key}`).hidden = key !== name;
  for (const a of document.querySelectorAll('#nav a')) {
    if (a.dataset.view === name) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  }
  document.body.dataset.view = name;
  window.scrollTo(0, 0);
  const v = VIEWS[name];
  if (v.enter) v.enter();
}

// --- status ----------------------------------------------------------------------------

async function pollStatus() {
  clearTimeout(statusTimer);
  if (!loggedIn) return;
  try {
    status = await api('GET', '/api/status');
    onStatus(status);
  } catch (e) {
    if (!loggedIn) return;
    if (e.network) setStreamStatus(false, 'Cannot reach the box; retrying…');
  }
  if (loggedIn) statusTimer = setTimeout(pollStatus, 2000);
}

function onStatus(s) {
  if (findingsPinned) {
    if (sameFindings(s.findings, findingsPinned.findings) || performance.now() > findingsPinned.until) findingsPinned = null;
    else s.findings = findingsPinned.findings;
  }
  showState(s.state, s.reason);
  if (currentView === 'dashboard') renderDashboard(s);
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
  if (!findingsDirty && s.findings) fillFindings(s.findings);
}

function showState(state, reason) {
  const pill = $('state-pill');
  pill.textContent = STATE_LABELS[state] || state || '…';
  pill.dataset.state = state || '';
  pill.title = reason || '';
  if (status) {
    status.state = state;
    status.reason = reason;
  }
}

function renderDashboard(s) {
  const st = $('dash-state');
  st.textContent = STATE_LABELS[s.state] || s.state;
  st.dataset.state = s.state;
  $('dash-reason').textContent = s.reason || '';
  $('dash-reason').hidden = !s.reason;
  $('dash-board').textContent = `${s.board || '–'}${s.sim ? ' (simulated)' : ''}`;
  $('dash-shell').textContent = s.shell || '–';
  $('dash-uptime').textContent = duration(s.uptime_s);
  $('dash-speaking').textContent = s.speaking ? 'yes' : 'no';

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

const shells = { key: '', busy: false };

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

// --- the event stream ------------------------------------------------------------------

const EVENT_KINDS = ['state', 'touch', 'touched', 'response_started', 'response_finished', 'findings',
  'mode_change', 'manual', 'progress', 'calibration_done', 'accuracy', 'accuracy_done'];

function setStreamStatus(ok, text) {
  const s = $('stream-status');
  s.dataset.connected = ok ? 'true' : 'false';
  s.textContent = text;
}

function startEvents() {
  stopEvents();
  const es = new EventSource('/api/events');
  events = es;
  es.addEventListener('open', () => setStreamStatus(true, 'Event stream: live'));
  for (const kind of EVENT_KINDS) {
    es.addEventListener(kind, (e) => {
      let data = {};
      try { data = JSON.parse(e.data); } catch { data = { raw: e.data }; }
      onEvent(kind, data);
    });
  }
  // "error" is both the server's event kind and EventSource's own connection error.
  es.addEventListener('error', async (e) => {
    if (e.data !== undefined) {
      let data = {};
      try { data = JSON.parse(e.data); } catch { data = { message: e.data }; }
      onEvent('error', data);
      return;
    }
    if (events !== es) return;
    if (es.readyState === EventSource.CLOSED) {
      // The server refused the stream (e.g. 401): check the session, then retry.
      setStreamStatus(false, 'Event stream: closed; retrying…');
      clearTimeout(eventsRetry);
      try {
        const s = await api('GET', '/api/session', undefined, { auth: true });
        if (!s.logged_in) { loggedOut('Your session has ended. Please log in again.'); return; }
      } catch { /* network: retry below */ }
      if (events === es && loggedIn) eventsRetry = setTimeout(startEvents, 3000);
    } else {
      setStreamStatus(false, 'Event stream: reconnecting…');
    }
  });
}

function stopEvents() {
  clearTimeout(eventsRetry);
  if (events) events.close();
  events = null;
  setStreamStatus(false, 'Event stream: off');
}

function onEvent(kind, d) {
  switch (kind) {
    case 'state':
      showState(d.state, d.reason);
      if (status && currentView === 'dashboard') renderDashboard(status);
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
      logEvent(kind, `Touched ${regionName(d.region || '')}${d.text ? `: “${d.text}”` : ''}`, d.region);
      break;
    case 'response_started':
      logEvent(kind, `Patient says: “${d.text || ''}”${d.reason ? ` (${regionName(d.reason)})` : ''}`, d.region && d.region !== 'none' ? d.region : d.reason in REGION_NAMES ? d.reason : undefined);
      onSpeech(d);
      break;
    case 'response_finished':
      logEvent(kind, `Patient finished${d.text ? `: “${d.text}”` : ''}`, d.region);
      break;
    case 'manual':
      logEvent(kind, `Manual ${d.action ? `action: ${d.action}` : d.line ? `line: ${d.line}` : JSON.stringify(d)}`);
      break;
    case 'accuracy_done':
      logEvent(kind, `Accuracy test done${d.summary ? `: mean ${num(d.summary.mean_mm, 2)} mm, p95 ${num(d.summary.p95_mm, 2)} mm, missed ${d.summary.missed ?? 0}` : ''}`);
      onAccuracyEvent(d);
      break;
    case 'mode_change':
    case 'findings': {
      const f = d.findings || d;
      if (status) status.findings = f;
      if (!findingsDirty) fillFindings(f);
      if (status && currentView === 'dashboard') renderDashboard(status);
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
    case 'error':
      logEvent(kind, `Error: ${d.message || JSON.stringify(d)}`);
      banner(`The box reports: ${d.message || 'an error'}`);
      break;
    default:
      logEvent(kind, JSON.stringify(d));
  }
}

const MAX_EVENTS = 300;
const KIND_LABELS = {
  state: 'state', touch: 'touch', touched: 'touched', response_started: 'answer', response_finished: 'answer end', mode_change: 'mode',
  manual: 'manual', accuracy_done: 'accuracy',
  findings: 'findings', calibration_done: 'calibration', accuracy: 'accuracy', error: 'error',
};

function logEvent(kind, text, region) {
  const list = $('event-list');
  const li = el('li', { class: `ev ev-${kind}`, dataset: { kind } },
    el('time', { text: nowClock() }),
    el('span', { class: 'kind', text: KIND_LABELS[kind] || kind }),
    el('span', { class: 'text', text }));
  if (region && region !== 'none') {
    li.dataset.region = region;
    li.append(el('code', { class: 'region', text: region }));
  }
  list.prepend(li);
  while (list.childElementCount > MAX_EVENTS) list.lastElementChild.remove();
}

// --- live view: preview, overlay, cameras, virtual finger ------------------------------

let liveActive = false;
let previewTimer = 0;
let cameraTimer = 0;
let overlayFrame = 0;
const touches = new Map();    // id -> {u, v, region, ended}
let drag = null;              // the virtual finger in progress

function projSize() {
  const p = status && status.projector;
  return p && p.width && p.height ? { w: p.width, h: p.height } : { w: 1920, h: 1080 };
}

function sizePreview(p) {
  const wrap = $('preview-wrap');
  const ratio = `${p.width} / ${p.height}`;
  if (wrap.style.aspectRatio !== ratio) wrap.style.aspectRatio = ratio;
}

function enterLive() {
  liveActive = true;
  loadPreview();
  refreshCameras();
  overlayFrame = requestAnimationFrame(drawOverlay);
}

function leaveLive() {
  liveActive = false;
  clearTimeout(previewTimer);
  clearTimeout(cameraTimer);
  cancelAnimationFrame(overlayFrame);
}

let previewIntervalMs = 250;   // at most 4 a second, or the box's preview_fps if lower
let previewStarted = 0;

function loadPreview() {
  clearTimeout(previewTimer);
  if (!liveActive) return;
  previewStarted = performance.now();
  $('preview').src = `/api/projector/preview.jpg?t=${Date.now()}`;
}

function previewDone(ok) {
  if (!liveActive) return;
  const wait = ok ? Math.max(0, previewIntervalMs - (performance.now() - previewStarted)) : 1000;
  previewTimer = setTimeout(loadPreview, wait);
}

function syncCameraViews(cameras) {
  const box = $('camera-views');
  const want = cameras.map((c, i) => `${i}:${c.name}`).join(',');
  if (box.dataset.cameras !== want) {
    box.dataset.cameras = want;
    box.replaceChildren(...cameras.map((c, i) => el('figure', { class: 'camera', dataset: { camera: i } },
      el('img', { id: `camera-${i}`, alt: `Camera ${c.name}`, 'data-testid': `camera-${i}` }),
      el('figcaption', { id: `camera-${i}-caption` }))));
  }
  cameras.forEach((c, i) => {
    const cap = $(`camera-${i}-caption`);
    if (cap) {
      cap.textContent = `${c.name}: ${num(c.fps)} fps${c.healthy ? '' : ' — NOT healthy'}`;
      cap.classList.toggle('bad', !c.healthy);
    }
  });
}

function refreshCameras() {
  clearTimeout(cameraTimer);
  if (!liveActive) return;
  const t = Date.now();
  for (const img of document.querySelectorAll('#camera-views img')) {
    const i = img.id.replace('camera-', '');
    img.src = `/api/cameras/${i}/frame.jpg?t=${t}`;
  }
  cameraTimer = setTimeout(refreshCameras, 500);
}

function onTouch(d) {
  const id = d.id ?? 'x';
  const t = touches.get(id) || {};
  Object.assign(t, { u: d.u, v: d.v, region: d.region ?? t.region, seen: performance.now() });
  if (d.phase === 'up' || d.phase === 'cancel' || d.phase === 'lost') t.ended = performance.now();
  else t.ended = 0;
  touches.set(id, t);
}

function fitCanvas(canvas) {
  const r = canvas.getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(r.width * dpr));
  const h = Math.max(1, Math.round(r.height * dpr));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
  }
  return { w, h, dpr };
}

function drawOverlay() {
  if (!liveActive) return;
  const canvas = $('overlay');
  const { w, h, dpr } = fitCanvas(canvas);
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, w, h);
  const P = projSize();
  const sx = w / P.w;
  const sy = h / P.h;
  const now = performance.now();
  ctx.font = `${Math.round(14 * dpr)}px system-ui, sans-serif`;
  ctx.lineWidth = 3 * dpr;
  for (const [id, t] of touches) {
    const age = t.ended ? now - t.ended : 0;
    if ((t.ended && age > 800) || now - t.seen > 4000) { touches.delete(id); continue; }
    const alpha = t.ended ? 1 - age / 800 : 1;
    const x = t.u * sx;
    const y = t.v * sy;
    ctx.globalAlpha = alpha;
    ctx.strokeStyle = '#ffd54a';
    ctx.fillStyle = 'rgba(255, 213, 74, 0.25)';
    ctx.beginPath();
    ctx.arc(x, y, 16 * dpr, 0, Math.PI * 2);
    ctx.fill();
    ctx.stroke();
    const label = `${id}: ${regionName(t.region || '')}`;
    const tw = ctx.measureText(label).width;
    ctx.fillStyle = 'rgba(0, 0, 0, 0.7)';
    ctx.fillRect(x + 20 * dpr, y - 12 * dpr, tw + 12 * dpr, 24 * dpr);
    ctx.fillStyle = '#fff';
    ctx.fillText(label, x + 26 * dpr, y + 5 * dpr);
  }
  ctx.globalAlpha = 1;
  if (drag && drag.points.length) {
    ctx.strokeStyle = drag.hover ? '#7fd3ff' : '#ff7f7f';
    ctx.setLineDash(drag.hover ? [8 * dpr, 6 * dpr] : []);
    ctx.beginPath();
    drag.points.forEach((p, i) => (i ? ctx.lineTo(p.u * sx, p.v * sy) : ctx.moveTo(p.u * sx, p.v * sy)));
    ctx.stroke();
    ctx.setLineDash([]);
  }
  overlayFrame = requestAnimationFrame(drawOverlay);
}

function toProjector(ev) {
  const r = $('overlay').getBoundingClientRect();
  const P = projSize();
  const u = Math.min(P.w - 1, Math.max(0, ((ev.clientX - r.left) / r.width) * P.w));
  const v = Math.min(P.h - 1, Math.max(0, ((ev.clientY - r.top) / r.height) * P.h));
  return { u: Math.round(u * 10) / 10, v: Math.round(v * 10) / 10 };
}

function wireFinger() {
  const canvas = $('overlay');
  canvas.addEventListener('pointerdown', (ev) => {
    if (!status || !status.sim || ev.button > 0) return;
    ev.preventDefault();
    canvas.setPointerCapture(ev.pointerId);
    const p = toProjector(ev);
    drag = {
      id: ev.pointerId, t0: performance.now(), x0: ev.clientX, y0: ev.clientY, moved: false,
      hover: ev.shiftKey || $('finger-hover').checked, points: [{ ...p, t_s: 0 }],
    };
  });
  canvas.addEventListener('pointermove', (ev) => {
    if (!drag || ev.pointerId !== drag.id) return;
    const t = (performance.now() - drag.t0) / 1000;
    if (Math.hypot(ev.clientX - drag.x0, ev.clientY - drag.y0) > 8) drag.moved = true;
    const last = drag.points[drag.points.length - 1];
    if (drag.moved && t - last.t_s >= 0.04 && drag.points.length < 199) drag.points.push({ ...toProjector(ev), t_s: Math.round(t * 1000) / 1000 });
  });
  const finish = async (ev, cancelled) => {
    if (!drag || ev.pointerId !== drag.id) return;
    const d = drag;
    drag = null;
    if (cancelled) return;
    let points = d.points;
    if (!d.moved) {
      points = [points[0]];
    } else {
      const t = (performance.now() - d.t0) / 1000;
      points.push({ ...toProjector(ev), t_s: Math.round(t * 1000) / 1000 });
    }
    const what = !d.moved ? 'tap' : 'drag';
    const at = `(${num(points[0].u, 0)}, ${num(points[0].v, 0)})`;
    try {
      await api('POST', '/api/sim/finger', { points, hover: d.hover });
      say($('finger-status'), `Sent a ${d.hover ? 'hovering ' : ''}${what} at ${at}${points.length > 1 ? `, ${points.length} points` : ''}.`, 'ok');
    } catch (e) {
      say($('finger-status'), explain(e), 'error');
    }
  };
  canvas.addEventListener('pointerup', (ev) => finish(ev, false));
  canvas.addEventListener('pointercancel', (ev) => finish(ev, true));
  $('preview').addEventListener('load', () => previewDone(true));
  $('preview').addEventListener('error', () => previewDone(false));
  $('events-clear').addEventListener('click', () => $('event-list').replaceChildren());
}

// --- patient: findings, responses, speech ----------------------------------------------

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

function fillFindings(f) {
  const form = $('findings-form');
  const set = (name, value) => {
    const input = form.querySelector(`input[name="${name}"][value="${value}"]`);
    if (input) input.checked = true;
  };
  if (f.mode) set('mode', f.mode);
  if (f.affected) set('affected', f.affected);
  for (const it of NIHSS) if (f[it.key] !== undefined) set(it.key, f[it.key]);
  if (f.ptosis !== undefined) $('finding-ptosis').checked = !!f.ptosis;
  syncFindingsEnabled();
}

function readFindings() {
  const form = $('findings-form');
  const val = (name) => (form.querySelector(`input[name="${name}"]:checked`) || {}).value;
  const f = { mode: val('mode'), affected: val('affected'), ptosis: $('finding-ptosis').checked };
  for (const it of NIHSS) f[it.key] = Number(val(it.key) || 0);
  return f;
}

function syncFindingsEnabled() {
  $('findings-fields').classList.toggle('inactive', readFindings().mode !== 'neurological');
}

function enterPatient() {
  if (!findingsDirty && status && status.findings) fillFindings(status.findings);
  if (!responsesLoaded) loadResponses();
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
    $('response-actions').replaceChildren(...actions.map((a) => el('button', {
      type: 'button', id: `action-${a.id}`, 'data-testid': `action-${a.id}`, text: a.label, onclick: () => respond({ action: a.id }),
    })));
    $('response-lines').replaceChildren(...lines.map((l) => el('button', {
      type: 'button', class: 'line', id: `line-${l.id}`, 'data-testid': `line-${l.id}`, title: l.id, onclick: () => respond({ line: l.id }),
    }, el('strong', { text: String(l.id).replace(/_/g, ' ') }), l.label !== String(l.id).replace(/_/g, ' ') ? el('span', { text: l.label }) : null)));
    responsesLoaded = true;
  } catch (e) {
    say($('responses-message'), `Cannot load the responses: ${explain(e)}`, 'error');
  }
}

let speechFallback = 0;
async function respond(body) {
  try {
    await api('POST', '/api/responses', body);
    say($('responses-message'), `Sent: ${body.action || body.line}`, 'ok');
    if (body.line) {
      // The response_started event plays it; if none comes, play the newest utterance anyway.
      clearTimeout(speechFallback);
      speechFallback = setTimeout(() => playSpeech(`t${Date.now()}`), 3000);
    }
  } catch (e) {
    say($('responses-message'), explain(e), 'error');
  }
}

function onSpeech(d) {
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

function wirePatient() {
  buildFindingItems();
  $('findings-form').addEventListener('change', () => { findingsDirty = true; syncFindingsEnabled(); say($('findings-message'), 'Not applied yet.', 'info'); });
  $('findings-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const f = readFindings();
    $('findings-apply').disabled = true;
    try {
      const r = await api('PUT', '/api/findings', f);
      findingsDirty = false;
      const now = (r && r.findings) || f;
      findingsPinned = { findings: now, until: performance.now() + 5000 };
      if (status) status.findings = now;
      fillFindings(now);
      say($('findings-message'), `Applied: ${now.mode === 'neurological' ? 'neurological' : 'normal'} — ${findingsSummary(now)}`, 'ok');
    } catch (e) {
      say($('findings-message'), e.status === 409 ? `The patient can be changed only in training mode (now: ${STATE_LABELS[status && status.state] || 'not training'}). ${e.body.error || ''}` : explain(e), 'error');
    } finally {
      $('findings-apply').disabled = false;
    }
  });
  $('sound-toggle').addEventListener('click', () => setSound(!soundOn));
}

// --- calibration wizard ----------------------------------------------------------------

const calib = { phase: 'idle', timer: 0, shownId: null };

function calibStep(n) {
  for (const k of [1, 2, 3]) $(`calib-step-${k}`).hidden = k !== n;
  $('calib-progress-box').hidden = n === 1;
  for (const li of document.querySelectorAll('#calib-steps li')) {
    const s = Number(li.dataset.step);
    li.className = s === n ? 'current' : s < n ? 'done' : '';
  }
}

function showCalibProgress(percent, step) {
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

function calibRunning() {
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

async function refreshCalibration() {
  clearTimeout(calib.timer);
  if (!loggedIn) return;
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

// A change the box may refuse for a moment with 503 (busy, e.g. while training restarts
// after a calibration): tried again a few times, saying so.
async function retryBusy(fn, messageNode, tries = 8) {
  for (let k = 1; ; ++k) {
    try {
      return await fn();
    } catch (e) {
      if (e.status !== 503 || k >= tries) throw e;
      say(messageNode, `The box is busy; trying again (${k} of ${tries - 1})…`, 'info');
      await sleep(1500);
    }
  }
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

function enterCalibration() {
  if (calib.phase === 'idle' && calib.shownId === null) calibStep(1);
  refreshCalibration();
  loadCalibrations();
}

// What a calibration keeps of the cameras, and what to do when there is nothing to keep.
function showCameraCalibration(c) {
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

function wireCalibration() {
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

// --- accuracy test ---------------------------------------------------------------------

const acc = { polling: false, timer: 0, last: null, refreshSoon: 0 };

function errorColour(mm) {
  // green at 0 mm, yellow at 2.5 mm, red at 5 mm or more
  const t = Math.max(0, Math.min(1, (Number(mm) || 0) / 5));
  return `hsl(${Math.round(120 * (1 - t))}, 85%, 45%)`;
}

function summarise(results) {
  const hits = results.filter((r) => !r.missed);
  const mm = hits.map((r) => r.error_mm).filter((x) => typeof x === 'number').sort((a, b) => a - b);
  const px = hits.map((r) => r.error_px).filter((x) => typeof x === 'number');
  const mean = (a) => (a.length ? a.reduce((s, x) => s + x, 0) / a.length : null);
  return {
    mean_mm: mean(mm),
    p95_mm: mm.length ? mm[Math.min(mm.length - 1, Math.ceil(0.95 * mm.length) - 1)] : null,
    max_mm: mm.length ? mm[mm.length - 1] : null,
    missed: results.length - hits.length,
    mean_px: mean(px),
  };
}

function drawAccuracy(a) {
  const box = $('acc-plot');
  const results = (a && a.results) || [];
  const P = projSize();
  const scale = Number($('acc-scale').value) || 1;
  const plot = svg('svg', {
    viewBox: `0 0 ${P.w} ${P.h}`, id: 'acc-svg', 'data-testid': 'acc-svg', role: 'img',
    'aria-label': `Targets and detected touches, ${results.length} targets, in projector pixels`,
    preserveAspectRatio: 'xMidYMid meet',
  });
  const grad = svg('linearGradient', { id: 'acc-legend-grad', x1: 0, x2: 1, y1: 0, y2: 0 });
  for (let i = 0; i <= 4; ++i) grad.append(svg('stop', { offset: `${i * 25}%`, 'stop-color': errorColour(i * 1.25) }));
  plot.append(svg('defs', {}, grad));
  plot.append(svg('rect', { x: 0, y: 0, width: P.w, height: P.h, class: 'plot-bg' }));
  for (let x = 240; x < P.w; x += 240) plot.append(svg('line', { x1: x, y1: 0, x2: x, y2: P.h, class: 'plot-grid' }));
  for (let y = 240; y < P.h; y += 240) plot.append(svg('line', { x1: 0, y1: y, x2: P.w, y2: y, class: 'plot-grid' }));
  results.forEach((r, i) => {
    if (!r.target) return;
    const [tx, ty] = r.target;
    const g = svg('g', { class: 'target-mark', 'data-index': i, 'data-missed': r.missed ? 'true' : 'false' });
    g.append(svg('title', { text: r.missed ? `target ${i + 1}: missed` : `target ${i + 1}: ${num(r.error_mm, 2)} mm, ${num(r.error_px, 1)} px` }));
    g.append(svg('circle', { cx: tx, cy: ty, r: 18, class: 'target-ring' }));
    g.append(svg('line', { x1: tx - 26, y1: ty, x2: tx + 26, y2: ty, class: 'target-cross' }));
    g.append(svg('line', { x1: tx, y1: ty - 26, x2: tx, y2: ty + 26, class: 'target-cross' }));
    g.append(svg('text', { x: tx + 24, y: ty < 50 ? ty + 48 : ty - 22, class: 'target-label', text: String(i + 1) }));
    if (r.missed || !r.detected) {
      g.append(svg('path', { d: `M${tx - 14},${ty - 14}L${tx + 14},${ty + 14}M${tx + 14},${ty - 14}L${tx - 14},${ty + 14}`, class: 'missed-mark' }));
    } else {
      const [dx, dy] = r.detected;
      const ex = tx + (dx - tx) * scale;
      const ey = ty + (dy - ty) * scale;
      const colour = errorColour(r.error_mm);
      g.append(svg('line', { x1: tx, y1: ty, x2: ex, y2: ey, class: 'error-line', stroke: colour }));
      g.append(svg('circle', { cx: ex, cy: ey, r: 9, class: 'detected-mark', fill: colour }));
    }
    plot.append(g);
  });
  if (a && a.running && Array.isArray(a.current)) {
    const [cx, cy] = a.current;
    plot.append(svg('circle', { cx, cy, r: 34, class: 'current-target' }));
  }
  const lx = 30;
  const ly = P.h - 70;
  plot.append(svg('rect', { x: lx - 12, y: ly - 40, width: 680, height: 96, class: 'legend-bg' }));
  plot.append(svg('rect', { x: lx, y: ly, width: 300, height: 22, fill: 'url(#acc-legend-grad)' }));
  plot.append(svg('text', { x: lx, y: ly - 10, class: 'legend-text', text: `error (mm); arrows ${scale === 1 ? 'true length' : `×${scale}`}` }));
  plot.append(svg('text', { x: lx, y: ly + 48, class: 'legend-text', text: '0' }));
  plot.append(svg('text', { x: lx + 300, y: ly + 48, class: 'legend-text', 'text-anchor': 'end', text: '≥5' }));
  plot.append(svg('text', { x: lx + 330, y: ly + 18, class: 'legend-text', text: '+ target, ● touch, ✕ missed' }));
  box.replaceChildren(plot);

  const s = { ...summarise(results), ...((a && a.summary) || {}) };
  fillKv($('acc-stats'), [
    ['Targets', `${results.length}${a && a.total ? ` of ${a.total}` : ''}`],
    ['Mean', `${num(s.mean_mm, 2)} mm`],
    ['p95', `${num(s.p95_mm, 2)} mm`],
    ['Max', `${num(s.max_mm, 2)} mm`],
    ['Missed', String(s.missed ?? '–')],
    ['Mean (projector)', `${num(s.mean_px, 1)} px`],
  ], true);
  const stats = $('acc-stats');
  stats.dataset.count = String(results.length);
  if (a && a.summary) stats.dataset.final = 'true';
  else delete stats.dataset.final;
}

function showAccuracy(a) {
  acc.last = a;
  const done = a.done || 0;
  const total = a.total || 0;
  $('acc-progress').max = Math.max(1, total);
  $('acc-progress').value = done;
  $('acc-progress-text').textContent = a.running ? `Running: ${done} of ${total} targets` : total ? `Finished: ${done} of ${total} targets${a.run_id != null ? ` (run #${a.run_id})` : ''}` : 'No test run yet.';
  $('acc-progress-text').dataset.running = a.running ? 'true' : 'false';
  $('acc-plot-title').textContent = a.run_id != null ? `Result of run #${a.run_id}` : 'Result';
  drawAccuracy(a);
}

async function pollAccuracy() {
  clearTimeout(acc.timer);
  acc.polling = true;
  try {
    const a = await api('GET', '/api/accuracy');
    if (currentView === 'accuracy' || a.running) showAccuracy(a);
    if (a.running) {
      acc.timer = setTimeout(pollAccuracy, 1000);
      return;
    }
    if (currentView === 'accuracy') loadRuns();
  } catch (e) {
    say($('acc-message'), explain(e), 'error');
  }
  acc.polling = false;
}

function onAccuracyEvent() {
  clearTimeout(acc.refreshSoon);
  acc.refreshSoon = setTimeout(pollAccuracy, 100);
}

async function loadRuns() {
  const body = $('acc-runs').tBodies[0];
  let runs = [];
  try {
    runs = (await api('GET', '/api/accuracy/runs')) || [];
    if (!Array.isArray(runs)) runs = runs.runs || [];
  } catch (e) {
    body.replaceChildren(el('tr', {}, el('td', { colspan: 8, class: 'error', text: explain(e) })));
    return;
  }
  body.replaceChildren(...runs.map((r) => {
    // A stored run: {id, calibration, started_ns, results}, where results is the test's
    // list of targets or the whole GET /api/accuracy answer.
    const id = r.run_id ?? r.id;
    const inner = r.results && !Array.isArray(r.results) && typeof r.results === 'object' ? r.results : {};
    const results = Array.isArray(r.results) ? r.results : Array.isArray(inner.results) ? inner.results : [];
    const s = { ...summarise(results), ...(inner.summary || {}), ...(r.summary || {}) };
    const total = r.total ?? inner.total ?? results.length;
    const started = r.started_s ?? (r.started_ns ? r.started_ns / 1e9 : inner.started_s);
    return el('tr', { dataset: { run: id } },
      el('td', { text: `#${id}` }),
      el('td', { text: started > 1e9 ? dateTime(started) : '–' }),
      el('td', { text: String(total) }),
      el('td', { text: num(s.mean_mm, 2) }),
      el('td', { text: num(s.p95_mm, 2) }),
      el('td', { text: num(s.max_mm, 2) }),
      el('td', { text: String(s.missed ?? '–') }),
      el('td', {}, results.length ? el('button', {
        type: 'button', class: 'small', text: 'Plot',
        onclick: () => showAccuracy({ running: false, run_id: id, done: results.length, total, results, summary: s }),
      }) : null));
  }));
  if (!runs.length) body.append(el('tr', {}, el('td', { colspan: 8, class: 'muted', text: 'No runs yet.' })));
}

function enterAccuracy() {
  if (acc.last) drawAccuracy(acc.last);
  pollAccuracy();
  loadRuns();
}

function wireAccuracy() {
  $('acc-start').addEventListener('click', async () => {
    const targets = Math.round(Number($('acc-targets').value));
    if (!(targets >= 4 && targets <= 100)) return say($('acc-message'), 'Targets: choose 4 to 100.', 'error');
    const body = { targets };
    if (status && status.sim) body.aim_noise_mm = Number($('acc-noise').value) || 0;
    $('acc-start').disabled = true;
    try {
      await api('POST', '/api/accuracy', body);
      say($('acc-message'), `Started with ${targets} targets.`, 'ok');
      acc.last = { running: true, done: 0, total: targets, results: [] };
      showAccuracy(acc.last);
      pollAccuracy();
    } catch (e) {
      say($('acc-message'), e.status === 409 ? `Cannot start now (409): ${e.body.error || 'the box is not in training mode'}.` : explain(e), 'error');
    } finally {
      $('acc-start').disabled = false;
    }
  });
  $('acc-stop').addEventListener('click', async () => {
    try {
      await api('DELETE', '/api/accuracy');
      say($('acc-message'), 'Stopped; the results so far are kept.', 'ok');
    } catch (e) {
      say($('acc-message'), explain(e), 'error');
    }
    pollAccuracy();
  });
  $('acc-scale').addEventListener('change', () => { if (acc.last) drawAccuracy(acc.last); });
}

// --- debrief ---------------------------------------------------------------------------

let debriefId = null;

async function enterDebrief() {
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
  mode_change: 'Findings set', mode_changed: 'Mode changed', manual: 'Manual response', response: 'Patient says',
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

function wireDebrief() {
  $('sessions-refresh').addEventListener('click', enterDebrief);
}

// --- settings --------------------------------------------------------------------------

let settings = { values: {}, schema: [] };

function settingKind(row, value) {
  const t = String(row.type || '').toLowerCase();
  if (Array.isArray(row.options) || Array.isArray(row.enum) || Array.isArray(row.choices)) return 'choice';
  if (['bool', 'boolean'].includes(t)) return 'bool';
  if (['int', 'integer', 'uint'].includes(t)) return 'int';
  if (['number', 'float', 'double', 'real'].includes(t)) return 'number';
  if (t === 'string' || t === 'text') return 'string';
  if (typeof value === 'boolean') return 'bool';
  if (typeof value === 'number') return Number.isInteger(value) ? 'int' : 'number';
  return 'string';
}

async function loadSettings() {
  try {
    settings = await api('GET', '/api/settings');
  } catch (e) {
    say($('settings-message'), explain(e), 'error');
    return;
  }
  const values = settings.values || {};
  if (values.preview_fps > 0) previewIntervalMs = Math.max(250, 1000 / values.preview_fps);
  const schema = settings.schema && settings.schema.length ? settings.schema : Object.keys(values).map((key) => ({ key }));
  $('settings-fields').replaceChildren(...schema.map((row) => {
    const key = row.key;
    const value = values[key];
    const kind = settingKind(row, value);
    const id = `setting-${key}`;
    let input;
    if (kind === 'bool') {
      input = el('input', { type: 'checkbox', id, checked: !!value });
    } else if (kind === 'choice') {
      input = el('select', { id }, ...(row.options || row.enum || row.choices).map((o) => el('option', { value: o, text: String(o), selected: o === value })));
    } else if (kind === 'int' || kind === 'number') {
      input = el('input', { type: 'number', id, min: row.min, max: row.max, step: kind === 'int' ? 1 : 'any', value: value ?? '' });
    } else {
      input = el('input', { type: 'text', id, value: value ?? '' });
    }
    input.dataset.key = key;
    input.dataset.kind = kind;
    input.setAttribute('data-testid', id);
    const range = row.min !== undefined || row.max !== undefined ? ` (${row.min ?? '…'} to ${row.max ?? '…'}${row.unit ? ` ${row.unit}` : ''})` : '';
    return el('div', { class: 'setting', dataset: { key } },
      el('label', { for: id }, el('strong', { text: key }), el('span', { class: 'muted', text: range })),
      input,
      row.description || row.needs_restart ? el('p', { class: 'muted desc', text: `${row.description || ''}${row.needs_restart ? ' (takes effect after a restart)' : ''}` }) : null,
      el('p', { class: 'error field-error', id: `${id}-error` }));
  }));
  $('settings-adjusted').replaceChildren();
  say($('settings-message'), '', 'info');
}

function readSetting(input) {
  switch (input.dataset.kind) {
    case 'bool': return input.checked;
    case 'int': return input.value === '' ? null : Math.round(Number(input.value));
    case 'number': return input.value === '' ? null : Number(input.value);
    default: return input.value;
  }
}

function wireSettings() {
  $('settings-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const body = {};
    for (const input of $('settings-fields').querySelectorAll('[data-key]')) {
      input.removeAttribute('aria-invalid');
      const err = $(`${input.id}-error`);
      if (err) err.textContent = '';
      const v = readSetting(input);
      if (v === null) continue;
      if (JSON.stringify(v) !== JSON.stringify((settings.values || {})[input.dataset.key])) body[input.dataset.key] = v;
    }
    $('settings-adjusted').replaceChildren();
    if (!Object.keys(body).length) return say($('settings-message'), 'Nothing changed.', 'info');
    try {
      const r = await api('PUT', '/api/settings', body);
      const adjusted = (r && r.adjusted) || [];
      await loadSettings();
      $('settings-adjusted').replaceChildren(...adjusted.map((a) => el('li', { dataset: { key: a.key }, text: `${a.key} was ${a.from}, set to ${a.to}${a.why ? `: ${a.why}` : ''}` })));
      say($('settings-message'), `Saved ${Object.keys(body).join(', ')}${adjusted.length ? '; some values were adjusted' : ''}.`, 'ok');
    } catch (e) {
      if (e.status === 422 && e.field) {
        const input = $(`setting-${e.field}`);
        if (input) {
          input.setAttribute('aria-invalid', 'true');
          const err = $(`setting-${e.field}-error`);
          if (err) err.textContent = e.body.error || 'invalid';
          input.focus();
        }
      }
      say($('settings-message'), `Nothing was saved. ${explain(e)}`, 'error');
    }
  });
  $('settings-reload').addEventListener('click', loadSettings);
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
  wireSettings();
  calibStep(1);
}

boot();
