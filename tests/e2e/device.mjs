// End-to-end test of the Device page (#/device) on the release build, on
// WebGL2 and on WebGPU, against the in-browser virtual quadcopter (lab's
// VirtualQuad on the rig): connect and handshake, parameter read-back and a
// refused value, arm, every mode, the live plots and 3D view following the
// telemetry, a recorded square-wave CSV that `quadlab identify` accepts, emergency stop by button and by Esc,
// disconnect and reconnect, settings kept over a reload, and the test
// transport.
// Usage: node device.mjs BASE_URL (cargo xtask test --only e2e).
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { mkdtempSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { BACKENDS, launch, newPage, readBackStats, signatureDistance, check, assert, summary } from './lib.mjs';

const base = process.argv[2];
if (!base) {
  console.error('usage: node device.mjs BASE_URL');
  process.exit(2);
}
const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');

/** `quadlab identify FILE` from the native build (QUADLAB_BIN, else `cargo run`). */
function identify(file) {
  const [cmd, args] = process.env.QUADLAB_BIN
    ? [process.env.QUADLAB_BIN, ['identify', file]]
    : ['cargo', ['run', '-q', '-p', 'quadlab-cli', '--', 'identify', file]];
  return execFileSync(cmd, args, { cwd: root, maxBuffer: 1 << 24, stdio: ['ignore', 'pipe', 'pipe'] }).toString();
}

const status = (page) => page.evaluate(() => window.wasmBindings.device_status());
const waitStatus = (page, pred, what, timeout = 5_000) =>
  page.waitForFunction(pred, null, { timeout }).catch(async () => {
    throw new Error(`${what}: ${JSON.stringify(await status(page))}`);
  });

async function openDevice(page) {
  await page.goto(`${base}/#/device`);
  await page.waitForFunction(() => window.wasmBindings?.device_status !== undefined, null, { timeout: 60_000 });
}

async function connectVirtual(page) {
  await page.locator('#device-kind').selectOption('virtual');
  await page.locator('#device-connect').click();
  await waitStatus(page, () => {
    const s = window.wasmBindings.device_status();
    return s.state === 'connected' && s.telemetry > 10;
  }, 'no handshake and telemetry');
}

const liveStatus = (page) => page.evaluate(() => window.wasmBindings.device_live_status());

/** Pixels of the φ series' colour (Okabe–Ito orange, #e69f00) in a plot canvas, and a hash of the canvas. */
const plotPixels = (page, id) => page.evaluate((id) => {
  const c = document.getElementById(id);
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let orange = 0, hash = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - 0xe6) < 40 && Math.abs(d[i + 1] - 0x9f) < 40 && d[i + 2] < 60) orange++;
    hash = (hash * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) >>> 0;
  }
  return { orange, hash, width: c.width };
}, id);

async function setMotors(page, pct) {
  for (let k = 1; k <= 4; k++) await page.locator(`#device-m${k}-value`).fill(String(pct));
  await page.locator('#device-update').click();
}

for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { page, problems, context } = await newPage(browser);

  await check(`${backend.name}: connect to the virtual quadcopter, handshake, status line`, async () => {
    await openDevice(page);
    const before = await page.locator('#device-status').textContent();
    assert(before.includes('disconnected'), `status '${before}'`);
    assert(await page.locator('#device-arm').isDisabled(), 'Arm enabled while disconnected');
    await connectVirtual(page);
    const version = await page.locator('#device-version').textContent();
    assert(/virtual quadcopter/.test(version) && /protocol v\d+ \(this page v\d+\)/.test(version), `version '${version}'`);
    await page.waitForTimeout(1200);
    const line = await page.locator('#device-status').textContent();
    assert(/Link: connected/.test(line) && /\d+ frames\/s/.test(line) && /latency \d+ ms/.test(line)
      && /CRC errors 0/.test(line) && /sequence gaps 0/.test(line) && /failsafe none/.test(line), `status '${line}'`);
  });

  await check(`${backend.name}: parameters read back; a bad value is refused before sending`, async () => {
    await waitStatus(page, () => window.wasmBindings.device_status().params !== undefined, 'no read-back');
    await page.locator('#device-param-square_period').fill('2');
    await page.locator('#device-param-square_period-set').click();
    await waitStatus(page, () => window.wasmBindings.device_status().params?.square_period === 2, 'no read-back of 2 s');
    const answer = await page.locator('#device-param-square_period-answer').textContent();
    assert(answer.includes('✓'), `answer '${answer}'`);
    await page.locator('#device-param-square_period').fill('-1');
    await page.locator('#device-param-square_period-set').click();
    const refused = await page.locator('#device-param-square_period-answer').textContent();
    assert(/✗ not sent/.test(refused), `answer '${refused}'`);
    assert((await status(page)).params.square_period === 2, 'the bad value reached the vehicle');
    await page.locator('#device-params-revert').click();
    await waitStatus(page, () => window.wasmBindings.device_status().params?.square_period === 1, 'revert did not read back 1 s');
  });

  await check(`${backend.name}: arm, manual mode (Update), single axis, square wave`, async () => {
    await page.locator('#device-arm').click();
    await waitStatus(page, () => window.wasmBindings.device_status().armed === true, 'not armed');
    await setMotors(page, 20);
    await waitStatus(page, () => window.wasmBindings.device_status().motors?.every((m) => Math.abs(m - 20) < 0.5), 'motors not at 20 %');
    assert(await page.locator('#device-arm').isDisabled(), 'Arm enabled while armed');
    await page.locator('#device-mode').selectOption('single');
    await page.locator('#device-set-mode').click();
    await waitStatus(page, () => window.wasmBindings.device_status().mode === 'single axis', 'not in single axis');
    await page.locator('#device-reference').fill('10');
    await page.locator('#device-set-reference').click();
    await waitStatus(page, () => Math.abs(window.wasmBindings.device_status().roll_ref_rad - 0.1745) < 1e-3, 'reference not 10°');
    await page.locator('#device-record').click();
    await page.locator('#device-sq-amp').fill('5');
    await page.locator('#device-sq-period').fill('1');
    await page.locator('#device-square').click();
    await waitStatus(page, () => window.wasmBindings.device_status().mode === 'square wave', 'not in square wave');
  });

  await check(`${backend.name}: the live plots and the 3D view follow the telemetry`, async () => {
    const s0 = await liveStatus(page);
    for (const k of ['angles', 'rates', 'commands', 'altitude']) {
      assert(s0.samples[k] > 50, `plot ${k} holds ${s0.samples[k]} samples`);
    }
    assert(s0.samples.rotors === undefined && s0.samples.residual === undefined, `plots ${Object.keys(s0.samples)}`);
    const p0 = await plotPixels(page, 'device-canvas-angles');
    assert(p0.width > 50 && p0.orange > 30, `the attitude plot shows no roll trace (${p0.orange} orange pixels)`);
    const readout = await page.locator('#device-readout-angles').textContent();
    assert(/now t = [\d.]+ s · φ -?[\d.]+°/.test(readout), `readout '${readout}'`);
    const v0 = await readBackStats(page, 'device-view3d');
    assert(v0.backend === backend.expect, `device view on ${v0.backend}`);
    // The square wave (±5°, 1 s) moves the roll: the view and the plot change.
    let moved = 0;
    for (let k = 0; k < 8 && moved <= 0.05; k++) {
      await page.waitForTimeout(250);
      moved = Math.max(moved, signatureDistance(v0.signature, (await readBackStats(page, 'device-view3d')).signature));
    }
    assert(moved > 0.05, `the device's 3D view changed by only ${moved.toFixed(3)}`);
    const v1 = await readBackStats(page, 'device-view3d');
    assert(v1.frames > v0.frames, `device view frames ${v0.frames} → ${v1.frames}`);
    const s1 = await liveStatus(page);
    assert(s1.samples.angles > s0.samples.angles, `no new samples (${s0.samples.angles} → ${s1.samples.angles})`);
    const p1 = await plotPixels(page, 'device-canvas-angles');
    assert(p1.hash !== p0.hash, 'the attitude plot did not change');
    // The Simulator's view is another one, untouched by telemetry.
    assert((await page.locator('#sim-canvas-angles').count()) === 1, 'the Simulator plot ids changed');
  });

  await check(`${backend.name}: a recorded square-wave CSV goes into quadlab identify`, async () => {
    await page.waitForTimeout(5000);
    await page.locator('#device-record').click();
    const s = await status(page);
    assert(s.rows >= 200, `only ${s.rows} rows`);
    const csv = await page.evaluate(() => window.wasmBindings.device_csv());
    assert(csv.startsWith('t,phi,'), `header '${csv.slice(0, 40)}'`);
    const dir = mkdtempSync(path.join(os.tmpdir(), 'quadlab-device-'));
    const file = path.join(dir, 'square.csv');
    writeFileSync(file, csv);
    const out = identify(file);
    assert(/gain|time_constant|natural|omega|zeta/i.test(out), `identify said '${out.slice(0, 200)}'`);
    const info = await page.locator('#device-record-info').textContent();
    assert(/rows recorded/.test(info), `record info '${info}'`);
  });

  await check(`${backend.name}: emergency stop latches, reset, Esc stops too`, async () => {
    await page.locator('#device-stop').click();
    await waitStatus(page, () => {
      const s = window.wasmBindings.device_status();
      return s.mode === 'EMERGENCY STOP' && s.armed === false;
    }, 'no emergency stop');
    assert(await page.locator('#device-arm').isDisabled(), 'Arm enabled while latched');
    await page.locator('#device-reset-stop').click();
    await waitStatus(page, () => window.wasmBindings.device_status().mode === 'disarmed', 'reset did not clear');
    await page.locator('#device-mode').selectOption('manual');
    await page.locator('#device-set-mode').click();
    await setMotors(page, 0);
    await waitStatus(page, () => window.wasmBindings.device_status().control_mode === 'manual', 'not manual');
    await page.waitForFunction(() => !document.getElementById('device-arm').disabled, null, { timeout: 5_000 });
    await page.locator('#device-arm').click();
    await waitStatus(page, () => window.wasmBindings.device_status().armed === true, 'not armed again');
    await page.locator('#device-title').focus();
    await page.keyboard.press('Escape');
    await waitStatus(page, () => window.wasmBindings.device_status().mode === 'EMERGENCY STOP', 'Esc did not stop');
  });

  await check(`${backend.name}: disconnect, then Connect works again`, async () => {
    await page.locator('#device-disconnect').click();
    await waitStatus(page, () => window.wasmBindings.device_status().state === 'disconnected', 'still connected', 1_000);
    assert(await page.locator('#device-stop').isDisabled(), 'stop enabled without a link');
    await connectVirtual(page);
    await page.locator('#device-disconnect').click();
  });

  await check(`${backend.name}: connection kind and last parameters survive a reload`, async () => {
    await page.locator('#device-kind').selectOption('virtual');
    await page.reload();
    await page.waitForFunction(() => window.wasmBindings?.device_status !== undefined, null, { timeout: 60_000 });
    assert((await page.locator('#device-kind').inputValue()) === 'virtual', 'kind not kept');
    const v = await page.locator('#device-param-square_period').inputValue();
    assert(Number(v) === 1, `square period field '${v}'`);
  });

  await check(`${backend.name}: the test transport handshakes`, async () => {
    await page.evaluate(() => window.wasmBindings.device_connect_test());
    await waitStatus(page, () => window.wasmBindings.device_status().state === 'connected', 'test transport not connected');
    await page.locator('#device-disconnect').click();
  });

  await check(`${backend.name}: no console errors`, async () => {
    assert(problems.length === 0, problems.join('\n'));
  });
  await context.close();
  await browser.close();
}

summary('device e2e');
