// The panel's state that more than one module reads or writes. A module cannot assign to a
// `let` it imports, so this state lives in one shared object whose fields are changed in place.

import { NIHSS, OTHER_FINDINGS } from './vocabulary.js';

// --- application state -----------------------------------------------------------------

export const session = {
  loggedIn: false,
  status: null,            // the last GET /api/status
  currentView: '',
  responsesLoaded: false,
  findingsDirty: false,
  // The findings just applied: GET /api/status may report the old ones for a moment after the
  // PUT, so until it catches up (or 5 s pass) the panel keeps showing what was applied.
  findingsPinned: null,
  previewIntervalMs: 250,  // the live preview: at most 4 a second, or the box's preview_fps if lower
};

export function sameFindings(a, b) {
  return !!a && !!b && ['mode', 'affected', ...Object.keys(OTHER_FINDINGS), ...NIHSS.map((it) => it.key)]
    .every((k) => JSON.stringify(a[k]) === JSON.stringify(b[k]));
}

// The projector's size from the last status (the live view's overlay and the accuracy plot).
export function projSize() {
  const p = session.status && session.status.projector;
  return p && p.width && p.height ? { w: p.width, h: p.height } : { w: 1920, h: 1080 };
}
