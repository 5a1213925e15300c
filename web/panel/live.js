// The live view: the projector preview, the touches drawn over it, the cameras, the virtual
// finger on sim boards, and the list of events from the stream.

import { $, el, num, nowClock, say } from './dom.js';
import { api, explain } from './api.js';
import { regionName } from './vocabulary.js';
import { session, projSize } from './state.js';

// --- live view: preview, overlay, cameras, virtual finger ------------------------------

let liveActive = false;
let previewTimer = 0;
let cameraTimer = 0;
let overlayFrame = 0;
const touches = new Map();    // id -> {u, v, region, ended}
let drag = null;              // the virtual finger in progress

export function sizePreview(p) {
  const wrap = $('preview-wrap');
  const ratio = `${p.width} / ${p.height}`;
  if (wrap.style.aspectRatio !== ratio) wrap.style.aspectRatio = ratio;
}

export function enterLive() {
  liveActive = true;
  loadPreview();
  refreshCameras();
  overlayFrame = requestAnimationFrame(drawOverlay);
}

export function leaveLive() {
  liveActive = false;
  clearTimeout(previewTimer);
  clearTimeout(cameraTimer);
  cancelAnimationFrame(overlayFrame);
}

// The preview's pace is session.previewIntervalMs, which the settings set from preview_fps.
let previewStarted = 0;

function loadPreview() {
  clearTimeout(previewTimer);
  if (!liveActive) return;
  previewStarted = performance.now();
  $('preview').src = `/api/projector/preview.jpg?t=${Date.now()}`;
}

function previewDone(ok) {
  if (!liveActive) return;
  const wait = ok ? Math.max(0, session.previewIntervalMs - (performance.now() - previewStarted)) : 1000;
  previewTimer = setTimeout(loadPreview, wait);
}

export function syncCameraViews(cameras) {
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

export function onTouch(d) {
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

// "Follow my finger": the pointer over the picture is the examiner's finger, sent at most
// 20 times a second; the eyes go back to rest when it leaves or the box is unticked. The
// requests go one after another, so that a stop is never overtaken by a move sent before it.
let lookSentAt = 0;
let lookPending = 0;
let lookChain = Promise.resolve();
function sendLook(body, status) {
  ++lookPending;
  lookChain = lookChain.then(async () => {
    try {
      await api('POST', '/api/look', body);
      if (status) say($('follow-status'), status, 'ok');
    } catch (e) {
      say($('follow-status'), explain(e), 'error');
    } finally {
      --lookPending;
    }
  });
}
function following() { return $('follow-finger').checked; }

export function wireFinger() {
  const canvas = $('overlay');
  canvas.addEventListener('pointermove', (ev) => {
    if (!following() || lookPending > 0 || performance.now() - lookSentAt < 50) return;
    lookSentAt = performance.now();
    const p = toProjector(ev);
    sendLook(p, `The eyes follow (${num(p.u, 0)}, ${num(p.v, 0)}).`);
  });
  canvas.addEventListener('pointerleave', () => { if (following()) sendLook({ stop: true }, 'The pointer left the picture: the eyes are back at rest.'); });
  $('follow-finger').addEventListener('change', () => { if (!following()) sendLook({ stop: true }, 'Stopped: the eyes are back at rest.'); });
  canvas.addEventListener('pointerdown', (ev) => {
    if (following() || !session.status || !session.status.sim || ev.button > 0) return;
    ev.preventDefault();
    canvas.setPointerCapture(ev.pointerId);
    const p = toProjector(ev);
    drag = {
      id: ev.pointerId, t0: performance.now(), x0: ev.clientX, y0: ev.clientY, moved: false,
      hover: ev.shiftKey || $('finger-hover').checked, points: [{ ...p, t_s: 0 }],
    };
  });
  canvas.addEventListener('pointermove', (ev) => {
    if (following() || !drag || ev.pointerId !== drag.id) return;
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

// --- the event list: the stream's events, newest first ---------------------------------

const MAX_EVENTS = 300;
const KIND_LABELS = {
  state: 'state', touch: 'touch', touched: 'touched', response_started: 'answer', response_finished: 'answer end', mode_change: 'mode',
  manual: 'manual', command: 'command', accuracy_done: 'accuracy',
  findings: 'findings', calibration_done: 'calibration', accuracy: 'accuracy', error: 'error',
};

// `mark`: 'finding' for a silence that is a sign of the findings (sensory loss, extinction).
export function logEvent(kind, text, region, mark) {
  const list = $('event-list');
  const li = el('li', { class: `ev ev-${kind}${mark ? ` ev-${mark}` : ''}`, dataset: { kind } },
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
