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
  // Headless Chromium 156 on SwiftShader destroys a WebGPU device at its
  // first canvas present ("Could not find SharedImageBackingFactory",
  // reproduced from plain JavaScript) unless ANGLE and the compositor run
  // on Vulkan too.
  {
    name: 'webgpu',
    args: ['--enable-unsafe-webgpu', '--enable-features=Vulkan,DefaultANGLEVulkan,VulkanFromANGLE', '--use-angle=vulkan'],
    expect: 'WebGPU',
  },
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

/** The most frequent colour of RGBA bytes (quantized to 16 levels per channel). */
export function dominantColour(rgba) {
  const counts = new Map();
  for (let i = 0; i < rgba.length; i += 4) {
    const key = ((rgba[i] >> 4) << 8) | ((rgba[i + 1] >> 4) << 4) | (rgba[i + 2] >> 4);
    counts.set(key, (counts.get(key) ?? 0) + 1);
  }
  let best = 0, bestCount = -1;
  for (const [k, c] of counts) if (c > bestCount) { best = k; bestCount = c; }
  return [((best >> 8) << 4) + 8, (((best >> 4) & 15) << 4) + 8, ((best & 15) << 4) + 8];
}

/** Statistics of an RGBA image against the 3D view's background and body colours. */
export function pixelStats(img) {
  let background = 0, body = 0, other = 0;
  const bg = dominantColour(img.data);
  for (let i = 0; i < img.data.length; i += 4) {
    const r = img.data[i], g = img.data[i + 1], b = img.data[i + 2];
    const dbg = Math.abs(r - bg[0]) + Math.abs(g - bg[1]) + Math.abs(b - bg[2]);
    if (dbg < 30) background++;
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

let passed = 0, failed = 0;

/** Runs one named check: prints `ok   NAME`, or `FAIL: NAME: why` and counts it. */
export async function check(name, fn) {
  try {
    await fn();
    console.log(`ok   ${name}`);
    passed++;
  } catch (e) {
    fail(`${name}: ${e.message}`);
    failed++;
  }
}

/** Throws `message` unless `cond`. */
export function assert(cond, message) {
  if (!cond) throw new Error(message);
}

/** Prints `LABEL: N passed, N failed` and exits non-zero if any failed. */
export function summary(label) {
  console.log(`${label}: ${passed} passed, ${failed} failed`);
  if (failed > 0) process.exit(1);
}

/**
 * Render a live 3D view (`figureId`: the Simulator's by default, or e.g.
 * `device-view3d`) once more offscreen on its own device and read it
 * back in the page (`view3d_read_back`, exported by the app), returning
 * pixel statistics plus a 16×16 luminance signature to compare views.
 * Headless Chromium does not composite WebGPU canvases into screenshots,
 * so this is how WebGPU frames are checked.
 */
export async function readBackStats(page, figureId) {
  return page.evaluate(async (id) => {
    const r = await window.wasmBindings.view3d_read_back(id);
    const { width, height, rgba } = r;
    const bg = [rgba[0], rgba[1], rgba[2]];
    let background = 0, body = 0, other = 0;
    const sig = new Array(256).fill(0), cnt = new Array(256).fill(0);
    for (let y = 0; y < height; y++) {
      for (let x = 0; x < width; x++) {
        const i = (y * width + x) * 4;
        const red = rgba[i], g = rgba[i + 1], b = rgba[i + 2];
        const d = Math.abs(red - bg[0]) + Math.abs(g - bg[1]) + Math.abs(b - bg[2]);
        if (d < 12) background++;
        else if (red > 120 && red > g + 30 && g > b + 20) body++;
        else other++;
        const cell = Math.floor((y * 16) / height) * 16 + Math.floor((x * 16) / width);
        sig[cell] += (red + g + b) / 3;
        cnt[cell]++;
      }
    }
    const n = width * height;
    return {
      backend: r.backend, frames: r.frames, width, height,
      background: background / n, body: body / n, other: other / n,
      signature: sig.map((v, k) => v / Math.max(1, cnt[k])),
    };
  }, figureId);
}

/** Mean absolute difference of two 16×16 luminance signatures [0–255]. */
export function signatureDistance(a, b) {
  let d = 0;
  for (let k = 0; k < a.length; k++) d += Math.abs(a[k] - b[k]);
  return d / a.length;
}
