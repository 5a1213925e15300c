// The accuracy test view: start and stop, progress, the result drawn like the paper's
// Figure 7, and the stored runs.

import { $, el, svg, num, dateTime, fillKv, say } from './dom.js';
import { api, explain } from './api.js';
import { session, projSize } from './state.js';

// --- accuracy test ---------------------------------------------------------------------

export const acc = { polling: false, timer: 0, last: null, refreshSoon: 0 };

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

export async function pollAccuracy() {
  clearTimeout(acc.timer);
  acc.polling = true;
  try {
    const a = await api('GET', '/api/accuracy');
    if (session.currentView === 'accuracy' || a.running) showAccuracy(a);
    if (a.running) {
      acc.timer = setTimeout(pollAccuracy, 1000);
      return;
    }
    if (session.currentView === 'accuracy') loadRuns();
  } catch (e) {
    say($('acc-message'), explain(e), 'error');
  }
  acc.polling = false;
}

export function onAccuracyEvent() {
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

export function enterAccuracy() {
  if (acc.last) drawAccuracy(acc.last);
  pollAccuracy();
  loadRuns();
}

export function wireAccuracy() {
  $('acc-start').addEventListener('click', async () => {
    const targets = Math.round(Number($('acc-targets').value));
    if (!(targets >= 4 && targets <= 100)) return say($('acc-message'), 'Targets: choose 4 to 100.', 'error');
    const body = { targets };
    if (session.status && session.status.sim) body.aim_noise_mm = Number($('acc-noise').value) || 0;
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
