// The page in Debian's headless Chromium (SwiftShader WebGL), against a real mocap-view: a replayed
// mocapd run, UDP lines, and mocapd's own UDP output. Run by CTest (tests/view) with
// MOCAP_VIEW_FIXTURE set to make_fixture.sh's folder and MOCAPD to the daemon.
'use strict';

const assert = require('node:assert/strict');
const { spawn } = require('node:child_process');
const dgram = require('node:dgram');
const fs = require('node:fs');
const { after, before, describe, it } = require('node:test');

const { fixture, freePort, startView, stopView, bodyJoints, jointPositions, largestError, launchChromium } = require('./support');

const kTolerance = 1e-4;  // m
const kStale = 0.5;       // s, mocap-view --stale
const kRateHz = 15;  // the 90-line clip plays 6 s: enough drawn poses on a loaded machine

describe('mocap-view in headless Chromium', () => {
  const fx = fixture();
  const lines = fs.readFileSync(fx.poses, 'utf8').split('\n').filter((l) => l.trim() !== '').map((l) => JSON.parse(l));
  const bySequence = new Map(lines.map((l) => [l.sequence, l]));
  const joints = bodyJoints();
  let browser, page, view, httpPort;

  before(async () => {
    browser = await launchChromium();
    httpPort = await freePort();
    view = await startView(['--blob', fx.blob, '--replay', fx.poses, '--rate', String(kRateHz), '--http', String(httpPort),
                            '--stale', String(kStale)]);
    page = await browser.newPage({ viewport: { width: 1000, height: 600 } });
    page.on('pageerror', (e) => { throw e; });
    await page.goto(view.url);
  });
  after(async () => {
    if (view) await stopView(view);
    if (browser) await browser.close();
  });

  it('connects, draws with WebGL on SwiftShader and goes live on a replayed mocapd run', async () => {
    await page.waitForFunction(() => window.mocapView && window.mocapView.state().state === 'live', null, { timeout: 30000 });
    const gl = await page.evaluate(() => window.mocapView.glRenderer());
    console.log(`# gl renderer: ${gl}`);
    assert.match(gl, /SwiftShader|ANGLE/);
  });

  it("follows the replayed clip: the scene's joint positions equal the lines' within 1e-4 m", async () => {
    const seen = new Map();
    const last = lines[lines.length - 1].sequence;
    for (;;) {
      const drawn = await page.evaluate(() => window.mocapView.jointPositions());
      if (drawn !== null && !seen.has(drawn.sequence)) seen.set(drawn.sequence, drawn.positions);
      if (drawn !== null && drawn.sequence === last) break;
      await page.waitForTimeout(40);
    }
    const sequences = [...seen.keys()];
    assert.ok(sequences.length >= 5, `only ${sequences.length} distinct poses drawn during the replay`);
    assert.deepEqual(sequences, [...sequences].sort((a, b) => a - b), 'the drawn sequences go forward');
    let worst = 0;
    for (const [sequence, positions] of seen) worst = Math.max(worst, largestError(positions, jointPositions(joints, bySequence.get(sequence))));
    console.log(`# ${sequences.length} drawn poses checked, largest joint error ${worst.toExponential(2)} m`);
    assert.ok(worst < kTolerance, `joint error ${worst} m`);
    // The arm moves: the check is not on a still pose.
    const first = new Map(seen.get(sequences[0]).map(([n, ...p]) => [n, p]));
    // The skinned body's bones are posed with the skeleton.
    await page.waitForFunction(() => window.mocapView.bodyLoaded(), null, { timeout: 30000 });
    const bones = await page.evaluate(() => window.mocapView.bodyBonePositions());
    assert.ok(bones && bones.length === joints.length, 'the body has a bone per joint');
    assert.ok(largestError(bones, jointPositions(joints, bySequence.get(last))) < kTolerance, 'the body follows the pose');
    const hand = seen.get(last).find(([n]) => n === 'wrist.L');
    assert.ok(Math.hypot(...hand.slice(1).map((v, c) => v - first.get('wrist.L')[c])) > 0.05, 'the left wrist moved');
  });

  it('shows a replay that ended as stopped, with the seconds since its last line', async () => {
    await page.waitForFunction(() => window.mocapView.bannerText().startsWith('stopped'), null, { timeout: 15000 });
    assert.match(await page.evaluate(() => window.mocapView.bannerText()), /^stopped — no data for \d+\.\d s/);
    assert.equal(await page.evaluate(() => window.mocapView.state().state), 'stopped');
  });

  it('reconnects after a reload and serves a second tab the same last pose', async () => {
    const last = lines[lines.length - 1].sequence;
    await page.reload();
    const second = await browser.newPage({ viewport: { width: 800, height: 500 } });
    await second.goto(view.url);
    for (const p of [page, second]) {
      await p.waitForFunction((s) => window.mocapView && window.mocapView.jointPositions()?.sequence === s &&
                                     window.mocapView.state().state === 'stopped', last, { timeout: 30000 });
      const drawn = await p.evaluate(() => window.mocapView.jointPositions());
      assert.ok(largestError(drawn.positions, jointPositions(joints, bySequence.get(last))) < kTolerance);
    }
    await second.close();
  });

  it('says disconnected, never live, when mocap-view goes away, and reconnects to a new one by itself', async () => {
    await stopView(view);
    await page.waitForFunction(() => window.mocapView.bannerText().startsWith('disconnected'), null, { timeout: 15000 });
    assert.match(await page.evaluate(() => window.mocapView.bannerText()), /^disconnected/);
    const udpPort = await freePort();
    view = await startView(['--blob', fx.blob, '--udp', `127.0.0.1:${udpPort}`, '--http', String(httpPort), '--stale', String(kStale)]);
    view.udpPort = udpPort;
    await page.waitForFunction(() => window.mocapView.state().state === 'waiting', null, { timeout: 30000 });
  });

  it('puts the joints of UDP lines with a moved, turned root and several rotated joints where the skeleton does', async () => {
    // mocapd's line format with what protocol A leaves still: the root's position and yaw, the
    // spine, both arms and a leg.
    const named = ['root', 'spine03', 'upperarm01.L', 'lowerarm01.L', 'upperarm01.R', 'upperleg01.R'];
    const socket = dgram.createSocket('udp4');
    const sent = [];
    for (let i = 0; i < 20; ++i) {
      const a = 0.05 * i;
      const line = {
        sequence: 1000 + i, trigger_ns: 1e9 + i * 33333333, frame_sequence: 1000 + i, status: 'ok', latency_us: 900,
        confidence: 0.9, filter_reset: false, camera_residual: [1.5, 2.5],
        root: { position_m: [0.3 * Math.sin(a), 0.05, -0.2 + a], yaw_deg: 20 + 10 * i },
        joints: named.map((name, k) => {
          const angle = 0.3 + 0.1 * k + a, axis = [Math.sin(k), Math.cos(k), 0.5];
          const n = Math.hypot(...axis), s = Math.sin(angle / 2);
          return { name, q: [Math.cos(angle / 2), (s * axis[0]) / n, (s * axis[1]) / n, (s * axis[2]) / n] };
        }),
        pose: [],
      };
      sent.push(line);
      await new Promise((r) => socket.send(JSON.stringify(line), view.udpPort, '127.0.0.1', r));
      await new Promise((r) => setTimeout(r, 20));
    }
    socket.close();
    const last = sent[sent.length - 1];
    await page.waitForFunction((s) => window.mocapView.jointPositions()?.sequence === s, last.sequence, { timeout: 30000 });
    const drawn = await page.evaluate(() => window.mocapView.jointPositions());
    const worst = largestError(drawn.positions, jointPositions(joints, last));
    console.log(`# crafted UDP line: largest joint error ${worst.toExponential(2)} m`);
    assert.ok(worst < kTolerance, `joint error ${worst} m`);
  });

  it("follows mocapd's own UDP output live (mocapd --output udp)", async () => {
    const mocapd = process.env.MOCAPD;
    assert.ok(mocapd && fs.existsSync(mocapd), 'MOCAPD names the mocapd executable');
    const run = spawn(mocapd, ['--blob', fx.blob, '--trigger', 'soft:30', '--camera', 'stdin', '--output', `udp:127.0.0.1:${view.udpPort}`],
                      { stdio: [fs.openSync(fx.stream, 'r'), 'ignore', 'pipe'] });
    const exited = new Promise((r) => run.on('exit', r));
    await page.waitForFunction(() => window.mocapView.state().state === 'live' && window.mocapView.drawnLine()?.sequence < 1000,
                               null, { timeout: 30000 });
    const drawn = await page.evaluate(() => ({ positions: window.mocapView.jointPositions(), line: window.mocapView.drawnLine() }));
    assert.equal(drawn.positions.sequence, drawn.line.sequence);
    assert.ok(largestError(drawn.positions.positions, jointPositions(joints, drawn.line)) < kTolerance);
    assert.equal(await exited, 0);
    await page.waitForFunction(() => window.mocapView.state().state === 'stopped', null, { timeout: 15000 });
  });
});
