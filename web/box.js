// The form's bed: the box, the stop rule (a layer height, a number of spheres, or whichever
// comes first) and the lateral boundary.

import {idOf, numberField, readNumber, selectField, shown} from './fields.js';
import {h} from './dom.js';

/** The fieldset: {element, fill(job), put(job)}. */
export function boxFieldset() {
  const element = h('fieldset', {id: 'fs-box', 'data-pointer': '/box'},
    h('legend', {}, 'Bed'),
    numberField('/box/x_um', 'Box length x (µm)', {required: true}),
    numberField('/box/y_um', 'Box width y (µm)', {required: true}),
    h('p', {class: 'hint'}, 'Stop at a layer height, after a number of spheres, or whichever comes first:'),
    numberField('/box/z_um', 'Layer height (µm)'),
    numberField('/particles', 'Spheres to drop', {integer: true}),
    selectField('/boundary', 'Lateral boundary', [['periodic', 'periodic'], ['walls', 'walls']]));
  const input = (pointer) => element.querySelector(`#${CSS.escape(idOf(pointer))}`);

  function fill(job) {
    const box = job.box || {};
    for (const k of ['x_um', 'y_um', 'z_um']) input(`/box/${k}`).value = shown(box[k]);
    input('/particles').value = shown(job.particles);
    input('/boundary').value = job.boundary || 'periodic';
  }

  /** Sets `job.box`, `job.particles` and `job.boundary`. */
  function put(job) {
    job.box = {x_um: readNumber(input('/box/x_um')), y_um: readNumber(input('/box/y_um'))};
    const z = readNumber(input('/box/z_um'));
    if (z !== undefined) job.box.z_um = z;
    const n = readNumber(input('/particles'));
    if (n !== undefined) job.particles = n;
    job.boundary = input('/boundary').value;
  }

  return {element, fill, put};
}
