// Shared helpers of QuadLab's browser end-to-end tests and benchmarks:
// Playwright (playwright-core) driving Debian's /usr/bin/chromium.
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';

/** Flags for headless Chromium on these machines (shared/TOOLCHAIN.md). */
export const COMMON_ARGS = [
  '--no-sandbox',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--disable-quic',
  '--disable-dev-shm-usage',
];

/** The browser configurations every page test runs in. */
export const BACKENDS = [
  { name: 'webgl2', args: [], expect: 'WebGL2' },
  { name: 'webgpu', args: ['--enable-unsafe-webgpu'], expect: 'WebGPU' },
];

export async function launch(extraArgs) {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: [...COMMON_ARGS, ...extraArgs],
  });
}

/** A page that records console errors, page errors and failed requests. */
export async function newPage(browser, viewport = { width: 1280, height: 720 }) {
  const context = await browser.newContext({ viewport });
  const page = await context.newPage();
  const problems = [];
  page.on('console', (m) => {
    if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
  });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} (${r.failure()?.errorText})`));
  page.on('response', (r) => {
    if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`);
  });
  return { context, page, problems };
}

/** Decode a PNG screenshot into { width, height, data (RGBA) }. */
export function decode(png) {
  return PNG.sync.read(png);
}

/** Statistics of an RGBA image against the 3D view's background and body colours. */
export function pixelStats(img) {
  let background = 0, body = 0, other = 0;
  const bg = [0, 0, 0];
  // The background is whatever the top-left corner shows.
  for (let c = 0; c < 3; c++) bg[c] = img.data[c];
  for (let i = 0; i < img.data.length; i += 4) {
    const r = img.data[i], g = img.data[i + 1], b = img.data[i + 2];
    const dbg = Math.abs(r - bg[0]) + Math.abs(g - bg[1]) + Math.abs(b - bg[2]);
    if (dbg < 12) background++;
    else if (r > 120 && r > g + 30 && g > b + 20) body++; // orange-ish, any lighting
    else other++;
  }
  const n = img.data.length / 4;
  return { background: background / n, body: body / n, other: other / n };
}

export function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exitCode = 1;
}
