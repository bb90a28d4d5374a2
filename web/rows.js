// The rows of a size distribution given as a table (a `table`'s bins, a `cumulative`
// curve's points, a `mixture`'s components): one input per cell, rows added and removed, and rows pasted from a
// spreadsheet, into a cell or into a box that replaces them all.

import {errIdOf, errorLine, idOf} from './fields.js';
import {h, replace} from './dom.js';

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

/**
 * The editor of `rows` (an array of rows of cell texts, edited in place) for the field
 * `/psd/{key}`: `columns` [{name, label, min, max}], `caption` and `example` (rows of
 * numbers, the paste box's placeholder) from the schema. `changed()` is called after each
 * change that is not typing in a cell (the form listens to those itself). Returns the nodes.
 */
export function rowsEditor({key, caption, columns, example, rows, changed}) {
  const tbody = h('tbody');
  const table = h('table', {class: 'rows', id: `rows-${key}`, 'data-pointer': `/psd/${key}`},
    h('caption', {}, caption),
    h('thead', {}, h('tr', {}, h('th', {scope: 'col'}, '#'), columns.map((c) => h('th', {scope: 'col'}, c.label)),
      h('th', {scope: 'col'}, h('span', {class: 'visually-hidden'}, 'Remove')))),
    tbody);
  const replaceFrom = (i, pasted) => {
    rows.splice(i, rows.length - i, ...pasted.map((r) => r.map(String)));
    redraw();
    changed();
  };
  const cell = (row, i, c, j) => {
    const pointer = `/psd/${key}/${i}/${c.name}`;
    // A JSON column (a mixture component's distribution) is text; every other a number.
    const kind = c.json ? {type: 'text', spellcheck: 'false', class: 'json'} : {type: 'number', step: 'any', inputmode: 'decimal'};
    const input = h('input', {id: idOf(pointer), ...kind, value: row[j],
      min: c.min, max: c.max, title: c.description,
      'data-pointer': pointer, 'aria-label': `${c.label}, row ${i + 1}`, 'aria-describedby': errIdOf(pointer)});
    input.addEventListener('input', () => { row[j] = input.value; });
    input.addEventListener('paste', (ev) => {
      const text = ev.clipboardData && ev.clipboardData.getData('text');
      if (!text || !/[\t\n;]/.test(text)) return;
      const pasted = parseRows(text, columns.length);
      if (!pasted.length) return;
      ev.preventDefault();
      replaceFrom(i, pasted);
    });
    return h('td', {}, input, errorLine(pointer, {live: false}));
  };
  function redraw() {
    replace(tbody, rows.map((row, i) => h('tr', {},
      h('th', {scope: 'row'}, String(i + 1)),
      columns.map((c, j) => cell(row, i, c, j)),
      h('td', {}, h('button', {type: 'button', class: 'small', 'aria-label': `Remove row ${i + 1}`,
        onclick: () => { rows.splice(i, 1); redraw(); changed(); }}, '×')))));
  }
  redraw();
  const paste = h('textarea', {id: `paste-${key}`, rows: 4, cols: 30, placeholder: example.map((r) => r.join('\t')).join('\n')});
  return [table, errorLine(`/psd/${key}`),
    h('div', {class: 'row-actions'},
      h('button', {type: 'button', onclick: () => { rows.push(columns.map(() => '')); redraw(); changed(); }}, 'Add a row')),
    h('details', {class: 'paste'},
      h('summary', {}, 'Paste rows from a spreadsheet'),
      h('label', {for: paste.id}, `Columns: ${columns.map((c) => c.label).join(', ')} (tab, semicolon or comma separated)`),
      paste,
      h('button', {type: 'button', id: `paste-${key}-use`, onclick: () => {
        const pasted = parseRows(paste.value, columns.length);
        if (pasted.length) replaceFrom(0, pasted);
      }}, 'Replace the rows'))];
}
