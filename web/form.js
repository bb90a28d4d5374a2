// The new-job form: every field of the job specification, the presets of configs/jobs/, a
// live preview from the server (problems, size curves, estimate), and submission. Every
// input is named by the JSON pointer of its field (`data-pointer`), so each problem the
// server reports (a 422's `errors`, or the preview's `problems`) is shown beside its field.

import {api, getJson, Problem} from './api.js';
import {psdCharts} from './chart.js';
import {fmtBytes, fmtInt, fmtNum, fmtSeconds, h, problemBlock, replace} from './dom.js';

/** The fields of each kind of `psd`: [name, label, required]. */
const KINDS = {
  monodisperse: {title: 'Monodisperse (one diameter)', fields: [['diameter_um', 'Diameter (µm)', true]]},
  uniform: {title: 'Uniform in d', fields: [['min_um', 'Smallest diameter (µm)', true], ['max_um', 'Largest diameter (µm)', true]]},
  normal: {title: 'Normal, truncated', fields: [['mean_um', 'Mean (µm)', true], ['std_um', 'Standard deviation (µm)', true],
    ['min_um', 'Smallest diameter (µm)', true], ['max_um', 'Largest diameter (µm)', true]]},
  lognormal: {title: 'Lognormal', fields: [['median_um', 'Median (µm)', true], ['sigma', 'σ of ln d', true],
    ['min_um', 'Smallest diameter (µm, optional)', false], ['max_um', 'Largest diameter (µm, optional)', false]]},
  percentiles: {title: 'Percentiles d10, d50, d90', fields: [['d10_um', 'd10 (µm)', true], ['d50_um', 'd50 (µm)', true],
    ['d90_um', 'd90 (µm)', true], ['min_um', 'Smallest diameter (µm, optional)', false], ['max_um', 'Largest diameter (µm, optional)', false]]},
  table: {title: 'Table of size bins', rows: 'bins', columns: [['min_um', 'From (µm)'], ['max_um', 'To (µm)'], ['fraction', 'Fraction (0-1)']],
    example: [[1, 5, 0.2], [5, 10, 0.5], [10, 16, 0.3]]},
  cumulative: {title: 'Cumulative curve (certificate)', rows: 'points', columns: [['d_um', 'Diameter (µm)'], ['passing_pct', 'Passing (%)']],
    example: [[1, 0], [5, 20], [8, 50], [12, 85], [16, 100]]},
};

const ADHESION = [['hamaker_j', 'Hamaker constant (J)', '1e-19'], ['gap_nm', 'Surface gap (nm)', '100'],
  ['density_kg_m3', 'Particle density (kg/m³)', '8000'], ['bond_threshold', 'Bond threshold', '1']];
const ANALYSIS = [['bin_um', 'Profile bin width (µm)', 'd_max / 4'], ['segment_um', 'Segment cube edge (µm)', '4 d_max'],
  ['profile_y_um', 'Segment row y (µm)', 'Ly / 2']];

const idOf = (pointer) => `f${pointer.replace(/\//g, '-')}`;
const errIdOf = (pointer) => `err${pointer.replace(/\//g, '-')}`;

/** A labelled number input for `pointer`, with its error line. */
function numberField(pointer, label, {placeholder, required, integer} = {}) {
  const id = idOf(pointer);
  const input = h('input', {id, name: pointer, type: 'number', step: integer ? '1' : 'any', inputmode: integer ? 'numeric' : 'decimal',
    'data-pointer': pointer, placeholder, 'aria-describedby': errIdOf(pointer), required: !!required});
  return h('div', {class: 'field'},
    h('label', {for: id}, label), input,
    h('p', {class: 'field-error', id: errIdOf(pointer), 'data-error-for': pointer, 'aria-live': 'polite'}));
}

function selectField(pointer, label, options) {
  const id = idOf(pointer);
  const sel = h('select', {id, name: pointer, 'data-pointer': pointer, 'aria-describedby': errIdOf(pointer)},
    options.map(([v, t]) => h('option', {value: v}, t)));
  return h('div', {class: 'field'}, h('label', {for: id}, label), sel,
    h('p', {class: 'field-error', id: errIdOf(pointer), 'data-error-for': pointer, 'aria-live': 'polite'}));
}

/** Rows pasted from a spreadsheet: tab, semicolon, comma or blank separated; a decimal
 * comma is read as a point when the cells are not comma-separated. */
export function parseRows(text, ncols) {
  const lines = text.split(/\r?\n/).map((l) => l.trim()).filter(Boolean);
  const rows = [];
  for (const line of lines) {
    let cells;
    if (line.includes('\t')) cells = line.split('\t');
    else if (line.includes(';')) cells = line.split(';');
    else if (/\d,\d+\s*,/.test(line) || (line.match(/,/g) || []).length >= ncols - 1) cells = line.split(',');
    else cells = line.split(/\s+/);
    const commaDecimal = !line.includes(',') || cells.length > 1 && !cells.every((c) => !c.includes(','));
    const nums = cells.map((c) => c.trim()).filter((c) => c !== '')
      .map((c) => Number(commaDecimal ? c.replace(',', '.') : c));
    if (nums.length >= ncols && nums.slice(0, ncols).every(Number.isFinite)) rows.push(nums.slice(0, ncols));
  }
  return rows;
}

export async function renderForm(root) {
  const presets = (await (await fetch(new URL('./presets.json', import.meta.url))).json()).presets;
  const state = {rows: {bins: [], points: []}};

  // --- the size distribution
  const kindSel = h('select', {id: idOf('/psd/kind'), name: '/psd/kind', 'data-pointer': '/psd/kind'},
    Object.entries(KINDS).map(([k, v]) => h('option', {value: k}, v.title)));
  const basisField = selectField('/psd/basis', 'Basis of fractions', [['volume', 'volume (mass; what certificates report)'], ['number', 'number']]);
  const kindFields = h('div', {class: 'kind-fields', id: 'psd-fields'});
  const psdSet = h('fieldset', {id: 'fs-psd', 'data-pointer': '/psd'},
    h('legend', {}, 'Powder: size distribution'),
    h('div', {class: 'field'}, h('label', {for: kindSel.id}, 'Kind'), kindSel),
    basisField, kindFields,
    h('p', {class: 'field-error', id: errIdOf('/psd'), 'data-error-for': '/psd', 'aria-live': 'polite'}));
  const values = {}; // typed values by field name, kept across kinds

  function drawKind() {
    const kind = kindSel.value;
    const spec = KINDS[kind];
    basisField.hidden = kind === 'monodisperse';
    if (!spec.rows) {
      replace(kindFields, spec.fields.map(([name, label, required]) => {
        const f = numberField(`/psd/${name}`, label, {required});
        const input = f.querySelector('input');
        if (values[name] !== undefined) input.value = values[name];
        input.addEventListener('input', () => { values[name] = input.value; });
        return f;
      }));
      return;
    }
    drawRows(kind, spec);
  }

  function drawRows(kind, spec) {
    const key = spec.rows;
    if (!state.rows[key].length) state.rows[key] = spec.example.map((r) => r.map(String));
    const rows = state.rows[key];
    const tbody = h('tbody');
    const table = h('table', {class: 'rows', id: `rows-${key}`, 'data-pointer': `/psd/${key}`},
      h('caption', {}, kind === 'table' ? 'Size bins (one per row; fractions sum to 1)' : 'Points of the passing curve (0 % to 100 %)'),
      h('thead', {}, h('tr', {}, h('th', {scope: 'col'}, '#'), spec.columns.map(([, label]) => h('th', {scope: 'col'}, label)),
        h('th', {scope: 'col'}, h('span', {class: 'visually-hidden'}, 'Remove')))),
      tbody);
    const redraw = () => {
      replace(tbody, rows.map((row, i) => h('tr', {},
        h('th', {scope: 'row'}, String(i + 1)),
        spec.columns.map(([name, label], j) => {
          const pointer = `/psd/${key}/${i}/${name}`;
          const input = h('input', {id: idOf(pointer), type: 'number', step: 'any', inputmode: 'decimal', value: row[j],
            'data-pointer': pointer, 'aria-label': `${label}, row ${i + 1}`, 'aria-describedby': errIdOf(pointer)});
          input.addEventListener('input', () => { row[j] = input.value; });
          input.addEventListener('paste', (ev) => {
            const text = ev.clipboardData && ev.clipboardData.getData('text');
            if (!text || !/[\t\n;]/.test(text)) return;
            const pasted = parseRows(text, spec.columns.length);
            if (!pasted.length) return;
            ev.preventDefault();
            rows.splice(i, rows.length - i, ...pasted.map((r) => r.map(String)));
            redraw();
            changed();
          });
          return h('td', {}, input, h('p', {class: 'field-error', id: errIdOf(pointer), 'data-error-for': pointer}));
        }),
        h('td', {}, h('button', {type: 'button', class: 'small', 'aria-label': `Remove row ${i + 1}`,
          onclick: () => { rows.splice(i, 1); redraw(); changed(); }}, '×')))));
    };
    redraw();
    const paste = h('textarea', {id: `paste-${key}`, rows: 4, cols: 30, placeholder: spec.example.map((r) => r.join('\t')).join('\n')});
    replace(kindFields, table,
      h('p', {class: 'field-error', id: errIdOf(`/psd/${key}`), 'data-error-for': `/psd/${key}`, 'aria-live': 'polite'}),
      h('div', {class: 'row-actions'},
        h('button', {type: 'button', onclick: () => { rows.push(spec.columns.map(() => '')); redraw(); changed(); }}, 'Add a row')),
      h('details', {class: 'paste'},
        h('summary', {}, 'Paste rows from a spreadsheet'),
        h('label', {for: paste.id}, `Columns: ${spec.columns.map((c) => c[1]).join(', ')} (tab, semicolon or comma separated)`),
        paste,
        h('button', {type: 'button', id: `paste-${key}-use`, onclick: () => {
          const pasted = parseRows(paste.value, spec.columns.length);
          if (!pasted.length) return;
          rows.splice(0, rows.length, ...pasted.map((r) => r.map(String)));
          redraw();
          changed();
        }}, 'Replace the rows')));
  }
  kindSel.addEventListener('change', () => { drawKind(); changed(); });

  // --- box, stop rule, boundary
  const boxSet = h('fieldset', {id: 'fs-box', 'data-pointer': '/box'},
    h('legend', {}, 'Bed'),
    numberField('/box/x_um', 'Box length x (µm)', {required: true}),
    numberField('/box/y_um', 'Box width y (µm)', {required: true}),
    h('p', {class: 'hint'}, 'Stop at a layer height, after a number of spheres, or whichever comes first:'),
    numberField('/box/z_um', 'Layer height (µm)'),
    numberField('/particles', 'Spheres to drop', {integer: true}),
    selectField('/boundary', 'Lateral boundary', [['periodic', 'periodic'], ['walls', 'walls']]));

  // --- adhesion
  const adhOn = h('input', {type: 'checkbox', id: 'adhesion-on', 'data-pointer': '/adhesion'});
  const adhFields = h('div', {class: 'adhesion-fields'},
    ADHESION.map(([name, label, def]) => numberField(`/adhesion/${name}`, label, {placeholder: def})));
  const adhSet = h('fieldset', {id: 'fs-adhesion'},
    h('legend', {}, 'Van der Waals adhesion'),
    h('div', {class: 'field check'}, adhOn, h('label', {for: adhOn.id}, 'Adhesion acts (blank fields take the default shown)')),
    adhFields,
    h('p', {class: 'field-error', id: errIdOf('/adhesion'), 'data-error-for': '/adhesion'}));
  adhOn.addEventListener('change', () => { adhFields.hidden = !adhOn.checked; });

  // --- seed and analysis
  const seedField = h('div', {class: 'field'},
    h('label', {for: idOf('/seed')}, 'Seed (blank: drawn and recorded)'),
    h('input', {id: idOf('/seed'), type: 'text', inputmode: 'numeric', pattern: '[0-9]*', 'data-pointer': '/seed',
      'aria-describedby': errIdOf('/seed')}),
    h('p', {class: 'field-error', id: errIdOf('/seed'), 'data-error-for': '/seed'}));
  const moreSet = h('fieldset', {id: 'fs-more'},
    h('legend', {}, 'Seed and analysis'), seedField,
    ANALYSIS.map(([name, label, def]) => numberField(`/analysis/${name}`, label, {placeholder: `default: ${def}`})));

  const formProblems = h('div', {id: 'form-problems', 'aria-live': 'polite'});
  const submit = h('button', {type: 'submit', id: 'submit', class: 'primary'}, 'Run this job');
  const form = h('form', {id: 'job-form', novalidate: true, 'aria-labelledby': 'new-job-title'},
    psdSet, boxSet, adhSet, moreSet, formProblems, h('div', {class: 'actions'}, submit));

  const presetButtons = h('div', {class: 'presets', role: 'group', 'aria-label': 'Presets'},
    h('span', {}, 'Start from a preset: '),
    presets.map((p) => h('button', {type: 'button', class: 'preset', 'data-preset': p.name, title: p.title,
      onclick: () => { fill(p.job); changed(); }}, p.title)));

  const preview = h('aside', {class: 'preview', id: 'preview', 'aria-label': 'Preview', 'aria-live': 'polite'});
  replace(root, h('section', {class: 'new-job'},
    h('h1', {id: 'new-job-title'}, 'New job'), presetButtons,
    h('div', {class: 'form-grid'}, form, preview)));

  const input = (pointer) => document.getElementById(idOf(pointer));

  /** Fills the form with `job` (a preset). */
  function fill(job) {
    const psd = job.psd || {};
    kindSel.value = psd.kind in KINDS ? psd.kind : 'monodisperse';
    for (const k of Object.keys(values)) delete values[k];
    for (const [k, v] of Object.entries(psd)) if (typeof v === 'number') values[k] = String(v);
    if (psd.bins) state.rows.bins = psd.bins.map((b) => [b.min_um, b.max_um, b.fraction].map(String));
    if (psd.points) state.rows.points = psd.points.map((p) => [p.d_um, p.passing_pct].map(String));
    input('/psd/basis').value = psd.basis || 'volume';
    drawKind();
    const box = job.box || {};
    input('/box/x_um').value = box.x_um ?? '';
    input('/box/y_um').value = box.y_um ?? '';
    input('/box/z_um').value = box.z_um ?? '';
    input('/particles').value = job.particles ?? '';
    input('/boundary').value = job.boundary || 'periodic';
    const a = job.adhesion;
    adhOn.checked = a === true || (typeof a === 'object' && a !== null && a.enabled !== false);
    adhFields.hidden = !adhOn.checked;
    for (const [name] of ADHESION) input(`/adhesion/${name}`).value = (typeof a === 'object' && a && a[name] !== undefined) ? a[name] : '';
    input('/seed').value = job.seed ?? '';
    for (const [name] of ANALYSIS) input(`/analysis/${name}`).value = (job.analysis && job.analysis[name]) ?? '';
  }

  const num = (pointer) => {
    const el = input(pointer);
    if (!el) return undefined;
    const t = el.value.trim();
    // An entry the browser cannot read as a number (its value is then '') is sent as text,
    // so the server's problem names this field.
    if (t === '') return el.validity && el.validity.badInput ? 'not a number' : undefined;
    return Number(t);
  };

  /** The job the form describes, as JSON text (the seed written digit for digit: a u64 does
   * not fit a JavaScript number). */
  function jobText() {
    const kind = kindSel.value;
    const spec = KINDS[kind];
    const psd = {kind};
    if (spec.rows) {
      psd[spec.rows] = state.rows[spec.rows].map((row, i) => {
        const o = {};
        spec.columns.forEach(([name], j) => {
          const v = num(`/psd/${spec.rows}/${i}/${name}`);
          if (v !== undefined) o[name] = v;
        });
        return o;
      });
    } else {
      for (const [name] of spec.fields) {
        const v = num(`/psd/${name}`);
        if (v !== undefined) psd[name] = v;
      }
    }
    if (kind !== 'monodisperse') psd.basis = input('/psd/basis').value;
    const job = {psd, box: {x_um: num('/box/x_um'), y_um: num('/box/y_um')}};
    const z = num('/box/z_um');
    if (z !== undefined) job.box.z_um = z;
    const n = num('/particles');
    if (n !== undefined) job.particles = n;
    job.boundary = input('/boundary').value;
    if (adhOn.checked) {
      const a = {};
      for (const [name] of ADHESION) {
        const v = num(`/adhesion/${name}`);
        if (v !== undefined) a[name] = v;
      }
      job.adhesion = Object.keys(a).length ? a : true;
    }
    const analysis = {};
    for (const [name] of ANALYSIS) {
      const v = num(`/analysis/${name}`);
      if (v !== undefined) analysis[name] = v;
    }
    if (Object.keys(analysis).length) job.analysis = analysis;
    const seed = input('/seed').value.trim();
    if (seed !== '') job.seed = /^\d+$/.test(seed) ? '@@seed@@' : seed;
    return JSON.stringify(job).replace('"@@seed@@"', seed);
  }

  /** Shows each problem beside its field (the field named by the longest pointer prefix
   * that has one), the rest above the button. */
  function markProblems(problems, {focus} = {}) {
    for (const el of root.querySelectorAll('[data-error-for]')) el.textContent = '';
    for (const el of root.querySelectorAll('[aria-invalid]')) el.removeAttribute('aria-invalid');
    const loose = [];
    let first = null;
    for (const p of problems) {
      let ptr = p.pointer || '';
      let err = null;
      while (true) {
        err = root.querySelector(`[data-error-for="${CSS.escape(ptr)}"]`);
        if (err || ptr === '') break;
        ptr = ptr.slice(0, ptr.lastIndexOf('/'));
      }
      if (!err || ptr === '') {
        loose.push(p);
        continue;
      }
      err.textContent = err.textContent ? `${err.textContent} ${p.detail}` : p.detail;
      const field = root.querySelector(`[data-pointer="${CSS.escape(ptr)}"]`);
      if (field) {
        field.setAttribute('aria-invalid', 'true');
        first = first || field;
      }
    }
    replace(formProblems, loose.length
      ? h('div', {class: 'problem', role: 'alert'}, h('ul', {}, loose.map((p) => h('li', {}, p.pointer ? h('code', {}, p.pointer) : null, ' ', p.detail))))
      : null);
    if (focus && first && first.focus) first.focus();
  }

  // --- live preview, as the user types
  let timer = null;
  let inflight = null;
  function changed() {
    clearTimeout(timer);
    timer = setTimeout(runPreview, 250);
  }
  async function runPreview() {
    if (inflight) inflight.abort();
    inflight = new AbortController();
    let p;
    try {
      p = await getJson('/processes/deposition/preview', {method: 'POST', body: jobText(), signal: inflight.signal});
    } catch (e) {
      if (e.name === 'AbortError') return;
      if (e instanceof Problem && e.status !== 401) replace(preview, problemBlock(e.doc));
      return;
    }
    markProblems(p.problems);
    drawPreview(p);
  }
  function drawPreview(p) {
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
    replace(preview, parts);
  }
  form.addEventListener('input', changed);
  form.addEventListener('change', changed);

  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    submit.disabled = true;
    try {
      const r = await api('/jobs', {method: 'POST', body: jobText()});
      const doc = await r.json();
      location.assign(`/jobs/${doc.jobID}`);
    } catch (e) {
      submit.disabled = false;
      if (!(e instanceof Problem)) throw e;
      if (e.status === 401) return;
      const d = e.doc;
      // A 422 lists every problem; a 400 for the wrong shape names one field in its detail.
      const problems = d.errors || [{pointer: pointerOf(d.detail), detail: d.detail}];
      markProblems(problems, {focus: true});
      if (!d.errors && !pointerOf(d.detail)) replace(formProblems, problemBlock(d));
    }
  });

  fill(presets[0].job);
  await runPreview();
}

/** The pointer that starts a 400's detail (`/psd/kind: unknown variant ...`), if any. */
function pointerOf(detail) {
  const m = /^(?:malformed JSON: )?(\/[^:\s]*):/.exec(detail || '');
  return m ? m[1] : '';
}
