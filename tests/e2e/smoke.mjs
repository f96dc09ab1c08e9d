// End-to-end test of the release build: loads #/sim, #/lessons and #/device
// in headless Chromium on WebGL2 and on WebGPU, and once with every 3D API
// disabled. Usage: node smoke.mjs BASE_URL (cargo xtask test --only e2e).
import { BACKENDS, launch, newPage, decode, pixelStats, readBackStats, signatureDistance, fail, check, assert, summary } from './lib.mjs';

const base = process.argv[2];
if (!base) {
  console.error('usage: node smoke.mjs BASE_URL');
  process.exit(2);
}

async function waitForBackend(page) {
  await page.waitForFunction(
    () => /Graphics: (WebGPU|WebGL2|unavailable)/.test(document.getElementById('status-backend')?.textContent ?? ''),
    null,
    { timeout: 60_000 },
  );
  return page.locator('#status-backend').textContent();
}

/** Hold the live simulation at t = 0 (the vehicle hovering), so that views
 * taken at different times compare like with like. */
const holdStill = (page) => page.evaluate(() => window.wasmBindings.sim_reset(true));

const nextFrames = (page) =>
  page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

/** What the page shows: a screenshot on WebGL2 (the real compositor path), a read-back on WebGPU. */
async function canvasStats(page, backend) {
  await nextFrames(page);
  if (backend.name === 'webgpu') return readBackStats(page);
  return pixelStats(decode(await page.locator('#view3d-canvas').screenshot()));
}

function assertQuadcopter(s, where) {
  assert(s.body > 0.002, `${where}: no body colour (${JSON.stringify({ ...s, signature: undefined })})`);
  assert(s.background > 0.3, `${where}: background missing (${JSON.stringify({ ...s, signature: undefined })})`);
  assert(s.other > 0.001, `${where}: no grid or axes (${JSON.stringify({ ...s, signature: undefined })})`);
}

for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { page, problems, context } = await newPage(browser);
  await check(`${backend.name}: #/sim renders the quadcopter`, async () => {
    await page.goto(`${base}/#/sim`);
    const status = await waitForBackend(page);
    assert(status.includes(`Graphics: ${backend.expect}`), `status line says '${status}', expected ${backend.expect}`);
    assert(/QuadLab v\d+\.\d+\.\d+/.test(await page.locator('#status-version').textContent()), 'version missing');
    await page.waitForFunction(() => document.body.dataset.firstFrame !== undefined, null, { timeout: 60_000 });
    await holdStill(page);
    assertQuadcopter(await canvasStats(page, backend), 'canvas');
    // The read-back renders on the page's own device and renderer, on both backends.
    const rb = await readBackStats(page);
    assert(rb.backend === backend.expect, `read-back ran on ${rb.backend}`);
    assertQuadcopter(rb, 'read-back');
    // The loop keeps presenting (a lost device would stop it).
    await page.waitForTimeout(500);
    const later = await readBackStats(page);
    assert(later.frames > rb.frames, `no new frames presented (${rb.frames} → ${later.frames})`);
  });
  await check(`${backend.name}: the Content-Security-Policy refuses script the page did not ship`, async () => {
    // A second wall behind the lesson sanitiser (xtask/src/csp.rs), in a page
    // of its own: the refusals are console errors by design.
    const p = await browser.newPage();
    await p.goto(`${base}/#/lessons`);
    await waitForBackend(p);
    const csp = await p.locator('meta[http-equiv="Content-Security-Policy"]').getAttribute('content');
    assert(/script-src 'self' 'wasm-unsafe-eval' 'sha256-/.test(csp ?? ''), `policy: ${csp}`);
    const ran = await p.evaluate(async () => {
      const s = document.createElement('script');
      s.textContent = 'window.__cspProbe = 1';
      document.body.append(s);
      const img = document.createElement('img');
      img.setAttribute('onerror', 'window.__cspProbe = 2');
      img.src = 'data:,not-an-image';
      document.body.append(img);
      await new Promise((r) => setTimeout(r, 300));
      return window.__cspProbe;
    });
    assert(ran === undefined, `injected script ran: ${ran}`);
    await p.close();
  });

  await check(`${backend.name}: keyboard orbit and follow mode change the view and survive a reload`, async () => {
    const canvas = page.locator('#view3d-canvas');
    await canvas.focus();
    const before = await readBackStats(page);
    for (let i = 0; i < 6; i++) await page.keyboard.press('ArrowLeft');
    await nextFrames(page);
    const after = await readBackStats(page);
    const d = signatureDistance(before.signature, after.signature);
    assert(d > 0.5, `orbiting changed the view by only ${d.toFixed(3)} (mean luminance difference)`);
    // The camera survives a reload (localStorage).
    await page.reload();
    await page.waitForFunction(() => document.body.dataset.firstFrame !== undefined, null, { timeout: 60_000 });
    await holdStill(page);
    await nextFrames(page);
    const reloaded = await readBackStats(page);
    const dr = signatureDistance(after.signature, reloaded.signature);
    assert(dr < d / 3, `after a reload the view moved by ${dr.toFixed(3)} (orbit moved it ${d.toFixed(3)})`);
    await canvas.focus();
    await page.keyboard.press('Home');
    await nextFrames(page);
    const home = await readBackStats(page);
    assert(signatureDistance(before.signature, home.signature) < d, 'Home did not bring the camera back');
    // Follow mode (F) survives a reload too, and F turns it back.
    const follow = page.locator('#view3d-follow');
    const followed = await follow.isChecked();
    await canvas.focus();
    await page.keyboard.press('f');
    assert(await follow.isChecked() === !followed, 'F did not toggle "Camera follows the vehicle"');
    await page.reload();
    await page.waitForFunction(() => document.body.dataset.firstFrame !== undefined, null, { timeout: 60_000 });
    assert(await follow.isChecked() === !followed, 'follow mode was not restored after a reload');
    await canvas.focus();
    await page.keyboard.press('f');
    assert(await follow.isChecked() === followed, 'F did not toggle follow mode back');
  });
  for (const route of ['lessons', 'device', 'sim']) {
    await check(`${backend.name}: header link to #/${route} (keyboard)`, async () => {
      await page.locator(`a[data-route-link="${route}"]`).focus();
      await page.keyboard.press('Enter');
      // The router runs on `hashchange`, after the hash itself changed.
      await page.waitForFunction(
        (r) => location.hash === `#/${r}` && !document.querySelector(`[data-route="${r}"]`).hidden,
        route,
        { timeout: 5_000 },
      );
      const visible = await page.evaluate(() =>
        [...document.querySelectorAll('[data-route]')].filter((s) => !s.hidden).map((s) => s.dataset.route));
      assert(visible.length === 1 && visible[0] === route, `visible sections: ${visible}`);
      const current = await page.locator('a[aria-current="page"]').getAttribute('data-route-link');
      assert(current === route, `aria-current is on ${current}`);
      const focused = await page.evaluate(() => document.activeElement?.id);
      assert(focused === `${route}-title`, `focus is on '${focused}', expected the heading`);
    });
  }
  await check(`${backend.name}: direct loads of every area`, async () => {
    for (const route of ['lessons', 'device', 'sim']) {
      await page.goto(`${base}/#/${route}`);
      await waitForBackend(page);
      if (route === 'sim') await holdStill(page);
      const title = await page.title();
      assert(title.endsWith('— QuadLab'), `title '${title}'`);
      assert(await page.locator(`[data-route="${route}"]`).isVisible(), `#/${route} not visible`);
    }
    assertQuadcopter(await canvasStats(page, backend), 'after reloads');
  });
  await check(`${backend.name}: tablet width keeps the shell usable`, async () => {
    await page.setViewportSize({ width: 768, height: 1024 });
    await page.evaluate(() => new Promise((r) => setTimeout(r, 300)));
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert(overflow <= 0, `page overflows horizontally by ${overflow}px`);
    assertQuadcopter(await canvasStats(page, backend), 'tablet width');
  });
  await check(`${backend.name}: no console errors`, async () => {
    assert(problems.length === 0, problems.join('\n'));
  });
  await context.close();
  await browser.close();
}

// No WebGPU, no WebGL: the shell still renders and explains.
{
  const browser = await launch(['--disable-3d-apis']);
  const { page, problems, context } = await newPage(browser);
  await check('no 3D API: the shell renders with an explanation', async () => {
    await page.goto(`${base}/#/sim`);
    const status = await waitForBackend(page);
    assert(status.includes('Graphics: unavailable'), `status '${status}'`);
    const message = await page.locator('#view3d-message').textContent();
    assert(/WebGL2/.test(message) && /WebGPU/.test(message), `message '${message}'`);
    assert(await page.locator('#view3d-message').isVisible(), 'message hidden');
    await page.locator('a[data-route-link="lessons"]').click();
    assert(await page.locator('[data-route="lessons"]').isVisible(), 'navigation broken without graphics');
    const errors = problems.filter((p) => !p.includes('WebGL'));
    assert(errors.length === 0, errors.join('\n'));
  });
  await context.close();
  await browser.close();
}

summary('e2e');
