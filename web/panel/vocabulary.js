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

// NIHSS items the patient simulates, with the scale's wording, shortened, in the scale's order.
export const NIHSS = [
  {
    key: 'consciousness', item: '1a', name: 'Level of consciousness',
    scores: [
      'Alert, keenly responsive',
      'Drowsy: arousable by minor stimulation; answers slowly',
      'Obtunded: answers only to repeated touch; eyes closed',
      'Unresponsive',
    ],
  },
  {
    key: 'questions', item: '1b', name: 'LOC questions (month, age)',
    scores: ['Answers both correctly', 'Answers one correctly (the age)', 'Answers neither correctly'],
  },
  {
    key: 'commands', item: '1c', name: 'LOC commands',
    scores: ['Performs both tasks', 'Performs one task (the eye command)', 'Performs neither task'],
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
    key: 'visual_fields', item: 3, name: 'Visual fields',
    scores: ['No visual loss', 'Partial hemianopia (on the affected side)', 'Complete hemianopia (on the affected side)', 'Bilateral hemianopia: blind'],
  },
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
    key: 'sensory', item: 8, name: 'Sensory',
    scores: [
      'Normal, no sensory loss',
      'Mild to moderate loss: touch feels less sharp or dull on the affected side',
      'Severe to total loss: not aware of being touched on the affected side',
    ],
  },
  {
    key: 'language', item: 9, name: 'Best language',
    scores: [
      'No aphasia, normal',
      'Mild to moderate aphasia: some paraphasias and word-finding pauses',
      'Severe aphasia: fragmentary speech, many words wrong',
      'Mute, global aphasia',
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
  {
    key: 'extinction', item: 11, name: 'Extinction and inattention',
    scores: [
      'No abnormality',
      'Extinction: a touch on the affected side is lost when both sides are touched at once',
      'Profound hemi-inattention: the affected side is ignored, touched alone or not',
    ],
  },
];

// The findings that are no NIHSS grade, with their defaults.
export const OTHER_FINDINGS = {
  palsy: 'central', gaze_to: 'lesion', ptosis: false, tongue_deviation: false,
  pupil_left: { size: 'normal', reaction: 'brisk' }, pupil_right: { size: 'normal', reaction: 'brisk' },
};
export const PUPIL_CHOICES = { size: ['small', 'normal', 'dilated'], reaction: ['brisk', 'sluggish', 'fixed'] };

// Why a touch was or was not answered (a touched event's reason), in words. The silences
// differ: a sign of the findings (sensory loss, extinction) is not a touch held back.
export const TOUCH_REASONS = {
  named: 'named',
  unroused: 'not answered: not roused yet (touch again)',
  unresponsive: 'not answered: unresponsive',
  mute: 'felt, not answered: mute',
  dull: 'felt dull (sensory loss)',
  no_sensation: 'not felt: sensory loss',
  extinguished: 'not felt: extinguished by the touch on the other side',
  inattention: 'ignored: inattention to this side',
  repeat: 'not answered: named a moment ago',
  busy: 'not answered: the patient was speaking',
  no_line: 'no line for this spot',
};
// The sign-bearing silences, which the log marks.
export const FINDING_SILENCES = ['no_sensation', 'extinguished', 'inattention', 'unroused', 'unresponsive', 'mute'];

// What an answer is about: its reason is a line's name or the places touched ("cheek_left"
// or, for touches at once, "cheek_left+cheek_right").
export function answerAbout(reason) {
  if (reason === 'instructor') return "the instructor's words";
  if (reason === 'case') return "the case's line";
  const spots = String(reason || '').split('+');
  return spots.every((r) => r in REGION_NAMES) ? spots.map(regionName).join(' and ') : String(reason || '').replace(/_/g, ' ');
}

// An exam command as the log shows it: what was asked, and whether the patient obeyed.
export const COMMAND_REASONS = {
  obeyed: 'obeyed',
  not_understood: 'not done: the command is not understood (LOC commands or aphasia)',
  unroused: 'not done: the patient is not roused',
  unresponsive: 'not done: the patient is unresponsive',
  mute: 'not answered: the patient is mute',
};
export function commandText(d) {
  return `Exam command ${String(d.text || '').replace(/_/g, ' ')}: ${COMMAND_REASONS[d.reason] || d.reason || ''}`;
}

export function touchedText(d) {
  const side = d.side && d.side !== 'midline' && !/_(left|right)$/.test(d.region || '') ? ` (${d.side} side)` : '';
  const why = d.reason && d.reason !== 'named' ? ` — ${TOUCH_REASONS[d.reason] || d.reason}` : '';
  const stim = d.stimulus ? ` [stimulus ${d.stimulus}]` : '';
  return `Touched ${regionName(d.region || '')}${side}${d.text ? `: “${d.text}”` : ''}${why}${stim}`;
}

export function findingsSummary(f) {
  if (!f) return '';
  const parts = [];
  for (const it of NIHSS) {
    const v = f[it.key];
    if (v) parts.push(`${it.name.toLowerCase()} ${v}`);
  }
  if (f.facial_palsy && f.palsy === 'peripheral') parts.push('peripheral (Bell\'s) palsy');
  if (f.best_gaze && f.gaze_to && f.gaze_to !== 'lesion') parts.push(`gaze to the ${f.gaze_to}`);
  if (f.ptosis) parts.push('ptosis');
  if (f.tongue_deviation) parts.push('tongue deviation');
  for (const eye of ['left', 'right']) {
    const p = f[`pupil_${eye}`];
    if (p && (p.size !== 'normal' || p.reaction !== 'brisk')) parts.push(`${eye} pupil ${p.size}, ${p.reaction}`);
  }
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
