// kanegen view: the scene written by src/view.rs (JSON in #scene-data),
// played back with three.js. Frames are float32 rows of named channels;
// playback interpolates linearly between rows at wall-clock time, so it
// does not depend on the frame rate. `#t=SECONDS` in the URL seeks there
// and pauses, `&play` plays from there, `&speed=X` sets the speed (the
// browser test uses them). The probe (#probe, hidden) holds the pose drawn,
// its place on the screen and any script error, for the test.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const S = JSON.parse(document.getElementById('scene-data').textContent);

function bytes(b64) {
  const bin = atob(b64);
  const u8 = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
  return u8;
}
const f32 = (b64) => new Float32Array(bytes(b64).buffer);

const F = f32(S.frames);
const stride = S.channels.length;
const n = S.n;
const ch = (name) => {
  const k = S.channels.indexOf(name);
  if (k < 0) throw new Error('scene has no channel ' + name);
  return k;
};
const t0 = F[0];
const t1 = F[(n - 1) * stride];

// The row index i with t_i <= t (clamped) and the weight of row i + 1.
function locate(t) {
  if (n < 2 || t <= t0) return [0, 0];
  if (t >= t1) return [n - 2, 1];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (F[mid * stride] <= t) lo = mid; else hi = mid;
  }
  const ta = F[lo * stride], tb = F[hi * stride];
  return [lo, tb > ta ? (t - ta) / (tb - ta) : 0];
}
const cur = new Float64Array(stride);
function sample(t) {
  const [i, a] = locate(t);
  const j = Math.min(i + 1, n - 1);
  for (let k = 0; k < stride; k++) cur[k] = F[i * stride + k] * (1 - a) + F[j * stride + k] * a;
  return i;
}

// --- renderer, camera, lights -------------------------------------------
const host = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setSize(window.innerWidth, window.innerHeight);
host.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2330);
const up = new THREE.Vector3(...S.up);
const camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, S.extent * 0.01, S.extent * 100);
camera.up.copy(up);
const controls = new OrbitControls(camera, renderer.domElement);
const focus = new THREE.Vector3(...S.focus);
const viewDir = new THREE.Vector3(...S.view_dir).normalize();
function resetView() {
  camera.position.copy(focus).addScaledVector(viewDir, S.extent * 2.6);
  controls.target.copy(focus);
  controls.update();
}
resetView();
scene.add(new THREE.HemisphereLight(0xdfe8ff, 0x30281c, 1.4));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.copy(focus).addScaledVector(up, S.extent * 4).add(new THREE.Vector3(S.extent, -S.extent, 0));
scene.add(sun);

const mat = (color, extra) => new THREE.MeshStandardMaterial(Object.assign({ color, roughness: 0.55, metalness: 0.1 }, extra || {}));

// --- trail (a path through the frames, coloured by phase) ----------------
let trail = null;
const PHASE_COLORS = [new THREE.Color(0xf2f2f2), new THREE.Color(0xffa229), new THREE.Color(0xff3b3b)];
if (S.trail) {
  const [cx, cy, cz] = S.trail.channels.map(ch);
  const pos = new Float32Array(3 * n);
  const col = new Float32Array(3 * n);
  const phase = S.trail.phase ? bytes(S.trail.phase) : null;
  for (let i = 0; i < n; i++) {
    pos[3 * i] = F[i * stride + cx];
    pos[3 * i + 1] = F[i * stride + cy];
    pos[3 * i + 2] = F[i * stride + cz];
    const c = PHASE_COLORS[phase ? phase[i] : 0];
    col[3 * i] = c.r; col[3 * i + 1] = c.g; col[3 * i + 2] = c.b;
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  g.setAttribute('color', new THREE.BufferAttribute(col, 3));
  trail = new THREE.Line(g, new THREE.LineBasicMaterial({ vertexColors: true }));
  scene.add(trail);
}
const PHASE_NAMES = ['rolling', 'rolling, torque band', 'slip (Ff/Fn > mu_s)'];
const phaseAt = S.trail && S.trail.phase ? bytes(S.trail.phase) : null;
const legend = document.getElementById('legend');
for (const item of S.legend) {
  const row = document.createElement('div');
  const sw = document.createElement('span');
  sw.style.background = item.color;
  row.appendChild(sw);
  row.appendChild(document.createTextNode(item.label));
  legend.appendChild(row);
}
if (!S.legend.length) legend.style.display = 'none';
if (!S.trail) document.getElementById('trail').parentElement.style.display = 'none';

// --- the systems ---------------------------------------------------------
let pose = () => ({});

function buildSurface(surf) {
  const p = f32(surf.positions);
  const nx = surf.nx, ny = surf.ny;
  const ok = (k) => Number.isFinite(p[3 * k]) && Number.isFinite(p[3 * k + 1]) && Number.isFinite(p[3 * k + 2]);
  const idx = [];
  for (let j = 0; j + 1 < ny; j++) {
    for (let i = 0; i + 1 < nx; i++) {
      const a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      if (ok(a) && ok(b) && ok(c) && ok(d)) idx.push(a, b, d, a, d, c);
    }
  }
  let zmin = Infinity, zmax = -Infinity;
  for (let k = 0; k < nx * ny; k++) if (ok(k)) { zmin = Math.min(zmin, p[3 * k + 2]); zmax = Math.max(zmax, p[3 * k + 2]); }
  const col = new Float32Array(3 * nx * ny);
  const lo = new THREE.Color(0x2f5d8a), hi = new THREE.Color(0xb9c9a3), band = new THREE.Color(0xffa229), c = new THREE.Color();
  for (let k = 0; k < nx * ny; k++) {
    const s = zmax > zmin && ok(k) ? (p[3 * k + 2] - zmin) / (zmax - zmin) : 0;
    c.copy(lo).lerp(hi, s);
    // the torque band r3 < r < r4 of a powered run, tinted
    if (S.band) {
      const r = Math.hypot(p[3 * k], p[3 * k + 1]);
      if (r > S.band[0] && r < S.band[1]) c.lerp(band, 0.13);
    }
    // faint grid lines every 8 cells, so the curvature reads at a glance
    const gi = k % nx, gj = Math.floor(k / nx);
    if (gi % 8 === 0 || gj % 8 === 0) c.multiplyScalar(0.8);
    col[3 * k] = c.r; col[3 * k + 1] = c.g; col[3 * k + 2] = c.b;
  }
  const pos = p.map((v) => (Number.isFinite(v) ? v : 0));
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  g.setAttribute('color', new THREE.BufferAttribute(col, 3));
  g.setIndex(idx);
  g.computeVertexNormals();
  const m = new THREE.Mesh(g, new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.9, side: THREE.DoubleSide }));
  scene.add(m);
}

function buildTop() {
  const T = S.top;
  buildSurface(S.surface);
  // the body in frame E: origin at the tip centre R, e3 along +z
  const body = new THREE.Group();
  body.matrixAutoUpdate = false;
  const z = (geo) => geo.rotateX(Math.PI / 2); // three's primitives stand on y; the top's axis is z
  if (T.r2 < 0) {
    // a tippe top (mass centre below the tip centre R): a ball of radius r1
    // cut flat near its top, and a stem along e3 from the cut
    const cut = 0.55 * T.r1;
    const ball = new THREE.Mesh(z(new THREE.SphereGeometry(T.r1, 40, 24, 0, 2 * Math.PI, Math.acos(cut / T.r1), Math.PI - Math.acos(cut / T.r1))), mat(0xd9a53c, { side: THREE.DoubleSide }));
    body.add(ball);
    const rc = Math.sqrt(T.r1 * T.r1 - cut * cut);
    const face = new THREE.Mesh(new THREE.CircleGeometry(rc, 40), mat(0xe8b84a, { side: THREE.DoubleSide }));
    face.position.z = cut;
    body.add(face);
    const stemL = 0.4 * T.r1; // within r1 of R: the model touches on the ball only, even upside down
    const stem = new THREE.Mesh(z(new THREE.CylinderGeometry(T.r1 * 0.16, T.r1 * 0.16, stemL, 16)), mat(0xd8d8d8, { metalness: 0.5 }));
    stem.position.z = cut + stemL / 2;
    body.add(stem);
    // a stripe along e1 over the face and down the ball, so the spin shows
    const stripe = new THREE.Mesh(new THREE.BoxGeometry(rc * 0.95, rc * 0.2, T.r1 * 0.04), mat(0x8a1020));
    stripe.position.set(rc * 0.5, 0, cut + T.r1 * 0.02);
    body.add(stripe);
    const band = new THREE.Mesh(new THREE.TorusGeometry(T.r1 * 1.002, T.r1 * 0.03, 8, 64, Math.PI / 2).rotateX(Math.PI / 2).rotateY(Math.PI / 2), mat(0x8a1020));
    body.add(band);
  } else {
    const tip = new THREE.Mesh(z(new THREE.SphereGeometry(T.r1, 24, 12, 0, 2 * Math.PI, Math.PI / 2, Math.PI / 2)), mat(0xd8d8d8, { metalness: 0.6 }));
    body.add(tip);
    const coneH = T.r2 - T.thickness / 2;
    const cone = new THREE.Mesh(z(new THREE.CylinderGeometry(T.radius, T.r1, coneH, 48, 1, true)), mat(0xd9a53c, { side: THREE.DoubleSide }));
    cone.position.z = coneH / 2;
    body.add(cone);
    const disc = new THREE.Mesh(z(new THREE.CylinderGeometry(T.radius, T.radius, T.thickness, 48)), mat(0xe8b84a));
    disc.position.z = T.r2;
    body.add(disc);
    const handle = new THREE.Mesh(z(new THREE.CylinderGeometry(T.radius * 0.14, T.radius * 0.14, T.handle, 16)), mat(0xd8d8d8, { metalness: 0.5 }));
    handle.position.z = T.r2 + T.thickness / 2 + T.handle / 2;
    body.add(handle);
    // the stripe along e1 on the top face and down the rim, so the spin q5 shows
    const stripe = new THREE.Mesh(new THREE.BoxGeometry(T.radius * 0.98, T.radius * 0.22, T.thickness * 0.12), mat(0x8a1020));
    stripe.position.set(T.radius * 0.49, 0, T.r2 + T.thickness * 0.5);
    body.add(stripe);
    const rim = new THREE.Mesh(new THREE.BoxGeometry(T.radius * 0.08, T.radius * 0.22, T.thickness * 1.02), mat(0x8a1020));
    rim.position.set(T.radius * 0.98, 0, T.r2);
    body.add(rim);
  }
  scene.add(body);
  // the contact point P = R - r1 n, from the scene's px, py, pz
  const contact = new THREE.Mesh(new THREE.SphereGeometry(S.extent * 0.012, 12, 8), mat(0xff3df2, { emissive: 0x660060 }));
  scene.add(contact);
  const m = new THREE.Matrix4();
  // the orientation C_E: from the paper's angles, or from the Euler
  // parameters of a quaternion run (interpolated component-wise, normalised)
  const orient = T.quaternion ? (() => {
    const k = ['q1', 'q2', 'z', 'qw', 'qx', 'qy', 'qz', 'px', 'py', 'pz'].map(ch);
    const q = new THREE.Quaternion(), o = new THREE.Vector3(), one = new THREE.Vector3(1, 1, 1);
    return () => {
      const [x, y, zr, qw, qx, qy, qz, px, py, pz] = k.map((i) => cur[i]);
      q.set(qx, qy, qz, qw).normalize();
      m.compose(o.set(x, y, zr), q, one);
      return [x, y, zr, px, py, pz];
    };
  })() : (() => {
    const k = ['q1', 'q2', 'z', 'q3', 'q4', 'q5', 'px', 'py', 'pz'].map(ch);
    return () => {
      const [x, y, zr, q3, q4, q5, px, py, pz] = k.map((i) => cur[i]);
      const c3 = Math.cos(q3), s3 = Math.sin(q3), c4 = Math.cos(q4), s4 = Math.sin(q4), c5 = Math.cos(q5), s5 = Math.sin(q5);
      // C_E = R1(q3) R2(q4) R3(q5): the paper's successive 1-2-3 rotations
      m.set(
        c4 * c5, -c4 * s5, s4, x,
        c3 * s5 + s3 * s4 * c5, c3 * c5 - s3 * s4 * s5, -s3 * c4, y,
        s3 * s5 - c3 * s4 * c5, s3 * c5 + c3 * s4 * s5, c3 * c4, zr,
        0, 0, 0, 1);
      return [x, y, zr, px, py, pz];
    };
  })();
  pose = () => {
    const [x, y, zr, px, py, pz] = orient();
    body.matrix.copy(m);
    body.matrixWorldNeedsUpdate = true;
    contact.position.set(px, py, pz);
    const e = m.elements; // column-major
    const M = [x + T.r2 * e[8], y + T.r2 * e[9], zr + T.r2 * e[10]];
    return { R: [e[12], e[13], e[14]], e1: [e[0], e[1], e[2]], e3: [e[8], e[9], e[10]], P: [px, py, pz], anchor: M };
  };
}

function buildPendulum() {
  const L = S.pendulum.lengths;
  const total = L.reduce((a, b) => a + b, 0);
  const rail = new THREE.Mesh(new THREE.BoxGeometry(S.pendulum.rail[1] - S.pendulum.rail[0], total * 0.015, total * 0.015), mat(0x8a8f99));
  rail.position.set((S.pendulum.rail[0] + S.pendulum.rail[1]) / 2, 0, 0);
  scene.add(rail);
  const cart = new THREE.Mesh(new THREE.BoxGeometry(total * 0.3, total * 0.14, total * 0.16), mat(0x3f7fd0));
  scene.add(cart);
  const links = [], bobs = [];
  for (let i = 0; i < L.length; i++) {
    const link = new THREE.Mesh(new THREE.CylinderGeometry(total * 0.012, total * 0.012, 1, 12), mat(0xd8d8d8, { metalness: 0.4 }));
    const bob = new THREE.Mesh(new THREE.SphereGeometry(total * 0.045, 20, 12), mat(i % 2 ? 0xffa229 : 0xff4136));
    scene.add(link); scene.add(bob);
    links.push(link); bobs.push(bob);
  }
  const kq = [ch('q0')].concat(L.map((_, i) => ch('q' + (i + 1))));
  const yAxis = new THREE.Vector3(0, 1, 0), d = new THREE.Vector3();
  pose = () => {
    let x = cur[kq[0]], y = 0;
    cart.position.set(x, 0, 0);
    const joints = [[x, y, 0]];
    for (let i = 0; i < L.length; i++) {
      const q = cur[kq[i + 1]];
      // each bob at the previous end plus l_i (sin q_i, -cos q_i)
      const nx = x + L[i] * Math.sin(q), ny = y - L[i] * Math.cos(q);
      d.set(nx - x, ny - y, 0).normalize();
      links[i].position.set((x + nx) / 2, (y + ny) / 2, 0);
      links[i].quaternion.setFromUnitVectors(yAxis, d);
      links[i].scale.set(1, L[i], 1);
      bobs[i].position.set(nx, ny, 0);
      x = nx; y = ny;
      joints.push([x, y, 0]);
    }
    return { joints, anchor: joints[joints.length - 1] };
  };
}

function buildGeneric() {
  const G = S.generic;
  const k = G.names.map(ch);
  const markers = G.names.map((_, i) => {
    const m = new THREE.Mesh(new THREE.SphereGeometry(0.12, 16, 10), mat(new THREE.Color().setHSL(i / G.names.length, 0.7, 0.55)));
    scene.add(m);
    const stem = new THREE.Mesh(new THREE.BoxGeometry(0.04, 2, 0.04), mat(0x555c6a));
    stem.position.set(i * G.spacing, 0, 0);
    scene.add(stem);
    return m;
  });
  pose = () => {
    const v = k.map((c, i) => cur[c] / G.scales[i]);
    markers.forEach((m, i) => m.position.set(i * G.spacing, v[i], 0));
    return { markers: v, anchor: [0, v[0], 0] };
  };
}

// The ground z = 0 under the scene's focus, with a grid.
function buildGround() {
  const size = 2 * S.extent;
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(size * 1.4, size * 1.4), mat(0x52606e, { roughness: 0.95 }));
  ground.position.set(S.focus[0], S.focus[1], 0);
  scene.add(ground);
  const grid = new THREE.GridHelper(size * 1.4, 28, 0x8a96a8, 0x6a7686);
  grid.rotateX(Math.PI / 2); // three's grid lies in x-z; the ground is x-y
  grid.position.set(S.focus[0], S.focus[1], 0.0005 * size);
  scene.add(grid);
}

function buildDisk() {
  const r = S.disk.r;
  buildGround();
  // the disk in frame C: its axis c2 along local y, its plane x-z
  const body = new THREE.Group();
  body.matrixAutoUpdate = false;
  const rim = new THREE.Mesh(new THREE.TorusGeometry(r * 0.96, r * 0.04, 12, 64).rotateX(Math.PI / 2), mat(0x2b2f36));
  const face = new THREE.Mesh(new THREE.CylinderGeometry(r * 0.93, r * 0.93, r * 0.05, 64), mat(0x3f7fd0, { side: THREE.DoubleSide }));
  const spoke = new THREE.Mesh(new THREE.BoxGeometry(r * 0.9, r * 0.07, r * 0.1), mat(0xff4136));
  spoke.position.x = r * 0.45;
  body.add(rim); body.add(face); body.add(spoke);
  scene.add(body);
  const k = ['q1', 'q2', 'q3', 'q4', 'q5'].map(ch);
  const m = new THREE.Matrix4(), a = new THREE.Matrix4();
  pose = () => {
    const [q1, q2, q3, x, y] = k.map((i) => cur[i]);
    // N_C = R3(q1) R1(q2) R2(q3); the centre is r b3 above the contact
    m.makeRotationZ(q1).multiply(a.makeRotationX(q2)).multiply(a.makeRotationY(q3));
    const b3 = [Math.sin(q1) * Math.sin(q2), -Math.cos(q1) * Math.sin(q2), Math.cos(q2)];
    const c = [x + r * b3[0], y + r * b3[1], r * b3[2]];
    m.setPosition(c[0], c[1], c[2]);
    body.matrix.copy(m);
    body.matrixWorldNeedsUpdate = true;
    const e = m.elements;
    return { centre: c, c1: [e[0], e[1], e[2]], c2: [e[4], e[5], e[6]], contact: [x, y, 0], anchor: c };
  };
}

// The rattleback's hull: the lower half of its body surface in body axes
// (b3 down), rings from the lowest point up to the deck z = 0 through O.
function hullGeometry(R) {
  const rings = 24, around = 64;
  const rho1 = R.a * R.a / R.c, rho2 = R.b * R.b / R.c;
  // ring i of `rings`, angle th: the ellipsoid by its polar angle from the
  // lowest point, the paraboloid z = c - x^2/(2 rho1) - y^2/(2 rho2) by its
  // fraction of the way to the deck
  const at = (i, th) => {
    const s = i / rings;
    if (R.surface === 'paraboloid') {
      const r = Math.sqrt(s);
      return [r * Math.cos(th) * Math.sqrt(2 * rho1 * R.c), r * Math.sin(th) * Math.sqrt(2 * rho2 * R.c), R.c * (1 - s)];
    }
    const phi = s * Math.PI / 2;
    return [R.a * Math.sin(phi) * Math.cos(th), R.b * Math.sin(phi) * Math.sin(th), R.c * Math.cos(phi)];
  };
  const pos = [], idx = [];
  for (let i = 0; i <= rings; i++) {
    for (let j = 0; j <= around; j++) pos.push(...at(i, (j / around) * 2 * Math.PI));
  }
  for (let i = 0; i < rings; i++) {
    for (let j = 0; j < around; j++) {
      const a = i * (around + 1) + j, b = a + 1, c = a + around + 1, d = c + 1;
      idx.push(a, c, b, b, c, d);
    }
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  g.setIndex(idx);
  g.computeVertexNormals();
  // the deck's half-axes: where the last ring is
  const e = at(rings, 0), f = at(rings, Math.PI / 2);
  return [g, Math.abs(e[0]), Math.abs(f[1])];
}

function buildRattleback() {
  const R = S.rattleback;
  buildGround();
  // the body in its own axes, origin at the surface's centre O
  const body = new THREE.Group();
  body.matrixAutoUpdate = false;
  const [hull, da, db] = hullGeometry(R);
  body.add(new THREE.Mesh(hull, mat(0xc9873a, { side: THREE.DoubleSide })));
  // the deck (z = 0, facing -b3: up at rest) and a stripe along b1 on it, so the yaw shows
  const deck = new THREE.Mesh(new THREE.CircleGeometry(1, 64), mat(0xe8c07a, { side: THREE.DoubleSide }));
  deck.scale.set(da, db, 1);
  body.add(deck);
  const stripe = new THREE.Mesh(new THREE.BoxGeometry(da * 0.9, db * 0.25, R.c * 0.08), mat(0x8a1020));
  stripe.position.set(da * 0.45, 0, -R.c * 0.04);
  body.add(stripe);
  // the mass centre G, h along b3 from O
  const g = new THREE.Mesh(new THREE.SphereGeometry(R.c * 0.2, 12, 8), mat(0x3f7fd0));
  g.position.set(0, 0, R.h);
  body.add(g);
  scene.add(body);
  const contact = new THREE.Mesh(new THREE.SphereGeometry(S.extent * 0.012, 12, 8), mat(0xff3df2, { emissive: 0x660060 }));
  scene.add(contact);
  const k = ['ox', 'oy', 'oz', 'qw', 'qx', 'qy', 'qz', 'cx', 'cy', 'cz'].map(ch);
  const q = new THREE.Quaternion(), o = new THREE.Vector3(), one = new THREE.Vector3(1, 1, 1);
  pose = () => {
    const [ox, oy, oz, qw, qx, qy, qz, cx, cy, cz] = k.map((i) => cur[i]);
    // the frames' quaternions interpolated component-wise, normalised
    q.set(qx, qy, qz, qw).normalize();
    o.set(ox, oy, oz);
    body.matrix.compose(o, q, one);
    body.matrixWorldNeedsUpdate = true;
    contact.position.set(cx, cy, cz);
    const e = body.matrix.elements; // column-major: the body's axes in the view
    // the anchor (what the test follows on the screen): the bow, a along b1
    const bow = [ox + R.a * e[0], oy + R.a * e[1], oz + R.a * e[2]];
    return { O: [ox, oy, oz], b1: [e[0], e[1], e[2]], b2: [e[4], e[5], e[6]], b3: [e[8], e[9], e[10]], contact: [cx, cy, cz], anchor: bow };
  };
}

({ top: buildTop, pendulum: buildPendulum, disk: buildDisk, rattleback: buildRattleback, generic: buildGeneric })[S.kind]();

// --- playback ------------------------------------------------------------
const readout = document.getElementById('readout');
const slider = document.getElementById('slider');
const playBtn = document.getElementById('play');
const speedSel = document.getElementById('speed');
const trailBox = document.getElementById('trail');
const probe = document.getElementById('probe');
let t = t0, playing = true, last = null;

// #t=SECONDS opens paused there; &play plays from there; &speed=X picks a speed
const hash = new URLSearchParams(location.hash.replace(/^#/, ''));
if (hash.has('t')) {
  const v = parseFloat(hash.get('t'));
  if (Number.isFinite(v)) t = Math.min(Math.max(v, t0), t1);
  playing = hash.has('play');
}
if (hash.has('speed')) {
  const v = hash.get('speed');
  if (![...speedSel.options].some((o) => o.value === v)) {
    const o = document.createElement('option');
    o.value = v; o.textContent = v + '×';
    speedSel.appendChild(o);
  }
  speedSel.value = v;
}
playBtn.textContent = playing ? 'pause' : 'play';

// ms from the start of navigation to the end of the first draw; the
// clock of the frame drawn
let firstDrawMs = null, clockMs = null;
function render() {
  const i = sample(t);
  const p = pose();
  if (trail) {
    trail.visible = trailBox.checked;
    trail.geometry.setDrawRange(0, i + 1);
  }
  renderer.render(scene, camera);
  let text = 't = ' + t.toFixed(3) + ' s of ' + t1.toFixed(3) + ' s\n';
  for (const r of S.readout) text += (r.label + ' = ').padStart(12) + (cur[ch(r.channel)] * r.scale).toFixed(r.digits) + ' ' + r.unit + '\n';
  if (phaseAt) text += '       phase = ' + PHASE_NAMES[phaseAt[i]] + '\n';
  readout.textContent = text.trimEnd();
  if (document.activeElement !== slider) slider.value = String(Math.round(t1 > t0 ? ((t - t0) / (t1 - t0)) * 10000 : 0));
  // where the moving body is on the screen, in CSS pixels (for the test)
  const a = new THREE.Vector3(...p.anchor).project(camera);
  const screen = [((a.x + 1) / 2) * window.innerWidth, ((1 - a.y) / 2) * window.innerHeight];
  if (firstDrawMs === null) firstDrawMs = performance.now();
  probe.textContent = JSON.stringify({ ready: true, t, frames: n, kind: S.kind, first_draw_ms: firstDrawMs, clock_ms: clockMs, play_from: playFrom, pose: p, screen, viewport: [window.innerWidth, window.innerHeight], errors: window.__viewErrors || [] });
}

// Draws only while playing or after a change (the camera, the slider, a
// button), so a paused view costs nothing.
let dirty = true;
const redraw = () => { dirty = true; };
// the page's clock when the current stretch of playing began, and t then
let playFrom = null;
function frame(now) {
  if (playing && last !== null) {
    if (playFrom === null) playFrom = { t, ms: last, speed: parseFloat(speedSel.value) };
    t += ((now - last) / 1000) * parseFloat(speedSel.value);
    if (t >= t1) { t = t1; playing = false; playBtn.textContent = 'play'; }
    dirty = true;
  }
  if (!playing) playFrom = null;
  last = now;
  clockMs = now;
  if (dirty) { dirty = false; render(); }
  requestAnimationFrame(frame);
}
controls.addEventListener('change', redraw);
speedSel.addEventListener('change', () => { playFrom = null; });
trailBox.addEventListener('change', redraw);

playBtn.addEventListener('click', () => {
  if (!playing && t >= t1) t = t0;
  playing = !playing;
  playBtn.textContent = playing ? 'pause' : 'play';
  redraw();
});
slider.addEventListener('input', () => { t = t0 + (parseInt(slider.value, 10) / 10000) * (t1 - t0); redraw(); });
document.getElementById('reset').addEventListener('click', () => { resetView(); redraw(); });
window.addEventListener('keydown', (e) => { if (e.code === 'Space' && e.target === document.body) { e.preventDefault(); playBtn.click(); } });
window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  redraw();
});
render();
requestAnimationFrame(frame);
