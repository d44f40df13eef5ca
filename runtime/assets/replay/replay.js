// pushrec replay: plays one or two runs back in 3D. World frame z up, SI units.
// three.js arrives as text in #three-src and is imported from a blob URL, so
// the page needs no network and no server.
const threeText = document.getElementById('three-src').textContent;
const THREE = await import(URL.createObjectURL(new Blob([threeText], { type: 'text/javascript' })));
const D = JSON.parse(document.getElementById('replay-data').textContent);

const FORCE_SCALE = 0.0025;      // m of arrow per N
const CONE_HEIGHT = 0.16;        // m
const SIDE_OFFSET = 1.1;         // m along x between runs side by side (display only)
const RUN_COLOURS = [
  { body: 0x8a9bb0, force: 0xc0392b, css: '#6c7d93' },
  { body: 0xe08a3c, force: 0x8e44ad, css: '#e08a3c' },
];

// ---------- kinematics (from the joint tree in the data) ----------
const bodies = D.robot.bodies;
const baseBody = bodies.findIndex((b) => b.v === 3);    // innermost base joint: roll, the base link's frame

function matrixOf(t) {
  const r = t.rotation, p = t.translation;
  return new THREE.Matrix4().set(r[0][0], r[0][1], r[0][2], p[0], r[1][0], r[1][1], r[1][2], p[1],
    r[2][0], r[2][1], r[2][2], p[2], 0, 0, 0, 1);
}
const placements = bodies.map((b) => matrixOf(b.placement));

/** World matrix of every body for configuration q (18). */
function forwardKinematics(q, out) {
  const motion = new THREE.Matrix4();
  bodies.forEach((b, k) => {
    const angle = q[b.v];
    const axis = new THREE.Vector3(...b.axis);
    if (b.joint === 'revolute') motion.makeRotationAxis(axis, angle);
    else motion.makeTranslation(axis.x * angle, axis.y * angle, axis.z * angle);
    const local = placements[k].clone().multiply(motion);
    out[k] = b.parent === null ? local : out[b.parent].clone().multiply(local);
  });
  return out;
}

/** x, y, z, roll, pitch, yaw of a matrix (R = Rz·Ry·Rx, as the conventions). */
function poseOf(m) {
  const e = m.elements;                 // column-major
  const r = (i, j) => e[j * 4 + i];
  return [e[12], e[13], e[14], Math.atan2(r(2, 1), r(2, 2)), Math.asin(-Math.max(-1, Math.min(1, r(2, 0)))),
    Math.atan2(r(1, 0), r(0, 0))];
}

function baseMatrix(pose) {
  const [x, y, z, roll, pitch, yaw] = pose;
  const m = new THREE.Matrix4().makeRotationZ(yaw);
  m.multiply(new THREE.Matrix4().makeRotationY(pitch)).multiply(new THREE.Matrix4().makeRotationX(roll));
  m.setPosition(x, y, z);
  return m;
}

// ---------- scene ----------
const canvas = document.getElementById('scene');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xeef2f6);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 50);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(2, -3, 4);
scene.add(sun);

const groundFrame = new THREE.Matrix4().set(
  D.ground.frame[0][0], D.ground.frame[0][1], D.ground.frame[0][2], 0,
  D.ground.frame[1][0], D.ground.frame[1][1], D.ground.frame[1][2], 0,
  D.ground.frame[2][0], D.ground.frame[2][1], D.ground.frame[2][2], 0, 0, 0, 0, 1);
const normal = new THREE.Vector3(D.ground.frame[0][2], D.ground.frame[1][2], D.ground.frame[2][2]);

function addGround() {
  const soft = D.ground.kind === 'soft';
  const size = 6;
  const plane = new THREE.Mesh(new THREE.PlaneGeometry(size, size),
    new THREE.MeshStandardMaterial({ color: soft ? 0xb59a72 : 0xd6d6d0, roughness: 1, side: THREE.DoubleSide }));
  const grid = new THREE.GridHelper(size, size * 5, soft ? 0x8a6d45 : 0x9a9a94, soft ? 0xa58a62 : 0xbdbdb6);
  grid.rotation.x = Math.PI / 2;
  grid.position.z = 0.001;
  const g = new THREE.Group();
  g.add(plane, grid);
  g.matrixAutoUpdate = false;
  g.matrix.copy(groundFrame);
  scene.add(g);
}
addGround();

function material(colour, opacity = 1) {
  return new THREE.MeshStandardMaterial({ color: colour, roughness: 0.6, metalness: 0.1,
    transparent: opacity < 1, opacity, depthWrite: opacity >= 1 });
}

function shapeMesh(s, mat) {
  let geometry;
  const k = s.kind;
  if (k.type === 'box') geometry = new THREE.BoxGeometry(...k.size);
  else if (k.type === 'sphere') geometry = new THREE.SphereGeometry(k.radius, 20, 12);
  else geometry = new THREE.CylinderGeometry(k.radius, k.radius, k.length, 20).rotateX(Math.PI / 2);
  const mesh = new THREE.Mesh(geometry, mat);
  mesh.matrixAutoUpdate = false;
  mesh.matrix.copy(matrixOf(s.pose));
  return mesh;
}

const SHAFT = new THREE.CylinderGeometry(1, 1, 1, 12).translate(0, 0.5, 0);   // along +y, base at 0
const HEAD = new THREE.ConeGeometry(1, 1, 16).translate(0, -0.5, 0);          // tip at 0
const Y_AXIS = new THREE.Vector3(0, 1, 0);

/** A solid arrow (shaft and head) that setArrow places. */
function arrow(colour, opacity = 1, radius = 0.007) {
  const mat = new THREE.MeshStandardMaterial({ color: colour, roughness: 0.5, transparent: opacity < 1, opacity });
  const a = new THREE.Group();
  a.shaft = new THREE.Mesh(SHAFT, mat);
  a.head = new THREE.Mesh(HEAD, mat);
  a.radius = radius;
  a.add(a.shaft, a.head);
  return a;
}

/** Points arrow `a` from `from` along `vector` (world lengths, m). */
function setArrow(a, from, vector) {
  const length = vector.length();
  a.visible = length > 1e-4;
  if (!a.visible) return;
  const head = Math.min(0.05, 0.35 * length);
  a.position.copy(from);
  a.quaternion.setFromUnitVectors(Y_AXIS, vector.clone().divideScalar(length));
  a.shaft.scale.set(a.radius, length - head, a.radius);
  a.head.position.set(0, length, 0);
  a.head.scale.set(2.4 * a.radius, head, 2.4 * a.radius);
}

const coneGeometry = (() => {
  const mu = D.ground.mu;
  // Apex at the origin, opening along +z.
  return new THREE.ConeGeometry(mu * CONE_HEIGHT, CONE_HEIGHT, 28, 1, true)
    .rotateX(Math.PI).translate(0, CONE_HEIGHT / 2, 0).rotateX(Math.PI / 2);
})();
const coneRim = new THREE.BufferGeometry().setFromPoints(Array.from({ length: 48 }, (_, i) => {
  const a = 2 * Math.PI * i / 48, r = D.ground.mu * CONE_HEIGHT;
  return new THREE.Vector3(r * Math.cos(a), r * Math.sin(a), CONE_HEIGHT);
}));
const coneRotation = new THREE.Matrix4().extractRotation(groundFrame);

const baseShape = bodies[baseBody].shapes.find((s) => s.kind.type === 'box');
const baseSize = baseShape ? baseShape.kind.size : [0.5, 0.3, 0.1];

/** Everything drawn for one run. */
function buildRun(run, index) {
  const colours = RUN_COLOURS[index % RUN_COLOURS.length];
  const opacity = index === 0 ? 1 : 0.8;
  const root = new THREE.Group();
  scene.add(root);
  const bodyMat = material(colours.body, opacity);
  const jointMat = material(0x3d4650, opacity);
  const links = bodies.map((b) => {
    const g = new THREE.Group();
    g.matrixAutoUpdate = false;
    for (const s of b.shapes) g.add(shapeMesh(s, bodyMat));
    if (b.v >= 6 && b.joint === 'revolute') g.add(new THREE.Mesh(new THREE.SphereGeometry(0.022, 16, 10), jointMat));
    root.add(g);
    return g;
  });
  D.robot.feet.forEach((f) => {
    const ball = new THREE.Mesh(new THREE.SphereGeometry(0.02, 16, 10), jointMat);
    ball.position.set(...f.point);
    links[f.body].add(ball);
  });
  const desired = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(...baseSize)),
    new THREE.LineDashedMaterial({ color: 0x333333, dashSize: 0.02, gapSize: 0.015 }));
  desired.computeLineDistances();
  desired.matrixAutoUpdate = false;
  root.add(desired);
  const trueForce = D.legs.map(() => arrow(colours.force));
  const predForce = D.legs.map(() => arrow(new THREE.Color(colours.force).lerp(new THREE.Color(0xffffff), 0.55), 0.85, 0.005));
  const cones = D.legs.map(() => {
    const c = new THREE.Mesh(coneGeometry, new THREE.MeshBasicMaterial({ color: 0x2ca02c, transparent: true,
      opacity: 0.42, side: THREE.DoubleSide, depthWrite: false }));
    c.matrixAutoUpdate = false;
    c.add(new THREE.LineLoop(coneRim, new THREE.LineBasicMaterial({ color: 0x555555 })));
    return c;
  });
  const rings = D.legs.map(() => {
    const r = new THREE.Mesh(new THREE.TorusGeometry(0.045, 0.008, 8, 28), new THREE.MeshBasicMaterial({ color: 0xd62728 }));
    r.matrixAutoUpdate = false;
    return r;
  });
  const push = arrow(0x1f5fbf, 1, 0.012);
  const targets = D.legs.map(() => new THREE.Mesh(new THREE.SphereGeometry(0.012, 12, 8),
    new THREE.MeshBasicMaterial({ color: 0x9467bd, transparent: true, opacity: 0.7 })));
  const edges = D.edges.map(() => new THREE.Line(new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]),
    new THREE.LineBasicMaterial({ color: 0x2ca02c })));
  const fill = new THREE.Mesh(new THREE.BufferGeometry(), new THREE.MeshBasicMaterial({ color: colours.body,
    transparent: true, opacity: 0.18, side: THREE.DoubleSide, depthWrite: false }));
  fill.geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(18), 3));
  // Stepping runs: the capture point on the ground (orange disc) and each swing's planned foothold (purple ring).
  const capture = new THREE.Mesh(new THREE.CircleGeometry(0.02, 24), new THREE.MeshBasicMaterial({ color: 0xe67800 }));
  const footholds = D.legs.map(() => new THREE.Mesh(new THREE.RingGeometry(0.018, 0.026, 24),
    new THREE.MeshBasicMaterial({ color: 0x9467bd, side: THREE.DoubleSide })));
  root.add(...trueForce, ...predForce, ...cones, ...rings, push, ...edges, fill, ...targets, capture, ...footholds);
  const labels = { edges: D.edges.map(() => label('')), feet: D.legs.map(() => label('')) };
  return { run, index, colours, root, links, desired, trueForce, predForce, cones, rings, push, edges, fill, labels, targets,
    capture, footholds, world: [], frame: 0 };
}

const labelBox = document.getElementById('labels');
function label(text) {
  const div = document.createElement('div');
  div.textContent = text;
  labelBox.appendChild(div);
  return div;
}

const views = D.runs.map(buildRun);

// ---------- one frame ----------
const onGround = (p) => p.clone().sub(normal.clone().multiplyScalar(p.dot(normal) - 0.002));
const vec = (a, i) => new THREE.Vector3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);

function frameAt(run, t) {
  const ts = run.t;
  let lo = 0, hi = ts.length - 1;
  if (t <= ts[0]) return 0;
  if (t >= ts[hi]) return hi;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (ts[mid] <= t) lo = mid; else hi = mid; }
  return t - ts[lo] <= ts[hi] - t ? lo : hi;
}

const RED = new THREE.Color(0xd62728), YELLOW = new THREE.Color(0xf0c419), GREEN = new THREE.Color(0x2ca02c);
/** Cone colour from the margin 1 − |f_t|/(μ f_n) of a contact-frame force: green (wide) → yellow → red (none). */
function marginColour(f, mu) {
  const ft = Math.hypot(f[0], f[1]), fn = f[2];
  if (!(fn > 0)) return new THREE.Color(0x7b2fbf);
  const m = Math.max(0, Math.min(1, 1 - ft / (mu * fn)));
  return m < 0.5 ? new THREE.Color().lerpColors(RED, YELLOW, 2 * m) : new THREE.Color().lerpColors(YELLOW, GREEN, 2 * m - 1);
}

function edgeColour(m) {
  if (!(m > 0)) return 0xd62728;
  return m < 10 ? 0xf0a020 : 0x2ca02c;
}

function drawRun(v, t) {
  const r = v.run, k = frameAt(r, t);
  v.frame = k;
  const side = layout.value === 'side' ? v.index * SIDE_OFFSET : 0;
  v.root.position.set(side, 0, 0);
  forwardKinematics(r.q[k], v.world);
  v.links.forEach((g, b) => g.matrix.copy(v.world[b]));
  v.links.forEach((g) => g.matrixWorldNeedsUpdate = true);
  v.desired.matrix.copy(baseMatrix(r.base_desired[k]));
  const mu = r.mu[k][0];
  const feet = D.legs.map((_, i) => vec(r.feet[k], i));
  D.legs.forEach((leg, i) => {
    setArrow(v.trueForce[i], feet[i], vec(r.force_true[k], i).multiplyScalar(FORCE_SCALE));
    setArrow(v.predForce[i], feet[i], vec(r.force_predicted[k], i).multiplyScalar(FORCE_SCALE));
    v.predForce[i].visible &&= showPred.checked;
    const local = r.force_true_local[k].slice(3 * i, 3 * i + 3);
    v.cones[i].material.color.copy(marginColour(local, mu));
    v.cones[i].matrix.copy(coneRotation).setPosition(feet[i]);
    const flag = r.flags[k][i];
    const swing = (flag & 16) !== 0;
    v.cones[i].visible = !swing;
    v.trueForce[i].visible &&= !swing;
    v.predForce[i].visible &&= !swing;
    v.targets[i].visible = swing && !!r.swing_target;
    if (v.targets[i].visible) v.targets[i].position.copy(vec(r.swing_target[k], i));
    const planned = r.foothold ? vec(r.foothold[k], i) : null;
    v.footholds[i].visible = !!planned && planned.lengthSq() > 0;
    if (v.footholds[i].visible) v.footholds[i].position.copy(planned).add(new THREE.Vector3(0, 0, 0.002));
    v.rings[i].visible = (flag & 1) !== 0;
    v.rings[i].matrix.copy(coneRotation).setPosition(onGround(feet[i]));
    const knee = (flag & 8) ? 'knee through straight' : (flag & 4) ? 'near full extension' : '';
    const impulse = r.impulse ? Math.hypot(...r.impulse[k].slice(3 * i, 3 * i + 3)) : 0;
    const phase = (flag & 32) ? `touch-down ${impulse.toFixed(2)} N·s` : swing ? 'in the air' : '';
    const text = [(flag & 1) ? 'slip' : '', (flag & 2) ? 'lift-off' : '', phase, knee].filter(Boolean).join(' + ');
    const l = v.labels.feet[i];
    l.className = (flag & 2) ? 'lift' : (flag & 1) ? 'slip' : 'reach';
    l.textContent = text ? `${leg} ${text}` : '';
    l.style.display = text ? '' : 'none';
    placeLabel(l, feet[i].clone().add(new THREE.Vector3(side, 0, -0.05)));
  });
  const p = vec(r.push[k], 0);
  const point = new THREE.Vector3(...r.push_point).applyMatrix4(v.world[baseBody]);
  const shown = p.clone().multiplyScalar(0.002);
  setArrow(v.push, point.clone().sub(shown), shown);
  const ground = feet.map(onGround);
  v.capture.visible = !!r.capture_point;
  if (v.capture.visible) {
    const [cx, cy] = r.capture_point[k];
    v.capture.position.copy(onGround(new THREE.Vector3(cx, cy, ground[0].z))).add(new THREE.Vector3(0, 0, 0.003));
  }
  const support = supportOf(r, k), names = r.support_names ? r.support_names[k] : D.edge_names;
  v.edges.forEach((line, e) => {
    const l = v.labels.edges[e];
    line.visible = e < support.length;
    if (!line.visible) { l.style.display = 'none'; return; }
    const [a, b] = support[e];
    line.geometry.setFromPoints([ground[a], ground[b]]);
    const m = r.edge_moments[k][e];
    line.material.color.setHex(edgeColour(m));
    l.textContent = `${names[e]}: ${m === null ? '–' : m.toFixed(1)}`;
    l.style.color = '#' + new THREE.Color(edgeColour(m)).getHexString();
    l.style.display = v.index === 0 || layout.value === 'side' ? '' : 'none';
    placeLabel(l, ground[a].clone().add(ground[b]).multiplyScalar(0.5).add(new THREE.Vector3(side, 0, 0)));
  });
  // The support polygon: the support edges' start feet in order, fanned from the first.
  const corners = support.map(([a]) => ground[a]);
  const pos = v.fill.geometry.attributes.position;
  [0, 1, 2, 0, 2, 3].forEach((c, j) => {
    const p = corners[Math.min(c, corners.length - 1)] ?? ground[0];
    pos.setXYZ(j, p.x, p.y, p.z);
  });
  pos.needsUpdate = true;
}

/** The support edges `[from, to]` of frame k: the run's own (a foot lifted) or the four. */
const supportOf = (r, k) => (r.support ? r.support[k] : D.edges);

function placeLabel(div, world) {
  const p = world.clone().project(camera);
  const w = canvas.clientWidth, h = canvas.clientHeight;
  div.style.left = `${(p.x + 1) / 2 * w}px`;
  div.style.top = `${(1 - p.y) / 2 * h}px`;
  if (p.z > 1) div.style.display = 'none';
}

function infoText() {
  const lines = [];
  for (const v of views) {
    const r = v.run, k = v.frame, q = r.q[k], d = r.base_desired[k];
    const e = q.slice(0, 6).map((x, i) => x - d[i]);
    const least = Math.min(...r.edge_moments[k].slice(0, supportOf(r, k).length).map((m) => m ?? Infinity));
    const feetDown = r.support ? `  on feet ${D.legs.filter((_, i) => !(r.flags[k][i] & 16)).join(' ')}` : '';
    const stance = feetDown + (r.steps ? `  steps ${r.steps[k]}` : '');
    lines.push(`${r.label}${views.length > 1 ? ` (${v.index === 0 ? 'grey' : 'orange'})` : ''}${stance}`,
      `  base error  x ${mm(e[0])}  y ${mm(e[1])}  z ${mm(e[2])} mm`,
      `              roll ${mrad(e[3])}  pitch ${mrad(e[4])}  yaw ${mrad(e[5])} mrad`,
      `  least edge moment ${least.toFixed(1)} N·m   push ${Math.hypot(...r.push[k]).toFixed(0)} N`);
  }
  return lines.join('\n');
}
const mm = (x) => (1000 * x).toFixed(1).padStart(6);
const mrad = (x) => (1000 * x).toFixed(1).padStart(6);

// ---------- camera ----------
const orbit = { azimuth: -1.35, elevation: 0.3, distance: 1.75, target: new THREE.Vector3(0, 0, 0.3) };
function placeCamera() {
  if (follow.checked) {
    const base = new THREE.Vector3().setFromMatrixPosition(views[0].world[baseBody] ?? new THREE.Matrix4());
    const side = layout.value === 'side' && views.length > 1 ? SIDE_OFFSET / 2 : 0;
    orbit.target.set(base.x + side, base.y, Math.max(0.15, base.z - 0.15));
  }
  const c = Math.cos(orbit.elevation);
  const distance = orbit.distance * (layout.value === 'side' && views.length > 1 ? 1.3 : 1);
  camera.position.set(orbit.target.x + distance * c * Math.cos(orbit.azimuth),
    orbit.target.y + distance * c * Math.sin(orbit.azimuth), orbit.target.z + distance * Math.sin(orbit.elevation));
  camera.lookAt(orbit.target);
}
let drag = null;
canvas.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
canvas.addEventListener('pointermove', (e) => {
  if (!drag) return;
  orbit.azimuth -= 0.006 * (e.clientX - drag.x);
  orbit.elevation = Math.max(-0.1, Math.min(1.5, orbit.elevation + 0.006 * (e.clientY - drag.y)));
  drag = { x: e.clientX, y: e.clientY };
  draw();
});
canvas.addEventListener('pointerup', () => { drag = null; });
canvas.addEventListener('wheel', (e) => {
  e.preventDefault();
  orbit.distance = Math.max(0.4, Math.min(12, orbit.distance * Math.exp(0.001 * e.deltaY)));
  draw();
}, { passive: false });

// ---------- controls and timeline ----------
const $ = (id) => document.getElementById(id);
const playButton = $('play'), scrub = $('scrub'), clock = $('clock'), speed = $('speed');
const layout = $('layout'), follow = $('follow'), showPred = $('show-pred');
const t0 = Math.min(...D.runs.map((r) => r.t[0]));
const t1 = Math.max(...D.runs.map((r) => r.t[r.t.length - 1]));
let now = t0, playing = false, lastWall = null;
$('layout-box').style.display = views.length > 1 ? '' : 'none';
$('title').textContent = D.title;
$('legend').innerHTML = '';
views.forEach((v) => {
  const s = document.createElement('span');
  s.innerHTML = `<i style="background:${v.colours.css}"></i>`;
  s.append(`${v.run.label}`);
  $('legend').appendChild(s);
});
$('legend').append(`ground: ${D.ground.kind}, μ = ${D.ground.mu}`);

const series = [
  { name: 'x (m)', get: (r, k) => r.q[k][0] },
  { name: 'z (m)', get: (r, k) => r.q[k][2] },
  { name: 'pitch (rad)', get: (r, k) => r.q[k][4] },
  { name: 'least edge moment (N·m)', get: (r, k) => Math.min(...r.edge_moments[k].slice(0, supportOf(r, k).length).map((m) => m ?? Infinity)) },
];
const timeline = $('timeline');
/** [start, end] times of the frames where the push acts. */
function pushIntervals(r) {
  const out = [];
  for (let k = 0; k < r.t.length; k++) {
    if (!r.push[k].some((p) => p !== 0)) continue;
    const last = out[out.length - 1];
    if (last && last.k === k - 1) { last[1] = r.t[k]; last.k = k; } else out.push(Object.assign([r.t[k], r.t[k]], { k }));
  }
  return out;
}
function drawTimeline() {
  const dpr = window.devicePixelRatio || 1;
  const W = timeline.clientWidth, H = timeline.clientHeight;
  if (timeline.width !== W * dpr || timeline.height !== H * dpr) { timeline.width = W * dpr; timeline.height = H * dpr; }
  const g = timeline.getContext('2d');
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, W, H);
  const left = 150, right = 12, rowH = H / series.length;
  const X = (t) => left + (t - t0) / Math.max(1e-9, t1 - t0) * (W - left - right);
  g.font = '11px system-ui, sans-serif';
  series.forEach((s, row) => {
    const top = row * rowH + 6, bottom = (row + 1) * rowH - 6;
    let lo = Infinity, hi = -Infinity;
    for (const r of D.runs) for (let k = 0; k < r.t.length; k++) {
      const y = s.get(r, k);
      if (Number.isFinite(y)) { lo = Math.min(lo, y); hi = Math.max(hi, y); }
    }
    if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
    const Y = (y) => bottom - (y - lo) / (hi - lo) * (bottom - top);
    g.fillStyle = '#333';
    g.fillText(s.name, 8, top + 10);
    g.fillStyle = '#777';
    g.fillText(hi.toPrecision(3), 8, top + 24);
    g.fillText(lo.toPrecision(3), 8, bottom);
    g.strokeStyle = '#e3e3e3';
    g.strokeRect(left, top, W - left - right, bottom - top);
    D.runs.forEach((r, i) => {
      g.fillStyle = 'rgba(31,95,191,0.12)';
      for (const [a, b] of pushIntervals(r)) g.fillRect(X(a), top, Math.max(1, X(b) - X(a)), bottom - top);
      g.strokeStyle = RUN_COLOURS[i % RUN_COLOURS.length].css;
      g.lineWidth = 1.4;
      g.beginPath();
      let pen = false;
      for (let k = 0; k < r.t.length; k++) {
        const y = s.get(r, k);
        if (!Number.isFinite(y)) { pen = false; continue; }
        if (pen) g.lineTo(X(r.t[k]), Y(y)); else g.moveTo(X(r.t[k]), Y(y));
        pen = true;
      }
      g.stroke();
    });
  });
  g.strokeStyle = '#d62728';
  g.lineWidth = 1.5;
  g.beginPath();
  g.moveTo(X(now), 0);
  g.lineTo(X(now), H);
  g.stroke();
  timeline.timeAt = (px) => t0 + (px - left) / (W - left - right) * (t1 - t0);
}
function scrubFromTimeline(e) {
  const rect = timeline.getBoundingClientRect();
  seek(timeline.timeAt(e.clientX - rect.left));
}
let timelineDrag = false;
timeline.addEventListener('pointerdown', (e) => { timelineDrag = true; timeline.setPointerCapture(e.pointerId); scrubFromTimeline(e); });
timeline.addEventListener('pointermove', (e) => { if (timelineDrag) scrubFromTimeline(e); });
timeline.addEventListener('pointerup', () => { timelineDrag = false; });
scrub.addEventListener('input', () => seek(t0 + scrub.value / 1000 * (t1 - t0)));
playButton.addEventListener('click', () => setPlaying(!playing));
document.addEventListener('keydown', (e) => { if (e.code === 'Space' && e.target.tagName !== 'SELECT') { e.preventDefault(); setPlaying(!playing); } });
for (const input of [layout, follow, showPred]) input.addEventListener('change', draw);

function setPlaying(on) {
  if (on && now >= t1) now = t0;
  playing = on;
  lastWall = null;
  playButton.textContent = on ? '❚❚' : '▶';
  if (on) requestAnimationFrame(tick);
}
function tick(wall) {
  if (!playing) return;
  if (lastWall !== null) now = Math.min(t1, now + (wall - lastWall) / 1000 * Number(speed.value));
  lastWall = wall;
  draw();
  if (now >= t1) setPlaying(false);
  else requestAnimationFrame(tick);
}

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', () => { resize(); draw(); });

function draw() {
  resize();
  views.forEach((v) => forwardKinematics(v.run.q[frameAt(v.run, now)], v.world));
  placeCamera();
  camera.updateMatrixWorld();
  views.forEach((v) => drawRun(v, now));
  renderer.render(scene, camera);
  clock.textContent = `${now.toFixed(3)} s`;
  scrub.value = String(Math.round((now - t0) / Math.max(1e-9, t1 - t0) * 1000));
  $('info').textContent = infoText();
  drawTimeline();
}

function seek(t) {
  now = Math.max(t0, Math.min(t1, Number(t)));
  draw();
  return views[0].run.t[views[0].frame];
}

// The hook the browser test reads back through; all poses from the page's own kinematics.
window.replay = {
  seek,
  time: () => views[0].run.t[views[0].frame],
  basePose: (run = 0) => poseOf(views[run].world[baseBody]),
  footPositions: (run = 0) => D.robot.feet.map((f) => {
    const p = new THREE.Vector3(...f.point).applyMatrix4(views[run].world[f.body]);
    return [p.x, p.y, p.z];
  }),
  frame: (run = 0) => { const v = views[run]; return { t: v.run.t[v.frame], q: v.run.q[v.frame] }; },
  support: (run = 0) => { const v = views[run]; return v.run.support_names ? v.run.support_names[v.frame] : D.edge_names; },
  capturePoint: (run = 0) => { const v = views[run]; return v.run.capture_point ? v.run.capture_point[v.frame] : null; },
  footholds: (run = 0) => views[run].footholds.map((m) => (m.visible ? [m.position.x, m.position.y, m.position.z] : null)),
  footLabels: (run = 0) => views[run].labels.feet.map((l) => (l.style.display === 'none' ? '' : l.textContent)),
  duration: [t0, t1],
  runs: D.runs.map((r) => r.label),
  ready: false,
};
seek(t0);
window.replay.ready = true;
