// End-to-end test of the Simulator page (#/sim) on the release build, on
// WebGL2 and on WebGPU: the browser's CSV equals `quadlab simulate`, the 3D
// view tilts with the roll step, the plots draw and read out, permalinks
// round-trip, bad input is refused inline, a diverging run stops with a
// banner, unknown link versions fall back to the defaults, and a hitch
// shows the "slowed" notice only for a while.
// Usage: node sim.mjs BASE_URL (cargo xtask test --only e2e).
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import path from 'node:path';
import { BACKENDS, launch, newPage, readBackStats, signatureDistance, fail, check, assert, summary } from './lib.mjs';

const base = process.argv[2];
if (!base) {
  console.error('usage: node sim.mjs BASE_URL');
  process.exit(2);
}
const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');


/** `quadlab simulate` of an example scenario, from the native build
 * (QUADLAB_BIN, else `cargo run`). */
const cliCsv = (scenario) => cliCsvOfFile(path.join(root, 'examples/scenarios', `${scenario}.toml`));

/** `quadlab simulate PATH` for a scenario file anywhere. */
function cliCsvOfFile(file) {
  const [cmd, args] = process.env.QUADLAB_BIN
    ? [process.env.QUADLAB_BIN, ['simulate', file]]
    : ['cargo', ['run', '-q', '-p', 'quadlab-cli', '--', 'simulate', file]];
  return execFileSync(cmd, args, { cwd: root, maxBuffer: 1 << 28, stdio: ['ignore', 'pipe', 'ignore'] }).toString();
}

/** Two CSV texts the same bytes; where they are not, the first number
 * off by more than 1e-9 (relative to max(1, |x|)), or the first line that
 * differs. The browser and the CLI run the same core, and its sin/cos is
 * libm's bit for bit on every target (`core/src/math.rs`). */
function compareCsv(a, b) {
  const near = compareCsvNumbers(a, b);
  if (a !== b) {
    const la = a.split('\n'), lb = b.split('\n');
    const i = la.findIndex((line, k) => line !== lb[k]);
    throw new Error(`the CSVs differ (all numbers within 1e-9, worst ${near.worst}); first at line ${i + 1}:\nbrowser ${la[i]}\nCLI     ${lb[i]}`);
  }
  return near;
}

/** Every number of two CSV texts within 1e-9 (relative to max(1, |x|)). */
function compareCsvNumbers(a, b) {
  const la = a.trim().split('\n'), lb = b.trim().split('\n');
  assert(la.length === lb.length, `row counts differ: browser ${la.length}, CLI ${lb.length}`);
  assert(la[0] === lb[0], `headers differ:\n${la[0]}\n${lb[0]}`);
  let worst = 0;
  for (let i = 1; i < la.length; i++) {
    const ra = la[i].split(','), rb = lb[i].split(',');
    assert(ra.length === rb.length, `row ${i}: ${ra.length} vs ${rb.length} columns`);
    for (let k = 0; k < ra.length; k++) {
      const x = Number(ra[k]), y = Number(rb[k]);
      assert(Number.isFinite(x) && Number.isFinite(y), `row ${i} col ${k}: '${ra[k]}' vs '${rb[k]}'`);
      const d = Math.abs(x - y) / Math.max(1, Math.abs(y));
      worst = Math.max(worst, d);
      assert(d <= 1e-9, `row ${i} col ${k}: browser ${ra[k]}, CLI ${rb[k]}`);
    }
  }
  return { rows: la.length - 1, worst };
}

const nextFrames = (page, n = 2) =>
  page.evaluate((n) => new Promise((r) => {
    let k = 0;
    const f = () => (++k >= n ? r() : requestAnimationFrame(f));
    requestAnimationFrame(f);
  }), n);

async function openSim(page, hash = '#/sim') {
  await page.goto(`${base}/${hash}`);
  await page.waitForFunction(() => window.wasmBindings?.sim_status !== undefined, null, { timeout: 60_000 });
  await page.waitForFunction(
    () => /Graphics: (WebGPU|WebGL2|unavailable)/.test(document.getElementById('status-backend')?.textContent ?? ''),
    null, { timeout: 60_000 });
}
const status = (page) => page.evaluate(() => window.wasmBindings.sim_status());
const runUntil = (page, t) => page.evaluate((t) => window.wasmBindings.sim_run_until(t), t);

/** Coloured (non-background, non-grid) pixels of a plot canvas, as a fraction. */
const plotInk = (page, id) => page.evaluate((id) => {
  const c = document.getElementById(id);
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let ink = 0;
  for (let i = 0; i < d.length; i += 4) {
    const r = d[i], g = d[i + 1], b = d[i + 2];
    const spread = Math.max(r, g, b) - Math.min(r, g, b);
    if (spread > 60) ink++; // series colours are saturated; background and grid are grey-blue
  }
  return ink / (d.length / 4);
}, id);

/** Every set-up field's shown value, by key. */
const fieldValues = (page) => page.evaluate(() => Object.fromEntries(
  [...document.querySelectorAll('[id^="sim-f-"]')].map((e) => [e.name, e.value])));

async function setField(page, key, value) {
  const el = page.locator(`#sim-f-${key}`);
  const tag = await el.evaluate((e) => e.tagName);
  if (tag === 'SELECT') await el.selectOption(value);
  else {
    await el.fill(value);
    await el.press('Enter');
  }
}

const expected = cliCsv('fig8-roll-step');

for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { page, problems, context } = await newPage(browser);
  await context.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: new URL(base).origin });

  await check(`${backend.name}: the page runs fig8-roll-step live`, async () => {
    await openSim(page);
    const s0 = await status(page);
    assert(/scenario=fig8-roll-step/.test(s0.query), `query '${s0.query}'`);
    await page.waitForFunction(() => window.wasmBindings.sim_status().t_s > 0.2, null, { timeout: 20_000 });
    const clock = await page.locator('#sim-clock').textContent();
    assert(/t = \d+\.\d{3} s \/ 5\.0 s/.test(clock), `clock '${clock}'`);
    assert((await page.locator('#sim-motor-diagram svg text').count()) >= 4, 'motor diagram has no numbers');
    const tune = await page.locator('#sim-tune-report').textContent();
    assert(/rad\/s/.test(tune) && /roll/.test(tune), `tune report '${tune}'`);
    // The run (and its auto-tune) starts after the 3D view's first frame,
    // not between navigation and it.
    const [frame, run] = await page.evaluate(() => ['quadlab-first-frame', 'quadlab-run-started']
      .map((n) => performance.getEntriesByName(n)[0]?.startTime ?? null));
    assert(frame !== null && run !== null && run >= frame, `first frame at ${frame} ms, run started at ${run} ms`);
  });

  await check(`${backend.name}: the 3D view tilts during the roll step`, async () => {
    await page.locator('#sim-reset').click();
    await page.locator('#sim-pause').click();
    await runUntil(page, 0.4);
    await nextFrames(page, 3);
    const before = await readBackStats(page);
    assert(before.backend === backend.expect, `read-back on ${before.backend}`);
    await nextFrames(page, 3);
    const again = await readBackStats(page);
    const t = await runUntil(page, 2.0);
    assert(Math.abs(t - 2.0) < 1e-6, `ran to ${t} s`);
    await nextFrames(page, 3);
    const after = await readBackStats(page);
    const noise = signatureDistance(before.signature, again.signature);
    const tilt = signatureDistance(before.signature, after.signature);
    const roll = await page.locator('#sim-ro-phi-true').textContent();
    assert(parseFloat(roll) > 5, `roll readout '${roll}' after the step`);
    assert(tilt > 0.05 && tilt > 3 * noise, `the view changed by ${tilt.toFixed(3)} (noise ${noise.toFixed(3)})`);
    if (process.env.VERBOSE) console.log(`     tilt ${tilt.toFixed(3)}, noise ${noise.toFixed(3)}`);
  });

  await check(`${backend.name}: exported CSV equals quadlab simulate byte for byte`, async () => {
    await page.locator('#sim-reset').click();
    await runUntil(page, Infinity);
    const s = await status(page);
    assert(s.done && s.stopped === null, `run not done: ${JSON.stringify(s)}`);
    const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#sim-csv').click()]);
    assert(download.suggestedFilename() === 'fig8-roll-step.csv', `file name ${download.suggestedFilename()}`);
    const file = await download.path();
    const { readFileSync } = await import('node:fs');
    const csv = readFileSync(file, 'utf8');
    const { rows } = compareCsv(csv, expected);
    assert(rows === 5001, `${rows} rows`);
  });

  await check(`${backend.name}: plots draw and the hover readout shows values`, async () => {
    await nextFrames(page, 2);
    for (const id of ['angles', 'rates', 'commands', 'rotors', 'altitude']) {
      const ink = await plotInk(page, `sim-canvas-${id}`);
      assert(ink > 0.002, `plot ${id} is blank (${ink})`);
    }
    assert(await page.locator('#sim-plot-residual').isHidden(), 'residual plot shown without a compared model');
    await page.locator('#sim-canvas-angles').scrollIntoViewIfNeeded();
    const box = await page.locator('#sim-canvas-angles').boundingBox();
    await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.5);
    await nextFrames(page, 3);
    const text = await page.locator('#sim-readout-angles').textContent();
    assert(/^at t = \d+\.\d{3} s · φ -?\d+\.\d{2}° · θ/.test(text), `readout '${text}'`);
    assert(!/NaN/.test(text), `readout '${text}'`);
    // Zoom: the wheel halves the window.
    const spanBefore = await page.locator('#sim-span').textContent();
    await page.mouse.wheel(0, -350);
    await nextFrames(page, 2);
    const spanAfter = await page.locator('#sim-span').textContent();
    assert(spanBefore !== spanAfter && /window \d+\.\d s/.test(spanAfter), `span ${spanBefore} → ${spanAfter}`);
    // PNG export.
    const [png] = await Promise.all([page.waitForEvent('download'), page.locator('#sim-plot-angles .sim-png').click()]);
    assert(png.suggestedFilename() === 'quadlab-angles.png', png.suggestedFilename());
    await page.mouse.move(0, 0);
  });

  await check(`${backend.name}: invalid input is shown inline and the set-up is kept`, async () => {
    const q0 = (await status(page)).query;
    const mass0 = await page.evaluate(() => window.wasmBindings.sim_get('mass'));
    for (const bad of ['-1', 'NaN', 'heavy']) {
      await setField(page, 'mass', bad);
      const err = await page.locator('#sim-err-mass').textContent();
      assert(err.length > 5 && /mass/.test(err), `no inline error for '${bad}': '${err}'`);
      assert((await page.locator('#sim-f-mass').getAttribute('aria-invalid')) === 'true', 'aria-invalid missing');
      const s = await status(page);
      assert(s.query === q0, `the set-up changed on '${bad}': ${s.query}`);
      assert(await page.evaluate(() => window.wasmBindings.sim_get('mass')) === mass0, 'mass changed');
    }
    // The run still goes on with the kept set-up.
    await page.locator('#sim-reset').click();
    if ((await status(page)).paused) await page.locator('#sim-pause').click();
    await page.waitForFunction(() => window.wasmBindings.sim_status().t_s > 0.1, null, { timeout: 20_000 });
    // A valid value clears the error.
    await setField(page, 'mass', String(Number(mass0) * 1.1));
    assert((await page.locator('#sim-err-mass').textContent()) === '', 'error not cleared');
    assert(/mass=/.test((await status(page)).query), 'valid mass not in the set-up');
    assert(/#\/sim\?v=1&.*mass=/.test(page.url()), `the address ${page.url()} does not hold the change`);
  });

  await check(`${backend.name}: permalink round trip through Copy link`, async () => {
    await setField(page, 'model', 'lagrange');
    await setField(page, 'compare', 'lagrange-printed');
    await setField(page, 'roll_kp', '2.5');
    await setField(page, 'roll_kd', '0.4');
    await setField(page, 'seed', '7');
    const shown = await fieldValues(page);
    await page.locator('#sim-copy-link').click();
    await page.waitForFunction(() => /copied|copy the link/i.test(document.getElementById('sim-notice').textContent), null, { timeout: 5_000 });
    let link = await page.evaluate(() => navigator.clipboard.readText().catch(() => ''));
    if (!link) link = await page.locator('#sim-link-text').inputValue();
    assert(link.includes('#/sim?v=1') && link.includes('roll_kp=2.5'), `link '${link}'`);
    // The residual plot runs with a compared model.
    assert(await page.locator('#sim-plot-residual').isVisible(), 'residual plot hidden with a compared model');
    const other = await context.newPage();
    await openSim(other, link.slice(link.indexOf('#')));
    const restored = await fieldValues(other);
    assert(JSON.stringify(restored) === JSON.stringify(shown),
      `fields differ:\n${JSON.stringify(shown)}\n${JSON.stringify(restored)}`);
    assert(await other.locator('#sim-notice').isHidden(), 'a valid link reported problems');
    // A reload restores it too.
    await other.reload();
    await other.waitForFunction(() => window.wasmBindings?.sim_status !== undefined, null, { timeout: 60_000 });
    assert(JSON.stringify(await fieldValues(other)) === JSON.stringify(shown), 'reload lost the set-up');
    await other.close();
  });

  await check(`${backend.name}: Save scenario reproduces the changed run in quadlab simulate`, async () => {
    // The set-up of the permalink check: Lagrange, given roll gains, seed 7, a heavier vehicle.
    await page.locator('#sim-reset').click();
    await runUntil(page, Infinity);
    const [csvDl] = await Promise.all([page.waitForEvent('download'), page.locator('#sim-csv').click()]);
    const [tomlDl] = await Promise.all([page.waitForEvent('download'), page.locator('#sim-save').click()]);
    assert(tomlDl.suggestedFilename() === 'fig8-roll-step.toml', tomlDl.suggestedFilename());
    const { readFileSync } = await import('node:fs');
    const browserCsv = readFileSync(await csvDl.path(), 'utf8');
    const toml = readFileSync(await tomlDl.path(), 'utf8');
    assert(/lagrange/.test(toml) && /2\.5/.test(toml), `saved scenario lacks the changes:\n${toml}`);
    const cli = cliCsvOfFile(await tomlDl.path());
    const { rows } = compareCsv(browserCsv, cli);
    assert(rows > 1000, `${rows} rows`);
  });

  await check(`${backend.name}: Load scenario… loads a file, and refuses a broken one`, async () => {
    const q0 = (await status(page)).query;
    await page.locator('#sim-load').setInputFiles({
      name: 'broken.toml', mimeType: 'text/plain', buffer: Buffer.from('model = 3\n'),
    });
    await page.waitForFunction(() => /not loaded/.test(document.getElementById('sim-notice').textContent), null, { timeout: 5_000 });
    assert((await status(page)).query === q0, 'a broken file changed the set-up');
    const { readFileSync } = await import('node:fs');
    const text = readFileSync(path.join(root, 'examples/scenarios/hover.toml'), 'utf8');
    await page.locator('#sim-load').setInputFiles({ name: 'mine.toml', mimeType: 'text/plain', buffer: Buffer.from(text) });
    await page.waitForFunction(() => /Loaded/.test(document.getElementById('sim-notice').textContent), null, { timeout: 5_000 });
    assert((await page.locator('#sim-f-scenario').inputValue()) === 'custom', 'scenario selector does not show custom');
    assert(/scenario=custom&file=/.test((await status(page)).query), 'the file is not in the permalink');
  });

  await check(`${backend.name}: a diverging run stops with a banner, plots stay finite`, async () => {
    await setField(page, 'scenario', 'pitch-to-singularity');
    assert(await page.locator('#sim-banner').isHidden(), 'banner before the run stops');
    await runUntil(page, Infinity);
    const s = await status(page);
    assert(s.stopped !== null, `the run did not stop: ${JSON.stringify(s)}`);
    await nextFrames(page, 3);
    const banner = await page.locator('#sim-banner');
    assert(await banner.isVisible(), 'no banner');
    const text = await banner.textContent();
    assert(/stopped at t = \d+\.\d{3} s/.test(text) && text.length > 40, `banner '${text}'`);
    const readouts = await page.locator('#route-sim').textContent();
    assert(!/NaN|Infinity/.test(readouts), 'NaN or Infinity shown on the page');
    const ink = await plotInk(page, 'sim-canvas-angles');
    assert(ink > 0.002, `the angle plot is blank after the stop (${ink})`);
    // Still responsive: Reset starts the run again.
    await page.locator('#sim-reset').click();
    const s2 = await status(page);
    assert(s2.t_s === 0 && s2.stopped === null, `after reset: ${JSON.stringify(s2)}`);
    assert(await banner.isHidden(), 'banner still shown after reset');
  });

  await check(`${backend.name}: keyboard: Space, R, arrows, ?`, async () => {
    await setField(page, 'scenario', 'fig8-roll-step');
    await page.locator('#sim-title').focus();
    const p0 = (await status(page)).paused;
    await page.keyboard.press('Space');
    assert((await status(page)).paused === !p0, 'Space did not toggle pause');
    if (!(await status(page)).paused) await page.keyboard.press('Space');
    // Each nudge moves the setpoint the controller holds; let it tick between them.
    await runUntil(page, 1.0);
    await page.keyboard.press('ArrowRight');
    await runUntil(page, 1.1);
    await page.keyboard.press('ArrowRight');
    await runUntil(page, 1.2);
    const ref = await page.locator('#sim-ro-phi-ref').textContent();
    assert(Math.abs(parseFloat(ref) - 12) < 1e-6, `roll reference '${ref}' after two nudges from 10°`);
    await page.keyboard.press('r');
    assert((await status(page)).t_s === 0, 'R did not reset');
    await page.keyboard.press('?');
    assert(await page.locator('#sim-keys-dialog').isVisible(), 'no key list');
    await page.keyboard.press('Escape');
    assert(await page.locator('#sim-keys-dialog').isHidden(), 'Esc did not close the key list');
  });

  await check(`${backend.name}: an unknown link version is explained and gives the defaults`, async () => {
    const fresh = await context.newPage();
    await openSim(fresh, '#/sim');
    const defaults = await fieldValues(fresh);
    await fresh.close();
    const other = await context.newPage();
    await openSim(other, '#/sim?v=99&mass=3&scenario=hover');
    const notice = other.locator('#sim-notice');
    assert(await notice.isVisible(), 'no explanation');
    const text = await notice.textContent();
    assert(/version 99/.test(text) && /default/.test(text), `notice '${text}'`);
    assert(JSON.stringify(await fieldValues(other)) === JSON.stringify(defaults), 'not the defaults');
    // Rejected fields of a valid version are named.
    await openSim(other, '#/sim?v=1&mass=-2&bogus=%3Cimg%20src%3Dx%3E');
    await other.waitForFunction(() => /unknown field/.test(document.getElementById('sim-notice').textContent), null, { timeout: 5_000 });
    const t2 = await other.locator('#sim-notice').textContent();
    assert(/mass/.test(t2) && /unknown field/.test(t2), `notice '${t2}'`);
    assert((await other.locator('#sim-notice img').count()) === 0, 'link text injected as HTML');
    await other.close();
  });

  await check(`${backend.name}: a 0.5 s hitch shows "slowed" with the rate, which clears once the run keeps up`, async () => {
    const clock = () => page.locator('#sim-clock').textContent();
    // ×0.25: the 5 s run lasts 20 s of wall time, so it is not done meanwhile.
    await page.locator('#sim-speed').selectOption('0.25');
    await page.evaluate(() => window.wasmBindings.sim_reset(false));
    await page.waitForTimeout(500);
    // The main thread blocked for 0.6 s: the next frame is late.
    await page.evaluate(() => { const t = performance.now(); while (performance.now() - t < 600); });
    await page.waitForFunction(() => /slowed: .* the run goes at ×\d\.\d\d of real time/.test(document.getElementById('sim-clock').textContent),
      null, { timeout: 2_000 }).catch(async () => { throw new Error(`no notice: '${await clock()}'`); });
    await page.waitForFunction(() => !/slowed/.test(document.getElementById('sim-clock').textContent),
      null, { timeout: 10_000 }).catch(async () => { throw new Error(`the notice stuck: '${await clock()}'`); });
    // A pause longer than the window does not count once the run resumes.
    await page.locator('#sim-pause').click();
    await page.waitForTimeout(2500);
    await page.locator('#sim-pause').click();
    await page.waitForTimeout(300);
    assert(!/slowed/.test(await clock()), `resumed: '${await clock()}'`);
    await page.locator('#sim-speed').selectOption('1');
  });

  await check(`${backend.name}: no console errors`, async () => {
    assert(problems.length === 0, problems.join('\n'));
  });
  await context.close();
  await browser.close();
}

// Without WebGPU and WebGL the simulation, its readouts and plots still run.
{
  const browser = await launch(['--disable-3d-apis']);
  const { page, problems, context } = await newPage(browser);
  await check('no 3D API: the simulation and the plots still run', async () => {
    await openSim(page);
    await page.waitForFunction(() => window.wasmBindings.sim_status().t_s > 0.7, null, { timeout: 20_000 });
    await nextFrames(page, 2);
    const ink = await plotInk(page, 'sim-canvas-angles');
    assert(ink > 0.002, `the angle plot is blank (${ink})`);
    const roll = await page.locator('#sim-ro-phi-true').textContent();
    assert(/^-?\d+\.\d{2}°$/.test(roll), `roll readout '${roll}'`);
    const errors = problems.filter((p) => !p.includes('WebGL'));
    assert(errors.length === 0, errors.join('\n'));
  });
  await context.close();
  await browser.close();
}

summary('sim e2e');
