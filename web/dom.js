// DOM and number helpers. Elements are built with textContent and attributes, never from
// HTML strings, so nothing the API returns is ever parsed as markup.

/** h('a', {href: '/'}, 'text', child...): an element with attributes and children. */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') el.className = v;
    else if (k === 'text') el.textContent = v;
    else if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k in el && typeof v !== 'string') el[k] = v;
    else el.setAttribute(k, v === true ? '' : String(v));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children.flat(Infinity)) {
    if (c === undefined || c === null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
}

/** Replaces the children of `el`. */
export function replace(el, ...children) {
  el.replaceChildren();
  append(el, children);
  return el;
}

/** An SVG element. */
export function svg(tag, attrs = {}, ...children) {
  const el = document.createElementNS('http://www.w3.org/2000/svg', tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v !== undefined && v !== null) el.setAttribute(k, String(v));
  }
  append(el, children);
  return el;
}

const intFormat = new Intl.NumberFormat('en-GB');

/** 1234567 -> "1,234,567". */
export function fmtInt(n) {
  return n === null || n === undefined ? '–' : intFormat.format(Math.round(n));
}

/** A number with `digits` significant digits, without exponent for ordinary sizes. */
export function fmtNum(x, digits = 3) {
  if (x === null || x === undefined || !Number.isFinite(x)) return '–';
  if (x === 0) return '0';
  const a = Math.abs(x);
  if (a >= 1e6 || a < 1e-3) return x.toExponential(digits - 1);
  return Number(x.toPrecision(digits)).toString();
}

/** A fraction as a percentage: 0.4213 -> "42.1 %". */
export function fmtPct(x) {
  return x === null || x === undefined ? '–' : `${(100 * x).toFixed(1)} %`;
}

/** Bytes in powers of ten, as the server's messages: 1.5 MB. */
export function fmtBytes(b) {
  const units = [[1e12, 'TB'], [1e9, 'GB'], [1e6, 'MB'], [1e3, 'kB']];
  for (const [s, u] of units) if (b >= s) return `${fmtNum(b / s, 2)} ${u}`;
  return `${b} B`;
}

/** Seconds as a person reads them: 0.4 s, 12 s, 3 min 20 s, 2 h 5 min. */
export function fmtSeconds(s) {
  if (s === null || s === undefined || !Number.isFinite(s)) return '–';
  if (s < 10) return `${s.toFixed(1)} s`;
  if (s < 60) return `${Math.round(s)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
  return `${Math.floor(s / 3600)} h ${Math.round((s % 3600) / 60)} min`;
}

/** An RFC 3339 time in the reader's locale, or a dash. */
export function fmtTime(t) {
  return t ? new Date(t).toLocaleString() : '–';
}

/** A problem document as a block: title, detail, and its field problems. */
export function problemBlock(p) {
  return h('div', {class: 'problem', role: 'alert'},
    h('p', {class: 'problem-title'}, h('strong', {}, `${p.status || ''} ${p.title || 'Error'}`)),
    p.detail ? h('p', {}, p.detail) : null,
    p.errors && p.errors.length
      ? h('ul', {}, p.errors.map((e) => h('li', {}, h('code', {}, e.pointer || '(job)'), ' ', e.detail)))
      : null,
    p.type ? h('p', {class: 'problem-type'}, h('code', {}, p.type)) : null);
}
