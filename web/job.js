// One job: its status and a progress bar fed by the job's Server-Sent Events, cancel and
// delete (a refusal shown beside the buttons); once it has finished, the summary, the
// figures (figures.js), a spread job's layer table (layers.js), every download, the 3D view and the job's JSON with the curl lines
// that fetch and rerun it.

import {api, downloadLink, getBytes, getJson, Problem, streamEvents, TERMINAL, token} from './api.js';
import {fmtInt, fmtNum, fmtPct, fmtSeconds, fmtTime, h, problemBlock, replace} from './dom.js';
import {showFigures} from './figures.js';
import {showLayers} from './layers.js';
import {statusBadge} from './jobs.js';

/** Most spheres the viewer asks for by default: a bed beyond it comes as a uniform subset. */
const DEFAULT_VIEW_MAX = 1_000_000;

export async function renderJob(root, id) {
  let doc = await getJson(`/jobs/${id}`);
  const badge = h('span', {id: 'job-status'});
  const message = h('p', {id: 'job-message', class: 'hint'});
  const bar = h('progress', {id: 'job-progress', max: 100, value: 0, 'aria-labelledby': 'progress-text'});
  const barText = h('p', {id: 'progress-text', 'aria-live': 'polite'});
  const facts = h('dl', {class: 'facts', id: 'job-facts'});
  const actions = h('div', {class: 'actions', id: 'job-actions'});
  const results = h('div', {id: 'results'});
  const scripts = h('section', {id: 'scripts', class: 'scripts'});
  replace(root, h('section', {class: 'job'},
    h('h1', {}, 'Job ', h('code', {}, id.slice(0, 8)), ' ', badge),
    message, h('div', {class: 'progress'}, bar, barText), actions, facts, results, scripts));

  const abort = new AbortController();
  let shownResults = false;

  function update(d) {
    doc = d;
    replace(badge, statusBadge(d.status));
    message.textContent = d.message || '';
    progress(d);
    replace(facts,
      h('dt', {}, 'Created'), h('dd', {}, fmtTime(d.created)),
      h('dt', {}, 'Started'), h('dd', {}, fmtTime(d.started)),
      h('dt', {}, 'Finished'), h('dd', {}, fmtTime(d.finished)),
      h('dt', {}, 'Seed'), h('dd', {}, String(d.seed)),
      h('dt', {}, 'Attempts'), h('dd', {}, String(d.attempts)));
    drawActions();
    drawScripts();
    if (d.status === 'successful' && !shownResults) {
      shownResults = true;
      showResults().catch((e) => replace(results, e.doc ? problemBlock(e.doc) : String(e)));
    }
  }

  function progress(p) {
    bar.value = p.progress;
    const parts = [`${p.progress} %`, `${fmtInt(p.placed)} of ${p.total_is_estimate ? 'about ' : ''}${fmtInt(p.total)} spheres`];
    if (p.mean_height_um !== null && p.mean_height_um !== undefined) parts.push(`mean height ${fmtNum(p.mean_height_um)} µm`);
    if (p.spheres_per_s) parts.push(`${fmtInt(p.spheres_per_s)} spheres/s`);
    if (p.eta_s !== null && p.eta_s !== undefined && doc.status === 'running') parts.push(`about ${fmtSeconds(p.eta_s)} left`);
    barText.textContent = parts.join(' · ');
  }

  let actionsFor = null;
  function drawActions() {
    // Drawn again only when the job ends: a button being clicked is never replaced.
    const ended = TERMINAL.has(doc.status);
    if (actionsFor === ended) return;
    actionsFor = ended;
    if (!ended) {
      replace(actions, h('button', {type: 'button', id: 'cancel', onclick: async (ev) => {
        ev.target.disabled = true;
        try {
          update(await (await api(`/jobs/${id}`, {method: 'DELETE'})).json());
        } catch (e) {
          ev.target.disabled = false;
          replace(results, e.doc ? problemBlock(e.doc) : String(e));
        }
      }}, 'Cancel the job'));
      return;
    }
    // A refused DELETE (the job removed meanwhile, the store unavailable) is shown here;
    // the page stays.
    const deleteProblem = h('div', {id: 'delete-problem', 'aria-live': 'polite'});
    const confirmBox = h('span', {class: 'confirm', hidden: true},
      'Delete this job and all its files? ',
      h('button', {type: 'button', id: 'delete-yes', class: 'danger', onclick: async (ev) => {
        ev.target.disabled = true;
        replace(deleteProblem);
        try {
          await api(`/jobs/${id}`, {method: 'DELETE'});
        } catch (e) {
          ev.target.disabled = false;
          if (e.status !== 401) replace(deleteProblem, e.doc ? problemBlock(e.doc) : h('p', {class: 'problem'}, String(e)));
          return;
        }
        abort.abort();
        location.assign('/jobs');
      }}, 'Yes, delete'), ' ',
      h('button', {type: 'button', id: 'delete-no', onclick: () => { confirmBox.hidden = true; del.hidden = false; del.focus(); }}, 'Keep it'));
    const del = h('button', {type: 'button', id: 'delete', onclick: () => {
      del.hidden = true;
      confirmBox.hidden = false;
      confirmBox.querySelector('button').focus();
    }}, 'Delete the job');
    replace(actions, del, confirmBox, ' ', h('a', {href: '/'}, 'New job'), deleteProblem);
  }

  function drawScripts() {
    const origin = location.origin;
    const auth = token() ? " -H 'Authorization: Bearer $TOKEN'" : '';
    const lines = [
      `curl -s${auth} ${origin}/jobs/${id}            # this status document`,
      `curl -N${auth} ${origin}/jobs/${id}/events     # its progress, as Server-Sent Events`,
    ];
    if (doc.status === 'successful') {
      lines.push(`curl -s${auth} ${origin}/jobs/${id}/results/job -o job.json   # the job as run, with its seed`,
        `curl -s${auth} ${origin}/jobs -H 'content-type: application/json' -d @job.json   # run it again: the same bed`,
        `curl -s${auth} ${origin}/jobs/${id}/results/packing -o packing.csv`);
    }
    replace(scripts, h('h2', {}, 'For scripts'),
      copyBlock('curl-lines', lines.join('\n'), 'curl'),
      h('h3', {}, 'Status document'), copyBlock('status-json', JSON.stringify(doc, null, 2), 'the status document'),
      h('div', {id: 'job-json'}));
    if (doc.status === 'successful') {
      getJson(`/jobs/${id}/results/job`).then((job) => {
        const el = document.getElementById('job-json');
        if (el) replace(el, h('h3', {}, 'The job (job.json)'), copyBlock('job-spec', JSON.stringify(job, null, 2), 'the job'));
      }).catch(() => {});
    }
  }

  async function showResults() {
    const res = await getJson(`/jobs/${id}/results`);
    const s = res.summary;
    const rest = Object.entries(s.rest_counts || {}).filter(([, n]) => n > 0).map(([k, n]) => `${k} ${fmtInt(n)}`).join(', ');
    const summary = h('section', {class: 'summary', id: 'summary'}, h('h2', {}, 'Summary'),
      h('dl', {class: 'facts'},
        h('dt', {}, 'Spheres'), h('dd', {}, fmtInt(s.particles)),
        h('dt', {}, 'Porosity, bulk'), h('dd', {id: 'sum-porosity-bulk'}, fmtPct(s.porosity_bulk)),
        h('dt', {}, 'Porosity, apparent (whole layer)'), h('dd', {}, fmtPct(s.porosity_apparent)),
        h('dt', {}, 'Porosity, mean of the segments'), h('dd', {}, fmtPct(s.segments_mean_porosity)),
        h('dt', {}, 'Coordination (mean, bulk)'), h('dd', {}, `${fmtNum(s.coordination_mean)}, ${fmtNum(s.coordination_bulk)}`),
        h('dt', {}, 'Rest kinds'), h('dd', {}, rest || '–'),
        h('dt', {}, 'Surface height (mean, roughness)'), h('dd', {}, `${fmtNum(s.surface_height_mean_um)} µm, ${fmtNum(s.surface_roughness_um)} µm`),
        h('dt', {}, 'Diameters'), h('dd', {}, `${fmtNum(s.d_min_um)} to ${fmtNum(s.d_max_um)} µm`),
        h('dt', {}, 'Time'), h('dd', {}, `${fmtSeconds(s.elapsed_s)} deposition, ${fmtInt(s.spheres_per_s)} spheres/s`)));

    const viewerBox = h('section', {class: 'viewer', id: 'viewer'}, h('h2', {}, '3D view'));
    const figures = h('section', {class: 'figures', id: 'figures'}, h('h2', {}, 'Figures'));
    const downloads = h('section', {class: 'downloads', id: 'downloads'}, h('h2', {}, 'Downloads'),
      h('ul', {}, res.links.filter((l) => l.rel === 'item' && !l.href.includes('/figures')).map((l) => {
        const name = downloadName(id, l.href);
        return h('li', {}, downloadLink(h('a', {}, l.title), l.href, name), ' ', h('span', {class: 'hint'}, l.type));
      })));
    const layers = s.spread ? h('section', {class: 'layers', id: 'layers'}, h('h2', {}, 'Layers')) : null;
    replace(results, summary, layers, viewerBox, figures, downloads);
    if (layers) showLayers(layers, id, s.spread);

    showViewer(viewerBox, s.particles).catch((e) => viewerBox.append(e.doc ? problemBlock(e.doc) : h('p', {class: 'problem'}, String(e.message || e))));
    await showFigures(figures, id);
  }

  async function showViewer(box, spheres) {
    if (!('WebGL2RenderingContext' in window)) {
      box.append(h('p', {class: 'problem'}, 'This browser has no WebGL2, which the 3D view needs (three.js 0.187 dropped WebGL1). The figures below show the bed.'));
      return;
    }
    const note = h('p', {id: 'viewer-note', class: 'hint', 'aria-live': 'polite'}, 'Loading the packing…');
    const maxSel = h('select', {id: 'viewer-max'}, [100_000, 300_000, 1_000_000, 2_000_000].map((n) =>
      h('option', {value: n, selected: n === DEFAULT_VIEW_MAX}, `at most ${fmtInt(n)} spheres`)));
    const colorSel = h('select', {id: 'viewer-color'}, [['diameter', 'diameter'], ['rest', 'rest kind'], ['height', 'height']].map(([v, t]) => h('option', {value: v}, t)));
    const clipOn = h('input', {type: 'checkbox', id: 'viewer-clip'});
    const clipY = h('input', {type: 'range', id: 'viewer-clip-y', min: 0, max: 1000, value: 500, disabled: true, 'aria-label': 'Section plane y'});
    const canvasBox = h('div', {class: 'canvas-box', id: 'viewer-canvas'});
    const legend = h('div', {class: 'legend-box', id: 'viewer-legend'});
    box.append(h('div', {class: 'viewer-controls'},
      h('label', {for: colorSel.id}, 'Colour by '), colorSel, ' ',
      h('span', {class: 'field check'}, clipOn, h('label', {for: clipOn.id}, 'Section at y')), ' ', clipY, ' ',
      h('label', {for: maxSel.id}, 'Show '), maxSel),
    canvasBox, legend, note,
    h('p', {class: 'hint'}, 'Drag to turn, scroll or pinch to zoom, right-drag or Shift+drag to pan; arrow keys pan when the view has focus.'));
    const {BedViewer} = await import('./viewer.js');
    const viewer = new BedViewer(canvasBox, legend);
    window.powderbedViewer = viewer; // for the browser tests and the curious
    const load = async () => {
      const max = Number(maxSel.value);
      note.textContent = 'Loading the packing…';
      const buf = await getBytes(`/jobs/${id}/results/packing?f=f32&max=${max}`);
      const info = viewer.load(buf);
      note.textContent = info.spheres < info.bed_spheres
        ? `Showing ${fmtInt(info.spheres)} of the bed's ${fmtInt(info.bed_spheres)} spheres (one in every ${info.stride}, evenly over the bed); the downloads hold them all.`
        : `Showing all ${fmtInt(info.spheres)} spheres.`;
      viewer.setColor(colorSel.value);
    };
    colorSel.addEventListener('change', () => viewer.setColor(colorSel.value));
    const clip = () => viewer.setClip(clipOn.checked, Number(clipY.value) / 1000);
    clipOn.addEventListener('change', () => { clipY.disabled = !clipOn.checked; clip(); });
    clipY.addEventListener('input', clip);
    maxSel.addEventListener('change', () => load().catch((e) => { note.textContent = String(e.message || e); }));
    if (spheres > DEFAULT_VIEW_MAX) note.textContent = `The bed has ${fmtInt(spheres)} spheres; loading a subset…`;
    await load();
  }

  update(doc);
  if (!TERMINAL.has(doc.status)) {
    streamEvents(`/jobs/${id}/events`, ({event, data}) => {
      if (event === 'progress') {
        progress({...doc, ...data});
      } else if (data && data.jobID) {
        update(data);
      }
    }, {signal: abort.signal}).catch((e) => {
      if (e instanceof Problem && e.status !== 401) replace(results, problemBlock(e.doc));
    });
  }
}

/** A <pre> with a copy button. */
function copyBlock(id, text, what) {
  const pre = h('pre', {id, tabindex: 0}, text);
  const button = h('button', {type: 'button', class: 'small', onclick: async () => {
    try {
      await navigator.clipboard.writeText(text);
      button.textContent = 'Copied';
    } catch {
      const sel = getSelection();
      const range = document.createRange();
      range.selectNodeContents(pre);
      sel.removeAllRanges();
      sel.addRange(range);
      button.textContent = 'Selected: press Ctrl+C';
    }
  }}, `Copy ${what}`);
  return h('div', {class: 'copy'}, button, pre);
}

/** The file name a download link saves as. */
function downloadName(id, href) {
  const u = new URL(href, location.origin);
  const f = u.searchParams.get('f');
  const last = u.pathname.split('/').pop();
  const ext = {csv: 'csv', json: 'json', vtp: 'vtp', lammps: 'dump', xyz: 'xyz', f32: 'f32'}[f];
  if (last === 'packing') return `${id}-packing.${ext || 'csv'}`;
  if (last === 'porosity') return `${id}-porosity${u.searchParams.get('axis') ? `-${u.searchParams.get('axis')}` : ''}.${f === 'csv' ? 'csv' : 'json'}`;
  if (last === 'job') return `${id}-job.json`;
  return `${id}-${last}`;
}
