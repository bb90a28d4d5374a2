// The job's figures (seven; a spread job's also `layers`): each PNG shown with its SVG and PNG downloads. With a token, an
// <img> cannot send it, so each PNG is fetched into an object URL (api.js `blobUrl`), which
// holds the image's bytes until revoked: it is revoked once the image has loaded (the
// element keeps what it decoded), and any still loading when the figures are drawn again or
// the page is left.

import {blobUrl, downloadLink, getJson} from './api.js';
import {h} from './dom.js';

/** Object URLs not yet revoked, by the <img> they are for. */
const pending = new Map();

function release(img) {
  const url = pending.get(img);
  if (url === undefined) return;
  pending.delete(img);
  URL.revokeObjectURL(url);
}

function releaseAll() {
  for (const img of [...pending.keys()]) release(img);
}

addEventListener('pagehide', releaseAll);

/** Shows `url` (an object URL or a path) in `img`, revoking the URL it replaces. */
function show(img, url) {
  release(img);
  if (url.startsWith('blob:')) {
    pending.set(img, url);
    const done = () => release(img);
    img.addEventListener('load', done, {once: true});
    img.addEventListener('error', done, {once: true});
  }
  img.src = url;
}

/** Appends the figures of job `id` to `section`. */
export async function showFigures(section, id) {
  releaseAll();
  const list = await getJson(`/jobs/${id}/results/figures`);
  const grid = h('div', {class: 'figure-grid'});
  section.append(grid);
  for (const f of list.figures) {
    const png = f.links.find((l) => l.type === 'image/png');
    const svgLink = f.links.find((l) => l.type === 'image/svg+xml');
    const img = h('img', {alt: f.title, width: 800, height: 500, decoding: 'async', 'data-figure': f.name});
    grid.append(h('figure', {}, img, h('figcaption', {}, f.title, ' · ',
      downloadLink(h('a', {}, 'SVG'), svgLink.href, `${id}-${f.name}.svg`), ' · ',
      downloadLink(h('a', {}, 'PNG'), png.href, `${id}-${f.name}.png`))));
    blobUrl(png.href).then((u) => show(img, u)).catch(() => { img.alt = `${f.title} (could not be drawn)`; });
  }
}
