// A spread job's layers on the job page: the summary's `spread` (the last layers' packing
// fraction, the effective layer thickness and its limit) and the table of
// GET /jobs/{id}/results/layers, one row a layer (the columns of layers.csv). A service
// without that route (or a job without the table) shows the summary alone and says so.

import {getJson, Problem} from './api.js';
import {fmtInt, fmtNum, fmtPct, h, problemBlock} from './dom.js';

/** The table's columns: [key, heading, format]. */
const COLUMNS = [
  ['layer', 'Layer', fmtInt],
  ['blade_um', 'Blade (µm)', fmtNum],
  ['substrate_um', 'Substrate (µm)', fmtNum],
  ['gap_um', 'Gap h (µm)', fmtNum],
  ['solid_um', 'Solid s (µm)', fmtNum],
  ['phi', 'φ = s / h', fmtNum],
  ['dropped', 'Dropped', fmtInt],
  ['removed', 'Removed', fmtInt],
  ['released', 'Released', fmtInt],
  ['kept', 'Kept', fmtInt],
  ['coverage', 'Coverage', fmtPct],
  ['roughness_um', 'Roughness (µm)', fmtNum],
  ['d10_um', 'd10 (µm)', fmtNum],
  ['d50_um', 'd50 (µm)', fmtNum],
  ['d90_um', 'd90 (µm)', fmtNum],
  ['feed_d50_um', 'Feed d50 (µm)', fmtNum],
];

/** Appends the layers of job `id` (its summary's `spread`) to `section`. */
export async function showLayers(section, id, spread) {
  section.append(h('dl', {class: 'facts', id: 'spread-facts'},
    h('dt', {}, 'Layers'), h('dd', {}, fmtInt(spread.layers)),
    h('dt', {}, 'Packing fraction of the last layers'), h('dd', {}, fmtNum(spread.phi_last)),
    h('dt', {}, 'Effective layer thickness (last gap, limit)'),
    h('dd', {}, `${fmtNum(spread.gap_last_um)} µm, ${spread.gap_limit_um === null ? '–' : `${fmtNum(spread.gap_limit_um)} µm`}`),
    h('dt', {}, 'Layers to within 5 % of the limit'), h('dd', {}, spread.layers_to_95pct === null ? '–' : fmtInt(spread.layers_to_95pct)),
    spread.capped ? [h('dt', {}, 'Capped'), h('dd', {}, 'the job\'s particles ran out before the last layer was covered')] : null));
  let rows;
  try {
    rows = await getJson(`/jobs/${id}/results/layers`);
  } catch (e) {
    if (e instanceof Problem && e.status === 404) {
      section.append(h('p', {class: 'hint', id: 'layers-missing'}, 'This service does not serve the layer table.'));
    } else {
      section.append(e.doc ? problemBlock(e.doc) : h('p', {class: 'problem'}, String(e.message || e)));
    }
    return;
  }
  section.append(h('div', {class: 'table-scroll'}, h('table', {id: 'layers-table'},
    h('thead', {}, h('tr', {}, COLUMNS.map(([, head]) => h('th', {scope: 'col'}, head)))),
    h('tbody', {}, rows.map((r) => h('tr', {}, COLUMNS.map(([key, , fmt]) => h('td', {}, fmt(r[key])))))))));
}
