// The page's only door to the service: the same JSON API that scripts use. Every call
// carries the bearer token when one is set (kept in sessionStorage: asked once per tab, gone
// when the tab closes), the event stream included: it is read with a streaming `fetch`
// rather than `EventSource`, which cannot send an Authorization header.

const TOKEN_KEY = 'powderbed.token';

export function token() {
  try { return sessionStorage.getItem(TOKEN_KEY); } catch { return null; }
}

export function setToken(t) {
  try {
    if (t) sessionStorage.setItem(TOKEN_KEY, t); else sessionStorage.removeItem(TOKEN_KEY);
  } catch { /* storage disabled: the token lives until the page is left */ }
  memoryToken = t || null;
}

let memoryToken = null;

function authHeaders(h = {}) {
  const t = token() || memoryToken;
  if (t) h.Authorization = `Bearer ${t}`;
  return h;
}

/** An RFC 9457 problem answered by the service (or a network failure made into one). */
export class Problem extends Error {
  constructor(doc) {
    super(`${doc.status} ${doc.title}: ${doc.detail || ''}`);
    this.doc = doc;
    this.status = doc.status;
  }
}

const unauthorizedListeners = [];
/** Calls `f(problem)` whenever the service answers 401. */
export function onUnauthorized(f) { unauthorizedListeners.push(f); }

async function problemOf(r) {
  let doc;
  try {
    doc = await r.json();
  } catch {
    doc = {};
  }
  if (typeof doc !== 'object' || doc === null || !doc.title) {
    doc = {status: r.status, title: r.statusText || 'Error', detail: `${r.status} from ${r.url}`};
  }
  doc.status = doc.status || r.status;
  const p = new Problem(doc);
  if (r.status === 401) for (const f of unauthorizedListeners) f(p);
  return p;
}

/** fetch with the token and JSON; throws a Problem on any status >= 400. */
export async function api(path, {method = 'GET', body, headers = {}, signal, accept = 'application/json'} = {}) {
  const h = authHeaders({Accept: accept, ...headers});
  let payload;
  if (body !== undefined) {
    h['Content-Type'] = 'application/json';
    payload = typeof body === 'string' ? body : JSON.stringify(body);
  }
  let r;
  try {
    r = await fetch(path, {method, headers: h, body: payload, signal, cache: 'no-store'});
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new Problem({status: 0, title: 'The service cannot be reached', detail: String(e.message || e)});
  }
  if (!r.ok) throw await problemOf(r);
  return r;
}

/** The JSON body of `path`. */
export async function getJson(path, opts) {
  return (await api(path, opts)).json();
}

/** The bytes of `path` (for the 3D viewer's packing). */
export async function getBytes(path, opts) {
  return (await api(path, {accept: 'application/octet-stream', ...opts})).arrayBuffer();
}

/** A URL an <img> or a link can use: the path itself without a token; with one, the body
 * fetched with the token into an object URL (an <img> cannot send headers). */
export async function blobUrl(path) {
  if (!token() && !memoryToken) return path;
  const r = await api(path, {accept: '*/*'});
  return URL.createObjectURL(await r.blob());
}

/** Makes `a` download `path` as `filename`, with the token when one is set. */
export function downloadLink(a, path, filename) {
  a.href = path;
  if (filename) a.download = filename;
  a.addEventListener('click', async (ev) => {
    if (!token() && !memoryToken) return; // the browser downloads it (and streams it to disk)
    ev.preventDefault();
    const url = await blobUrl(path);
    const tmp = document.createElement('a');
    tmp.href = url;
    tmp.download = filename || path.split('/').pop();
    document.body.append(tmp);
    tmp.click();
    tmp.remove();
    setTimeout(() => URL.revokeObjectURL(url), 60_000);
  });
  return a;
}

/** The statuses after which a job or a study changes no more. */
export const TERMINAL = new Set(['successful', 'failed', 'dismissed']);

/**
 * Reads the Server-Sent Events of `path`, calling `onEvent({event, data, id})` for each
 * (data parsed as JSON), until a terminal event (successful, failed, dismissed), a 4xx, or
 * `signal` aborts. Reconnects after a dropped connection with `Last-Event-ID`, waiting the
 * stream's `retry:` (2 s by default), as EventSource would.
 */
export async function streamEvents(path, onEvent, {signal} = {}) {
  let lastId = null;
  let retry = 2000;
  while (!signal || !signal.aborted) {
    let ended = false;
    try {
      const headers = authHeaders({Accept: 'text/event-stream'});
      if (lastId !== null) headers['Last-Event-ID'] = lastId;
      const r = await fetch(path, {headers, signal, cache: 'no-store'});
      if (!r.ok) throw await problemOf(r);
      const reader = r.body.pipeThrough(new TextDecoderStream()).getReader();
      let buf = '';
      let ev = {event: 'message', data: [], id: null};
      for (;;) {
        const {value, done} = await reader.read();
        if (done) break;
        buf += value;
        let nl;
        while ((nl = buf.indexOf('\n')) >= 0) {
          const line = buf.slice(0, nl).replace(/\r$/, '');
          buf = buf.slice(nl + 1);
          if (line === '') {
            if (ev.data.length) {
              if (ev.id !== null) lastId = ev.id;
              let data;
              try { data = JSON.parse(ev.data.join('\n')); } catch { data = ev.data.join('\n'); }
              onEvent({event: ev.event, data, id: ev.id});
              if (TERMINAL.has(ev.event)) ended = true;
            }
            ev = {event: 'message', data: [], id: null};
            continue;
          }
          if (line.startsWith(':')) continue;
          const colon = line.indexOf(':');
          const field = colon < 0 ? line : line.slice(0, colon);
          const val = colon < 0 ? '' : line.slice(colon + 1).replace(/^ /, '');
          if (field === 'event') ev.event = val;
          else if (field === 'data') ev.data.push(val);
          else if (field === 'id') ev.id = val;
          else if (field === 'retry' && /^\d+$/.test(val)) retry = Number(val);
        }
      }
    } catch (e) {
      if (e.name === 'AbortError' || (signal && signal.aborted)) return;
      if (e instanceof Problem && e.status >= 400 && e.status < 500) throw e;
    }
    if (ended) return;
    await new Promise((res) => setTimeout(res, retry));
  }
}
