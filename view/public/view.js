// The page: a three.js scene with the blob's skeleton posed by the latest line and the rig's
// cameras, a panel with the stream's numbers, and a banner whenever the view is not live (no lines
// for the stale time, or no connection to mocap-view). Test hook: window.mocapView.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const kCameraColours = [0x4fc3f7, 0xffb74d, 0xba68c8, 0x81c784];
const kFrustumDepthM = 0.35;
const kStatusTimeoutMs = 2000;  // mocap-view sends a status every 250 ms
const kFrameLog = 8192;

const el = (id) => document.getElementById(id);
const nowMs = () => performance.timeOrigin + performance.now();

const container = el('scene');
// Multisampling only on a GPU: with it a software renderer (SwiftShader, llvmpipe) spends about
// twice the time on each frame of the body.
function softwareRenderer() {
  const gl = document.createElement('canvas').getContext('webgl2');
  const info = gl && gl.getExtension('WEBGL_debug_renderer_info');
  const name = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : '';
  gl?.getExtension('WEBGL_lose_context')?.loseContext();
  return /SwiftShader|llvmpipe|softpipe|Software/i.test(name);
}
const renderer = new THREE.WebGLRenderer({ antialias: !softwareRenderer() });
renderer.setPixelRatio(window.devicePixelRatio);
container.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x15181c);
const view = new THREE.PerspectiveCamera(45, 1, 0.01, 100);
const controls = new OrbitControls(view, renderer.domElement);
// Frames are drawn on demand (a new pose, a moved view, a changed state), not on every tick: the
// idle page leaves the CPU to the drawing of poses, which matters for a software renderer.
let needsRender = true;
controls.addEventListener('change', () => { needsRender = true; });
addLights();

let model = null;
let joints = [];        // THREE.Object3D per blob joint, parents first
let rootJoint = -1;     // the joint the line's root moves (the first root, as mocapd --bvh)
let boneLines = null;   // one segment per joint with a parent, and an end bone per leaf
let leafEnds = [];      // [joint index, THREE.Vector3 end in the joint's frame]
let activeMarkers = []; // [joint index, mesh]
let skeletonMaterials = [];
let bodyBones = [];     // [joint index, the body's bone of the same name]
let bodyMaterial = null;
let pendingLine = null; // the newest line not yet drawn
let pendingRecvMs = 0;
let drawnLine = null;
let received = 0, skipped = 0, drawnCount = 0;
const frameLog = [];
let status = null, statusAtMs = 0;
let socket = null, connected = false;
let lineRateHz = null, lastRateSample = null;
let renderFrames = [], drawnFrames = [];

function addLights() {
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2.0));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(1, 3, 2);
  scene.add(sun);
}

// The skinned body: its bones carry the blob's joint names and rest offsets (no rest rotations),
// so each frame copies the joints' local transforms onto them. Calls done() once it is drawn or
// has failed.
function loadBody(m, done) {
  bodyBones = [];
  new GLTFLoader().load('/body.glb', (gltf) => {
    if (model !== m) return;  // a newer model arrived meanwhile
    // The loader strips '.', ':', '/' and brackets from node names ("upperarm01.L" → "upperarm01L").
    const byName = new Map(m.joints.map((j, i) => [THREE.PropertyBinding.sanitizeNodeName(j.name), i]));
    let mesh = null;
    gltf.scene.traverse((o) => {
      if (o.isSkinnedMesh) mesh = o;
      if (o.isBone && byName.has(o.name)) bodyBones.push([byName.get(o.name), o]);
    });
    if (mesh === null) {
      el('model').textContent += ' — the body file has no skinned mesh';
      return done();
    }
    bodyMaterial = new THREE.MeshLambertMaterial({ color: 0x8a9bb0, transparent: true });
    mesh.material = bodyMaterial;
    mesh.frustumCulled = false;
    scene.add(gltf.scene);
    updateSkeleton();
    needsRender = true;
    done();
  }, undefined, (error) => {
    el('model').textContent += ` — the body did not load (${error.message || error})`;
    done();
  });
}

function buildModel(m) {
  if (model !== null) {  // a reconnect to a new mocap-view: rebuild
    scene.clear();
    addLights();
  }
  model = m;
  joints = m.joints.map((j) => {
    const o = new THREE.Object3D();
    o.name = j.name;
    o.position.fromArray(j.offset_m);
    return o;
  });
  rootJoint = m.joints.findIndex((j) => j.parent < 0);
  m.joints.forEach((j, i) => (j.parent < 0 ? scene : joints[j.parent]).add(joints[i]));
  const children = m.joints.map(() => 0);
  m.joints.forEach((j) => { if (j.parent >= 0) children[j.parent] += 1; });
  leafEnds = [];
  m.joints.forEach((j, i) => {
    const d = new THREE.Vector3().fromArray(j.rest_bone_direction);
    if (children[i] === 0 && d.lengthSq() > 0) leafEnds.push([i, d.normalize().multiplyScalar(0.05)]);
  });
  const segments = m.joints.filter((j) => j.parent >= 0).length + leafEnds.length;
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(segments * 6), 3));
  // Drawn over the body (no depth test), so the skeleton shows through it.
  const lineMaterial = new THREE.LineBasicMaterial({ color: 0xe8edf2, transparent: true, depthTest: false });
  boneLines = new THREE.LineSegments(geometry, lineMaterial);
  boneLines.frustumCulled = false;
  boneLines.renderOrder = 1;
  scene.add(boneLines);
  const ball = new THREE.SphereGeometry(0.018, 16, 12);
  const activeMaterial = new THREE.MeshLambertMaterial({ color: 0xff7043, transparent: true, depthTest: false });
  activeMarkers = [];
  m.joints.forEach((j, i) => {
    if (!j.active) return;
    const s = new THREE.Mesh(ball, activeMaterial);
    s.renderOrder = 2;
    joints[i].add(s);
    activeMarkers.push([i, s]);
  });
  skeletonMaterials = [lineMaterial, activeMaterial];

  scene.updateMatrixWorld(true);
  const rest = new THREE.Box3();
  joints.forEach((o) => rest.expandByPoint(o.getWorldPosition(new THREE.Vector3())));
  const centre = rest.getCenter(new THREE.Vector3());
  const grid = new THREE.GridHelper(6, 24, 0x3a4350, 0x262c34);
  grid.position.set(centre.x, rest.min.y, centre.z);
  scene.add(grid);

  const all = rest.clone();
  el('cameras').innerHTML = '';
  m.cameras.forEach((c, i) => all.expandByPoint(addCamera(c, kCameraColours[i % kCameraColours.length], i)));
  // From the actor's front, above, far enough back for the skeleton and every camera.
  const sphere = all.getBoundingSphere(new THREE.Sphere());
  const distance = (0.85 * sphere.radius) / Math.sin((view.fov * Math.PI) / 360);
  controls.target.copy(sphere.center);
  view.position.copy(sphere.center).add(new THREE.Vector3(0.25, 0.5, 1).normalize().multiplyScalar(distance));
  controls.update();
  bodyMaterial = null;
  // Ready to draw: a replay starts playing for the first page that says so.
  const ready = () => { if (socket !== null && socket.readyState === WebSocket.OPEN) socket.send('{"type":"ready"}'); };
  if (m.body) loadBody(m, ready);
  else ready();
  updateSkeleton();
  needsRender = true;
  el('model').textContent = `${m.joints.length} joints (${m.joints.filter((j) => j.active).length} in the pose), ` +
    `${m.cameras.length} cameras, ${m.pose_encoding}, protocol ${m.protocol || '?'}, blob format ${m.format_version}` +
    (m.pose_encoding === 'rot6d' ? '' : ' — its lines carry bone directions, not rotations: the skeleton stays at rest');
  el('source').textContent = m.source;
}

// Draws camera c's frustum (OpenCV pinhole: x right, y down, looking along +z) and returns its centre.
function addCamera(c, colour, index) {
  const R = c.camera_from_world;  // [R | t], row-major 3×4
  const rt = (v) => new THREE.Vector3(  // world = Rᵀ (v − t)
    R[0] * (v[0] - R[3]) + R[4] * (v[1] - R[7]) + R[8] * (v[2] - R[11]),
    R[1] * (v[0] - R[3]) + R[5] * (v[1] - R[7]) + R[9] * (v[2] - R[11]),
    R[2] * (v[0] - R[3]) + R[6] * (v[1] - R[7]) + R[10] * (v[2] - R[11]));
  const K = c.matrix;
  const pixel = (u, v) => [(u - K[2]) / K[0] * kFrustumDepthM, (v - K[5]) / K[4] * kFrustumDepthM, kFrustumDepthM];
  const centre = rt([0, 0, 0]);
  const corners = [pixel(0, 0), pixel(c.width_px, 0), pixel(c.width_px, c.height_px), pixel(0, c.height_px)].map(rt);
  const top = rt(pixel(c.width_px / 2, -0.15 * c.height_px));  // a tick on the image's top edge
  const points = [];
  corners.forEach((p, i) => points.push(centre, p, p, corners[(i + 1) % 4]));
  points.push(corners[0], top, top, corners[1]);
  const frustum = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(points),
                                         new THREE.LineBasicMaterial({ color: colour }));
  scene.add(frustum);
  const label = makeLabel(c.name, colour);
  label.position.copy(centre).add(new THREE.Vector3(0, 0.08, 0));
  scene.add(label);
  const row = document.createElement('div');
  const hex = `#${colour.toString(16).padStart(6, '0')}`;
  row.innerHTML = `<div><span style="color:${hex}">■</span> ${c.name} <span class="muted">${c.width_px}×${c.height_px}</span>` +
    `<span style="float:right" id="residual${index}">–</span></div><div class="bar"><div id="bar${index}" style="width:0;background:${hex}"></div></div>`;
  el('cameras').appendChild(row);
  return centre;
}

function makeLabel(text, colour) {
  const canvas = document.createElement('canvas');
  canvas.width = 256;
  canvas.height = 64;
  const g = canvas.getContext('2d');
  g.font = 'bold 36px sans-serif';
  g.fillStyle = `#${colour.toString(16).padStart(6, '0')}`;
  g.textAlign = 'center';
  g.fillText(text, 128, 44);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(canvas), depthTest: false }));
  sprite.scale.set(0.6, 0.15, 1);
  return sprite;
}

const yAxis = new THREE.Vector3(0, 1, 0);

// Poses the joints from a line: each active joint's rotation relative to its parent (w x y z),
// identity for the others; the first root at the line's root position, turned by its yaw about +Y.
function applyLine(line) {
  const byName = new Map();
  for (const j of line.joints || []) if (Array.isArray(j.q)) byName.set(j.name, j.q);
  model.joints.forEach((j, i) => {
    const q = byName.get(j.name);
    if (q) joints[i].quaternion.set(q[1], q[2], q[3], q[0]).normalize();
    else joints[i].quaternion.identity();
    joints[i].position.fromArray(j.offset_m);
  });
  if (rootJoint >= 0 && line.root) {
    const o = joints[rootJoint];
    o.position.fromArray(line.root.position_m);
    const turn = new THREE.Quaternion().setFromAxisAngle(yAxis, (line.root.yaw_deg * Math.PI) / 180);
    o.quaternion.premultiply(turn);
  }
  updateSkeleton();
}

function updateSkeleton() {
  for (const [i, bone] of bodyBones) {
    bone.position.copy(joints[i].position);
    bone.quaternion.copy(joints[i].quaternion);
  }
  scene.updateMatrixWorld(true);
  const pos = boneLines.geometry.attributes.position;
  const a = new THREE.Vector3(), b = new THREE.Vector3();
  let k = 0;
  model.joints.forEach((j, i) => {
    if (j.parent < 0) return;
    joints[j.parent].getWorldPosition(a);
    joints[i].getWorldPosition(b);
    pos.setXYZ(k++, a.x, a.y, a.z);
    pos.setXYZ(k++, b.x, b.y, b.z);
  });
  for (const [i, end] of leafEnds) {
    joints[i].getWorldPosition(a);
    b.copy(end).applyMatrix4(joints[i].matrixWorld);
    pos.setXYZ(k++, a.x, a.y, a.z);
    pos.setXYZ(k++, b.x, b.y, b.z);
  }
  pos.needsUpdate = true;
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  socket = ws;
  ws.onopen = () => { connected = true; statusAtMs = nowMs(); };
  ws.onclose = () => {
    if (socket !== ws) return;
    connected = false;
    setTimeout(connect, 1000);
  };
  ws.onerror = () => ws.close();
  ws.onmessage = (event) => {
    const msg = JSON.parse(event.data);
    if (msg.type === 'model') {
      buildModel(msg);
    } else if (msg.type === 'status') {
      // The line rate on mocap-view's clock: a page that is slow to read its messages gets them
      // in bursts.
      if (lastRateSample === null || msg.now_ms < lastRateSample.t || msg.lines < lastRateSample.lines) {
        lastRateSample = { t: msg.now_ms, lines: msg.lines };
      } else if (msg.now_ms > lastRateSample.t + 900) {
        lineRateHz = ((msg.lines - lastRateSample.lines) * 1000) / (msg.now_ms - lastRateSample.t);
        lastRateSample = { t: msg.now_ms, lines: msg.lines };
      }
      const t = nowMs();
      status = msg;
      statusAtMs = t;
    } else if (msg.type === 'pose') {
      received += 1;
      if (pendingLine !== null) skipped += 1;  // replaced before it was drawn: only the latest counts
      pendingLine = msg.line;
      pendingRecvMs = msg.recv_ms;
      // A line newer than the last status is fresh; the last line that a (re)connected page is
      // sent first is not, and must not make a stopped stream look live.
      if (status !== null && msg.recv_ms > status.now_ms) {
        status.since_last_ms = 0;
        status.now_ms = msg.recv_ms;
        statusAtMs = nowMs();
      }
    }
  };
}

// 'disconnected' | 'waiting' | 'stopped' | 'live', and the banner's words.
function viewState() {
  const t = nowMs();
  if (!connected || t - statusAtMs > kStatusTimeoutMs)
    return { state: 'disconnected', text: 'disconnected — no connection to mocap-view, retrying' };
  if (model === null || status === null) return { state: 'waiting', text: 'connecting' };
  if (status.since_last_ms === null) return { state: 'waiting', text: `waiting for lines from ${model.source}` };
  const age = (status.since_last_ms + t - statusAtMs) / 1000;
  if (age > model.stale_s)
    return { state: 'stopped', text: `stopped — no data for ${age.toFixed(1)} s${status.ended ? ' (the replay ended)' : ''}` };
  return { state: 'live', text: 'live' };
}

const fmt = (v, digits) => (typeof v === 'number' && Number.isFinite(v) ? v.toFixed(digits) : '–');

function updatePanel(s) {
  el('state').className = s.state;
  el('state').textContent = s.state === 'live' ? 'LIVE' : s.text;
  const banner = el('banner');
  banner.className = s.state === 'live' ? '' : s.state;
  banner.textContent = s.state === 'live' ? '' : s.text;
  const dim = s.state === 'live' ? 1 : 0.35;
  if (skeletonMaterials.length > 0 && skeletonMaterials[0].opacity !== dim) needsRender = true;
  for (const mat of skeletonMaterials) mat.opacity = dim;
  if (bodyMaterial !== null) bodyMaterial.opacity = 0.9 * dim;
  const line = drawnLine;
  if (line !== null) {
    el('sequence').textContent = line.sequence;
    el('status').textContent = line.status + (line.reason ? ` (${line.reason})` : '');
    el('confidence').textContent = fmt(line.confidence, 3);
    el('latency').textContent = typeof line.latency_us === 'number' ? `${(line.latency_us / 1000).toFixed(2)} ms` : '–';
    el('root').textContent = line.root ? line.root.position_m.map((v) => v.toFixed(3)).join(', ') + ' m' : 'not estimated';
    el('yaw').textContent = line.root ? `${fmt(line.root.yaw_deg, 1)}°` : '–';
    (line.camera_residual || []).forEach((r, i) => {
      const text = el(`residual${i}`), bar = el(`bar${i}`);
      if (text === null) return;
      text.textContent = fmt(r, 2);
      bar.style.width = `${Math.min(100, (100 * (r || 0)) / 5)}%`;
    });
  }
  if (status !== null) {
    const drops = Object.entries(status.statuses).filter(([k]) => k !== 'ok');
    el('rate').textContent = lineRateHz === null ? '–' : `${lineRateHz.toFixed(1)} Hz`;
    el('lines').textContent = status.lines;
    el('drops').textContent = drops.length === 0 ? '0' : drops.map(([k, v]) => `${k} ${v}`).join(', ');
    el('gaps').textContent = status.sequence_gaps;
    el('bad').textContent = status.bad_lines;
  }
  el('drawn').textContent = `${rateOf(drawnFrames).toFixed(1)} /s (${skipped} skipped)`;
  el('fps').textContent = `${rateOf(renderFrames).toFixed(1)} fps`;
}

function rateOf(times) {
  const t = performance.now();
  while (times.length > 0 && times[0] < t - 1000) times.shift();
  return times.length;
}

function resize() {
  const w = container.clientWidth, h = container.clientHeight;
  renderer.setSize(w, h, false);
  view.aspect = w / Math.max(1, h);
  view.updateProjectionMatrix();
  needsRender = true;
}
window.addEventListener('resize', resize);

let lastPanelMs = 0;
function frame(timestamp) {
  requestAnimationFrame(frame);
  // The first tick after a pose was drawn: the compositor has taken that frame by now.
  const last = frameLog[frameLog.length - 1];
  if (last !== undefined && last.next_frame_ms === null) last.next_frame_ms = nowMs();
  if (model !== null && pendingLine !== null) {
    const line = pendingLine, recv = pendingRecvMs;
    pendingLine = null;
    if (line.status === 'ok') applyLine(line);
    drawnLine = line;
    drawnCount += 1;
    drawnFrames.push(performance.now());
    renderer.render(scene, view);
    needsRender = false;
    renderFrames.push(performance.now());
    if (frameLog.length === kFrameLog) frameLog.shift();
    frameLog.push({ sequence: line.sequence, sent_ms: line.sent_ms ?? null, recv_ms: recv,
                    raf_ms: performance.timeOrigin + timestamp, drawn_ms: nowMs(), next_frame_ms: null });
  } else if (needsRender) {
    renderer.render(scene, view);
    needsRender = false;
    renderFrames.push(performance.now());
  }
  if (timestamp - lastPanelMs > 100) {
    lastPanelMs = timestamp;
    updatePanel(viewState());
  }
}

resize();
connect();
requestAnimationFrame(frame);

window.mocapView = {
  // The drawn pose: its line's sequence and every joint's world position (m) in the scene.
  jointPositions() {
    if (model === null || drawnLine === null) return null;
    const v = new THREE.Vector3();
    return { sequence: drawnLine.sequence, positions: joints.map((o) => [o.name, ...o.getWorldPosition(v).toArray()]) };
  },
  drawnLine: () => drawnLine,
  state: () => viewState(),
  bannerText: () => el('banner').textContent,
  bodyLoaded: () => bodyBones.length > 0,
  // The body's bones in the drawn pose: [[joint name, x, y, z], ...] (m, world).
  bodyBonePositions() {
    const v = new THREE.Vector3();
    return bodyBones.map(([i, bone]) => [model.joints[i].name, ...bone.getWorldPosition(v).toArray()]);
  },
  counts: () => ({ received, skipped, drawn: drawnCount }),
  frames: () => frameLog.slice(),
  clearFrames() { frameLog.length = 0; },
  glRenderer() {
    const gl = renderer.getContext();
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  },
};
