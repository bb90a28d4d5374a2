// The form's van der Waals adhesion: on or off, and its parameters, each blank taking the
// default the job's schema states (shown as the placeholder).

import {errorLine, idOf, numberField, readNumber} from './fields.js';
import {h} from './dom.js';

/** The parameters: [name, label]. */
const PARAMS = [['hamaker_j', 'Hamaker constant (J)'], ['gap_nm', 'Surface gap (nm)'],
  ['density_kg_m3', 'Particle density (kg/m³)'], ['bond_threshold', 'Bond threshold']];

/** The fieldset: {element, fill(job), put(job)}; `adhesionSchema` is the job schema's
 * `adhesion` (its object form holds the defaults). */
export function adhesionFieldset(adhesionSchema) {
  const params = (adhesionSchema.oneOf || []).find((s) => s.type === 'object') || {properties: {}};
  const on = h('input', {type: 'checkbox', id: 'adhesion-on', 'data-pointer': '/adhesion'});
  const fields = h('div', {class: 'adhesion-fields'}, PARAMS.map(([name, label]) => {
    const p = params.properties[name] || {};
    return numberField(`/adhesion/${name}`, label, {placeholder: p.default, title: p.description});
  }));
  const element = h('fieldset', {id: 'fs-adhesion'},
    h('legend', {}, 'Van der Waals adhesion'),
    h('div', {class: 'field check'}, on, h('label', {for: on.id}, 'Adhesion acts (blank fields take the default shown)')),
    fields, errorLine('/adhesion'));
  on.addEventListener('change', () => { fields.hidden = !on.checked; });
  const input = (name) => element.querySelector(`#${CSS.escape(idOf(`/adhesion/${name}`))}`);

  function fill(job) {
    const a = job.adhesion;
    const given = typeof a === 'object' && a !== null ? a : {};
    on.checked = a === true || (typeof a === 'object' && a !== null && a.enabled !== false);
    fields.hidden = !on.checked;
    for (const [name] of PARAMS) input(name).value = given[name] !== undefined ? given[name] : '';
  }

  /** Sets `job.adhesion` when it acts: the parameters given, or `true` for the defaults. */
  function put(job) {
    if (!on.checked) return;
    const a = {};
    for (const [name] of PARAMS) {
      const v = readNumber(input(name));
      if (v !== undefined) a[name] = v;
    }
    job.adhesion = Object.keys(a).length ? a : true;
  }

  return {element, fill, put};
}
