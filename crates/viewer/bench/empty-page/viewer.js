// A stand-in for spark-viewer's page that draws nothing but the background, to measure the
// browser's own frame-rate limit on a machine: `spark-viewer --page-dir` with this directory
// (the frame-rate measurement's `VIEWER_PAGE_DIR`, see docs/viewer.md). It reads each frame as
// the real page does and writes the same probe (frames drawn, the robots of the latest frame)
// so that the same measurement runs on it; every animation frame calls renderer.render once.
import * as THREE from 'three';

const renderer = new THREE.WebGLRenderer({ antialias: false, stencil: false });
renderer.setPixelRatio(1);
const container = document.getElementById('view');
container.appendChild(renderer.domElement);
renderer.setSize(container.clientWidth || innerWidth, container.clientHeight || innerHeight);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1f24);
const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 300);

let pendingText = null;
let latest = null;
const socket = new WebSocket(`ws://${location.host}/ws`);
socket.onmessage = (event) => { pendingText = event.data; };

let frames = 0, drawMs = 0, renderMs = 0, parseMs = 0;
const probe = document.getElementById('probe');
function animate(now) {
  requestAnimationFrame(animate);
  const start = performance.now();
  if (pendingText !== null) {
    latest = JSON.parse(pendingText);
    pendingText = null;
    parseMs += performance.now() - start;
  }
  const renderStart = performance.now();
  renderer.render(scene, camera);
  renderMs += performance.now() - renderStart;
  drawMs += performance.now() - start;
  frames++;
  const robots = latest?.scene?.robots ?? [];
  probe.textContent = JSON.stringify({
    t: now, frames, drawMs, renderMs, parseMs,
    drawCalls: renderer.info.render.calls, triangles: renderer.info.render.triangles,
    size: [renderer.domElement.width, renderer.domElement.height], gpu: 'empty page',
    robots: robots.map((r) => ({ team: r.team, unum: r.unum })),
  });
}
requestAnimationFrame(animate);
