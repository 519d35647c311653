#!/usr/bin/env node
// The view's update rate and the lag from a UDP line to its drawn frame, in headless Chromium.
// Sends mocapd's lines (a recorded run, renumbered, each stamped with its send time "sent_ms") to
// a mocap-view over UDP at each rate for a few seconds; the page logs, per pose it draws, the time
// its render call returned and the time of the next animation frame (the compositor has the frame
// by then). The page's clock is set against this process's by the quickest of 20 round trips.
// Prints one JSON object.
//
// usage: measure_lag.js --blob FILE --lines FILE.jsonl [--rates 60,120] [--seconds S] [--body none] [--size WxH]
'use strict';

const dgram = require('dgram');
const fs = require('fs');
const { performance } = require('perf_hooks');
const { freePort, startView, stopView, launchChromium } = require('../test/support');

function args() {
  const o = { blob: null, lines: null, rates: [60, 120], seconds: 5, body: null, width: 1280, height: 720 };
  const a = process.argv.slice(2);
  for (let i = 0; i < a.length; i += 2) {
    if (a[i] === '--blob') o.blob = a[i + 1];
    else if (a[i] === '--lines') o.lines = a[i + 1];
    else if (a[i] === '--rates') o.rates = a[i + 1].split(',').map(Number);
    else if (a[i] === '--seconds') o.seconds = Number(a[i + 1]);
    else if (a[i] === '--body') o.body = a[i + 1];
    else if (a[i] === '--size') [o.width, o.height] = a[i + 1].split('x').map(Number);
    else throw new Error(`unknown argument ${a[i]}`);
  }
  if (!o.blob || !o.lines) throw new Error('usage: measure_lag.js --blob FILE --lines FILE.jsonl [--rates 60,120] [--seconds S] [--body none] [--size WxH]');
  return o;
}

const nowMs = () => performance.timeOrigin + performance.now();
const percentile = (sorted, p) => sorted[Math.min(sorted.length - 1, Math.ceil((p / 100) * sorted.length) - 1)];
const summary = (values) => {
  const s = [...values].sort((a, b) => a - b);
  return { p50: +percentile(s, 50).toFixed(2), p95: +percentile(s, 95).toFixed(2), max: +s[s.length - 1].toFixed(2) };
};

async function pageClockOffset(page) {
  let best = null;
  for (let i = 0; i < 20; ++i) {
    const t0 = nowMs();
    const p = await page.evaluate(() => performance.timeOrigin + performance.now());
    const t1 = nowMs();
    if (best === null || t1 - t0 < best.rtt) best = { rtt: t1 - t0, offset: p - (t0 + t1) / 2 };
  }
  return best;
}

async function main() {
  const o = args();
  const lines = fs.readFileSync(o.lines, 'utf8').split('\n').filter((l) => l.trim() !== '').map((l) => JSON.parse(l))
    .filter((l) => l.status === 'ok');
  const udpPort = await freePort();
  const view = await startView(['--blob', o.blob, '--udp', `127.0.0.1:${udpPort}`, '--http', String(await freePort()),
                                ...(o.body ? ['--body', o.body] : [])]);
  const browser = await launchChromium();
  const page = await browser.newPage({ viewport: { width: o.width, height: o.height } });
  await page.goto(view.url);
  await page.waitForFunction(() => window.mocapView && window.mocapView.state().state === 'waiting', null, { timeout: 60000 });
  if (!o.body) await page.waitForFunction(() => window.mocapView.bodyLoaded(), null, { timeout: 60000 });
  const socket = dgram.createSocket('udp4');
  const result = { gl_renderer: await page.evaluate(() => window.mocapView.glRenderer()), body: o.body !== 'none',
                   viewport: `${o.width}x${o.height}`, seconds: o.seconds, runs: [] };
  let sequence = 0;
  for (const rate of o.rates) {
    const clock = await pageClockOffset(page);
    await page.evaluate(() => window.mocapView.clearFrames());
    const count0 = await page.evaluate(() => window.mocapView.counts());
    const first = sequence;
    const n = Math.round(rate * o.seconds);
    const start = nowMs() + 50;
    for (let i = 0; i < n; ++i) {
      const due = start + (i * 1000) / rate;
      const wait = due - nowMs();
      if (wait > 1) await new Promise((r) => setTimeout(r, wait - 1));
      while (nowMs() < due) { /* the last millisecond: spin for an on-time send */ }
      const line = { ...lines[i % lines.length], sequence: sequence++, sent_ms: nowMs() };
      socket.send(JSON.stringify(line), udpPort, '127.0.0.1');
    }
    await new Promise((r) => setTimeout(r, 1000));
    const frames = (await page.evaluate(() => window.mocapView.frames())).filter((f) => f.sequence >= first && f.sent_ms !== null);
    const count1 = await page.evaluate(() => window.mocapView.counts());
    const drawnLag = frames.map((f) => f.drawn_ms - clock.offset - f.sent_ms);
    const shownLag = frames.filter((f) => f.next_frame_ms !== null).map((f) => f.next_frame_ms - clock.offset - f.sent_ms);
    const span = frames.length > 1 ? (frames[frames.length - 1].drawn_ms - frames[0].drawn_ms) / 1000 : NaN;
    result.runs.push({
      line_rate_hz: rate, lines_sent: n, lines_at_page: count1.received - count0.received,
      poses_drawn: frames.length, update_rate_hz: +((frames.length - 1) / span).toFixed(1),
      lag_to_drawn_ms: summary(drawnLag), lag_to_next_frame_ms: summary(shownLag),
      clock_round_trip_ms: +clock.rtt.toFixed(2),
    });
  }
  socket.close();
  await browser.close();
  await stopView(view);
  console.log(JSON.stringify(result, null, 1));
}

main().catch((e) => {
  console.error(`measure_lag: ${e.message}`);
  process.exit(1);
});
