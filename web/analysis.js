// The form's seed and analysis parameters, each blank taking its default (the seed drawn
// and recorded by the service).

import {errIdOf, errorLine, idOf, numberField, readNumber} from './fields.js';
import {h} from './dom.js';

/** The analysis parameters: [name, label, default]. */
const PARAMS = [['bin_um', 'Profile bin width (µm)', 'd_max / 4'], ['segment_um', 'Segment cube edge (µm)', '4 d_max'],
  ['profile_y_um', 'Segment row y (µm)', 'Ly / 2']];

/** The fieldset: {element, fill(job), put(job)}. The seed is put as the text typed (a u64
 * does not fit a JavaScript number): the form writes digits as a JSON number. */
export function analysisFieldset() {
  const seed = h('input', {id: idOf('/seed'), type: 'text', inputmode: 'numeric', pattern: '[0-9]*', 'data-pointer': '/seed',
    'aria-describedby': errIdOf('/seed')});
  const element = h('fieldset', {id: 'fs-more'},
    h('legend', {}, 'Seed and analysis'),
    h('div', {class: 'field'}, h('label', {for: seed.id}, 'Seed (blank: drawn and recorded)'), seed, errorLine('/seed')),
    PARAMS.map(([name, label, def]) => numberField(`/analysis/${name}`, label, {placeholder: `default: ${def}`})));
  const input = (name) => element.querySelector(`#${CSS.escape(idOf(`/analysis/${name}`))}`);

  function fill(job) {
    seed.value = job.seed ?? '';
    for (const [name] of PARAMS) input(name).value = (job.analysis && job.analysis[name]) ?? '';
  }

  /** Sets `job.analysis` (when a parameter is given) and `job.seed` (as text, when given). */
  function put(job) {
    const analysis = {};
    for (const [name] of PARAMS) {
      const v = readNumber(input(name));
      if (v !== undefined) analysis[name] = v;
    }
    if (Object.keys(analysis).length) job.analysis = analysis;
    const s = seed.value.trim();
    if (s !== '') job.seed = s;
  }

  return {element, fill, put};
}
