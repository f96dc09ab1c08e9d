// Browser benchmarks: navigation → first 3D frame, per backend, the median
// of 3 cold loads; the core's speed in wasm; the live simulator's frame
// time; and the Device page fed 100 Hz and 1 kHz telemetry over WebSerial.
// Prints one JSON line per figure.
// Usage: node bench.mjs BASE_URL [PART] — PART (load, wasm, sim or device)
// runs only that part (`cargo xtask bench` runs them all; the device part
// needs the release `quadlab`, QUADLAB_BIN).
import { BACKENDS, launch, newPage, readBackStats } from './lib.mjs';
import { Sitl, fakeSerial, quadlabBin } from './lib_serial.mjs';

const base = process.argv[2];
const part = process.argv[3];

/** The page's clock resolution, as the frame-interval figures carry it:
 * `cargo xtask bench` serves the site cross-origin isolated, where
 * Chromium's frame times have 5 µs steps; without it they have 100 µs
 * steps, and a 16.67 ms vsync interval reads as 16.6–16.8 ms. */
const timerResolution = (page) => page.evaluate(() => (window.crossOriginIsolated ? 'isolated: 5 µs' : 'not isolated: 100 µs'));
if (!base || (part && !['load', 'wasm', 'sim', 'device'].includes(part))) {
  console.error('usage: node bench.mjs BASE_URL [load|wasm|sim|device]');
  process.exit(2);
}
const want = (name) => !part || part === name;
const RUNS = 3;
if (want('load')) for (const backend of BACKENDS) {
  const samples = [];
  for (let i = 0; i < RUNS; i++) {
    const browser = await launch(backend.args);
    const { page, context } = await newPage(browser);
    await page.goto(`${base}/#/sim`);
    await page.waitForFunction(() => document.body.dataset.firstFrame !== undefined, null, { timeout: 60_000 });
    // The run starts after the first frame: its mark too.
    await page.waitForFunction(() => performance.getEntriesByName('quadlab-run-started').length > 0, null, { timeout: 60_000 });
    // The start-up steps (the app's performance marks, and the main wasm
    // module's download), so a slower first frame says where it went.
    const { ms, split } = await page.evaluate(() => {
      const at = (name) => performance.getEntriesByName(name)[0]?.startTime;
      const wasm = performance.getEntriesByType('resource')
        .find((r) => /quadlab-web[^/]*\.wasm$/.test(r.name));
      const split = { 'wasm-downloaded': wasm?.responseEnd };
      for (const m of ['wasm-start', 'sim-started', 'app-started', 'gpu-device', 'renderer-ready', 'run-started']) {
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
if (want('wasm')) {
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
// frames that missed a vsync, and the main thread's time per frame. Then
// the same with Chromium's CPU throttling at 2× (DevTools' "CPU slowdown":
// the page's own threads run at half speed; the GPU process does not), for
// "a machine twice as slow": the figures' names end in `-cpu-2x-slower`.
const SIM_SLOWDOWNS = [1, 2];
if (want('sim')) for (const slowdown of SIM_SLOWDOWNS) for (const backend of BACKENDS) {
  const suffix = slowdown > 1 ? `-cpu-${slowdown}x-slower` : '';
  const browser = await launch(backend.args);
  const { page, context } = await newPage(browser, { width: 1280, height: 720 });
  if (slowdown > 1) {
    const cdp = await context.newCDPSession(page);
    await cdp.send('Emulation.setCPUThrottlingRate', { rate: slowdown });
  }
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
    name: `sim-frame-p95-${backend.name}${suffix}`, value: Math.round(r.p95 * 10) / 10, unit: 'ms',
    frames: r.frames, plots: r.plots, timer: await timerResolution(page),
  }));
  console.log(JSON.stringify({
    name: `sim-frames-missed-${backend.name}${suffix}`, value: r.missed, unit: 'frames', of: r.frames,
  }));
  console.log(JSON.stringify({
    name: `sim-frame-work-p95-${backend.name}${suffix}`, value: Math.round(r.work * 100) / 100, unit: 'ms',
    mean_split_ms: r.split,
  }));
  console.log(JSON.stringify({
    name: `sim-physics-rate-${backend.name}${suffix}`, value: Math.round(r.simPerWall * 1000), unit: 'steps/s',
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
      name: `sim-main-thread-frame-p95-${backend.name}${suffix}`,
      value: Math.round(main[Math.min(main.length - 1, Math.floor(main.length * 0.95))] * 10) / 10,
      unit: 'ms',
      mean: Math.round((main.reduce((a, b) => a + b, 0) / main.length) * 10) / 10,
      frames: main.length,
    }));
  }
  await context.close();
  await browser.close();
}

// The Device page keeping up with telemetry over the real WebSerial code
// path: the fake `navigator.serial` of device_serial.mjs (lib_serial.mjs),
// its port bridged to `quadlab sitl --stdio --telemetry-hz HZ`, at 100 Hz
// and at 1 kHz, 1280×720, the 3D view and the four live plots drawing.
// After the handshake and 1 s, DEVICE_SECONDS of animation frames: the
// telemetry frames the page's link counted in that time, the sequence
// gaps and CRC errors its link statistics counted over the whole session
// (`device_status`, what the status line shows), and the p95 of the
// intervals between animation frames (goal: 0 gaps, p95 ≤ 16.7 ms).
// Then 1 kHz again with the CPU throttled 2× (as the Simulator's), the
// figures' names ending in `-cpu-2x-slower`.
const DEVICE_CASES = [[100, 1], [1000, 1], [1000, 2]];
const DEVICE_SECONDS = 10;
if (want('device')) {
  const bin = quadlabBin('bench');
  for (const backend of BACKENDS) {
    for (const [hz, slowdown] of DEVICE_CASES) {
      const suffix = slowdown > 1 ? `-cpu-${slowdown}x-slower` : '';
      const browser = await launch(backend.args);
      const { page, context, problems } = await newPage(browser, { width: 1280, height: 720 });
      if (slowdown > 1) {
        const cdp = await context.newCDPSession(page);
        await cdp.send('Emulation.setCPUThrottlingRate', { rate: slowdown });
      }
      const sitl = new Sitl(bin, ['--telemetry-hz', String(hz)]);
      await page.exposeFunction('__sitlRead', (id) => (id === 'bench' ? sitl.read() : { end: 'error' }));
      await page.exposeFunction('__sitlWrite', (id, bytes) => { if (id === 'bench') sitl.write(bytes); });
      await page.addInitScript(fakeSerial);
      await page.goto(`${base}/#/device`);
      await page.waitForFunction(() => window.wasmBindings?.device_status !== undefined, null, { timeout: 60_000 });
      await page.evaluate(() => window.__fakeSerial.plug('bench'));
      await page.locator('#device-kind').selectOption('serial');
      await page.locator('#device-connect').click();
      await page.waitForFunction(() => {
        const s = window.wasmBindings.device_status();
        return s.state === 'connected' && s.telemetry > 10;
      }, null, { timeout: 30_000 }).catch(() => {
        throw new Error(`device ${hz} Hz on ${backend.name}: no handshake over the fake port; sitl said: ${sitl.stderr.trim()}`);
      });
      const r = await page.evaluate((seconds) => new Promise((resolve) => {
        const times = [];
        let s0 = null, t0 = 0;
        const start = performance.now();
        const tick = (now) => {
          if (now - start > 1000) {
            if (s0 === null) {
              s0 = window.wasmBindings.device_status();
              t0 = performance.now();
            }
            times.push(now);
          }
          if (now - start < 1000 + seconds * 1000) {
            requestAnimationFrame(tick);
            return;
          }
          const s1 = window.wasmBindings.device_status();
          const wall = (performance.now() - t0) / 1000;
          const d = [];
          for (let i = 1; i < times.length; i++) d.push(times[i] - times[i - 1]);
          d.sort((a, b) => a - b);
          const plots = window.wasmBindings.device_live_status().samples;
          resolve({
            p95: d[Math.min(d.length - 1, Math.floor(d.length * 0.95))],
            missed: d.filter((x) => x > 1.5 * (1000 / 60)).length,
            intervals: d.length,
            telemetry: s1.telemetry - s0.telemetry,
            total: s1.telemetry,
            rate: (s1.telemetry - s0.telemetry) / wall,
            gaps: s1.gaps,
            crc: s1.crc,
            state: s1.state,
            plots,
          });
        };
        requestAnimationFrame(tick);
      }), DEVICE_SECONDS);
      const view = await readBackStats(page, 'device-view3d');
      if (view.backend !== backend.expect) throw new Error(`device view on ${view.backend}, expected ${backend.expect}`);
      if (r.state !== 'connected') throw new Error(`device ${hz} Hz on ${backend.name}: the link ended ${r.state}`);
      if (problems.length > 0) throw new Error(`device ${hz} Hz on ${backend.name}: ${problems.join('; ')}`);
      const name = `device-${hz}hz`;
      console.log(JSON.stringify({
        name: `${name}-telemetry-rate-${backend.name}${suffix}`, value: Math.round(r.rate * 10) / 10, unit: 'frames/s',
        frames: r.telemetry, seconds: DEVICE_SECONDS, plot_samples: r.plots.angles,
      }));
      console.log(JSON.stringify({
        name: `${name}-sequence-gaps-${backend.name}${suffix}`, value: r.gaps, unit: 'gaps',
        crc_errors: r.crc, of_frames: r.total,
      }));
      console.log(JSON.stringify({
        name: `${name}-frame-p95-${backend.name}${suffix}`, value: Math.round(r.p95 * 10) / 10, unit: 'ms',
        intervals: r.intervals, missed: r.missed, timer: await timerResolution(page),
      }));
      sitl.unplug('end');
      await context.close();
      await browser.close();
    }
  }
}
