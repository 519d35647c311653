#!/usr/bin/env node
// A screenshot of a live mocap-view page in headless Chromium: waits until the page is live and
// has drawn the line of sequence N or later, then writes the PNG.
// usage: screenshot.js URL OUT.png [--sequence N] [--size WxH]
'use strict';

const { launchChromium } = require('../test/support');

async function main() {
  const [url, out, ...rest] = process.argv.slice(2);
  if (!url || !out) throw new Error('usage: screenshot.js URL OUT.png [--sequence N] [--size WxH]');
  let sequence = 0, width = 1280, height = 720;
  for (let i = 0; i < rest.length; i += 2) {
    if (rest[i] === '--sequence') sequence = Number(rest[i + 1]);
    else if (rest[i] === '--size') [width, height] = rest[i + 1].split('x').map(Number);
    else throw new Error(`unknown argument ${rest[i]}`);
  }
  const browser = await launchChromium();
  const page = await browser.newPage({ viewport: { width, height } });
  await page.goto(url);
  await page.waitForFunction((s) => window.mocapView && window.mocapView.state().state === 'live' &&
                                    window.mocapView.bannerText() === '' && window.mocapView.drawnLine()?.sequence >= s,
                             sequence, { timeout: 300000, polling: 20 });
  await page.screenshot({ path: out });
  const line = await page.evaluate(() => window.mocapView.drawnLine());
  console.log(`screenshot: ${out} at sequence ${line.sequence}`);
  await browser.close();
}

main().catch((e) => {
  console.error(`screenshot: ${e.message}`);
  process.exit(1);
});
