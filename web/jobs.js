// The jobs list: newest first, filtered by status, its progress updating live (polled every
// 1.5 s while the tab is visible).

import {getJson} from './api.js';
import {fmtInt, fmtTime, h, replace} from './dom.js';

const STATUSES = ['accepted', 'running', 'successful', 'failed', 'dismissed'];

export function statusBadge(status) {
  return h('span', {class: `status status-${status}`, 'data-status': status}, status);
}

export function progressCell(doc) {
  const label = `${doc.progress} %: ${fmtInt(doc.placed)} of ${doc.total_is_estimate ? 'about ' : ''}${fmtInt(doc.total)} spheres`;
  return h('div', {class: 'progress-cell'},
    h('progress', {max: 100, value: doc.progress, 'aria-label': label}),
    h('span', {class: 'progress-text'}, `${doc.progress} %`));
}

export async function renderJobs(root, {title, limit = 50, compact = false} = {}) {
  const params = new URLSearchParams(location.search);
  const chosen = new Set((params.get('status') || '').split(',').filter((s) => STATUSES.includes(s)));
  const filters = h('fieldset', {class: 'filters'}, h('legend', {}, 'Show'),
    STATUSES.map((s) => {
      const id = `filter-${s}`;
      const box = h('input', {type: 'checkbox', id, value: s, checked: chosen.has(s)});
      box.addEventListener('change', () => {
        if (box.checked) chosen.add(s); else chosen.delete(s);
        const q = chosen.size ? `?status=${[...chosen].join(',')}` : '';
        if (!compact) history.replaceState(null, '', `/jobs${q}`);
        refresh();
      });
      return h('span', {class: 'filter'}, box, h('label', {for: id}, s));
    }));
  const tbody = h('tbody');
  const table = h('table', {class: 'jobs', id: 'jobs-table'},
    h('caption', {class: 'visually-hidden'}, 'Jobs, newest first'),
    h('thead', {}, h('tr', {}, ['Job', 'Status', 'Progress', 'Spheres', 'Created', 'Seed'].map((t) => h('th', {scope: 'col'}, t)))),
    tbody);
  const empty = h('p', {class: 'hint', id: 'jobs-empty', hidden: true}, 'No jobs yet.');
  replace(root, h('section', {class: 'jobs-list'},
    h('h1', {class: compact ? 'h2' : ''}, title),
    compact ? h('p', {}, h('a', {href: '/jobs'}, 'All jobs')) : null,
    filters, table, empty));

  async function refresh() {
    const q = new URLSearchParams({limit: String(limit)});
    if (chosen.size) q.set('status', [...chosen].join(','));
    const list = await getJson(`/jobs?${q}`);
    empty.hidden = list.jobs.length > 0;
    replace(tbody, list.jobs.map((j) => h('tr', {'data-job': j.jobID},
      h('td', {}, h('a', {href: `/jobs/${j.jobID}`}, j.jobID.slice(0, 8)), ' ', h('span', {class: 'hint'}, j.jobID.slice(8, 13))),
      h('td', {}, statusBadge(j.status)),
      h('td', {}, progressCell(j)),
      h('td', {class: 'num'}, fmtInt(j.placed)),
      h('td', {}, fmtTime(j.created)),
      h('td', {class: 'num'}, String(j.seed)))));
    return list;
  }
  await refresh();
  const tick = async () => {
    if (!root.isConnected) return;
    if (document.visibilityState === 'visible') {
      try { await refresh(); } catch { /* shown again on the next tick */ }
    }
    setTimeout(tick, 1500);
  };
  setTimeout(tick, 1500);
}
