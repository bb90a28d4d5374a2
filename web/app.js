// The page's entry: one shell for `/`, `/jobs`, `/jobs/{id}` and `/studies/{id}` (the
// server answers it to a browser by content negotiation); this module reads the path and
// draws the view from the API's JSON. Views: the new-job form (or study: its "Run a study"
// mode) with the latest jobs (`/`), the jobs list (`/jobs`), one job (`/jobs/{id}`), one
// study (`/studies/{id}`).

import {onUnauthorized, setToken, token} from './api.js';
import {h, problemBlock, replace} from './dom.js';
import {renderForm} from './form.js';
import {renderJob} from './job.js';
import {renderJobs} from './jobs.js';
import {renderStudy} from './study.js';

const main = document.getElementById('main');

// An error the page did not expect is shown on it, not only in the console.
window.addEventListener('unhandledrejection', (ev) => showCrash(ev.reason));
window.addEventListener('error', (ev) => showCrash(ev.error || ev.message));

function showCrash(e) {
  const banner = document.getElementById('crash') || h('div', {id: 'crash', class: 'problem', role: 'alert'});
  replace(banner, h('strong', {}, 'The page failed: '), String((e && e.message) || e));
  document.body.prepend(banner);
}

let asking = false;

/** The 401 problem, and a form for the token; the view is drawn again once one is given. */
function askToken(problem) {
  if (asking) return;
  asking = true;
  const input = h('input', {id: 'token', type: 'password', autocomplete: 'current-password', required: true,
    'aria-describedby': 'token-help'});
  const form = h('form', {class: 'token-form', id: 'token-form'},
    h('h1', {}, 'A token is needed'),
    problemBlock(problem.doc),
    h('p', {id: 'token-help'}, 'This service has bearer tokens configured. Enter yours: every request the page makes will carry it (kept in this tab only).'),
    h('label', {for: 'token'}, 'Token'), ' ', input, ' ',
    h('button', {type: 'submit', id: 'token-submit'}, 'Use this token'));
  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    setToken(input.value.trim());
    asking = false;
    route();
  });
  replace(main, form);
  input.focus();
}

onUnauthorized((p) => askToken(p));

function showAuthState() {
  const el = document.getElementById('auth-state');
  if (!el) return;
  if (!token()) {
    replace(el);
    return;
  }
  replace(el, 'Token set · ', h('button', {type: 'button', class: 'link', id: 'forget-token',
    onclick: () => { setToken(null); location.reload(); }}, 'forget it'));
}

function route() {
  showAuthState();
  const path = location.pathname.replace(/\/+$/, '') || '/';
  const m = path.match(/^\/jobs\/([^/]+)$/);
  const s = path.match(/^\/studies\/([^/]+)$/);
  let view;
  if (path === '/') view = renderHome();
  else if (path === '/jobs') view = renderJobs(main, {title: 'Jobs'});
  else if (m) view = renderJob(main, decodeURIComponent(m[1]));
  else if (s) view = renderStudy(main, decodeURIComponent(s[1]));
  else view = Promise.resolve(replace(main, h('p', {}, 'No such page. '), h('a', {href: '/'}, 'Start a job')));
  view.catch((e) => {
    if (e && e.status === 401) return; // askToken has drawn its form
    replace(main, e && e.doc ? problemBlock(e.doc) : h('p', {class: 'problem'}, String(e)));
  });
}

async function renderHome() {
  const form = h('div', {id: 'home-form'});
  const list = h('div', {id: 'home-jobs'});
  replace(main, form, list);
  await renderForm(form);
  await renderJobs(list, {title: 'Latest jobs', limit: 10, compact: true});
}

route();
