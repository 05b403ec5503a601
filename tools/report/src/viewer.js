// The 3-D replay of detumble's report.html. It draws the poses recorded by the simulation
// (crates/detumble/src/sim/replay.rs) exactly as they are: world poses of the base, arm links,
// palms and the target, the recorded hinge angles and drive positions, the recorded tip forces.
// Nothing is simulated here. Frames are f32 little-endian in base64 (layout in the meta JSON).
// World frame: z up, metres, radians inside (degrees only on screen).

import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { makeFigures } from './figures.js';

const COLORS = {
  background: 0x0b1020,
  base: 0x8a94a6,
  link: 0x5b8def,
  joint: 0x3a5fb0,
  palm: 0xb0b8c8,
  wheel: 0x7a8599,
  finger: 0xd0d6e0,
  tip: 0xf2f4f8,
  tipContact: 0x3ddc84,
  target: 0xe6b422, // hue 45 deg: the browser test counts these pixels
  panel: 0x2a4d9b,
  face: 0x22d3ee,
  marker: 0xff00ff, // the marked corner (+x, +y, +z) of the target box
  force: 0xff5522,
};

const meta = JSON.parse(document.getElementById('detumble-meta').textContent);

function decodeFrames(id) {
  const s = document.getElementById(id).textContent.trim();
  const bin = atob(s);
  const u8 = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
  // the data are little-endian; DataView keeps that right on any host
  const n = u8.length >> 2;
  const out = new Float32Array(n);
  const dv = new DataView(u8.buffer);
  for (let i = 0; i < n; i++) out[i] = dv.getFloat32(4 * i, true);
  return out;
}

const runs = meta.runs.map((r) => ({ ...r, data: decodeFrames(r.data_id) }));

// ---- renderer, camera, lights
const canvas = document.getElementById('view3d');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
const scene = new THREE.Scene();
scene.background = new THREE.Color(COLORS.background);
const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 1000);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x30343f, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(6, -9, 12);
scene.add(sun);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;
controls.addEventListener('change', () => requestRender());

const mat = (color, extra = {}) => new THREE.MeshStandardMaterial({ color, roughness: 0.65, metalness: 0.1, ...extra });

// a cylinder of radius r from a to b (vectors in the parent frame)
function strut(a, b, r, material) {
  const d = new THREE.Vector3().subVectors(b, a);
  const len = d.length();
  const m = new THREE.Mesh(new THREE.CylinderGeometry(r, r, len, 16), material);
  m.position.copy(a).addScaledVector(d, 0.5);
  m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d.clone().normalize());
  return m;
}

// ---- one run's scene graph
let world = null; // { root, bodies: [Group], hands: [...], target, tips: [...], arrows: [...] }

function buildWorld(run) {
  if (world) scene.remove(world.root);
  const sc = run.scene;
  const root = new THREE.Group();
  const bodies = sc.bodies.map((b) => {
    const g = new THREE.Group();
    g.matrixAutoUpdate = true;
    if (b.kind === 'base') {
      const s = sc.base_size;
      g.add(new THREE.Mesh(new THREE.BoxGeometry(s[0], s[1], s[2]), mat(COLORS.base)));
      for (const seg of b.segments) {
        g.add(strut(new THREE.Vector3(), new THREE.Vector3(...seg), 0.05, mat(COLORS.base)));
      }
    } else if (b.kind === 'link') {
      for (const seg of b.segments) g.add(strut(new THREE.Vector3(), new THREE.Vector3(...seg), 0.06, mat(COLORS.link)));
      g.add(new THREE.Mesh(new THREE.SphereGeometry(0.095, 20, 12), mat(COLORS.joint)));
    }
    root.add(g);
    return g;
  });
  const tips = [];
  const hands = sc.hands.map((h) => {
    const palm = bodies[h.palm];
    palm.add(new THREE.Mesh(new THREE.SphereGeometry(0.08, 20, 12), mat(COLORS.joint)));
    const disc = new THREE.Mesh(new THREE.CylinderGeometry(0.12, 0.12, 0.04, 24), mat(COLORS.palm));
    disc.rotation.z = Math.PI / 2; // axis along the hand axis X_h
    palm.add(disc);
    // the drive wheel slides along X_h at x_c
    const wheel = new THREE.Mesh(new THREE.TorusGeometry(h.r0, 0.012, 8, 40), mat(COLORS.wheel));
    wheel.rotation.y = Math.PI / 2;
    palm.add(wheel);
    palm.add(strut(new THREE.Vector3(), new THREE.Vector3(h.finger_length * 0.9, 0, 0), 0.012, mat(COLORS.wheel)));
    const hinges = h.fingers.map((f) => {
      const mount = new THREE.Group();
      mount.position.set(...f.position);
      mount.quaternion.set(...f.quaternion);
      const hinge = new THREE.Group();
      mount.add(hinge);
      const tipPos = new THREE.Vector3(...f.tip);
      hinge.add(strut(new THREE.Vector3(), tipPos, 0.016, mat(COLORS.finger)));
      const tip = new THREE.Mesh(new THREE.SphereGeometry(h.tip_radius, 20, 12), mat(COLORS.tip));
      tip.position.copy(tipPos);
      hinge.add(tip);
      tips.push(tip);
      palm.add(mount);
      return { hinge, axis: new THREE.Vector3(...f.axis).normalize() };
    });
    return { wheel, hinges };
  });
  // target: box, panels, body axes, contact faces (outlined), marked corner
  const t = sc.target;
  const target = new THREE.Group();
  const [hx, hy, hz] = t.half;
  target.add(new THREE.Mesh(new THREE.BoxGeometry(2 * hx, 2 * hy, 2 * hz), mat(COLORS.target)));
  for (const [c, hh] of t.panels) {
    const p = new THREE.Mesh(new THREE.BoxGeometry(2 * hh[0], 2 * hh[1], 2 * hh[2]), mat(COLORS.panel));
    p.position.set(...c);
    target.add(p);
  }
  const hmax = Math.max(hx, hy, hz);
  // body axes x, y, z as red, green, blue rods from the centre, 2.2 half extents long
  [[1, 0, 0, 0xff3030], [0, 1, 0, 0x30d030], [0, 0, 1, 0x3070ff]].forEach(([x, y, z, color]) => {
    const end = new THREE.Vector3(x, y, z).multiplyScalar(2.2 * hmax);
    target.add(strut(new THREE.Vector3(), end, 0.012 * hmax + 0.004, new THREE.MeshBasicMaterial({ color })));
  });
  for (const n of t.contact_faces) {
    const nv = new THREE.Vector3(...n);
    const e = 1.004;
    const corners = [];
    // rectangle of the face whose outward normal is n (a box face: n is a signed unit axis)
    const ax = Math.abs(n[0]) > 0.5 ? 0 : Math.abs(n[1]) > 0.5 ? 1 : 2;
    const [u, v] = [0, 1, 2].filter((k) => k !== ax);
    for (const [su, sv] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
      const p = [0, 0, 0];
      p[ax] = nv.getComponent(ax) * t.half[ax] * e;
      p[u] = su * t.half[u];
      p[v] = sv * t.half[v];
      corners.push(new THREE.Vector3(...p));
    }
    const g = new THREE.BufferGeometry().setFromPoints(corners);
    target.add(new THREE.LineLoop(g, new THREE.LineBasicMaterial({ color: COLORS.face })));
    const cross = new THREE.BufferGeometry().setFromPoints([corners[0], corners[2], corners[1], corners[3]]);
    target.add(new THREE.LineSegments(cross, new THREE.LineBasicMaterial({ color: COLORS.face, transparent: true, opacity: 0.5 })));
  }
  const marker = new THREE.Mesh(
    new THREE.SphereGeometry(0.07 * hmax, 20, 12),
    new THREE.MeshBasicMaterial({ color: COLORS.marker, depthTest: false }),
  );
  marker.renderOrder = 10;
  marker.position.set(...t.marker);
  target.add(marker);
  root.add(target);
  const arrows = tips.map(() => {
    const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, COLORS.force, 0.08, 0.05);
    a.visible = false;
    root.add(a);
    return a;
  });
  scene.add(root);
  world = { root, bodies, hands, target, tips, arrows, run, hmax };
}

// arrow length per newton [m/N]: the 95th percentile of the tip forces in contact is drawn
// as long as the target's largest half extent (impacts then draw longer)
function forceScale(r) {
  const ref = r.force_p95 > 0 ? r.force_p95 : r.force_max;
  return ref > 0 ? world.hmax / ref : 0;
}

// ---- time: frame lookup and interpolation between the two neighbouring recorded frames
let runIndex = 0;
let time = 0;
let playing = false;
let speed = 10;
let follow = false;
let dirty = true;
function requestRender() {
  dirty = true;
}

const frameLen = (r) => r.layout.frame_len;
const frameTime = (r, i) => r.data[i * frameLen(r) + r.layout.t];
const tStart = (r) => frameTime(r, 0);
const tEnd = (r) => frameTime(r, r.frames - 1);

function frameIndex(r, t) {
  let lo = 0;
  let hi = r.frames - 1;
  if (t <= frameTime(r, 0)) return 0;
  if (t >= frameTime(r, hi)) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (frameTime(r, mid) <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}

const qa = new THREE.Quaternion();
const qb = new THREE.Quaternion();
const tmp = new THREE.Vector3();
function lerpAt(r, i, a, off) {
  const n = frameLen(r);
  const x0 = r.data[i * n + off];
  if (a === 0 || i + 1 >= r.frames) return x0;
  return x0 + a * (r.data[(i + 1) * n + off] - x0);
}
function poseAt(r, i, a, off, obj) {
  const n = frameLen(r);
  const d = r.data;
  const b = i * n + off;
  obj.position.set(lerpAt(r, i, a, off), lerpAt(r, i, a, off + 1), lerpAt(r, i, a, off + 2));
  qa.set(d[b + 3], d[b + 4], d[b + 5], d[b + 6]);
  if (a > 0 && i + 1 < r.frames) {
    const c = (i + 1) * n + off;
    qb.set(d[c + 3], d[c + 4], d[c + 5], d[c + 6]);
    qa.slerp(qb, a);
  }
  obj.quaternion.copy(qa.normalize());
}

const hud = document.getElementById('hud');
function applyTime() {
  const r = runs[runIndex];
  const i = frameIndex(r, time);
  const t0 = frameTime(r, i);
  const t1 = i + 1 < r.frames ? frameTime(r, i + 1) : t0;
  const a = t1 > t0 ? Math.min(Math.max((time - t0) / (t1 - t0), 0), 1) : 0;
  const L = r.layout;
  poseAt(r, i, a, L.target, world.target);
  world.bodies.forEach((g, k) => poseAt(r, i, a, L.bodies + 7 * k, g));
  world.hands.forEach((h, k) => {
    const o = L.hands + 4 * k;
    h.wheel.position.set(lerpAt(r, i, a, o), 0, 0);
    h.hinges.forEach((f, p) => f.hinge.quaternion.setFromAxisAngle(f.axis, lerpAt(r, i, a, o + 1 + p)));
  });
  world.root.updateMatrixWorld(true);
  const scale = forceScale(r);
  const fn = [0, 0];
  world.tips.forEach((tip, k) => {
    const o = L.tips + 4 * k;
    const f = new THREE.Vector3(lerpAt(r, i, a, o), lerpAt(r, i, a, o + 1), lerpAt(r, i, a, o + 2));
    const n = lerpAt(r, i, a, o + 3);
    fn[Math.floor(k / 3)] += n;
    const arrow = world.arrows[k];
    const len = f.length() * scale;
    tip.material.color.setHex(n > 0 ? COLORS.tipContact : COLORS.tip);
    if (len > 1e-4) {
      // the force acts on the target at the tip: the arrow ends there, its tail outside
      tip.getWorldPosition(tmp);
      f.normalize();
      arrow.position.copy(tmp).addScaledVector(f, -len);
      arrow.setDirection(f);
      arrow.setLength(len, Math.min(0.3 * len, 0.08), Math.min(0.2 * len, 0.05));
      arrow.visible = true;
    } else {
      arrow.visible = false;
    }
  });
  const w = Math.hypot(lerpAt(r, i, a, L.omega), lerpAt(r, i, a, L.omega + 1), lerpAt(r, i, a, L.omega + 2));
  if (follow) {
    tmp.subVectors(world.target.position, controls.target);
    camera.position.add(tmp);
    controls.target.copy(world.target.position);
    controls.update();
  }
  hud.innerHTML =
    `<span id="hud-run">${r.name}</span>\n` +
    `t       = <span id="hud-t">${time.toFixed(2)}</span> s\n` +
    `|omega| = <span id="hud-omega">${((w * 180) / Math.PI).toFixed(3)}</span> deg/s\n` +
    `F_n hand 1 = <span id="hud-fn1">${fn[0].toFixed(3)}</span> N\n` +
    `F_n hand 2 = <span id="hud-fn2">${fn[1].toFixed(3)}</span> N`;
  scrub.value = String(time);
  timeLabel.textContent = `${time.toFixed(2)} / ${tEnd(r).toFixed(1)} s`;
  figures.setTime(time);
  requestRender();
}

function setTime(t) {
  const r = runs[runIndex];
  time = Math.min(Math.max(Number(t) || 0, tStart(r)), tEnd(r));
  applyTime();
}

function resetView() {
  const sc = world.run.scene;
  const r = world.run;
  const L = r.layout;
  const tp = new THREE.Vector3(r.data[L.target], r.data[L.target + 1], r.data[L.target + 2]);
  const bp = new THREE.Vector3(r.data[L.bodies], r.data[L.bodies + 1], r.data[L.bodies + 2]);
  // the action is at the target: look at a point a third of the way from the target towards
  // the base, from the side of the base-target line and a little from above
  const dist = tp.distanceTo(bp);
  const span = Math.max(dist, ...sc.base_size, 6 * world.hmax);
  const c = new THREE.Vector3().lerpVectors(tp, bp, 0.3);
  const d = new THREE.Vector3().subVectors(tp, bp).normalize();
  const side = new THREE.Vector3(0, 0, 1).cross(d);
  if (side.lengthSq() < 1e-6) side.set(1, 0, 0);
  side.normalize();
  camera.position
    .copy(c)
    .addScaledVector(side, -0.75 * span)
    .addScaledVector(new THREE.Vector3(0, 0, 1), 0.3 * span)
    .addScaledVector(d, 0.25 * span);
  controls.target.copy(c);
  camera.near = span / 200;
  camera.far = span * 60;
  camera.updateProjectionMatrix();
  controls.update();
  requestRender();
}

function resize() {
  const w = canvas.clientWidth;
  const h = canvas.clientHeight;
  if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) || canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    requestRender();
  }
}

// ---- controls
const bar = document.getElementById('controls');
function el(tag, attrs = {}, text = '') {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
}
const playBtn = el('button', { id: 'play', type: 'button' }, 'Play');
const speedSel = el('select', { id: 'speed', 'aria-label': 'playback speed' });
for (const s of [1, 2, 5, 10, 20, 50, 100]) {
  const o = el('option', { value: String(s) }, `${s}x`);
  if (s === speed) o.selected = true;
  speedSel.append(o);
}
const scrub = el('input', { id: 'scrub', type: 'range', 'aria-label': 'time' });
const timeLabel = el('span', { id: 'time-label' });
const followBox = el('input', { id: 'follow', type: 'checkbox' });
const followLabel = el('label', { for: 'follow' }, ' follow the target');
const resetBtn = el('button', { id: 'reset-view', type: 'button' }, 'Reset view');
bar.append(playBtn, speedSel, scrub, timeLabel, followBox, followLabel, resetBtn);
let runSel = null;
if (runs.length > 1) {
  runSel = el('select', { id: 'run', 'aria-label': 'run' });
  runs.forEach((r, k) => runSel.append(el('option', { value: String(k) }, r.name)));
  bar.prepend(runSel);
  runSel.addEventListener('change', () => selectRun(Number(runSel.value), time));
}

playBtn.addEventListener('click', () => {
  const r = runs[runIndex];
  if (!playing && time >= tEnd(r)) time = tStart(r);
  playing = !playing;
  playBtn.textContent = playing ? 'Pause' : 'Play';
});
speedSel.addEventListener('change', () => {
  speed = Number(speedSel.value);
});
scrub.addEventListener('input', () => setTime(Number(scrub.value)));
followBox.addEventListener('change', () => {
  follow = followBox.checked;
  applyTime();
});
resetBtn.addEventListener('click', resetView);

function legend(r) {
  const scale = forceScale(r);
  const perMetre = scale > 0 ? 1 / scale : 0;
  document.getElementById('legend').innerHTML =
    `<div><span class="sw" style="background:#e6b422"></span>target (body axes x y z: red green blue)</div>` +
    `<div><span class="sw" style="background:#ff00ff"></span>marked corner (+x, +y, +z)</div>` +
    `<div><span class="sw" style="background:#22d3ee"></span>contact faces (&plusmn;y)</div>` +
    `<div><span class="sw" style="background:#3ddc84"></span>tip in contact</div>` +
    `<div><span class="sw" style="background:#ff5522"></span>force on the target: 1 m = ${perMetre.toPrecision(3)} N ` +
    `(largest ${r.force_max.toPrecision(3)} N)</div>` +
    `<div>${r.frames} recorded frames at ${Number(r.rate.toPrecision(4))} Hz` +
    `${r.stride > 1 ? ` (every ${r.stride}th of the run's)` : ''}</div>`;
}

function selectRun(k, t) {
  runIndex = k;
  const r = runs[k];
  buildWorld(r);
  scrub.min = String(tStart(r));
  scrub.max = String(tEnd(r));
  scrub.step = String(1 / r.rate);
  legend(r);
  resetView();
  setTime(t);
}

// ---- the figures
const figures = makeFigures(document.getElementById('figure-list'), meta.figures, {
  onTime: (t) => setTime(t),
});

// ---- #t=123.4 (and #run=NAME&t=...)
function applyHash() {
  const h = new URLSearchParams(location.hash.replace(/^#/, ''));
  if (h.has('run') && runs.length > 1) {
    const k = runs.findIndex((r) => r.name === h.get('run'));
    if (k >= 0 && k !== runIndex) {
      if (runSel) runSel.value = String(k);
      selectRun(k, time);
    }
  }
  if (h.has('t')) setTime(Number(h.get('t')));
}
window.addEventListener('hashchange', applyHash);

let last = performance.now();
function loop(now) {
  const dt = Math.min((now - last) / 1000, 0.25);
  last = now;
  resize();
  if (playing) {
    const r = runs[runIndex];
    const t = time + dt * speed;
    if (t >= tEnd(r)) {
      playing = false;
      playBtn.textContent = 'Play';
    }
    setTime(t);
  }
  if (dirty) {
    renderer.render(scene, camera);
    dirty = false;
  }
  requestAnimationFrame(loop);
}

selectRun(0, tStart(runs[0]));
applyHash();
resize();
renderer.render(scene, camera);
requestAnimationFrame(loop);

// for tests and the curious: the state of the replay
window.detumble = {
  meta,
  runs,
  setTime,
  time: () => time,
  runIndex: () => runIndex,
  selectRun: (k) => selectRun(k, time),
  render: () => {
    resize();
    renderer.render(scene, camera);
    dirty = false;
  },
  camera: () => {
    camera.updateMatrixWorld();
    const rect = canvas.getBoundingClientRect();
    return {
      view: camera.matrixWorldInverse.elements.slice(),
      projection: camera.projectionMatrix.elements.slice(),
      rect: { x: rect.left, y: rect.top, width: rect.width, height: rect.height },
    };
  },
  ready: true,
};
