// The panel's fixed vocabulary: the box's states, the face's regions and the NIHSS items in
// words, and the findings and a calibration's metrics put into words for the instructor.

import { flattenMetrics } from './dom.js';

// --- vocabulary ------------------------------------------------------------------------

export const STATE_LABELS = {
  booting: 'Booting',
  training: 'Training',
  calibrating: 'Calibrating',
  accuracy_test: 'Accuracy test',
  calibration_needed: 'Calibration needed',
  degraded: 'Degraded',
};

export const REGION_NAMES = {
  forehead: 'forehead', chin: 'chin', eye_left: 'left eye', eye_right: 'right eye',
  cheek_left: 'left cheek', cheek_right: 'right cheek', nose: 'nose',
  lip_upper: 'upper lip', lip_lower: 'lower lip', none: 'off the face', '': 'off the face',
};
export const regionName = (r) => (r in REGION_NAMES ? REGION_NAMES[r] : String(r).replace(/_/g, ' '));

// NIHSS items the patient simulates, with the scale's wording, shortened.
export const NIHSS = [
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

export function findingsSummary(f) {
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

// The calibration metrics that matter to a technician, in words; anything unknown generically.
export function calibrationMetrics(m) {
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
