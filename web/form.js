// The new-job form: one fieldset a module (psd.js, whose kinds come from the job's JSON
// Schema; box.js; spread.js, from the schema too; adhesion.js; analysis.js), the presets of configs/jobs/, a live preview
// from the server (preview.js), and submission. Every input is named by the JSON pointer of
// its field (`data-pointer`), so each problem the server reports (a 422's `errors`, or the
// preview's `problems`) is shown beside its field. In study mode (study-form.js) the job
// is the base of a study over one of its fields, POSTed to /studies.

import {adhesionFieldset} from './adhesion.js';
import {analysisFieldset} from './analysis.js';
import {api, getJson, Problem} from './api.js';
import {boxFieldset} from './box.js';
import {h, problemBlock, replace} from './dom.js';
import {drawPreview} from './preview.js';
import {psdFieldset} from './psd.js';
import {spreadFieldset} from './spread.js';
import {onTheForm, studyFieldset} from './study-form.js';

export async function renderForm(root) {
  const [presets, process] = await Promise.all([
    fetch(new URL('./presets.json', import.meta.url)).then((r) => r.json()).then((d) => d.presets),
    getJson('/processes/deposition'),
  ]);
  const schema = process.jobSchema.properties;
  const box = boxFieldset();
  // The spread fieldset comes after the bed's: its put clears the bed's layer height.
  const fieldsets = [psdFieldset(schema.psd, changed), box, spreadFieldset(schema.spread, box.element),
    adhesionFieldset(schema.adhesion), analysisFieldset()];

  const formProblems = h('div', {id: 'form-problems', 'aria-live': 'polite'});
  const submit = h('button', {type: 'submit', id: 'submit', class: 'primary'}, 'Run this job');
  const study = studyFieldset(root, (on) => {
    submit.textContent = on ? 'Run this study' : 'Run this job';
    if (on) study.refresh(JSON.parse(jobText()));
  });
  const form = h('form', {id: 'job-form', novalidate: true, 'aria-labelledby': 'new-job-title'},
    fieldsets.map((f) => f.element), study.element, formProblems, h('div', {class: 'actions'}, submit));
  const presetButtons = h('div', {class: 'presets', role: 'group', 'aria-label': 'Presets'},
    h('span', {}, 'Start from a preset: '),
    presets.map((p) => h('button', {type: 'button', class: 'preset', 'data-preset': p.name, title: p.title,
      onclick: () => { fill(p.job); changed(); }}, p.title)));
  const preview = h('aside', {class: 'preview', id: 'preview', 'aria-label': 'Preview', 'aria-live': 'polite'});
  replace(root, h('section', {class: 'new-job'},
    h('h1', {id: 'new-job-title'}, 'New job'), presetButtons, study.modeSwitch,
    h('div', {class: 'form-grid'}, form, preview)));

  /** Fills the form with `job` (a preset). */
  function fill(job) {
    for (const f of fieldsets) f.fill(job);
  }

  /** The job the form describes, as JSON text (a seed of digits written as a JSON number,
   * digit for digit: a u64 does not fit a JavaScript number). */
  function jobText() {
    const job = {};
    for (const f of fieldsets) f.put(job);
    const seed = job.seed;
    if (seed === undefined || !/^\d+$/.test(seed)) return JSON.stringify(job);
    job.seed = '@@seed@@';
    return JSON.stringify(job).replace('"@@seed@@"', seed);
  }

  /** Shows each problem beside its field (the field named by the longest pointer prefix
   * that has one), the rest above the button. The preview's (`jobOnly`) are the job's: they
   * leave the study fields' marks, which only a submission sets. */
  function markProblems(problems, {focus, jobOnly} = {}) {
    const mine = (el) => !(jobOnly && el.closest('#fs-study'));
    for (const el of root.querySelectorAll('[data-error-for]')) if (mine(el)) el.textContent = '';
    for (const el of root.querySelectorAll('[aria-invalid]')) if (mine(el)) el.removeAttribute('aria-invalid');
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
    if (study.active()) study.refresh(JSON.parse(jobText()));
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
    markProblems(p.problems, {jobOnly: true});
    drawPreview(preview, p);
  }
  form.addEventListener('input', changed);
  form.addEventListener('change', changed);

  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    submit.disabled = true;
    try {
      if (study.active()) {
        const r = await api('/studies', {method: 'POST', body: study.bodyText(jobText())});
        location.assign(`/studies/${(await r.json()).studyID}`);
        return;
      }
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
      markProblems(study.active() ? onTheForm(problems) : problems, {focus: true});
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
