// The settings view: a form built from the settings' schema, the values the box adjusted,
// and a refused value marked on its field.

import { $, el, say } from './dom.js';
import { api, explain } from './api.js';
import { session } from './state.js';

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

export async function loadSettings() {
  try {
    settings = await api('GET', '/api/settings');
  } catch (e) {
    say($('settings-message'), explain(e), 'error');
    return;
  }
  const values = settings.values || {};
  if (values.preview_fps > 0) session.previewIntervalMs = Math.max(250, 1000 / values.preview_fps);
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
  // Each load rebuilds the fields: counted, so that a test (or anything) can tell the fields
  // of this load from the last one's, which a value typed too early would be lost with.
  const form = $('settings-form');
  form.dataset.loads = String(Number(form.dataset.loads || 0) + 1);
}

function readSetting(input) {
  switch (input.dataset.kind) {
    case 'bool': return input.checked;
    case 'int': return input.value === '' ? null : Math.round(Number(input.value));
    case 'number': return input.value === '' ? null : Number(input.value);
    default: return input.value;
  }
}

export function wireSettings() {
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
  $('password-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const old = $('password-old').value, fresh = $('password-new').value;
    if (fresh !== $('password-new2').value) return say($('password-message'), 'The two new passwords differ.', 'error');
    if (fresh.length < 8 || fresh.length > 256) return say($('password-message'), 'The new password needs 8 to 256 characters.', 'error');
    try {
      await api('POST', '/api/password', { old, new: fresh });
      for (const id of ['password-old', 'password-new', 'password-new2']) $(id).value = '';
      say($('password-message'), 'Password changed; every other browser is logged out.', 'ok');
    } catch (e) {
      const why = e.status === 403 && e.field === 'old' ? 'The password in use is not that one.' : explain(e);
      say($('password-message'), `The password was not changed. ${why}`, 'error');
    }
  });
}
