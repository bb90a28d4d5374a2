// One study (`/studies/{id}`): its status and overall progress, followed on the study's
// event stream; a table of its points, each with its status, its progress (the mean of its
// jobs') and links to its jobs; Cancel while it runs. Once successful: the table of
// `study.json` (its columns as given), the plot `figures/study.svg`, a fit's outcome and the
// downloads. Failed or dismissed: the study's message.

import {api, blobUrl, downloadLink, getJson, streamEvents, TERMINAL} from './api.js';
import {fmtNum, fmtTime, h, problemBlock, replace} from './dom.js';
import {statusBadge} from './jobs.js';

/** The item links of a study's status document grouped by point: [{point, jobs: [{id,
 * href, title, seed, status, progress}]}], by point then seed (each numbered from 0, as
 * the links' titles `point P, seed S of it` are). */
export function pointsOf(doc) {
  const points = new Map();
  for (const l of doc.links || []) {
    if (l.rel !== 'item') continue;
    const m = /^point (\d+), seed (\d+)/.exec(l.title || '');
    const point = m ? Number(m[1]) : -1;
    if (!points.has(point)) points.set(point, []);
    points.get(point).push({id: l.href.split('/').pop(), href: l.href, title: l.title, seed: m ? Number(m[2]) : 0,
      status: l.status, progress: l.progress ?? (l.status === 'successful' ? 100 : 0)});
  }
  return [...points].sort(([a], [b]) => a - b)
    .map(([point, jobs]) => ({point, jobs: jobs.sort((a, b) => a.seed - b.seed)}));
}

/** A point's status from its jobs': the first of failed, dismissed, running (some started,
 * not all done), successful (all), accepted (none started). */
function pointStatus(jobs) {
  const has = (s) => jobs.some((j) => j.status === s);
  if (has('failed')) return 'failed';
  if (has('dismissed')) return 'dismissed';
  if (jobs.every((j) => j.status === 'successful')) return 'successful';
  if (has('running') || has('successful')) return 'running';
  return 'accepted';
}

/** A cell of the results table: a number to 4 digits, the varied field's to 6 (the exact
 * value in `data-value`), a list joined, the jobs as links. */
function cell(column, v, field) {
  if (column === 'jobs') {
    const ids = Array.isArray(v) ? v : String(v || '').split(/\s+/).filter(Boolean);
    return h('td', {}, ids.map((id, i) => [i ? ' ' : null, h('a', {href: `/jobs/${id}`, 'data-job': id}, id.slice(0, 8))]));
  }
  if (Array.isArray(v)) return h('td', {class: 'num'}, v.join(' '));
  if (typeof v !== 'number') return h('td', {class: 'num', 'data-value': 'null'}, '–');
  return h('td', {class: 'num', 'data-value': String(v)}, fmtNum(v, field ? 6 : 4));
}

export async function renderStudy(root, id) {
  let doc = await getJson(`/studies/${id}`);
  const base = `/studies/${id}`;
  const badge = h('span', {id: 'study-status'});
  const message = h('p', {id: 'study-message', class: 'hint'});
  const bar = h('progress', {id: 'study-progress', max: 100, value: 0, 'aria-labelledby': 'study-progress-text'});
  const barText = h('p', {id: 'study-progress-text', 'aria-live': 'polite'});
  const actions = h('div', {class: 'actions', id: 'study-actions'});
  const problem = h('div', {id: 'study-problem', 'aria-live': 'polite'});
  const pointsBody = h('tbody');
  const pointsTable = h('table', {class: 'jobs', id: 'study-points'},
    h('caption', {class: 'visually-hidden'}, 'The study\'s points, each with its jobs'),
    h('thead', {}, h('tr', {}, ['Point', 'Value', 'Status', 'Progress', 'Jobs (one a seed)'].map((t) => h('th', {scope: 'col'}, t)))),
    pointsBody);
  const results = h('div', {id: 'study-results'});
  replace(root, h('section', {class: 'job study'},
    h('h1', {}, 'Study ', h('code', {}, id.slice(0, 8)), ' ', badge),
    message, h('div', {class: 'progress'}, bar, barText), actions, problem,
    h('dl', {class: 'facts', id: 'study-facts'}),
    h('h2', {}, 'Points'), h('div', {class: 'table-scroll'}, pointsTable), results));
  const facts = root.querySelector('#study-facts');

  const abort = new AbortController();
  /** The varied field's value of each job, once the table is read: job id -> value. */
  const valueOf = new Map();
  let shownResults = false;

  function update(d) {
    doc = d;
    replace(badge, statusBadge(d.status));
    message.textContent = d.message || '';
    bar.value = d.progress;
    const counts = d.jobs || {};
    const total = Object.values(counts).reduce((a, b) => a + b, 0);
    const parts = [`${d.progress} %`, `${counts.successful || 0} of ${total} jobs done`];
    if (counts.running) parts.push(`${counts.running} running`);
    if (counts.failed) parts.push(`${counts.failed} failed`);
    barText.textContent = parts.join(' · ');
    replace(facts, h('dt', {}, 'Created'), h('dd', {}, fmtTime(d.created)),
      h('dt', {}, 'Updated'), h('dd', {}, fmtTime(d.updated)));
    drawPoints();
    drawActions();
    if (d.status === 'failed' || d.status === 'dismissed') {
      replace(problem, h('div', {class: 'problem', role: 'alert'}, h('p', {}, h('strong', {}, `The study ${d.status}: `), d.message || '')));
    }
    if (d.status === 'successful' && !shownResults) {
      shownResults = true;
      showResults().catch((e) => replace(results, e.doc ? problemBlock(e.doc) : String(e)));
    }
  }

  function drawPoints() {
    replace(pointsBody, pointsOf(doc).map(({point, jobs}) => {
      const progress = Math.round(jobs.reduce((a, j) => a + j.progress, 0) / jobs.length);
      const status = pointStatus(jobs);
      const value = valueOf.get(jobs[0].id);
      return h('tr', {'data-point': point, 'data-status': status},
        h('td', {class: 'num'}, String(point)),
        h('td', {class: 'num point-value'}, value === undefined ? '–' : fmtNum(value, 6)),
        h('td', {}, statusBadge(status)),
        h('td', {}, h('div', {class: 'progress-cell'},
          h('progress', {max: 100, value: progress, 'aria-label': `point ${point}: ${progress} %`}),
          h('span', {class: 'progress-text'}, `${progress} %`))),
        h('td', {}, jobs.map((j, i) => [i ? ' ' : null,
          h('a', {href: j.href, 'data-job': j.id, 'data-status': j.status, title: `${j.title}: ${j.status}, ${j.progress} %`},
            `seed ${j.seed}`)])));
    }));
  }

  let actionsFor = null;
  function drawActions() {
    const ended = TERMINAL.has(doc.status);
    if (actionsFor === ended) return;
    actionsFor = ended;
    if (ended) {
      replace(actions, h('a', {href: '/'}, 'New job or study'));
      return;
    }
    replace(actions, h('button', {type: 'button', id: 'study-cancel', onclick: async (ev) => {
      ev.target.disabled = true;
      try {
        update(await (await api(base, {method: 'DELETE'})).json());
      } catch (e) {
        ev.target.disabled = false;
        if (e.status !== 401) replace(problem, e.doc ? problemBlock(e.doc) : String(e));
      }
    }}, 'Cancel the study'));
  }

  async function showResults() {
    const [table, index] = await Promise.all([getJson(`${base}/results/study.json`), getJson(`${base}/results`)]);
    const files = new Set(index.links.map((l) => l.title));
    const fields = new Set(table.columns.filter((c) => c.startsWith('/')));
    for (const row of table.rows) {
      const first = table.columns.find((c) => fields.has(c));
      for (const j of row.jobs || []) valueOf.set(j, row[first]);
    }
    drawPoints();
    const tableEl = h('table', {class: 'jobs study-table', id: 'study-table'},
      h('caption', {class: 'visually-hidden'}, 'The study\'s table: one row a point'),
      h('thead', {}, h('tr', {}, table.columns.map((c) => h('th', {scope: 'col'}, h('code', {}, c))))),
      h('tbody', {}, table.rows.map((row) => h('tr', {}, table.columns.map((c) => cell(c, row[c], fields.has(c)))))));
    const img = h('img', {id: 'study-figure', alt: 'Each measure against the varied field: the mean over the seeds, with error bars of one standard deviation', 'data-figure': 'study'});
    const downloads = h('ul', {});
    for (const [name, path] of [['study.csv', 'study.csv'], ['study.json', 'study.json'], ['fit.json', 'fit.json'],
      ['study.svg', 'figures/study.svg'], ['study.png', 'figures/study.png']]) {
      if (!files.has(path)) continue;
      downloads.append(h('li', {}, downloadLink(h('a', {}, name), `${base}/results/${path}`, `study-${id.slice(0, 8)}-${name}`)));
    }
    const fit = files.has('fit.json') ? await getJson(`${base}/results/fit.json`) : null;
    replace(results,
      fit ? fitBlock(fit) : null,
      h('h2', {}, 'Table'), h('div', {class: 'table-scroll'}, tableEl),
      h('h2', {}, 'Plot'), h('figure', {class: 'study-figure'}, img),
      h('section', {class: 'downloads', id: 'study-downloads'}, h('h2', {}, 'Downloads'), downloads));
    img.src = await blobUrl(`${base}/results/figures/study.svg`);
  }

  update(doc);
  if (!TERMINAL.has(doc.status)) {
    streamEvents(`${base}/events`, ({event, data}) => {
      if (!root.isConnected) return abort.abort();
      if ((event === 'status' || TERMINAL.has(event)) && data && data.studyID) update(data);
    }, {signal: abort.signal}).catch((e) => replace(problem, e.doc ? problemBlock(e.doc) : String(e)));
  }
}

/** A fit's outcome: the value found and what it achieved, or why none. */
function fitBlock(fit) {
  const span = Array.isArray(fit.span) ? `${fmtNum(fit.span[0], 4)} to ${fmtNum(fit.span[1], 4)}` : '–';
  return h('section', {id: 'study-fit'}, h('h2', {}, 'Fit'),
    h('dl', {class: 'facts'},
      h('dt', {}, 'Value'), h('dd', {id: 'fit-value', 'data-value': String(fit.value)},
        fit.value === null ? 'none: the target is outside what the range reaches' : fmtNum(fit.value, 6)),
      h('dt', {}, 'Achieved'), h('dd', {}, fit.achieved_mean === null ? '–' : `${fmtNum(fit.achieved_mean, 4)} ± ${fmtNum(fit.achieved_std, 2)}`),
      h('dt', {}, 'Reached'), h('dd', {class: fit.reached ? 'ok' : 'bad'}, fit.reached ? 'yes' : 'no'),
      h('dt', {}, 'Means seen'), h('dd', {}, span),
      h('dt', {}, 'Stopped by'), h('dd', {}, fit.stop || '–')));
}
