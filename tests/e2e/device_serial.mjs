// End-to-end test of the Device page's WebSerial path (issue 12, acceptance
// (b)) on the release build, on WebGL2 and on WebGPU. A fake
// `navigator.serial` is injected into the page; its ports' readable and
// writable streams are bridged (Playwright exposeFunction) to
// `quadlab sitl --stdio` children running natively, so the page's real
// WebSerial code (requestPort with the USB filters, open with the baud,
// one reader loop, one writer) drives the same vehicle program as the
// board would. Checked: handshake and versions, parameters set and read
// back, arm, live manual mode (rate-limited, only while armed in manual),
// manual with Update, single axis, square wave, a downloaded CSV that
// `quadlab identify` accepts, the virtual twin following every command,
// its trace overlaid on the plots while it is on and gone when off,
// emergency stop, a recoverable parity error, two kinds of unplug
// (stream error + `disconnect` event; stream end) each shown as
// "disconnected" within a second with nothing written after, reconnect to
// the same adapter without the chooser, a busy port, close and reopen of
// one port, another port's disconnect ignored; then permission denied
// (NotFoundError, SecurityError) and a browser without WebSerial.
// No real board is involved.
// Usage: node device_serial.mjs BASE_URL (cargo xtask test --only e2e; the
// stage sets QUADLAB_BIN to the dev-profile `quadlab` it builds).
import { execFileSync } from 'node:child_process';
import { mkdtempSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { BACKENDS, launch, newPage, check, assert, summary } from './lib.mjs';
import { Sitl, fakeSerial, quadlabBin, root } from './lib_serial.mjs';

const base = process.argv[2];
if (!base) {
  console.error('usage: node device_serial.mjs BASE_URL');
  process.exit(2);
}
const bin = quadlabBin('device_serial');

/** `quadlab identify FILE`. */
function identify(file) {
  return execFileSync(bin, ['identify', file], { cwd: root, maxBuffer: 1 << 24, stdio: ['ignore', 'pipe', 'pipe'] }).toString();
}

const status = (page) => page.evaluate(() => window.wasmBindings.device_status());
const twin = (page) => page.evaluate(() => window.wasmBindings.device_twin());
const fakeLog = (page) => page.evaluate(() => JSON.parse(JSON.stringify(window.__fakeSerial.log)));
const waitFor = (page, pred, what, timeout = 5_000, arg = null) =>
  page.waitForFunction(pred, arg, { timeout }).catch(async () => {
    const s = await status(page).catch(() => ({}));
    const t = await twin(page).catch(() => ({}));
    throw new Error(`${what}: status ${JSON.stringify(s)} twin ${JSON.stringify(t)} message '${await page.locator('#device-message').textContent()}'`);
  });
const connected = () => {
  const s = window.wasmBindings.device_status();
  return s.state === 'connected' && s.telemetry > 10;
};

async function openDevice(page) {
  await page.goto(`${base}/#/device`);
  await page.waitForFunction(() => window.wasmBindings?.device_status !== undefined, null, { timeout: 60_000 });
}

/** Set slider `k` (1–4) to `value` as a user drag does: value, then an input event. */
const slide = (page, k, value) => page.evaluate(([k, v]) => {
  const s = document.getElementById(`device-m${k}`);
  s.value = String(v);
  s.dispatchEvent(new Event('input', { bubbles: true }));
}, [k, value]);

async function setMotors(page, pct) {
  for (let k = 1; k <= 4; k++) await page.locator(`#device-m${k}-value`).fill(String(pct));
  await page.locator('#device-update').click();
}

/** Unplug `id` and check: "disconnected" within 1 s, no hang, nothing written after. */
async function checkUnplug(page, sitl, id, how) {
  const t0 = Date.now();
  sitl.unplug(how.end ? 'end' : 'error');
  await page.evaluate(([id, how]) => window.__fakeSerial.unplug(id, how), [id, how]);
  await waitFor(page, () => window.wasmBindings.device_status().state === 'disconnected', 'not disconnected within 1 s', 1_000);
  const took = Date.now() - t0;
  const message = await page.locator('#device-message').textContent();
  assert(/disconnected/i.test(message), `message '${message}'`);
  assert(!(await page.locator('#device-connect').isDisabled()), 'Connect disabled after the unplug');
  assert(await page.locator('#device-arm').isDisabled(), 'Arm enabled without a link');
  await page.waitForTimeout(1_500);
  const t1 = Date.now();
  await page.evaluate(() => 1);
  assert(Date.now() - t1 < 500, 'the page hangs');
  const log = await fakeLog(page);
  assert(log.writesAfterUnplug === 0, `${log.writesAfterUnplug} writes after the unplug`);
  return took;
}

for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { page, problems, context } = await newPage(browser);
  const sitls = new Map();
  const plug = async (id) => {
    sitls.set(id, new Sitl(bin));
    await page.evaluate((id) => window.__fakeSerial.plug(id), id);
  };
  await page.exposeFunction('__sitlRead', (id) => sitls.get(id)?.read() ?? { end: 'error' });
  await page.exposeFunction('__sitlWrite', (id, bytes) => sitls.get(id)?.write(bytes));
  await page.addInitScript(fakeSerial);

  await check(`${backend.name}: WebSerial connect (filters, baud, one writer), handshake and versions`, async () => {
    await openDevice(page);
    await plug('a');
    await page.locator('#device-kind').selectOption('serial');
    await page.locator('#device-twin').check();
    await page.locator('#device-connect').click();
    await waitFor(page, connected, 'no handshake and telemetry over the fake port', 15_000);
    const version = await page.locator('#device-version').textContent();
    assert(/virtual quadcopter/.test(version) && /firmware “quadlab/.test(version) && /protocol v\d+ \(this page v\d+\)/.test(version), `version '${version}'`);
    const log = await fakeLog(page);
    assert(log.requests.length === 1, `${log.requests.length} requestPort calls`);
    const ids = (log.requests[0].filters ?? []).map((f) => `${f.usbVendorId.toString(16)}:${f.usbProductId.toString(16)}`).sort();
    assert(JSON.stringify(ids) === JSON.stringify(['403:6001', '483:374b', '483:5740', '10c4:ea60', '1a86:7523'].sort()), `filters ${ids}`);
    assert(log.opens.length === 1 && log.opens[0].baudRate === 115200, `opens ${JSON.stringify(log.opens)}`);
    assert(log.getWriter === 1 && log.getReader === 1, `${log.getWriter} writers, ${log.getReader} readers`);
    assert(sitls.get('a').bytesIn > 0, 'nothing reached quadlab sitl');
    await page.waitForTimeout(1_200);
    const line = await page.locator('#device-status').textContent();
    assert(/Link: connected/.test(line) && /CRC errors 0/.test(line) && /sequence gaps 0/.test(line), `status '${line}'`);
    assert((await fakeLog(page)).getWriter === 1, 'a second writer during the session');
  });

  await check(`${backend.name}: parameter set and read-back over WebSerial`, async () => {
    await waitFor(page, () => window.wasmBindings.device_status().params !== undefined, 'no read-back');
    await page.locator('#device-param-square_period').fill('2');
    await page.locator('#device-param-square_period-set').click();
    await waitFor(page, () => window.wasmBindings.device_status().params?.square_period === 2, 'no read-back of 2 s');
    const answer = await page.locator('#device-param-square_period-answer').textContent();
    assert(answer.includes('✓'), `answer '${answer}'`);
    await page.locator('#device-params-revert').click();
    await waitFor(page, () => window.wasmBindings.device_status().params?.square_period === 1, 'revert did not read back 1 s');
  });

  await check(`${backend.name}: live manual sends nothing while disarmed, and nothing later`, async () => {
    await page.locator('#device-live').check();
    await slide(page, 1, 10);
    await page.waitForTimeout(300);
    const live = await page.evaluate(() => window.wasmBindings.device_live());
    assert(live.sent === 0 && live.allowed === false, `live ${JSON.stringify(live)}`);
    const info = await page.locator('#device-live-info').textContent();
    assert(/only while armed/.test(info), `live info '${info}'`);
    await slide(page, 1, 0);
    await page.locator('#device-arm').click();
    await waitFor(page, () => window.wasmBindings.device_status().armed === true, 'not armed');
    await page.waitForTimeout(300);
    const s = await status(page);
    assert(s.motors.every((m) => m === 0), `motors ${s.motors} after arming`);
  });

  await check(`${backend.name}: live manual follows the slider, rate-limited, armed in manual`, async () => {
    const before = (await page.evaluate(() => window.wasmBindings.device_live())).sent;
    const t0 = Date.now();
    // Motors 1 and 3 (the roll pair) move together, so the rig feels no
    // roll torque and is still near level for the square-wave run below
    // (motor 1 alone at 40 % swings the pendulum rig over the top).
    for (let v = 1; v <= 40; v++) {
      await slide(page, 1, v);
      await slide(page, 3, v);
      await page.waitForTimeout(5);
    }
    const elapsed = Date.now() - t0;
    await waitFor(page, () => {
      const m = window.wasmBindings.device_status().motors;
      return m[0] === 40 && m[1] === 0 && m[2] === 40 && m[3] === 0;
    }, 'motors 1 and 3 did not follow the sliders to 40 %');
    const sent = (await page.evaluate(() => window.wasmBindings.device_live())).sent - before;
    // At most one command per 50 ms, plus the first and the trailing one.
    assert(sent >= 2 && sent <= Math.ceil((elapsed + 200) / 50) + 2, `${sent} live commands in ${elapsed} ms for 40 moves`);
    assert(sent < 80, `not rate-limited: ${sent} commands for 80 moves`);
    await waitFor(page, () => window.wasmBindings.device_twin().motors?.[0] === 40, 'the twin did not follow the live command');
    await page.locator('#device-live').uncheck();
  });

  await check(`${backend.name}: manual (Update), single axis, square wave; the twin follows`, async () => {
    await setMotors(page, 20);
    await waitFor(page, () => window.wasmBindings.device_status().motors?.every((m) => Math.abs(m - 20) < 0.5), 'motors not at 20 %');
    await waitFor(page, () => {
      const t = window.wasmBindings.device_twin();
      return t.armed === true && t.mode === 'manual' && t.motors?.every((m) => Math.abs(m - 20) < 0.5);
    }, 'the twin is not armed at 20 %');
    await page.locator('#device-mode').selectOption('single');
    await page.locator('#device-set-mode').click();
    await waitFor(page, () => window.wasmBindings.device_status().mode === 'single axis', 'not in single axis');
    await page.locator('#device-reference').fill('10');
    await page.locator('#device-set-reference').click();
    await waitFor(page, () => Math.abs(window.wasmBindings.device_status().roll_ref_rad - 0.1745) < 1e-3, 'reference not 10°');
    await waitFor(page, () => {
      const t = window.wasmBindings.device_twin();
      return t.mode === 'single axis' && Math.abs(t.roll_ref_rad - 0.1745) < 1e-3;
    }, 'the twin is not holding 10°');
    await page.locator('#device-record').click();
    await page.locator('#device-sq-amp').fill('5');
    await page.locator('#device-sq-period').fill('1');
    await page.locator('#device-square').click();
    await waitFor(page, () => window.wasmBindings.device_status().mode === 'square wave', 'not in square wave');
    await waitFor(page, () => window.wasmBindings.device_twin().mode === 'square wave', 'the twin is not in square wave');
  });

  await check(`${backend.name}: the downloaded square-wave CSV goes into quadlab identify`, async () => {
    const seen = (await twin(page)).samples;
    await page.waitForTimeout(5_000);
    await page.locator('#device-record').click();
    const s = await status(page);
    assert(s.rows >= 200, `only ${s.rows} rows`);
    const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#device-download').click()]);
    const file = path.join(mkdtempSync(path.join(os.tmpdir(), 'quadlab-serial-')), 'square.csv');
    await download.saveAs(file);
    const out = identify(file);
    assert(/gain|time_constant|natural|omega|zeta/i.test(out), `identify said '${out.slice(0, 200)}'`);
    // The twin's trace over the same 5 s: the square wave's two levels.
    const rows = await page.evaluate((seen) => window.wasmBindings.device_twin_trace(seen), seen);
    assert(rows.length >= 200, `${rows.length} twin samples in 5 s`);
    const refs = new Set(rows.map((r) => Math.round((r[2] * 180) / Math.PI)));
    assert(refs.has(15) && refs.has(5), `twin references ${[...refs]}`);
    assert(rows.every((r, k) => k === 0 || r[0] >= rows[k - 1][0]), 'twin samples out of order');
  });

  await check(`${backend.name}: emergency stop latches on the board and the twin`, async () => {
    await page.locator('#device-stop').click();
    await waitFor(page, () => {
      const s = window.wasmBindings.device_status();
      return s.mode === 'EMERGENCY STOP' && s.armed === false;
    }, 'no emergency stop');
    await waitFor(page, () => window.wasmBindings.device_twin().mode === 'EMERGENCY STOP', 'the twin did not stop');
    const t = await twin(page);
    assert(t.nacks === 0, `the twin refused ${t.nacks} commands the board took`);
  });

  await check(`${backend.name}: the plots overlay the twin's trace while the twin is on, not when it is off`, async () => {
    const kinds = ['angles', 'rates', 'commands', 'altitude'];
    const drawnOnEvery = () => {
      const l = window.wasmBindings.device_live_status();
      return l.overlay_shown && ['angles', 'rates', 'commands', 'altitude'].every((k) => l.overlay[k] > 20 && l.overlay_drawn[k] > 0);
    };
    await waitFor(page, drawnOnEvery, 'the twin is not overlaid on every plot');
    for (const k of kinds) {
      const legend = page.locator(`#device-legend-twin-${k}`);
      assert(await legend.isVisible(), `no twin legend entry on the ${k} plot`);
      assert(/twin/.test(await legend.textContent()), `legend '${await legend.textContent()}'`);
    }
    assert((await page.locator('#device-legend-twin-angles').textContent()).includes('twin φ'), 'no “twin φ” in the legend');
    await waitFor(page, () => document.getElementById('device-readout-angles').textContent.includes('twin φ'), 'the readout has no twin value');
    await page.locator('#device-twin').uncheck();
    await waitFor(page, () => {
      const l = window.wasmBindings.device_live_status();
      return !l.overlay_shown && Object.values(l.overlay_drawn).every((n) => n === 0);
    }, 'the overlay stayed after unticking the twin');
    for (const k of kinds) assert(await page.locator(`#device-legend-twin-${k}`).isHidden(), `the ${k} twin legend stayed`);
    await page.waitForTimeout(300);
    assert(!(await page.locator('#device-readout-angles').textContent()).includes('twin'), 'the readout still names the twin');
    assert((await page.evaluate(() => window.wasmBindings.device_live_status())).samples.angles > 0, 'the board trace went with the twin');
    // Ticked again mid-session: a new twin joins, and its trace is overlaid.
    await page.locator('#device-twin').check();
    await waitFor(page, () => window.wasmBindings.device_twin().running === true, 'no twin joined');
    await waitFor(page, drawnOnEvery, 'the new twin is not overlaid');
  });

  await check(`${backend.name}: a parity error is recovered; the link carries on`, async () => {
    const before = (await status(page)).telemetry;
    await page.evaluate(() => window.__fakeSerial.injectError('a', 'ParityError'));
    await waitFor(page, () => /Recovered from a serial ParityError/.test(document.getElementById('device-message').textContent), 'no recovery message');
    await waitFor(page, (n) => window.wasmBindings.device_status().telemetry > n + 50, 'telemetry stopped after the parity error', 5_000, before);
    const s = await status(page);
    assert(s.state === 'connected', `state ${s.state}`);
    assert((await fakeLog(page)).getReader === 2, 'not one new reader after the error');
  });

  await check(`${backend.name}: unplug (stream error + disconnect event): disconnected within 1 s, nothing written after`, async () => {
    const took = await checkUnplug(page, sitls.get('a'), 'a', { end: false, event: true });
    const t = await twin(page);
    assert(t.running === false, 'the twin still runs');
    console.log(`     unplug → disconnected in ${took} ms`);
  });

  await check(`${backend.name}: replugged: Connect finds the same adapter without the chooser`, async () => {
    await plug('b');
    await waitFor(page, () => /plugged in/.test(document.getElementById('device-message').textContent), 'no plugged-in message');
    await page.locator('#device-connect').click();
    await waitFor(page, connected, 'no handshake after replugging', 15_000);
    const log = await fakeLog(page);
    assert(log.requests.length === 1, `the chooser opened again (${log.requests.length} requestPort calls)`);
    assert(log.opens.length === 2 && log.opens[1].id === 'b', `opens ${JSON.stringify(log.opens)}`);
    assert(log.getWriter === 2, `${log.getWriter} writers for 2 connections`);
    assert((await twin(page)).running === true, 'no twin on the new connection');
  });

  await check(`${backend.name}: unplug (the stream ends): disconnected within 1 s, nothing written after`, async () => {
    const took = await checkUnplug(page, sitls.get('b'), 'b', { end: true, event: false });
    console.log(`     stream end → disconnected in ${took} ms`);
  });

  await check(`${backend.name}: a busy port says so; Disconnect closes and Connect reopens the same port`, async () => {
    await plug('c');
    await page.evaluate(() => { window.__fakeSerial.mode.busy = true; });
    await page.locator('#device-connect').click();
    await waitFor(page, () => /busy/.test(document.getElementById('device-message').textContent), 'no busy message');
    assert((await status(page)).state === 'disconnected', 'connected to a busy port');
    assert(!(await page.locator('#device-connect').isDisabled()), 'Connect disabled after a busy port');
    await page.evaluate(() => { window.__fakeSerial.mode.busy = false; });
    await page.locator('#device-connect').click();
    await waitFor(page, connected, 'no handshake after the port was freed', 15_000);
    await page.evaluate(() => window.__fakeSerial.disconnectOther());
    await page.waitForTimeout(300);
    assert((await status(page)).state === 'connected', "another port's disconnect dropped the link");
    const closes = (await fakeLog(page)).closes;
    await page.locator('#device-disconnect').click();
    await waitFor(page, () => window.wasmBindings.device_status().state === 'disconnected', 'Disconnect did not', 1_000);
    await waitFor(page, (n) => window.__fakeSerial.log.closes > n, 'the port was not closed (locked streams?)', 2_000, closes);
    await page.locator('#device-connect').click();
    await waitFor(page, connected, 'the same port did not reopen', 15_000);
    const log = await fakeLog(page);
    assert(log.requests.length === 1, `${log.requests.length} requestPort calls`);
    assert(log.opens.filter((o) => o.id === 'c').length === 2, `opens ${JSON.stringify(log.opens)}`);
    await page.locator('#device-disconnect').click();
    sitls.get('c').unplug('end');
  });

  await check(`${backend.name}: no console errors`, async () => {
    assert(problems.length === 0, problems.join('\n'));
  });
  for (const s of sitls.values()) if (!s.ended) s.unplug('end');
  await context.close();

  // Permission denied: the chooser rejects.
  {
    const { page, problems, context } = await newPage(browser);
    await page.addInitScript(fakeSerial);
    await check(`${backend.name}: permission denied (NotFoundError, SecurityError) is said plainly`, async () => {
      await openDevice(page);
      await page.evaluate(() => window.__fakeSerial.plug('x'));
      await page.locator('#device-kind').selectOption('serial');
      for (const [name, want] of [['NotFoundError', /No port was chosen/], ['SecurityError', /Permission denied/]]) {
        await page.evaluate((n) => { window.__fakeSerial.mode.request = n; }, name);
        await page.locator('#device-connect').click();
        await waitFor(page, (re) => new RegExp(re).test(document.getElementById('device-message').textContent), `no message for ${name}`, 5_000, want.source);
        assert((await status(page)).state === 'disconnected', `connected after ${name}`);
        assert(!(await page.locator('#device-connect').isDisabled()), `Connect disabled after ${name}`);
      }
      assert(problems.length === 0, problems.join('\n'));
    });
    await context.close();
  }

  // No WebSerial at all (Firefox, Safari, an insecure origin).
  {
    const { page, problems, context } = await newPage(browser);
    await page.addInitScript(() => { delete Navigator.prototype.serial; });
    await check(`${backend.name}: without WebSerial the page says which browsers work; the virtual quadcopter still does`, async () => {
      await openDevice(page);
      assert(await page.evaluate(() => navigator.serial === undefined), 'navigator.serial still there');
      const message = await page.locator('#device-message').textContent();
      assert(/no WebSerial/.test(message) && /Chrome, Edge or Opera/.test(message) && /virtual quadcopter works/.test(message), `message '${message}'`);
      await page.locator('#device-kind').selectOption('serial');
      await page.locator('#device-connect').click();
      assert((await status(page)).state === 'disconnected', 'connected without WebSerial');
      assert(/no WebSerial/.test(await page.locator('#device-message').textContent()), 'no message on Connect');
      await page.locator('#device-kind').selectOption('virtual');
      await page.locator('#device-connect').click();
      await waitFor(page, connected, 'the virtual quadcopter did not connect');
      await page.locator('#device-disconnect').click();
      assert(problems.length === 0, problems.join('\n'));
    });
    await context.close();
  }
  await browser.close();
}

summary('device serial e2e');
