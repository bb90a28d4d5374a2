// The form's building blocks: a labelled input named by the JSON pointer of its field
// (`data-pointer`), with the line where a problem the server reports for that pointer is
// shown (`data-error-for`), and the reading of a number from it.

import {h} from './dom.js';

export const idOf = (pointer) => `f${pointer.replace(/\//g, '-')}`;
export const errIdOf = (pointer) => `err${pointer.replace(/\//g, '-')}`;

/** The line that shows the problems of `pointer` (read out as it changes, unless `live`
 * is false: a table's cells). */
export function errorLine(pointer, {live = true} = {}) {
  return h('p', {class: 'field-error', id: errIdOf(pointer), 'data-error-for': pointer, 'aria-live': live ? 'polite' : undefined});
}

/** A labelled number input for `pointer`, with its error line. `min` and `max` are the
 * schema's bounds (the server checks them; the browser's spinner keeps to them). */
export function numberField(pointer, label, {placeholder, required, integer, min, max, title} = {}) {
  const id = idOf(pointer);
  const input = h('input', {id, name: pointer, type: 'number', step: integer ? '1' : 'any', inputmode: integer ? 'numeric' : 'decimal',
    'data-pointer': pointer, placeholder, min, max, title, 'aria-describedby': errIdOf(pointer), required: !!required});
  return h('div', {class: 'field'}, h('label', {for: id}, label), input, errorLine(pointer));
}

/** A labelled select for `pointer`: `options` [value, text]. */
export function selectField(pointer, label, options) {
  const id = idOf(pointer);
  const sel = h('select', {id, name: pointer, 'data-pointer': pointer, 'aria-describedby': errIdOf(pointer)},
    options.map(([v, t]) => h('option', {value: v}, t)));
  return h('div', {class: 'field'}, h('label', {for: id}, label), sel, errorLine(pointer));
}

/** The number in `input`, or undefined when it is blank. An entry the browser cannot read
 * as a number (its value is then '') is returned as text, so the server's problem names
 * this field. */
export function readNumber(input) {
  if (!input) return undefined;
  const t = input.value.trim();
  if (t === '') return input.validity && input.validity.badInput ? 'not a number' : undefined;
  return Number(t);
}

/** The value for an input from a job's field: blank when absent. */
export const shown = (v) => (v === undefined || v === null ? '' : String(v));
