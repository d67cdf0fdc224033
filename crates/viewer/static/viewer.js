// spark-viewer's page: draws the latest frame the viewer sends over /ws with three.js.
// The server's world is z-up, x along the field (left goal at -x), y across it; the page keeps
// those axes (the camera's up is +z) so positions from the stream are used as they are.

import * as THREE from 'three';
import { OrbitControls } from '/vendor/three/OrbitControls.js';

// ---------------------------------------------------------------- the page's report
// Opened with ?report=1, the page posts a summary of what it draws to /report every half second
// (and any error that stops it), so that a test can check the page in any browser it can start
// on a URL, without a driver for that browser.
const reportMode = new URLSearchParams(location.search).has('report');
let reportInFlight = false;
function postReport(summary) {
  if (!reportMode || reportInFlight) return;
  reportInFlight = true;
  fetch('/report', { method: 'POST', body: JSON.stringify(summary), headers: { 'Content-Type': 'application/json' } })
    .catch(() => {})
    .finally(() => { reportInFlight = false; });
}
window.addEventListener('error', (event) => {
  reportInFlight = false;
  postReport({ error: String(event.message ?? event), userAgent: navigator.userAgent });
});

const TEAM_COLOUR = { left: 0x3b6cff, right: 0xe8392e, none: 0x9a9a9a };
const FIXED_COLOUR = { yellow: 0xf2d21b, red: 0xd01010, grey: 0x4a4a4a };

// ---------------------------------------------------------------- renderer, camera, lights
// What a frame costs is mostly per draw (three.js's work, and in software WebGL the browser's
// and the rasteriser's fixed cost of each draw, which it pays per instance of an instanced
// draw), not per pixel, so the page keeps draws few: the static field is four meshes, the ball
// one, all robots' parts one and all their number labels one: seven draw calls whatever the
// number of robots. No shadows; nothing allocated per frame but the frame's JSON.
const container = document.getElementById('view');

// The GPU's name; software renderers (SwiftShader, llvmpipe: headless browsers, machines
// without a GPU) draw without multisampling and at one pixel per CSS pixel, which is several
// times cheaper for them.
function glRenderer() {
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const name = gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER);
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return String(name);
  } catch (e) {
    return 'unknown';
  }
}
const gpu = glRenderer();
const software = /swiftshader|llvmpipe|software/i.test(gpu);
const renderer = new THREE.WebGLRenderer({ antialias: !software, stencil: false, powerPreference: 'high-performance' });
renderer.setPixelRatio(software ? 1 : Math.min(window.devicePixelRatio, 2));
container.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1f24);
const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 300);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = true;
controls.maxPolarAngle = Math.PI * 0.495;

const sky = new THREE.HemisphereLight(0xffffff, 0x335533, 1.6);
scene.add(sky);
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(-8, -12, 20);
scene.add(sun);

// The colour MeshLambertMaterial gives a flat surface of colour `hex` facing `normal` under the
// two lights above (three's Lambert: irradiance times colour over pi; the hemisphere light's
// direction is its position, the sun's from its target to it). The grass and the lines on it
// are drawn with this colour and MeshBasicMaterial: the same pixels for a much cheaper shader
// on the surface that covers most of the screen.
function litColour(hex, normal) {
  const toSun = sun.position.clone().sub(sun.target.position).normalize();
  const up = sky.position.clone().normalize();
  const hemi = sky.groundColor.clone().lerp(sky.color, 0.5 * normal.dot(up) + 0.5).multiplyScalar(sky.intensity);
  const direct = sun.color.clone().multiplyScalar(sun.intensity * Math.max(normal.dot(toSun), 0));
  return new THREE.Color(hex).multiply(hemi.add(direct)).multiplyScalar(1 / Math.PI);
}

function resize() {
  const w = container.clientWidth || window.innerWidth;
  const h = container.clientHeight || window.innerHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = '100%';
  renderer.domElement.style.height = '100%';
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

// An object that never moves: its matrix is computed once, not every frame.
function fixed(object) {
  object.updateMatrix();
  object.matrixAutoUpdate = false;
  return object;
}

// ---------------------------------------------------------------- the field
let field = { length: 30, width: 20, goal_width: 2.1, goal_depth: 0.6, goal_height: 0.8, ball_radius: 0.042 };
let fieldGroup = null;
let fieldKey = '';

// Pieces placed with a matrix and merged into one geometry (position, normal and a colour per
// vertex), so that a whole family of static pieces is one draw call.
class Merger {
  constructor() { this.pieces = []; }
  add(geometry, matrix, colour) {
    const g = (geometry.index ? geometry.toNonIndexed() : geometry.clone()).applyMatrix4(matrix);
    this.pieces.push({ g, colour: new THREE.Color(colour) });
  }
  geometry() {
    const n = this.pieces.reduce((sum, p) => sum + p.g.attributes.position.count, 0);
    const position = new Float32Array(3 * n), normal = new Float32Array(3 * n), colour = new Float32Array(3 * n);
    let at = 0;
    for (const { g, colour: c } of this.pieces) {
      position.set(g.attributes.position.array, 3 * at);
      normal.set(g.attributes.normal.array, 3 * at);
      for (let i = 0; i < g.attributes.position.count; i++) colour.set([c.r, c.g, c.b], 3 * (at + i));
      at += g.attributes.position.count;
      g.dispose();
    }
    const merged = new THREE.BufferGeometry();
    merged.setAttribute('position', new THREE.BufferAttribute(position, 3));
    merged.setAttribute('normal', new THREE.BufferAttribute(normal, 3));
    merged.setAttribute('color', new THREE.BufferAttribute(colour, 3));
    return merged;
  }
}
const place = (x, y, z, rz = 0) =>
  new THREE.Matrix4().compose(new THREE.Vector3(x, y, z), new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(0, 0, 1), rz), new THREE.Vector3(1, 1, 1));

function buildField(f) {
  const key = JSON.stringify(f);
  if (key === fieldKey) return;
  fieldKey = key;
  field = f;
  if (fieldGroup) {
    scene.remove(fieldGroup);
    fieldGroup.traverse((o) => o.geometry?.dispose());
  }
  const g = new THREE.Group();
  const L = f.length, W = f.width, hl = L / 2, hw = W / 2;
  const upward = new THREE.Vector3(0, 0, 1);
  // The grass and the white lines on it (5 cm strips, drawn after it, 3 mm above): one unlit
  // mesh. Each line is also a one-pixel GL line, since far away a strip is thinner than a
  // pixel and, without multisampling, would break up or vanish.
  const strips = new Merger();
  strips.add(new THREE.PlaneGeometry(L + 4, W + 4), new THREE.Matrix4(), litColour(0x2f7a32, upward));
  const linePoints = [];
  const lineStrip = (x1, y1, x2, y2) => {
    linePoints.push(x1, y1, 0.004, x2, y2, 0.004);
    const dx = x2 - x1, dy = y2 - y1;
    strips.add(new THREE.PlaneGeometry(Math.hypot(dx, dy) + 0.05, 0.05), place((x1 + x2) / 2, (y1 + y2) / 2, 0.003, Math.atan2(dy, dx)), 0xffffff);
  };
  // Outline, halfway line, centre circle and spot, penalty areas (1.8 m by 3.9 m as in the
  // rules of the 3D league's 30 x 20 field).
  lineStrip(-hl, -hw, hl, -hw); lineStrip(-hl, hw, hl, hw);
  lineStrip(-hl, -hw, -hl, hw); lineStrip(hl, -hw, hl, hw);
  lineStrip(0, -hw, 0, hw);
  strips.add(new THREE.RingGeometry(1.975, 2.025, 96), place(0, 0, 0.003), 0xffffff);
  for (let i = 0; i < 96; i++) {
    const a = (i / 96) * 2 * Math.PI, b = ((i + 1) / 96) * 2 * Math.PI;
    linePoints.push(2 * Math.cos(a), 2 * Math.sin(a), 0.004, 2 * Math.cos(b), 2 * Math.sin(b), 0.004);
  }
  strips.add(new THREE.CircleGeometry(0.06, 24), place(0, 0, 0.003), 0xffffff);
  const pa = 1.8, pw = 3.9 / 2;
  for (const s of [-1, 1]) {
    const x = s * hl, xi = s * (hl - pa);
    lineStrip(xi, -pw, xi, pw);
    lineStrip(x, -pw, xi, -pw);
    lineStrip(x, pw, xi, pw);
  }
  g.add(fixed(new THREE.Mesh(strips.geometry(), new THREE.MeshBasicMaterial({ vertexColors: true }))));
  const thinLines = new THREE.BufferGeometry();
  thinLines.setAttribute('position', new THREE.Float32BufferAttribute(linePoints, 3));
  g.add(fixed(new THREE.LineSegments(thinLines, new THREE.LineBasicMaterial({ color: 0xffffff }))));

  // Goals (posts and crossbar in the team's colour; the left team defends -x) and corner flags
  // (grey poles, cloth in the colour of the team whose half it is in): one lit mesh coloured
  // per vertex. The nets, see-through, are one more.
  const solid = new Merger();
  const nets = new Merger();
  const r = 0.05;
  const postGeometry = new THREE.CylinderGeometry(r, r, f.goal_height, 16).rotateX(Math.PI / 2);
  const barGeometry = new THREE.CylinderGeometry(r, r, f.goal_width + 2 * r, 16);
  const netGeometry = new THREE.BoxGeometry(f.goal_depth, f.goal_width, f.goal_height);
  for (const [s, team] of [[-1, 'left'], [1, 'right']]) {
    const x = s * (hl + r);
    for (const y of [-f.goal_width / 2 - r, f.goal_width / 2 + r]) solid.add(postGeometry, place(x, y, f.goal_height / 2), TEAM_COLOUR[team]);
    solid.add(barGeometry, place(x, 0, f.goal_height), TEAM_COLOUR[team]);
    nets.add(netGeometry, place(s * (hl + f.goal_depth / 2), 0, f.goal_height / 2), 0xffffff);
  }
  const flagPole = new THREE.CylinderGeometry(0.02, 0.02, 0.6, 8).rotateX(Math.PI / 2);
  const flagCloth = new THREE.BoxGeometry(0.02, 0.2, 0.12);
  for (const [sx, team] of [[-1, 'left'], [1, 'right']]) {
    for (const sy of [-1, 1]) {
      solid.add(flagPole, place(sx * hl, sy * hw, 0.3), 0xdddddd);
      solid.add(flagCloth, place(sx * hl, sy * (hw - 0.1), 0.54), TEAM_COLOUR[team]);
    }
  }
  g.add(fixed(new THREE.Mesh(solid.geometry(), new THREE.MeshLambertMaterial({ vertexColors: true }))));
  g.add(fixed(new THREE.Mesh(nets.geometry(),
    new THREE.MeshLambertMaterial({ color: 0xffffff, transparent: true, opacity: 0.25, side: THREE.DoubleSide, depthWrite: false, forceSinglePass: true }))));
  for (const geometry of [postGeometry, barGeometry, netGeometry, flagPole, flagCloth]) geometry.dispose();
  fixed(g);
  scene.add(g);
  fieldGroup = g;
}
buildField(field);

// ---------------------------------------------------------------- ball and robots
const ball = new THREE.Mesh(new THREE.SphereGeometry(1, 16, 10),
  new THREE.MeshLambertMaterial({ color: 0xfafafa, emissive: 0x222222 }));
ball.visible = false;
scene.add(ball);

// All robots' parts are one mesh, and all number labels another: two draw calls for any number
// of robots. Their vertices are placed in world coordinates here, once per frame from the
// viewer (about 5 500 vertices for 22 robots). Instancing would
// make fewer bytes to upload, but software WebGL (SwiftShader, in headless Chromium and on
// machines without a GPU) runs every instance as a draw of its own, with a draw's whole fixed
// cost: 500 instances cost it about as much as 500 draw calls. The primitives are coarse
// (parts are a few pixels on screen) and share their vertices; the faces' normals come from
// the fragment shader (flat shading), so no normals are uploaded and a box is 8 vertices.

// A primitive's vertices (x, y, z flat) and triangles, from a three.js geometry.
function template(geometry) {
  const positions = Float32Array.from(geometry.attributes.position.array);
  const count = geometry.attributes.position.count;
  const index = geometry.index ? Uint32Array.from(geometry.index.array) : Uint32Array.from({ length: count }, (_, i) => i);
  geometry.dispose();
  return { positions, count, index };
}
const unitBox = (() => {
  const corners = [];
  for (let i = 0; i < 8; i++) corners.push(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
  // Two triangles a face, counter-clockwise seen from outside.
  const index = [0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4, 2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5];
  return { positions: Float32Array.from(corners), count: 8, index: Uint32Array.from(index) };
})();
const unitSphere = template(new THREE.SphereGeometry(1, 8, 6)); // the head
// Joints, a few centimetres across (a pixel or two in the overview): an octahedron.
const smallSphere = (() => {
  const positions = Float32Array.from([1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1]);
  const index = [];
  for (const sx of [0, 1]) {
    for (const sy of [2, 3]) {
      for (const sz of [4, 5]) {
        // Counter-clockwise seen from outside: x, y, z when an even number of them point down.
        const odd = (sx + sy + sz - 6) % 2 === 1;
        index.push(...(odd ? [sx, sz, sy] : [sx, sy, sz]));
      }
    }
  }
  return { positions, count: 6, index: Uint32Array.from(index) };
})();
const capsules = new Map();
function capsuleTemplate(radius, length) {
  const key = `${radius}:${length}`;
  let t = capsules.get(key);
  if (!t) {
    // three's capsule runs along y, the server's along z.
    t = template(new THREE.CapsuleGeometry(radius, length, 2, 6).rotateX(Math.PI / 2));
    capsules.set(key, t);
  }
  return t;
}
const colours = new Map();
function partColour(part, team) {
  const hex = part.colour ? FIXED_COLOUR[part.colour] ?? 0x888888 : TEAM_COLOUR[team] ?? TEAM_COLOUR.none;
  let c = colours.get(hex);
  if (!c) {
    c = new THREE.Color(hex);
    colours.set(hex, c);
  }
  return c;
}

// A growable dynamic geometry: attributes of `sizes` floats per vertex, and an index.
class Dynamic {
  constructor(sizes, material, renderOrder = 0) {
    this.sizes = sizes;
    this.material = material;
    this.renderOrder = renderOrder;
    this.vertices = 0;
    this.indices = 0;
    this.mesh = null;
    this.reserve(1024, 2048);
  }
  // Room for `vertices` and `indices` (doubling, keeping what is there).
  reserve(vertices, indices) {
    if (this.mesh && vertices <= this.vertexRoom && indices <= this.indexRoom) return;
    this.vertexRoom = Math.max(vertices, 2 * (this.vertexRoom ?? 0));
    this.indexRoom = Math.max(indices, 2 * (this.indexRoom ?? 0));
    const geometry = new THREE.BufferGeometry();
    for (const [name, size] of Object.entries(this.sizes)) {
      const array = new Float32Array(size * this.vertexRoom);
      if (this.mesh) array.set(this.mesh.geometry.attributes[name].array);
      geometry.setAttribute(name, new THREE.BufferAttribute(array, size).setUsage(THREE.DynamicDrawUsage));
    }
    const index = new Uint32Array(this.indexRoom);
    if (this.mesh) {
      index.set(this.mesh.geometry.index.array);
      scene.remove(this.mesh);
      this.mesh.geometry.dispose();
    }
    geometry.setIndex(new THREE.BufferAttribute(index, 1).setUsage(THREE.DynamicDrawUsage));
    geometry.setDrawRange(0, this.indices);
    this.mesh = fixed(new THREE.Mesh(geometry, this.material));
    this.mesh.frustumCulled = false;
    this.mesh.renderOrder = this.renderOrder;
    scene.add(this.mesh);
    this.structureChanged = true;
  }
  attribute(name) { return this.mesh.geometry.attributes[name]; }
  // The frame's vertices and indices are written: draw that many, upload what changed.
  finish(names, structureChanged) {
    const geometry = this.mesh.geometry;
    geometry.setDrawRange(0, this.indices);
    for (const name of names) {
      const a = geometry.attributes[name];
      a.clearUpdateRanges();
      a.addUpdateRange(0, this.vertices * a.itemSize);
      a.needsUpdate = true;
    }
    if (structureChanged || this.structureChanged) {
      geometry.index.clearUpdateRanges();
      geometry.index.addUpdateRange(0, this.indices);
      geometry.index.needsUpdate = true;
      this.structureChanged = false;
    }
  }
}

const partMaterial = new THREE.MeshLambertMaterial({ vertexColors: true, flatShading: true });
const parts = new Dynamic({ position: 3, color: 3 }, partMaterial);
const drawnParts = []; // parts drawn per robot, for the probe
const drawnBoxes = []; // per robot, [its first box part, where that box's vertex 7 is], for the probe
let partKinds = new Array(0); // the template and colour of each part last frame
const partMatrix = new THREE.Matrix4();
const partPosition = new THREE.Vector3();
const partQuaternion = new THREE.Quaternion();
const partScale = new THREE.Vector3();

// The number labels: a quad per robot that faces the camera (in the vertex shader, from its
// centre and corner), showing its cell of a texture atlas of numbered discs drawn once per
// team and number.
const ATLAS = 8; // cells a side, 64 px each
const atlasCanvas = document.createElement('canvas');
atlasCanvas.width = atlasCanvas.height = ATLAS * 64;
const atlas = atlasCanvas.getContext('2d');
const atlasTexture = new THREE.CanvasTexture(atlasCanvas);
const atlasCells = new Map();
function labelCell(team, unum) {
  const key = `${team}${unum}`;
  let cell = atlasCells.get(key);
  if (cell === undefined) {
    if (atlasCells.size === ATLAS * ATLAS) {
      // Full (more kinds of label than any game has): start over.
      atlasCells.clear();
      atlas.clearRect(0, 0, atlasCanvas.width, atlasCanvas.height);
    }
    cell = atlasCells.size;
    atlasCells.set(key, cell);
    const x = (cell % ATLAS) * 64, y = Math.floor(cell / ATLAS) * 64;
    atlas.fillStyle = '#' + (TEAM_COLOUR[team] ?? TEAM_COLOUR.none).toString(16).padStart(6, '0');
    atlas.beginPath(); atlas.arc(x + 32, y + 32, 30, 0, 2 * Math.PI); atlas.fill();
    atlas.fillStyle = '#fff';
    atlas.font = 'bold 36px sans-serif';
    atlas.textAlign = 'center'; atlas.textBaseline = 'middle';
    atlas.fillText(unum == null ? '?' : String(unum), x + 32, y + 34);
    atlasTexture.needsUpdate = true;
  }
  return cell;
}
const labelMaterial = new THREE.ShaderMaterial({
  uniforms: { map: { value: atlasTexture }, size: { value: 0.25 }, cells: { value: ATLAS } },
  vertexShader: `
    attribute vec3 labelAt;
    attribute vec3 labelCorner; // x, y in -0.5..0.5; z the atlas cell
    uniform float size, cells;
    varying vec2 vUv;
    void main() {
      vec4 at = modelViewMatrix * vec4(labelAt, 1.0);
      at.xy += labelCorner.xy * size;
      gl_Position = projectionMatrix * at;
      float cell = labelCorner.z;
      vec2 origin = vec2(mod(cell, cells), cells - 1.0 - floor(cell / cells));
      vUv = (origin + labelCorner.xy + 0.5) / cells;
    }`,
  fragmentShader: `
    uniform sampler2D map;
    varying vec2 vUv;
    void main() {
      gl_FragColor = texture2D(map, vUv);
      #include <colorspace_fragment>
    }`,
  transparent: true,
  depthTest: false,
  depthWrite: false,
});
// three.js needs a position attribute to draw; the labels' is their centre.
const labels = new Dynamic({ position: 3, labelAt: 3, labelCorner: 3 }, labelMaterial, 1);
const CORNERS = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]];
const QUAD = [0, 1, 2, 0, 2, 3]; // a label's two triangles

function drawRobots(robots) {
  let partCount = 0, vertexCount = 0, indexCount = 0;
  for (const robot of robots) {
    for (const part of robot.parts) {
      const t = part.shape === 'box' ? unitBox : part.shape === 'sphere' ? (part.size[0] < 0.03 ? smallSphere : unitSphere) : capsuleTemplate(part.size[0], part.size[1]);
      vertexCount += t.count;
      indexCount += t.index.length;
      partCount++;
    }
  }
  parts.reserve(vertexCount, indexCount);
  if (partKinds.length < 2 * partCount) partKinds = new Array(4 * partCount); // two entries a part
  const position = parts.attribute('position').array, colour = parts.attribute('color').array;
  const index = parts.mesh.geometry.index.array;
  let v = 0, n = 0, k = 0, structureChanged = false;
  drawnParts.length = 0;
  drawnBoxes.length = 0;
  for (const robot of robots) {
    let box = null;
    for (let p = 0; p < robot.parts.length; p++) {
      const part = robot.parts[p];
      let t;
      if (part.shape === 'box') {
        t = unitBox;
        partScale.set(part.size[0], part.size[1], part.size[2]);
      } else if (part.shape === 'sphere') {
        t = part.size[0] < 0.03 ? smallSphere : unitSphere;
        partScale.setScalar(part.size[0]);
      } else {
        t = capsuleTemplate(part.size[0], part.size[1]);
        partScale.setScalar(1);
      }
      const c = partColour(part, robot.team);
      partPosition.set(part.pos[0], part.pos[1], part.pos[2]);
      partQuaternion.set(part.quat[0], part.quat[1], part.quat[2], part.quat[3]);
      const e = partMatrix.compose(partPosition, partQuaternion, partScale).elements;
      const src = t.positions;
      for (let i = 0; i < t.count; i++) {
        const x = src[3 * i], y = src[3 * i + 1], z = src[3 * i + 2], o = 3 * (v + i);
        position[o] = e[0] * x + e[4] * y + e[8] * z + e[12];
        position[o + 1] = e[1] * x + e[5] * y + e[9] * z + e[13];
        position[o + 2] = e[2] * x + e[6] * y + e[10] * z + e[14];
      }
      // Indices and colours only change with the parts' kinds (a robot joins, leaves, or
      // changes team): compare with last frame's.
      if (partKinds[k] !== t || partKinds[k + 1] !== c) {
        structureChanged = true;
        partKinds[k] = t;
        partKinds[k + 1] = c;
      }
      if (structureChanged) {
        for (let i = 0; i < t.count; i++) {
          const o = 3 * (v + i);
          colour[o] = c.r; colour[o + 1] = c.g; colour[o + 2] = c.b;
        }
        for (let i = 0; i < t.index.length; i++) index[n + i] = v + t.index[i];
      }
      // The corner (+x, +y, +z) of the first box, read back from the mesh by the probe.
      if (!box && t === unitBox) box = [p, 3 * (v + 7)];
      v += t.count;
      n += t.index.length;
      k += 2;
    }
    drawnParts.push(robot.parts.length);
    drawnBoxes.push(box);
  }
  if (partKinds[k] !== undefined) {
    // Fewer parts than last frame.
    structureChanged = true;
    partKinds[k] = undefined;
  }
  parts.vertices = v;
  parts.indices = n;
  parts.finish(structureChanged ? ['position', 'color'] : ['position'], structureChanged);

  labels.reserve(4 * robots.length, 6 * robots.length);
  const at = labels.attribute('labelAt').array, corner = labels.attribute('labelCorner').array;
  const centre = labels.attribute('position').array, quads = labels.mesh.geometry.index.array;
  for (let r = 0; r < robots.length; r++) {
    const robot = robots[r], cell = labelCell(robot.team, robot.unum);
    for (let j = 0; j < 4; j++) {
      const o = 3 * (4 * r + j);
      at[o] = centre[o] = robot.torso[0];
      at[o + 1] = centre[o + 1] = robot.torso[1];
      at[o + 2] = centre[o + 2] = robot.torso[2] + 0.4;
      corner[o] = CORNERS[j][0]; corner[o + 1] = CORNERS[j][1]; corner[o + 2] = cell;
    }
    for (let j = 0; j < 6; j++) quads[6 * r + j] = 4 * r + QUAD[j];
  }
  labels.vertices = 4 * robots.length;
  labels.indices = 6 * robots.length;
  labels.finish(['position', 'labelAt', 'labelCorner'], true);
}

// ---------------------------------------------------------------- cameras
let follow = null; // null, 'ball', or a robot key such as 'left7'
const robotPick = document.getElementById('robot-pick');

function setCamera(name) {
  const hl = field.length / 2, hw = field.width / 2;
  follow = null;
  robotPick.value = '';
  if (name === 'overview') {
    camera.position.set(0, -hw * 2.2, field.length * 0.68);
    controls.target.set(0, 0, 0);
  } else if (name === 'left-goal') {
    camera.position.set(-hl - 6, 0, 4);
    controls.target.set(-hl + 6, 0, 0);
  } else if (name === 'right-goal') {
    camera.position.set(hl + 6, 0, 4);
    controls.target.set(hl - 6, 0, 0);
  } else {
    follow = name;
    const at = followTarget();
    const from = at ?? new THREE.Vector3();
    controls.target.copy(from);
    camera.position.set(from.x - 3, from.y - 3, from.z + 2.5);
  }
  controls.update();
}

for (const button of document.querySelectorAll('[data-camera]')) {
  button.addEventListener('click', () => setCamera(button.dataset.camera));
}
robotPick.addEventListener('change', () => {
  if (robotPick.value) {
    const pick = robotPick.value;
    setCamera(pick);
    robotPick.value = pick;
  }
});

const followAt = new THREE.Vector3();
// Where the followed thing is (a vector reused every frame), or null.
function followTarget() {
  if (!latest?.scene || !follow) return null;
  if (follow === 'ball') {
    const b = latest.scene.ball;
    return b ? followAt.fromArray(b.pos) : null;
  }
  const robot = latest.scene.robots.find((r) => `${r.team}${r.unum}` === follow);
  return robot ? followAt.fromArray(robot.torso) : null;
}

let robotListKey = '';
function updateRobotList(robots) {
  const keys = robots.map((r) => `${r.team}${r.unum}`);
  const key = keys.join(',');
  if (key === robotListKey) return;
  robotListKey = key;
  const chosen = robotPick.value;
  robotPick.length = 1;
  robots.forEach((r) => {
    const option = document.createElement('option');
    option.value = `${r.team}${r.unum}`;
    option.textContent = `${r.team === 'left' ? 'Left' : r.team === 'right' ? 'Right' : '?'} ${r.unum ?? '?'}`;
    robotPick.appendChild(option);
  });
  robotPick.value = keys.includes(chosen) ? chosen : '';
}

setCamera('overview');

// ---------------------------------------------------------------- game state and playback
const el = (id) => document.getElementById(id);
const playback = el('playback');
const seek = el('seek');
let seeking = false;

function clock(t) {
  const m = Math.floor(t / 60), s = t - 60 * m;
  return `${m}:${s.toFixed(1).padStart(4, '0')}`;
}

function showStatus(text) {
  setText('status', text);
}

// Text is only written when it changed: a write makes the browser lay the page out again.
function setText(id, text) {
  const node = el(id);
  if (node.textContent !== text) node.textContent = text;
}

function drawGame(frame) {
  const status = frame.status ?? {};
  const s = frame.scene;
  let note = status.message ?? '';
  if (status.mode === 'live' && status.connected && !s) note = note || 'connected; waiting for the first full state';
  showStatus(note);
  if (s) {
    const g = s.game;
    setText('team-left', g.teams[0] || 'Left');
    setText('team-right', g.teams[1] || 'Right');
    setText('score', `${g.score[0]} : ${g.score[1]}`);
    setText('clock', clock(g.time));
    setText('half', g.half ? `half ${g.half}` : '');
    setText('play-mode', s.play_mode);
  }
  const log = status.log;
  playback.hidden = !log;
  if (log) {
    setText('play', log.playing ? 'Pause' : 'Play');
    seek.max = String(log.duration);
    if (!seeking) seek.value = String(log.position);
    setText('position', `${log.position.toFixed(1)} / ${log.duration.toFixed(1)} s`);
    const speed = String(log.speed);
    if ([...el('speed').options].some((o) => o.value === speed)) el('speed').value = speed;
  }
}

function control(command) {
  fetch('/control', { method: 'POST', body: command }).catch(() => {});
}
el('play').addEventListener('click', () => control(latest?.status?.log?.playing ? 'pause' : 'play'));
el('speed').addEventListener('change', () => control(`speed ${el('speed').value}`));
seek.addEventListener('input', () => { seeking = true; control(`seek ${seek.value}`); });
seek.addEventListener('change', () => { seeking = false; control(`seek ${seek.value}`); });

// ---------------------------------------------------------------- the feed
// Frames are kept as text and only the newest is read, once per drawn frame: when the stream
// runs faster than the screen (a sync-mode server) the others are never parsed.
let latest = null;
let pendingText = null;
let parseMs = 0; // time spent reading frames' JSON, in total
let received = 0;
let socketOpen = false;

function connect() {
  const socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onopen = () => { socketOpen = true; };
  socket.onmessage = (event) => {
    if (typeof event.data === 'string') {
      pendingText = event.data;
      received++;
    }
  };
  socket.onclose = () => {
    socketOpen = false;
    showStatus('lost the connection to spark-viewer; reconnecting');
    setTimeout(connect, 1000);
  };
}
connect();

// ---------------------------------------------------------------- drawing loop and probe
let frames = 0, fps = 0, fpsFrames = 0, fpsSince = performance.now();
const probe = el('probe');
let probeAt = 0;

let renderMs = 0; // of which three.js rendering
let drawMs = 0; // the page's own work in frames (applying a frame and rendering), in total

function animate(now) {
  requestAnimationFrame(animate);
  const workStart = performance.now();
  let fresh = false;
  if (pendingText !== null) {
    try {
      latest = JSON.parse(pendingText);
      fresh = true;
    } catch (e) {
      showStatus(`a frame from the viewer could not be read: ${e}`);
    }
    pendingText = null;
    parseMs += performance.now() - workStart;
  }
  if (fresh && latest) {
    drawGame(latest);
    const s = latest.scene;
    if (s) {
      buildField(s.field);
      if (s.ball) {
        ball.visible = true;
        ball.position.set(s.ball.pos[0], s.ball.pos[1], s.ball.pos[2]);
        ball.scale.setScalar(s.ball.radius);
      } else {
        ball.visible = false;
      }
      drawRobots(s.robots);
      updateRobotList(s.robots);
    }
  }
  if (follow) {
    const at = followTarget();
    if (at) {
      camera.position.add(at).sub(controls.target);
      controls.target.copy(at);
    }
  }
  controls.update();
  const renderStart = performance.now();
  renderer.render(scene, camera);
  renderMs += performance.now() - renderStart;
  drawMs += performance.now() - workStart;
  frames++;
  fpsFrames++;
  if (now - fpsSince >= 1000) {
    fps = (fpsFrames * 1000) / (now - fpsSince);
    fpsFrames = 0;
    fpsSince = now;
    setText('fps', `${fps.toFixed(0)} fps`);
  }
  // What the page draws, for tests driving a headless browser (read off the three.js objects,
  // not the JSON, so that it checks the drawing code too).
  if (now - probeAt >= 200) {
    probeAt = now;
    const summary = drawnSummary(now);
    probe.textContent = JSON.stringify(summary);
    if (reportMode && now - reportAt >= 500) {
      reportAt = now;
      summary.pixels = samplePixels();
      postReport(summary);
    }
  }
}

let reportAt = 0;
const pixel = new Uint8Array(4);
// Colours of what was just drawn, read back from the drawing buffer (still valid in the task
// that rendered it): five points across the canvas on a line a third of the way up, which
// shows the field in the overview. Tells a test that WebGL really drew, not only that it exists.
function samplePixels() {
  const gl = renderer.getContext();
  const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
  const colours = [];
  for (let i = 1; i <= 5; i++) {
    gl.readPixels(Math.floor((w * i) / 6), Math.floor(h / 3), 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    colours.push([pixel[0], pixel[1], pixel[2]]);
  }
  return colours;
}
// The page's work per frame over the last second: totals at the window's start.
let windowStart = { at: performance.now(), frames: 0, drawMs: 0 };
let workPerFrameMs = 0;

// Objects in the scene graph (what three.js walks every frame).
function objectCount() {
  let n = 0;
  scene.traverse(() => { n++; });
  return n;
}

function drawnSummary(now) {
  if (now - windowStart.at >= 1000) {
    workPerFrameMs = (drawMs - windowStart.drawMs) / Math.max(frames - windowStart.frames, 1);
    windowStart = { at: now, frames, drawMs };
  }
  const robots = latest?.scene?.robots ?? [];
  return {
    t: now, frames, fps, workPerFrameMs, drawMs, renderMs, parseMs, received, socketOpen,
    gpu, webgl2: renderer.capabilities.isWebGL2, drawCalls: renderer.info.render.calls,
    triangles: renderer.info.render.triangles, objects: objectCount(),
    size: [renderer.domElement.width, renderer.domElement.height],
    userAgent: navigator.userAgent,
    camera: camera.position.toArray(), target: controls.target.toArray(), follow,
    ball: ball.visible ? ball.position.toArray() : null,
    // Each robot's torso as placed (its label sits 0.4 m above it) and its parts drawn.
    robots: robots.map((r, i) => {
      const o = labels.attribute('labelAt');
      const box = drawnBoxes[i], at = parts.attribute('position').array;
      return {
        team: r.team, unum: r.unum, torso: [o.getX(4 * i), o.getY(4 * i), o.getZ(4 * i) - 0.4], parts: drawnParts[i],
        boxCorner: box && { part: box[0], at: [at[box[1]], at[box[1] + 1], at[box[1] + 2]] },
      };
    }),
  };
}
requestAnimationFrame(animate);
