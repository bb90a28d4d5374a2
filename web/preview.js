// The form's preview: what the service answers for the job as typed (POST
// /processes/deposition/preview): the size curves with d10, d50, d90 on both bases, the
// estimated spheres, run time and peak memory, and whether the job is ready to run.

import {psdCharts} from './chart.js';
import {fmtBytes, fmtInt, fmtNum, fmtSeconds, h, replace} from './dom.js';

/** Draws the preview `p` into `aside`. */
export function drawPreview(aside, p) {
  const parts = [h('h2', {}, 'Preview')];
  if (p.psd) {
    const c = p.psd;
    parts.push(psdCharts(c), h('dl', {class: 'facts'},
      h('dt', {}, 'd10 / d50 / d90 by volume'), h('dd', {id: 'pv-volume-q'}, `${fmtNum(c.volume.d10_um)} / ${fmtNum(c.volume.d50_um)} / ${fmtNum(c.volume.d90_um)} µm`),
      h('dt', {}, 'd10 / d50 / d90 by number'), h('dd', {}, `${fmtNum(c.number.d10_um)} / ${fmtNum(c.number.d50_um)} / ${fmtNum(c.number.d90_um)} µm`),
      h('dt', {}, 'Diameters drawn'), h('dd', {}, `${fmtNum(c.d_min_um)} to ${fmtNum(c.d_max_um)} µm (mean ${fmtNum(c.mean_diameter_um)} µm by number)`)));
  } else {
    parts.push(h('p', {class: 'hint'}, 'The size distribution has a problem: see its fields.'));
  }
  if (p.estimate) {
    const e = p.estimate;
    parts.push(h('dl', {class: 'facts', id: 'estimate'},
      h('dt', {}, 'Spheres'), h('dd', {id: 'pv-spheres'}, `${e.spheres_is_estimate ? 'about ' : ''}${fmtInt(e.spheres)}`),
      h('dt', {}, 'Run time'), h('dd', {id: 'pv-seconds'}, `about ${fmtSeconds(e.seconds)} (at ${fmtInt(e.reference_spheres_per_s)} spheres/s)`),
      h('dt', {}, 'Peak memory'), h('dd', {}, `at most ${fmtBytes(e.peak_memory_bytes)} (limit ${fmtBytes(e.memory_limit_bytes)})`)));
  }
  parts.push(h('p', {id: 'pv-valid', class: p.valid ? 'ok' : 'bad'}, p.valid ? 'Ready to run.' : `${p.problems.length} problem(s): see the fields marked.`));
  replace(aside, parts);
}
