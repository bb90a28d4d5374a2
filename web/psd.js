// The form's size distribution: one fieldset whose kinds, and each kind's fields (names,
// labels, required or optional, bounds, descriptions, the order they come in), are read
// from the job's JSON Schema (`jobSchema` of GET /processes/deposition), so that the form
// offers exactly what the service accepts. A kind with an array property (`table`'s bins,
// `cumulative`'s points, `mixture`'s components) is edited as rows (rows.js); a column that
// is not a number (a mixture component's own `psd`) is edited as JSON text.

import {errorLine, idOf, numberField, readNumber, selectField} from './fields.js';
import {h, replace} from './dom.js';
import {rowsEditor} from './rows.js';

/** What the `basis` choices mean, beside their names. */
const BASIS_NOTES = {volume: 'mass; what certificates report'};

/** A property's label: its schema title with its unit (from the name's suffix, `_um` or
 * `_pct`, or the bounds of a number in [0, 1]) and whether it may be left blank. */
function label(name, prop, required) {
  const unit = name.endsWith('_um') ? 'µm' : name.endsWith('_pct') ? '%'
    : prop.minimum !== undefined && prop.maximum !== undefined ? `${prop.minimum}-${prop.maximum}`
    : prop.type !== 'number' ? 'JSON' : null;
  const notes = [unit, required ? null : 'optional'].filter(Boolean);
  return notes.length ? `${prop.title || name} (${notes.join(', ')})` : prop.title || name;
}

/** The properties of an object schema in their `x-order`, less `skip`. */
function ordered(schema, skip = []) {
  return Object.entries(schema.properties || {})
    .filter(([name]) => !skip.includes(name))
    .sort(([, a], [, b]) => (a['x-order'] ?? 0) - (b['x-order'] ?? 0));
}

const field = (name, prop, required) => ({name, label: label(name, prop, required), required,
  min: prop.minimum ?? prop.exclusiveMinimum, max: prop.maximum ?? prop.exclusiveMaximum, description: prop.description,
  json: prop.type !== 'number'});

/** A cell's text: a number as typed, an object (a component's distribution) as JSON. */
const cellText = (v) => (v !== null && typeof v === 'object' ? JSON.stringify(v) : String(v));

/** The kinds of the `psd` schema: [{name, title, description, fields} or {..., rows}]. */
export function kindsOf(psdSchema) {
  return psdSchema.oneOf.map((k) => {
    const required = new Set(k.required || []);
    const kind = {name: k.properties.kind.const, title: k.title || k.properties.kind.const, description: k.description || ''};
    const props = ordered(k, ['kind', 'basis']);
    const array = props.find(([, p]) => p.type === 'array');
    if (!array) return {...kind, fields: props.map(([name, p]) => field(name, p, required.has(name)))};
    const [key, p] = array;
    const columns = ordered(p.items).map(([name, c]) => field(name, c, true));
    const example = ((p.examples && p.examples[0]) || []).map((o) => columns.map((c) => o[c.name]));
    return {...kind, rows: {key, caption: p.title || key, columns, example}};
  });
}

/** The basis choices of the schema: [value, text]. */
function basisOptions(psdSchema) {
  const b = psdSchema.oneOf[0].properties.basis;
  return {default: b.default, title: b.title, options: b.enum.map((v) => [v, BASIS_NOTES[v] ? `${v} (${BASIS_NOTES[v]})` : v])};
}

/** The fieldset: {element, fill(job), put(job)}; `changed()` after a change the form's
 * own input listener does not see (a kind drawn, rows added, removed or pasted). */
export function psdFieldset(psdSchema, changed) {
  const kinds = kindsOf(psdSchema);
  const byName = Object.fromEntries(kinds.map((k) => [k.name, k]));
  const basis = basisOptions(psdSchema);
  const values = {}; // the typed text of each numeric field, by name, kept across kinds
  const rows = Object.fromEntries(kinds.filter((k) => k.rows).map((k) => [k.rows.key, []]));

  const kindSel = h('select', {id: idOf('/psd/kind'), name: '/psd/kind', 'data-pointer': '/psd/kind', 'aria-describedby': 'psd-kind-about'},
    kinds.map((k) => h('option', {value: k.name}, k.title)));
  const about = h('p', {class: 'hint', id: 'psd-kind-about'});
  const basisField = selectField('/psd/basis', basis.title, basis.options);
  const basisSel = basisField.querySelector('select');
  const kindFields = h('div', {class: 'kind-fields', id: 'psd-fields'});
  const element = h('fieldset', {id: 'fs-psd', 'data-pointer': '/psd'},
    h('legend', {}, 'Powder: size distribution'),
    h('div', {class: 'field'}, h('label', {for: kindSel.id}, 'Kind'), kindSel),
    basisField, about, kindFields, errorLine('/psd'));

  function draw() {
    const kind = byName[kindSel.value];
    about.textContent = kind.description;
    basisField.hidden = kind.name === 'monodisperse';
    if (kind.rows) {
      const r = kind.rows;
      if (!rows[r.key].length) rows[r.key] = r.example.map((row) => row.map(cellText));
      replace(kindFields, rowsEditor({...r, rows: rows[r.key], changed}));
      return;
    }
    replace(kindFields, kind.fields.map((f) => {
      const div = numberField(`/psd/${f.name}`, f.label, {required: f.required, min: f.min, max: f.max, title: f.description});
      const input = div.querySelector('input');
      if (values[f.name] !== undefined) input.value = values[f.name];
      input.addEventListener('input', () => { values[f.name] = input.value; });
      return div;
    }));
  }
  kindSel.addEventListener('change', () => { draw(); changed(); });

  /** Shows `job.psd` (a preset's). */
  function fill(job) {
    const psd = job.psd || {};
    kindSel.value = psd.kind in byName ? psd.kind : kinds[0].name;
    for (const k of Object.keys(values)) delete values[k];
    for (const [k, v] of Object.entries(psd)) if (typeof v === 'number') values[k] = String(v);
    for (const k of kinds.filter((k) => k.rows)) {
      const given = psd[k.rows.key];
      if (given) rows[k.rows.key] = given.map((o) => k.rows.columns.map((c) => cellText(o[c.name])));
    }
    basisSel.value = psd.basis || basis.default;
    draw();
  }

  const input = (pointer) => element.querySelector(`#${CSS.escape(idOf(pointer))}`);
  const read = (pointer) => readNumber(input(pointer));
  /** A JSON cell's value; text that is not JSON is sent as it is, so the server's problem
   * names the cell. */
  const readJson = (pointer) => {
    const t = (input(pointer)?.value || '').trim();
    if (t === '') return undefined;
    try { return JSON.parse(t); } catch { return t; }
  };

  /** Sets `job.psd` to what the fieldset shows. */
  function put(job) {
    const kind = byName[kindSel.value];
    const psd = {kind: kind.name};
    if (kind.rows) {
      const {key, columns} = kind.rows;
      psd[key] = rows[key].map((row, i) => {
        const o = {};
        for (const c of columns) {
          const pointer = `/psd/${key}/${i}/${c.name}`;
          const v = c.json ? readJson(pointer) : read(pointer);
          if (v !== undefined) o[c.name] = v;
        }
        return o;
      });
    } else {
      for (const f of kind.fields) {
        const v = read(`/psd/${f.name}`);
        if (v !== undefined) psd[f.name] = v;
      }
    }
    if (kind.name !== 'monodisperse') psd.basis = basisSel.value;
    job.psd = psd;
  }

  return {element, fill, put};
}
