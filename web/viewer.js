// The bed in 3D: one instanced mesh of spheres (three.js, WebGL2), orbit controls, colour by
// diameter, rest kind or height with a legend, a clipping plane at y to look inside (the
// paper's sections), the box outline. The packing comes as the service's float32 records
// (GET /jobs/{id}/results/packing?f=f32&max=N, format in src/export/f32.rs).
//
// Rendering is on demand (on a change of view or of settings), so an idle page costs no GPU
// time. The sphere mesh's detail falls with the count, so that a million spheres stay near
// twenty million triangles.

import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';
// The figures' own colour maps (viridis, and the rest kinds' Okabe-Ito colours), which the
// server writes from src/figures/style.rs: the view and the figures colour alike.
import {REST_COLORS, VIRIDIS} from './palette.js';

const LUT_SIZE = 256;

/** Viridis at `t` in [0, 1], linear between the stops (as the figures interpolate). */
function viridis(t) {
  const x = Math.min(Math.max(t, 0), 1) * (VIRIDIS.length - 1);
  const k = Math.min(Math.floor(x), VIRIDIS.length - 2);
  const f = x - k;
  return VIRIDIS[k].map((c, i) => c + f * (VIRIDIS[k + 1][i] - c));
}

/** A lookup table of linear-light colours (three works in linear light) for `srgb(t)`. */
function lut(srgb, n) {
  const out = new Float32Array(3 * n);
  const c = new THREE.Color();
  for (let k = 0; k < n; k++) {
    const [r, g, b] = srgb(n === 1 ? 0 : k / (n - 1));
    c.setRGB(r / 255, g / 255, b / 255, THREE.SRGBColorSpace);
    out.set([c.r, c.g, c.b], 3 * k);
  }
  return out;
}

/** Reads a packing.f32: its header and views of its records. */
export function parsePacking(buf) {
  const head = new Uint8Array(buf, 0, 8);
  if (String.fromCharCode(...head.subarray(0, 4)) !== 'PBF1') throw new Error('not a powderbed f32 packing');
  const len = new DataView(buf).getUint32(4, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 8, len)));
  const off = 8 + len;
  const n = header.spheres;
  return {header, n, f32: new Float32Array(buf, off, 5 * n), u8: new Uint8Array(buf, off, 20 * n)};
}

export class BedViewer {
  constructor(container, legend) {
    this.container = container;
    this.legend = legend;
    this.renderer = new THREE.WebGLRenderer({antialias: true});
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.localClippingEnabled = true;
    const canvas = this.renderer.domElement;
    canvas.tabIndex = 0;
    canvas.setAttribute('role', 'img');
    canvas.setAttribute('aria-label', 'The bed in 3D');
    container.append(canvas);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf3f4f6);
    this.camera = new THREE.PerspectiveCamera(35, 1, 0.1, 1e7);
    this.camera.up.set(0, 0, 1);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x556070, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(0.4, 0.2, 1);
    this.camera.add(sun);
    this.scene.add(this.camera);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.listenToKeyEvents(canvas);
    this.controls.addEventListener('change', () => this.render());
    this.plane = new THREE.Plane(new THREE.Vector3(0, 1, 0), 0);
    this.frames = 0;
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 100);
    const hgt = Math.max(Math.round(w * 0.62), 240);
    this.renderer.setSize(w, hgt);
    this.camera.aspect = w / hgt;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  /** Shows the packing in `buf`; returns its counts. */
  load(buf) {
    const {header, n, f32, u8} = parsePacking(buf);
    this.header = header;
    this.data = {n, f32, u8};
    if (this.mesh) {
      this.scene.remove(this.mesh, this.outline);
      this.mesh.geometry.dispose();
      this.mesh.material.dispose();
      this.mesh.dispose();
    }
    const detail = n <= 20_000 ? 3 : n <= 250_000 ? 1 : 0;
    const geometry = new THREE.IcosahedronGeometry(1, detail);
    const material = new THREE.MeshLambertMaterial({color: 0xffffff});
    const mesh = new THREE.InstancedMesh(geometry, material, Math.max(n, 1));
    mesh.count = n;
    const m = mesh.instanceMatrix.array;
    for (let i = 0; i < n; i++) {
      const r = f32[5 * i + 3];
      const o = 16 * i;
      m[o] = r; m[o + 5] = r; m[o + 10] = r;
      m[o + 12] = f32[5 * i]; m[o + 13] = f32[5 * i + 1]; m[o + 14] = f32[5 * i + 2];
    }
    mesh.instanceMatrix.needsUpdate = true;
    mesh.instanceColor = new THREE.InstancedBufferAttribute(new Float32Array(3 * Math.max(n, 1)), 3);
    // Every sphere is inside the box: no per-frame bounds over a million instances.
    mesh.frustumCulled = false;
    this.mesh = mesh;
    const [lx, ly, top] = header.box_um;
    const box = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(lx, ly, top)),
      new THREE.LineBasicMaterial({color: 0x333333}));
    box.position.set(lx / 2, ly / 2, top / 2);
    this.outline = box;
    this.scene.add(mesh, box);
    const span = Math.max(lx, ly, top);
    this.controls.target.set(lx / 2, ly / 2, top / 3);
    const az = THREE.MathUtils.degToRad(-60), el = THREE.MathUtils.degToRad(28), d = 1.9 * span;
    this.camera.position.set(lx / 2 + d * Math.cos(el) * Math.cos(az), ly / 2 + d * Math.cos(el) * Math.sin(az), top / 3 + d * Math.sin(el));
    this.camera.near = span / 1000;
    this.camera.far = span * 20;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.setColor(this.mode || 'diameter');
    return {spheres: n, bed_spheres: header.bed_spheres, stride: header.stride, detail};
  }

  /** Colours every sphere by `mode`: diameter, rest or height; draws the legend. */
  setColor(mode) {
    this.mode = mode;
    if (!this.mesh) return;
    const {n, f32, u8} = this.data;
    const c = this.mesh.instanceColor.array;
    const legend = [];
    if (mode === 'rest') {
      const table = lut((t) => REST_COLORS[Math.round(t * 4)], 5);
      const counts = [0, 0, 0, 0, 0];
      for (let i = 0; i < n; i++) {
        const k = Math.min(u8[20 * i + 16], 4);
        counts[k]++;
        c[3 * i] = table[3 * k]; c[3 * i + 1] = table[3 * k + 1]; c[3 * i + 2] = table[3 * k + 2];
      }
      this.header.rest_kinds.forEach((name, k) => {
        if (counts[k]) legend.push(swatch(`rgb(${REST_COLORS[k].join(',')})`, `${name} (${counts[k].toLocaleString('en-GB')})`));
      });
    } else {
      const field = mode === 'height' ? 2 : 3;
      let lo = Infinity, hi = -Infinity;
      for (let i = 0; i < n; i++) {
        const v = f32[5 * i + field];
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
      const scale = field === 3 ? 2 : 1; // radius -> diameter
      const table = lut(viridis, LUT_SIZE);
      const span = hi - lo || 1;
      for (let i = 0; i < n; i++) {
        const k = Math.round(((f32[5 * i + field] - lo) / span) * (LUT_SIZE - 1));
        c[3 * i] = table[3 * k]; c[3 * i + 1] = table[3 * k + 1]; c[3 * i + 2] = table[3 * k + 2];
      }
      const grad = `linear-gradient(to right, ${VIRIDIS.map((v) => `rgb(${v.join(',')})`).join(', ')})`;
      const what = field === 3 ? 'diameter' : 'height of the centre';
      legend.push(el('span', {}, `${fmt(lo * scale)} µm`), el('span', {class: 'ramp', style: `background: ${grad}`}),
        el('span', {}, `${fmt(hi * scale)} µm`), el('span', {class: 'hint'}, ` ${what}`));
    }
    this.mesh.instanceColor.needsUpdate = true;
    this.legend.replaceChildren(...legend);
    this.render();
  }

  /** Cuts the bed at y = `frac` of its width (the paper's sections), keeping the part
   * beyond the plane, so the cut face looks at the opening camera. */
  setClip(on, frac) {
    if (!this.mesh) return;
    this.plane.constant = -frac * this.header.box_um[1];
    this.mesh.material.clippingPlanes = on ? [this.plane] : [];
    // Cut spheres show their inside (as filled discs would) rather than a hollow shell.
    this.mesh.material.side = on ? THREE.DoubleSide : THREE.FrontSide;
    this.mesh.material.needsUpdate = true;
    this.render();
  }

  render() {
    if (!this.mesh) return;
    this.renderer.render(this.scene, this.camera);
    this.frames++;
  }

  /** Frames per second over `frames` frames of a turning view (for measurements): each frame
   * rendered and finished (gl.finish) before the next. */
  async fps(frames = 20) {
    const gl = this.renderer.getContext();
    const t = this.controls.target;
    const axis = new THREE.Vector3(0, 0, 1);
    const start = performance.now();
    for (let k = 0; k < frames; k++) {
      const p = this.camera.position.clone().sub(t).applyAxisAngle(axis, 0.02);
      this.camera.position.copy(t).add(p);
      this.camera.lookAt(t);
      this.render();
      gl.finish();
      await new Promise((r) => requestAnimationFrame(r));
    }
    return (1000 * frames) / (performance.now() - start);
  }
}

function fmt(x) {
  return Number(x.toPrecision(3)).toString();
}

function el(tag, attrs, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
}

function swatch(color, label) {
  const s = el('span', {class: 'item'});
  s.append(el('span', {class: 'swatch', style: `background: ${color}`}), document.createTextNode(label));
  return s;
}
