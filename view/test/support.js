// What the view's tests share: starting mocap-view, free ports, and the joints' world positions
// computed from a pose line and the body's joint file (data/mesh/*_joints.json: each joint's rest
// head in world metres), independently of the page, its three.js scene and the blob reader.
'use strict';

const { spawn } = require('child_process');
const fs = require('fs');
const net = require('net');
const path = require('path');

const kView = path.join(__dirname, '..', 'bin', 'mocap-view');
const kDataDir = path.join(__dirname, '..', '..', 'data');

function fixture() {
  const dir = process.env.MOCAP_VIEW_FIXTURE;
  if (!dir || !fs.existsSync(path.join(dir, 'poses.jsonl')))
    throw new Error('MOCAP_VIEW_FIXTURE must name the folder view/test/make_fixture.sh wrote');
  return { dir, blob: path.join(dir, 'model.blob'), poses: path.join(dir, 'poses.jsonl'), stream: path.join(dir, 'motion.stream') };
}

// A TCP (and, by the same number, very likely UDP) port nobody listens on now.
function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

// Starts mocap-view with `args`; resolves with {proc, url} once it prints its URL line.
function startView(args) {
  return new Promise((resolve, reject) => {
    const proc = spawn(process.execPath, [kView, ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', err = '';
    proc.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/mocap-view: (http:\/\/\S+)/);
      if (m) resolve({ proc, url: m[1] });
    });
    proc.stderr.on('data', (d) => { err += d; });
    proc.on('exit', (code) => reject(new Error(`mocap-view exited ${code} before its URL: ${err.trim()}`)));
  });
}

function stopView(view) {
  return new Promise((resolve) => {
    if (view.proc.exitCode !== null) return resolve();
    view.proc.removeAllListeners('exit');
    view.proc.on('exit', () => resolve());
    view.proc.kill('SIGTERM');
  });
}

// Runs mocap-view to its exit: {code, stdout, stderr}.
function runView(args) {
  return new Promise((resolve) => {
    const proc = spawn(process.execPath, [kView, ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
    let stdout = '', stderr = '';
    proc.stdout.on('data', (d) => { stdout += d; });
    proc.stderr.on('data', (d) => { stderr += d; });
    proc.on('exit', (code) => resolve({ code, stdout, stderr }));
  });
}

// Quaternions as [w, x, y, z].
function qmul(a, b) {
  return [a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]];
}
function qnormalise(q) {
  const n = Math.hypot(...q);
  return q.map((v) => v / n);
}
function qrotate(q, v) {
  const r = qmul(qmul(q, [0, ...v]), [q[0], -q[1], -q[2], -q[3]]);
  return [r[1], r[2], r[3]];
}

// The body's joints: [{name, parent (index or -1), head}] in file order (parents first).
function bodyJoints(file = path.join(kDataDir, 'mesh', 'makehuman_body_default_rig_joints.json')) {
  const joints = JSON.parse(fs.readFileSync(file, 'utf8')).joints;
  const index = new Map(joints.map((j, i) => [j.name, i]));
  return joints.map((j) => ({ name: j.name, parent: j.parent === null ? -1 : index.get(j.parent), head: j.head }));
}

// Every joint's world position in a line's live pose: a joint turns its children by its rotation
// relative to its parent ("q", identity when the line does not carry it); the first root sits at
// the line's root position, turned by its yaw about +Y; the offsets are the rest heads' differences.
function jointPositions(joints, line) {
  const q = new Map((line.joints || []).map((j) => [j.name, qnormalise(j.q)]));
  const rot = [], pos = [];
  const firstRoot = joints.findIndex((j) => j.parent < 0);
  joints.forEach((j, i) => {
    const local = q.get(j.name) || [1, 0, 0, 0];
    if (j.parent < 0) {
      if (i === firstRoot && line.root) {
        const half = (line.root.yaw_deg * Math.PI) / 360;
        rot.push(qmul([Math.cos(half), 0, Math.sin(half), 0], local));
        pos.push(line.root.position_m.slice());
      } else {
        rot.push(local);
        pos.push(j.head.slice());
      }
      return;
    }
    const p = j.parent;
    const offset = [0, 1, 2].map((c) => j.head[c] - joints[p].head[c]);
    const turned = qrotate(rot[p], offset);
    pos.push([0, 1, 2].map((c) => pos[p][c] + turned[c]));
    rot.push(qmul(rot[p], local));
  });
  return new Map(joints.map((j, i) => [j.name, pos[i]]));
}

// The largest distance (m) between the page's positions ([[name, x, y, z], ...]) and the expected
// ones; throws when the page lacks a joint or has one more.
function largestError(pagePositions, expected) {
  if (pagePositions.length !== expected.size) throw new Error(`the page has ${pagePositions.length} joints, expected ${expected.size}`);
  let worst = 0;
  for (const [name, x, y, z] of pagePositions) {
    const e = expected.get(name);
    if (e === undefined) throw new Error(`the page has a joint ${name} the body does not`);
    worst = Math.max(worst, Math.hypot(x - e[0], y - e[1], z - e[2]));
  }
  return worst;
}

const kChromiumArgs = ['--headless=new', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-sandbox'];

// Debian's Chromium (MOCAP_VIEW_CHROMIUM overrides the path), never a downloaded browser.
async function launchChromium() {
  const executablePath = process.env.MOCAP_VIEW_CHROMIUM || '/usr/bin/chromium';
  if (!fs.existsSync(executablePath)) throw new Error(`no ${executablePath}: scripts/setup-debian.sh installs Debian's chromium`);
  let chromium;
  try {
    ({ chromium } = require('playwright-core'));
  } catch (e) {
    throw new Error(`playwright-core is not installed in view/node_modules: run scripts/setup-debian.sh (npm ci in view/)`);
  }
  return chromium.launch({ executablePath, headless: true, args: kChromiumArgs });
}

module.exports = { fixture, freePort, startView, stopView, runView, bodyJoints, jointPositions, largestError, launchChromium, kView };
