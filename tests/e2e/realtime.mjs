// The Simulator keeps up in the build `cargo xtask serve` serves: on both
// backends, from 3 s on (its first second, plus the 2 s the "slowed" meter
// looks back over, so a start-up hitch has aged out), the simulated clock
// advances at ×1 of wall time (≥ 0.9) and the clock never says "slowed". The serve-watch
// stage runs it against `trunk serve` (xtask/src/serve.rs); not part of the
// e2e stage. Usage: node realtime.mjs BASE_URL
import { BACKENDS, launch, newPage, check, assert, summary } from './lib.mjs';

const base = process.argv[2];
if (!base) {
  console.error('usage: node realtime.mjs BASE_URL');
  process.exit(2);
}

for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { page, problems, context } = await newPage(browser);
  await check(`${backend.name}: the served Simulator runs at ×1 without "slowed" once start-up has aged out of the meter`, async () => {
    await page.goto(`${base}/#/sim?v=1&scenario=fig8-roll-step&duration=60`);
    await page.waitForFunction(() => document.body.dataset.firstFrame !== undefined, null, { timeout: 120_000 });
    await page.waitForFunction(() => window.wasmBindings?.sim_status !== undefined, null, { timeout: 60_000 });
    const status = await page.locator('#status-backend').textContent();
    assert(status.includes(backend.expect), `status line says '${status}', expected ${backend.expect}`);
    const r = await page.evaluate(() => new Promise((resolve) => {
      const start = performance.now();
      let t0Sim = null, t0Wall = null, slowed = null, frames = 0;
      const tick = (now) => {
        if (now - start > 3000) {
          if (t0Sim === null) {
            t0Sim = window.wasmBindings.sim_status().t_s;
            t0Wall = now;
          }
          frames++;
          const clock = document.getElementById('sim-clock')?.textContent ?? '';
          if (slowed === null && /slowed/.test(clock)) slowed = `${((now - start) / 1000).toFixed(2)} s: ${clock}`;
        }
        if (now - start < 7000) requestAnimationFrame(tick);
        else {
          const t = window.wasmBindings.sim_status().t_s;
          resolve({ simPerWall: (t - t0Sim) / ((now - t0Wall) / 1000), slowed, frames, seconds: (now - t0Wall) / 1000 });
        }
      };
      requestAnimationFrame(tick);
    }));
    console.log(`     ${backend.name}: ×${r.simPerWall.toFixed(3)} of wall time, ${(r.frames / r.seconds).toFixed(1)} frames/s`);
    assert(r.simPerWall >= 0.9, `the simulated clock ran at ×${r.simPerWall.toFixed(3)} of wall time`);
    assert(r.slowed === null, `the clock said "slowed" after 3 s (at ${r.slowed})`);
    assert(problems.length === 0, problems.join('; '));
  });
  await context.close();
  await browser.close();
}
summary('realtime');
