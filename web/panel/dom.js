// The panel's small DOM and formatting helpers: elements built with textContent only (never
// markup), numbers, durations and times for reading, and the messages and the banner.

export const $ = (id) => document.getElementById(id);

// --- small helpers ------------------------------------------------------------------

export function el(tag, props = {}, ...children) {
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
export function svg(tag, attrs = {}, ...children) {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null) continue;
    if (k === 'text') e.textContent = v;
    else e.setAttribute(k, String(v));
  }
  for (const c of children) if (c) e.append(c);
  return e;
}

export function num(x, digits = 1) {
  if (x === null || x === undefined || Number.isNaN(Number(x))) return '–';
  return Number(x).toFixed(digits);
}

export function duration(s) {
  if (s === null || s === undefined) return '–';
  s = Number(s);
  if (s < 60) return `${s.toFixed(0)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${Math.floor(s % 60)} s`;
  if (s < 86400) return `${Math.floor(s / 3600)} h ${Math.floor((s % 3600) / 60)} min`;
  return `${Math.floor(s / 86400)} d ${Math.floor((s % 86400) / 3600)} h`;
}

// Seconds as m:ss (a case's clock, a debrief's times).
export function mmss(s) {
  const t = Math.max(0, Math.floor(s));
  return `${Math.floor(t / 60)}:${String(t % 60).padStart(2, '0')}`;
}

export function clock(epochS) {
  if (!epochS) return '–';
  return new Date(epochS * 1000).toLocaleTimeString([], { hour12: false });
}

export function dateTime(epochS) {
  if (!epochS) return '–';
  return new Date(epochS * 1000).toLocaleString([], { hour12: false });
}

export function nowClock() {
  return new Date().toLocaleTimeString([], { hour12: false });
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Flattens a metrics object one or two levels deep into [label, text] pairs.
export function flattenMetrics(metrics, limit = 14) {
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

export function fillKv(dl, pairs, grouped = false) {
  dl.replaceChildren();
  for (const [k, v] of pairs) {
    if (grouped) dl.append(el('div', { dataset: { stat: k } }, el('dt', { text: k }), el('dd', { text: v })));
    else dl.append(el('dt', { text: k }), el('dd', { text: v }));
  }
}

export function say(node, text, kind = 'ok') {
  node.textContent = text;
  node.dataset.kind = kind;
}

let bannerTimer = 0;
export function banner(text, kind = 'error') {
  const b = $('banner');
  b.textContent = text;
  b.dataset.kind = kind;
  b.hidden = false;
  clearTimeout(bannerTimer);
  bannerTimer = setTimeout(() => { b.hidden = true; }, 8000);
}
