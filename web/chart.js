// Small SVG line charts for the form's preview of the size distribution. The numbers are
// the server's (POST /processes/deposition/preview): this module only draws them.

import {fmtNum, h, svg} from './dom.js';

/** 1, 2 or 5 times a power of ten, about span / target. */
function niceStep(span, target) {
  const raw = span / Math.max(target, 1);
  const p = 10 ** Math.floor(Math.log10(raw));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

function ticks(lo, hi, target) {
  if (!(hi > lo)) return [lo];
  const step = niceStep(hi - lo, target);
  const out = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) out.push(Number(t.toPrecision(12)));
  return out;
}

/**
 * A line chart: `series` [{name, xs, ys, cls}], axes from the data (y from 0). Returns a
 * <figure> with the SVG (role img, labelled by its caption) and a legend.
 */
export function lineChart({title, xLabel, yLabel, series, yMax}) {
  const W = 420, H = 240, L = 52, R = 12, T = 12, B = 40;
  const xs = series.flatMap((s) => s.xs);
  const ys = series.flatMap((s) => s.ys).filter(Number.isFinite);
  const x0 = Math.min(...xs), x1 = Math.max(...xs);
  const y1 = yMax ?? Math.max(1e-12, ...ys) * 1.1;
  const sx = (x) => L + ((x - x0) / (x1 - x0 || 1)) * (W - L - R);
  const sy = (y) => H - B - (y / y1) * (H - T - B);
  const id = `chart-${Math.random().toString(36).slice(2, 8)}`;
  const g = svg('svg', {viewBox: `0 0 ${W} ${H}`, role: 'img', 'aria-labelledby': id, class: 'chart'});
  for (const t of ticks(x0, x1, 6)) {
    g.append(svg('line', {x1: sx(t), x2: sx(t), y1: T, y2: H - B, class: 'grid'}));
    g.append(svg('text', {x: sx(t), y: H - B + 14, 'text-anchor': 'middle', class: 'tick'}, fmtNum(t, 3)));
  }
  for (const t of ticks(0, y1, 4)) {
    g.append(svg('line', {x1: L, x2: W - R, y1: sy(t), y2: sy(t), class: 'grid'}));
    g.append(svg('text', {x: L - 6, y: sy(t) + 4, 'text-anchor': 'end', class: 'tick'}, fmtNum(t, 3)));
  }
  g.append(svg('line', {x1: L, x2: W - R, y1: H - B, y2: H - B, class: 'axis'}));
  g.append(svg('line', {x1: L, x2: L, y1: T, y2: H - B, class: 'axis'}));
  g.append(svg('text', {x: (L + W - R) / 2, y: H - 6, 'text-anchor': 'middle', class: 'label'}, xLabel));
  g.append(svg('text', {x: 12, y: (T + H - B) / 2, 'text-anchor': 'middle', class: 'label',
    transform: `rotate(-90 12 ${(T + H - B) / 2})`}, yLabel));
  for (const s of series) {
    const d = s.xs.map((x, k) => `${k ? 'L' : 'M'}${sx(x).toFixed(1)},${sy(Math.min(s.ys[k], y1)).toFixed(1)}`).join('');
    g.append(svg('path', {d, class: `line ${s.cls}`}));
  }
  const legend = h('ul', {class: 'legend'}, series.map((s) => h('li', {}, h('span', {class: `swatch ${s.cls}`}), s.name)));
  return h('figure', {class: 'chart-figure'}, g, h('figcaption', {id}, title), legend);
}

/** The preview's two charts: density per micrometre, and cumulative percent. */
export function psdCharts(c) {
  const mids = [];
  const dens = (pct) => {
    const out = [];
    for (let k = 0; k + 1 < c.d_um.length; k++) {
      out.push((pct[k + 1] - pct[k]) / (c.d_um[k + 1] - c.d_um[k]));
    }
    return out;
  };
  for (let k = 0; k + 1 < c.d_um.length; k++) mids.push((c.d_um[k] + c.d_um[k + 1]) / 2);
  return h('div', {class: 'charts'},
    lineChart({
      title: 'Size distribution: share per micrometre',
      xLabel: 'diameter (µm)', yLabel: '% per µm',
      series: [
        {name: 'by number', xs: mids, ys: dens(c.number_pct), cls: 's-number'},
        {name: 'by volume (mass)', xs: mids, ys: dens(c.volume_pct), cls: 's-volume'},
      ],
    }),
    lineChart({
      title: 'Cumulative: percent finer than',
      xLabel: 'diameter (µm)', yLabel: '% finer', yMax: 100,
      series: [
        {name: 'by number', xs: c.d_um, ys: c.number_pct, cls: 's-number'},
        {name: 'by volume (mass)', xs: c.d_um, ys: c.volume_pct, cls: 's-volume'},
      ],
    }));
}
