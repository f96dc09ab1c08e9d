// Browser benchmarks: navigation → first 3D frame, per backend, the median
// of 3 cold loads. Prints one JSON line per figure. Usage: node bench.mjs BASE_URL
import { BACKENDS, launch, newPage } from './lib.mjs';

const base = process.argv[2];
const RUNS = 3;
for (const backend of BACKENDS) {
  const samples = [];
  for (let i = 0; i < RUNS; i++) {
    const browser = await launch(backend.args);
    const { page, context } = await newPage(browser);
    await page.goto(`${base}/#/sim`);
    await page.waitForFunction(() => document.body.dataset.firstFrame !== undefined, null, { timeout: 60_000 });
    const ms = await page.evaluate(() => performance.getEntriesByName('quadlab-first-frame')[0]?.startTime);
    const status = await page.locator('#status-backend').textContent();
    if (!status.includes(backend.expect)) throw new Error(`expected ${backend.expect}, got '${status}'`);
    samples.push(ms);
    await context.close();
    await browser.close();
  }
  samples.sort((a, b) => a - b);
  console.log(JSON.stringify({
    name: `first-3d-frame-${backend.name}`,
    value: Math.round(samples[Math.floor(RUNS / 2)]),
    unit: 'ms',
  }));
}

// The core compiled to wasm, in the page (the same workload `quadlab bench`
// times natively; cargo xtask bench prints the ratio).
{
  const browser = await launch(BACKENDS[0].args);
  const { page, context } = await newPage(browser);
  await page.goto(`${base}/#/sim`);
  await page.waitForFunction(() => window.wasmBindings?.bench_steps_per_second !== undefined, null, { timeout: 60_000 });
  for (const name of ['newton-euler-rk4', 'lagrange-rk4']) {
    const sps = await page.evaluate((n) => window.wasmBindings.bench_steps_per_second(n, 2.0), name);
    console.log(JSON.stringify({ name: `${name}-wasm`, value: Math.round(sps), unit: 'steps/s' }));
  }
  const tune = await page.evaluate(() => window.wasmBindings.bench_autotune_ms(5));
  console.log(JSON.stringify({ name: 'autotune-4-axes-wasm', value: Math.round(tune * 10) / 10, unit: 'ms' }));
  await context.close();
  await browser.close();
}
