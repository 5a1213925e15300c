// The panel's API client (docs/api.md): every call, with the CSRF token on every change, the
// errors put into words, and the event stream. It imports no view: what to do when the session
// ends and with each event are handed to it by app.js.

import { $, say, sleep } from './dom.js';
import { session } from './state.js';

// What the panel does when the box says the session has ended, and with each event from the
// stream: given by app.js, so that this module needs none of the views.
const handlers = { loggedOut: () => {}, event: () => {} };

export function setHandlers(h) {
  Object.assign(handlers, h);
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

// The token comes from the setup or login reply, or from GET /api/session after a reload.
export function setCsrf(token) {
  csrf = token;
}

export async function api(method, path, body, { auth = false } = {}) {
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
    if (r.status === 401 && !auth && session.loggedIn) handlers.loggedOut('Your session has ended. Please log in again.');
    throw err;
  }
  return data;
}

// Says what went wrong in words for the instructor.
export function explain(err) {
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

// A change the box may refuse for a moment with 503 (busy, e.g. while training restarts
// after a calibration): tried again a few times, saying so.
export async function retryBusy(fn, messageNode, tries = 8) {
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

// --- the event stream ------------------------------------------------------------------

const EVENT_KINDS = ['state', 'touch', 'touched', 'response_started', 'response_finished', 'findings',
  'mode_change', 'manual', 'command', 'case', 'say', 'progress', 'calibration_done', 'accuracy', 'accuracy_done'];

let events = null;            // EventSource
let eventsRetry = 0;

export function setStreamStatus(ok, text) {
  const s = $('stream-status');
  s.dataset.connected = ok ? 'true' : 'false';
  s.textContent = text;
}

export function startEvents() {
  stopEvents();
  const es = new EventSource('/api/events');
  events = es;
  es.addEventListener('open', () => setStreamStatus(true, 'Event stream: live'));
  for (const kind of EVENT_KINDS) {
    es.addEventListener(kind, (e) => {
      let data = {};
      try { data = JSON.parse(e.data); } catch { data = { raw: e.data }; }
      handlers.event(kind, data);
    });
  }
  // "error" is both the server's event kind and EventSource's own connection error.
  es.addEventListener('error', async (e) => {
    if (e.data !== undefined) {
      let data = {};
      try { data = JSON.parse(e.data); } catch { data = { message: e.data }; }
      handlers.event('error', data);
      return;
    }
    if (events !== es) return;
    if (es.readyState === EventSource.CLOSED) {
      // The server refused the stream (e.g. 401): check the session, then retry.
      setStreamStatus(false, 'Event stream: closed; retrying…');
      clearTimeout(eventsRetry);
      try {
        const s = await api('GET', '/api/session', undefined, { auth: true });
        if (!s.logged_in) { handlers.loggedOut('Your session has ended. Please log in again.'); return; }
      } catch { /* network: retry below */ }
      if (events === es && session.loggedIn) eventsRetry = setTimeout(startEvents, 3000);
    } else {
      setStreamStatus(false, 'Event stream: reconnecting…');
    }
  });
}

export function stopEvents() {
  clearTimeout(eventsRetry);
  if (events) events.close();
  events = null;
  setStreamStatus(false, 'Event stream: off');
}
