// The form's spread layers (docs/model.md 8): off by default; when on, the layer thickness,
// the number of layers and the recoater's options, their bounds, defaults and choices read
// from the job's JSON Schema (`jobSchema.properties.spread` of GET /processes/deposition).
// A spread job takes its height from its layers, so the bed's layer height (`box.z_um`,
// refused with `spread`) is hidden and cleared while this is on.

import {errorLine, idOf, numberField, readNumber, selectField} from './fields.js';
import {h} from './dom.js';

/** The labels of the schema's properties, where the schema has no title. */
const LABELS = {layer_um: 'Layer thickness t', layers: 'Layers', first_gap_um: 'First gap above the floor',
  strike: 'Strike-off', melt: 'Melt each layer before the next', solid_fraction: 'Solid fraction of a melted layer',
  overfill_um: 'Overfill above the blade'};

/** What the strike choices mean, beside their names. */
const STRIKE_NOTES = {top: 'remove spheres whose top is above the blade', centre: 'remove spheres whose centre is'};

/** A number property's label: title, unit (from the `_um` suffix) and whether it may be blank. */
function label(name, prop, required) {
  const notes = [name.endsWith('_um') ? 'µm' : null, required ? null : 'optional'].filter(Boolean);
  const text = prop.title || LABELS[name] || name;
  return notes.length ? `${text} (${notes.join(', ')})` : text;
}

/** The fieldset: {element, fill(job), put(job)}; `spreadSchema` is the job schema's
 * `spread`, `boxElement` the bed's fieldset (whose layer height is hidden while on). */
export function spreadFieldset(spreadSchema, boxElement) {
  const props = spreadSchema.properties || {};
  const required = new Set(spreadSchema.required || []);
  const numbers = Object.entries(props).filter(([, p]) => p.type === 'number' || p.type === 'integer');
  const on = h('input', {type: 'checkbox', id: 'spread-on', 'data-pointer': '/spread'});
  const strike = props.strike || {enum: ['top']};
  const strikeField = selectField('/spread/strike', label('strike', strike, true),
    strike.enum.map((v) => [v, STRIKE_NOTES[v] ? `${v} (${STRIKE_NOTES[v]})` : v]));
  const melt = h('input', {type: 'checkbox', id: idOf('/spread/melt'), 'data-pointer': '/spread/melt'});
  const fields = h('div', {class: 'spread-fields', id: 'spread-fields'},
    numbers.map(([name, p]) => numberField(`/spread/${name}`, label(name, p, required.has(name)), {
      required: required.has(name), integer: p.type === 'integer', min: p.minimum ?? p.exclusiveMinimum,
      max: p.maximum ?? p.exclusiveMaximum, placeholder: p.default !== undefined ? `default: ${p.default}` : undefined,
      title: p.description})),
    strikeField,
    h('div', {class: 'field check'}, melt, h('label', {for: melt.id, title: (props.melt || {}).description}, label('melt', props.melt || {}, true))),
    errorLine('/spread'));
  const element = h('fieldset', {id: 'fs-spread'},
    h('legend', {}, 'Spread layers'),
    h('div', {class: 'field check'}, on, h('label', {for: on.id}, 'Spread layers with a recoater (the bed\'s height then comes from its layers)')),
    h('p', {class: 'hint'}, spreadSchema.description || ''), fields);
  const input = (name) => element.querySelector(`#${CSS.escape(idOf(`/spread/${name}`))}`);
  const zField = () => boxElement.querySelector(`#${CSS.escape(idOf('/box/z_um'))}`);

  /** Shows the fields while on, and hides (and clears) the bed's layer height. */
  function sync() {
    fields.hidden = !on.checked;
    const z = zField();
    if (!z) return;
    z.closest('.field').hidden = on.checked;
    if (on.checked) z.value = '';
  }
  on.addEventListener('change', sync);

  function fill(job) {
    const s = job.spread && typeof job.spread === 'object' ? job.spread : null;
    on.checked = !!s;
    for (const [name] of numbers) input(name).value = s && s[name] !== undefined ? String(s[name]) : '';
    input('strike').value = (s && s.strike) || strike.default || strike.enum[0];
    melt.checked = s && s.melt !== undefined ? !!s.melt : (props.melt || {}).default !== false;
    sync();
  }

  /** Sets `job.spread` when on (the fields given; strike and melt when not the default). */
  function put(job) {
    if (!on.checked) return;
    const s = {};
    for (const [name] of numbers) {
      const v = readNumber(input(name));
      if (v !== undefined) s[name] = v;
    }
    const st = input('strike').value;
    if (st !== (strike.default || strike.enum[0])) s.strike = st;
    if (melt.checked !== ((props.melt || {}).default !== false)) s.melt = melt.checked;
    job.spread = s;
    if (job.box) delete job.box.z_um;
  }

  return {element, fill, put};
}
