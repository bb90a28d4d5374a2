// The form's "Run a study" mode: the job the form builds becomes a study's `base`, run at
// each value of one of its numeric fields (a list of values, or a range from, to, steps on
// a linear or log scale), `seeds` seeds a value, with the measures asked for (blank: the
// service's). One axis only: two-axis grids and fits are the API's (docs/studies.md). The
// study's inputs are named by the pointers of the request (`/vary/0/field`, `/seeds`), so a
// 422's problems land beside them as the job's do beside the job's fields.

import {errIdOf, errorLine, idOf, numberField, readNumber, selectField} from './fields.js';
import {h, replace} from './dom.js';

const AXIS = '/vary/0';

/** A text input named by `pointer`, with its label, hint and error line. */
function textField(pointer, label, {placeholder, hint} = {}) {
  const input = h('input', {id: idOf(pointer), type: 'text', name: pointer, 'data-pointer': pointer, placeholder,
    spellcheck: 'false', 'aria-describedby': errIdOf(pointer)});
  return h('div', {class: 'field'}, h('label', {for: input.id}, label), input,
    hint ? h('p', {class: 'hint'}, hint) : null, errorLine(pointer));
}

/** The value at `pointer` (RFC 6901) in `doc`, or undefined. */
export function at(doc, pointer) {
  let v = doc;
  for (const key of pointer.split('/').slice(1).map((k) => k.replace(/~1/g, '/').replace(/~0/g, '~'))) {
    if (v === null || typeof v !== 'object') return undefined;
    v = v[key];
  }
  return v;
}

/** Every numeric leaf of `doc`: [pointer, value]. */
function numericLeaves(doc, prefix = '') {
  if (typeof doc === 'number') return [[prefix, doc]];
  if (doc === null || typeof doc !== 'object') return [];
  return Object.entries(doc).flatMap(([k, v]) => numericLeaves(v, `${prefix}/${k.replace(/~/g, '~0').replace(/\//g, '~1')}`));
}

/**
 * The mode switch and the study's fieldset: {modeSwitch, element, active(), refresh(job),
 * bodyText(jobText), baseOf(problems)}. `form` is the job form (its number inputs are the
 * fields offered, with their labels); `onMode(study)` is called when the mode changes.
 */
export function studyFieldset(form, onMode) {
  const one = h('input', {type: 'radio', name: 'mode', id: 'mode-job', value: 'job', checked: true});
  const many = h('input', {type: 'radio', name: 'mode', id: 'mode-study', value: 'study'});
  const modeSwitch = h('div', {class: 'mode', role: 'radiogroup', 'aria-label': 'What to run'},
    h('span', {class: 'filter'}, one, h('label', {for: one.id}, 'Run one job')),
    h('span', {class: 'filter'}, many, h('label', {for: many.id}, 'Run a study')));

  const field = selectField(`${AXIS}/field`, 'Field to vary', []);
  field.classList.add('wide');
  const select = field.querySelector('select');
  const current = h('p', {class: 'hint', id: 'study-current'});
  const byValues = h('input', {type: 'radio', name: 'study-by', id: 'study-by-values', value: 'values', checked: true});
  const byRange = h('input', {type: 'radio', name: 'study-by', id: 'study-by-range', value: 'range'});
  const values = textField(`${AXIS}/values`, 'Values', {placeholder: 'e.g. 20, 50, 100', hint: 'Separated by commas or spaces.'});
  const range = h('div', {class: 'kind-fields', id: 'study-range', hidden: true},
    numberField(`${AXIS}/from`, 'From'), numberField(`${AXIS}/to`, 'To'),
    numberField(`${AXIS}/steps`, 'Steps (values, ends included)', {integer: true, min: 2}),
    selectField(`${AXIS}/scale`, 'Spacing', [['linear', 'linear'], ['log', 'log (from, to > 0)']]));
  const seeds = numberField('/seeds', 'Seeds a value', {integer: true, min: 1, required: true});
  const measures = textField('/measures', 'Measures (optional)', {
    placeholder: 'blank: the service\'s default',
    hint: 'Names from summary.json, e.g. segments_mean_porosity, coordination_mean; blank: the porosities, coordination, surface height and roughness.'});
  const element = h('fieldset', {id: 'fs-study', hidden: true, 'data-pointer': AXIS},
    h('legend', {}, 'Study'),
    h('p', {class: 'hint', id: 'study-help'}, 'The job above, run at each value of one of its numeric fields, with several seeds a value: one row a value in the table, the measures against the field in the plot. The form varies one field; two-field grids and fits are requests to POST /studies (docs/studies.md).'),
    field, current,
    h('div', {class: 'field check', role: 'radiogroup', 'aria-label': 'Values given as'},
      h('span', {class: 'filter'}, byValues, h('label', {for: byValues.id}, 'a list of values')),
      h('span', {class: 'filter'}, byRange, h('label', {for: byRange.id}, 'a range'))),
    values, range, seeds, measures, errorLine(AXIS), errorLine('/vary'));
  const input = (pointer) => element.querySelector(`#${CSS.escape(idOf(pointer))}`);
  input('/seeds').value = '3';

  const showBy = () => {
    values.hidden = !byValues.checked;
    range.hidden = !byRange.checked;
  };
  byValues.addEventListener('change', showBy);
  byRange.addEventListener('change', showBy);
  const showMode = () => {
    element.hidden = !many.checked;
    onMode(many.checked);
  };
  one.addEventListener('change', showMode);
  many.addEventListener('change', showMode);

  let job = {};
  let shownKey = null;
  const showCurrent = () => {
    const v = at(job, select.value);
    current.textContent = select.value ? `In the job: ${v === undefined ? 'not given (its default)' : v}` : '';
  };
  select.addEventListener('change', showCurrent);

  /** Lists the numeric fields of `job` (the form's object): the form's number inputs that
   * are shown and either hold a number or sit in an object the job has (a blank adhesion
   * parameter takes its default), then any other numeric leaf (inside a mixture
   * component's distribution), by pointer. The choice made is kept while it is offered. */
  function refresh(j) {
    job = j;
    const offered = new Map();
    for (const el of form.querySelectorAll('input[type=number][data-pointer]')) {
      const p = el.dataset.pointer;
      if (el.closest('[hidden]') || p === '/seed' || el.closest('#fs-study')) continue;
      const parent = at(job, p.slice(0, p.lastIndexOf('/')) || '');
      if (typeof at(job, p) !== 'number' && !(parent === true || (parent && typeof parent === 'object'))) continue;
      const label = (el.labels && el.labels.length ? el.labels[0].textContent : el.getAttribute('aria-label')) || p;
      offered.set(p, label);
    }
    for (const [p] of numericLeaves(job)) if (!offered.has(p) && p !== '/seed') offered.set(p, p);
    const key = JSON.stringify([...offered]);
    if (key === shownKey) return showCurrent();
    shownKey = key;
    const chosen = select.value;
    replace(select, [...offered].map(([p, label]) => h('option', {value: p}, label === p ? p : `${label} · ${p}`)));
    if (offered.has(chosen)) select.value = chosen;
    showCurrent();
  }

  /** The numbers of the values field ('' for none); an entry that is not one is kept as
   * text, so the service's problem names it. */
  function listed() {
    const t = input(`${AXIS}/values`).value.trim();
    return t === '' ? [] : t.split(/[\s,;]+/).map((s) => (Number.isFinite(Number(s)) ? Number(s) : s));
  }

  /** The study's request as JSON text, around `baseText` (the job as the form writes it). */
  function bodyText(baseText) {
    const pointer = select.value;
    const axis = {field: pointer};
    if (byValues.checked) axis.values = listed();
    else {
      for (const k of ['from', 'to', 'steps']) axis[k] = readNumber(input(`${AXIS}/${k}`));
      axis.scale = input(`${AXIS}/scale`).value;
    }
    let base = baseText;
    // A parent the form writes as `true` (adhesion with every parameter at its default)
    // becomes the object the varied field goes in.
    const parentPath = pointer.slice(0, pointer.lastIndexOf('/'));
    if (parentPath.lastIndexOf('/') === 0 && at(JSON.parse(baseText), parentPath) === true) {
      base = baseText.replace(`"${parentPath.slice(1)}":true`, `"${parentPath.slice(1)}":{}`);
    }
    const rest = {vary: [axis], seeds: readNumber(input('/seeds'))};
    const names = input('/measures').value.split(/[\s,;]+/).filter(Boolean);
    if (names.length) rest.measures = names;
    return `{"base":${base},${JSON.stringify(rest).slice(1)}`;
  }

  return {modeSwitch, element, refresh, bodyText, active: () => many.checked};
}

/** A study's problems placed on the form: `/base/...` at the job's own fields. */
export function onTheForm(problems) {
  return problems.map((p) => (p.pointer && p.pointer.startsWith('/base/')
    ? {...p, pointer: p.pointer.slice('/base'.length)}
    : p));
}
