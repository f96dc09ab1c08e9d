// Browser benchmarks: navigation → first 3D frame, per backend, the median
// of 3 cold loads; the core's speed in wasm; and the live simulator's frame
// time. Prints one JSON line per figure. Usage: node bench.mjs BASE_URL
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
    // The start-up steps (the app's performance marks, and the main wasm
    // module's download), so a slower first frame says where it went.
    const { ms, split } = await page.evaluate(() => {
      const at = (name) => performance.getEntriesByName(name)[0]?.startTime;
      const wasm = performance.getEntriesByType('resource')
        .find((r) => /quadlab-web[^/]*\.wasm$/.test(r.name));
      const split = { 'wasm-downloaded': wasm?.responseEnd };
      for (const m of ['wasm-start', 'sim-started', 'app-started', 'gpu-device', 'renderer-ready']) {
        split[m] = at(`quadlab-${m}`);
      }
      for (const k of Object.keys(split)) split[k] = split[k] === undefined ? null : Math.round(split[k]);
      return { ms: at('quadlab-first-frame'), split };
    });
    const status = await page.locator('#status-backend').textContent();
    if (!status.includes(backend.expect)) throw new Error(`expected ${backend.expect}, got '${status}'`);
    samples.push({ ms, split });
    await context.close();
    await browser.close();
  }
  samples.sort((a, b) => a.ms - b.ms);
  const median = samples[Math.floor(RUNS / 2)];
  console.log(JSON.stringify({
    name: `first-3d-frame-${backend.name}`,
    value: Math.round(median.ms),
    unit: 'ms',
    split_ms: median.split,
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

// The live simulator at 1280×720: physics at dt = 1 ms in real time, the 3D
// view and the five live plots of a run without a compared model (the fig8
// scenario, lengthened so it runs through the whole measurement). The p95 of
// the intervals between animation frames over 5 s, after 1 s of warm-up, the
// frames that missed a vsync, and the main thread's time per frame.
for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { page, context } = await newPage(browser, { width: 1280, height: 720 });
  await page.goto(`${base}/#/sim?v=1&scenario=fig8-roll-step&duration=60`);
  await page.waitForFunction(() => document.body.dataset.firstFrame !== undefined, null, { timeout: 60_000 });
  await page.waitForFunction(() => window.wasmBindings?.sim_status !== undefined, null, { timeout: 60_000 });
  const status = await page.locator('#status-backend').textContent();
  if (!status.includes(backend.expect)) throw new Error(`expected ${backend.expect}, got '${status}'`);
  const r = await page.evaluate(() => new Promise((resolve) => {
    const times = [];
    let t0Sim = null, t0Wall = null;
    const start = performance.now();
    const tick = (now) => {
      if (now - start > 1000) {
        if (t0Sim === null) {
          t0Sim = window.wasmBindings.sim_status().t_s;
          t0Wall = now;
        }
        times.push(now);
      }
      if (now - start < 6000) requestAnimationFrame(tick);
      else {
        const st = window.wasmBindings.sim_status();
        const d = [];
        for (let i = 1; i < times.length; i++) d.push(times[i] - times[i - 1]);
        d.sort((a, b) => a - b);
        const plots = [...document.querySelectorAll('.sim-plot')].filter((f) => !f.hidden).length;
        resolve({
          p95: d[Math.min(d.length - 1, Math.floor(d.length * 0.95))],
          // Intervals longer than 1.5 vsync periods: frames the page missed.
          missed: d.filter((x) => x > 1.5 * (1000 / 60)).length,
          frames: d.length,
          simPerWall: (st.t_s - t0Sim) / ((now - t0Wall) / 1000),
          plots,
          work: st.work_p95_ms,
          split: Object.fromEntries(['physics', 'scene', 'plots', 'text'].map((k) => [k, Math.round(st[`work_${k}_mean_ms`] * 100) / 100])),
        });
      }
    };
    requestAnimationFrame(tick);
  }));
  console.log(JSON.stringify({
    name: `sim-frame-p95-${backend.name}`, value: Math.round(r.p95 * 10) / 10, unit: 'ms',
    frames: r.frames, plots: r.plots,
  }));
  console.log(JSON.stringify({
    name: `sim-frames-missed-${backend.name}`, value: r.missed, unit: 'frames', of: r.frames,
  }));
  console.log(JSON.stringify({
    name: `sim-frame-work-p95-${backend.name}`, value: Math.round(r.work * 100) / 100, unit: 'ms',
    mean_split_ms: r.split,
  }));
  console.log(JSON.stringify({
    name: `sim-physics-rate-${backend.name}`, value: Math.round(r.simPerWall * 1000), unit: 'steps/s',
  }));
  // The main thread's time per frame (Chromium's `ProxyMain::BeginMainFrame`:
  // the animation-frame callbacks, style, layout, paint and the commit,
  // which waits for a WebGL canvas's pixels), from a 3 s trace right after:
  // the time it takes to make a frame, where the intervals above are the
  // display's period.
  const tracePath = `${process.env.TMPDIR ?? '/tmp'}/quadlab-bench-trace-${process.pid}.json`;
  await browser.startTracing(page, { path: tracePath, categories: ['cc'] }); // 'cc' only: more categories slow the page
  await page.waitForTimeout(3000);
  await browser.stopTracing();
  const { readFileSync, rmSync } = await import('node:fs');
  const events = JSON.parse(readFileSync(tracePath, 'utf8')).traceEvents ?? [];
  rmSync(tracePath, { force: true });
  const main = events
    .filter((e) => e.ph === 'X' && e.name === 'ProxyMain::BeginMainFrame' && e.dur > 0)
    .map((e) => e.dur / 1000)
    .sort((a, b) => a - b);
  if (main.length > 0) {
    console.log(JSON.stringify({
      name: `sim-main-thread-frame-p95-${backend.name}`,
      value: Math.round(main[Math.min(main.length - 1, Math.floor(main.length * 0.95))] * 10) / 10,
      unit: 'ms',
      mean: Math.round((main.reduce((a, b) => a + b, 0) / main.length) * 10) / 10,
      frames: main.length,
    }));
  }
  await context.close();
  await browser.close();
}
