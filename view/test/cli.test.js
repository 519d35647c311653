// mocap-view's command line: --help, and the one-line refusals (bad blob, bad replay file, a port in
// use) with a non-zero exit. Run by CTest (tests/view) with MOCAP_VIEW_FIXTURE set.
'use strict';

const assert = require('node:assert/strict');
const dgram = require('node:dgram');
const fs = require('node:fs');
const net = require('node:net');
const os = require('node:os');
const path = require('node:path');
const { describe, it } = require('node:test');

const { fixture, freePort, runView } = require('./support');

function oneLine(result) {
  assert.notEqual(result.code, 0, 'exits non-zero');
  const lines = result.stderr.trim().split('\n');
  assert.equal(lines.length, 1, `one line on stderr, got: ${result.stderr}`);
  return lines[0];
}

describe('mocap-view command line', () => {
  const fx = fixture();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'mocap-view-cli-'));

  it('--help says how to start it and exits 0', async () => {
    const r = await runView(['--help']);
    assert.equal(r.code, 0);
    assert.match(r.stdout, /mocap-view --blob model\.blob --udp 9870/);
    assert.match(r.stdout, /--output udp:127\.0\.0\.1:9870/);
  });

  it('refuses a replay file that is not JSON lines in one line naming the file and the line', async () => {
    const bad = path.join(tmp, 'not_lines.jsonl');
    fs.writeFileSync(bad, fs.readFileSync(fx.poses, 'utf8').split('\n').slice(0, 2).join('\n') + '\nthis is not JSON\n');
    const line = oneLine(await runView(['--blob', fx.blob, '--replay', bad, '--http', '0']));
    assert.match(line, new RegExp(`^mocap-view: --replay ${bad}:3: not a mocapd pose line: not JSON`));
  });

  it('refuses a replay file of JSON that is not pose lines', async () => {
    const bad = path.join(tmp, 'objects.jsonl');
    fs.writeFileSync(bad, '{"frame": 1}\n');
    assert.match(oneLine(await runView(['--blob', fx.blob, '--replay', bad, '--http', '0'])), /objects\.jsonl:1: not a mocapd pose line: no integer "sequence"/);
  });

  it('refuses a page port in use in one line', async () => {
    const blocker = net.createServer();
    await new Promise((r) => blocker.listen(0, '127.0.0.1', r));
    const port = blocker.address().port;
    try {
      const line = oneLine(await runView(['--blob', fx.blob, '--replay', fx.poses, '--http', String(port)]));
      assert.equal(line, `mocap-view: http 127.0.0.1:${port}: port in use (another mocap-view? choose one with --http PORT)`);
    } finally {
      blocker.close();
    }
  });

  it('refuses a UDP port in use in one line', async () => {
    const blocker = dgram.createSocket('udp4');
    await new Promise((r) => blocker.bind(0, '127.0.0.1', r));
    const port = blocker.address().port;
    try {
      const line = oneLine(await runView(['--blob', fx.blob, '--udp', String(port), '--http', String(await freePort())]));
      assert.equal(line, `mocap-view: udp 127.0.0.1:${port}: port in use (is another mocap-view listening?)`);
    } finally {
      blocker.close();
    }
  });

  it('refuses a file that is not a model blob in one line', async () => {
    assert.equal(oneLine(await runView(['--blob', fx.poses, '--http', '0'])), `mocap-view: --blob ${fx.poses}: not a model blob (magic)`);
    assert.match(oneLine(await runView(['--replay', fx.poses])), /^mocap-view: --blob FILE is required/);
  });
});
