// The published site (`cargo xtask dist`) on a plain static file server
// under /course/, on both backends: it loads, a deep lesson link opens, the
// fixture course's lessons are listed (not the repository's), the
// Simulator runs; the first visit's page is taken over by the service
// worker, and with the server stopped a reload still runs the app, the
// Simulator, a lesson and the printable pages from the worker while the
// footer says offline. Then the server comes back with a second build (one
// lesson changed): the open page offers "A new version is available —
// reload", and after the reload every file the page loaded is the second
// build's, byte for byte, and the lesson shows the new text.
// The `dist` test stage builds both sites (xtask/src/test.rs); not part of
// the e2e stage. Usage: node dist.mjs SITE_A SITE_B
import http from 'node:http';
import { readFile } from 'node:fs/promises';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { BACKENDS, launch, newPage, check, assert, summary } from './lib.mjs';

const [siteA, siteB] = process.argv.slice(2);
if (!siteA || !siteB) {
  console.error('usage: node dist.mjs SITE_A SITE_B');
  process.exit(2);
}

const TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8', '.wasm': 'application/wasm', '.json': 'application/json',
  '.otf': 'font/otf', '.woff2': 'font/woff2', '.txt': 'text/plain; charset=utf-8',
};

/** A plain static file server: `/course/<file>` is `<site>/<file>`, a
 * folder is its index.html, anything else is 404. */
function serve(site, port) {
  const sockets = new Set();
  const server = http.createServer(async (req, res) => {
    const url = new URL(req.url, 'http://x');
    let rel = decodeURIComponent(url.pathname);
    if (!rel.startsWith('/course/') || rel.includes('..')) {
      res.writeHead(404).end('not found');
      return;
    }
    rel = rel.slice('/course/'.length);
    if (rel === '' || rel.endsWith('/')) rel += 'index.html';
    try {
      const body = await readFile(path.join(site, rel));
      res.writeHead(200, { 'Content-Type': TYPES[path.extname(rel)] ?? 'application/octet-stream' }).end(body);
    } catch {
      res.writeHead(404).end('not found');
    }
  });
  server.on('connection', (s) => {
    sockets.add(s);
    s.on('close', () => sockets.delete(s));
  });
  return new Promise((resolve) => server.listen(port, '127.0.0.1', () => resolve({
    port: server.address().port,
    stop: () => new Promise((done) => {
      for (const s of sockets) s.destroy();
      server.close(done);
    }),
  })));
}

const versionOf = (site) => /<meta name="quadlab-version" content="([0-9a-f]+)">/.exec(
  readFileSync(path.join(site, 'index.html'), 'utf8'))?.[1];
const versionA = versionOf(siteA), versionB = versionOf(siteB);
assert(versionA && versionB && versionA !== versionB, `site versions ${versionA}, ${versionB}`);

const FIRST_TEXT = 'Fixture course text: four rotors';

const lessonText = (page) => page.locator('#lesson-view').textContent();
async function openLesson(page, slug) {
  await page.evaluate((s) => { window.location.hash = `#/lessons/${s}`; }, slug);
  await page.waitForFunction((s) => !document.getElementById('lesson-view').hidden
    && window.location.hash === `#/lessons/${s}`
    && document.getElementById('lesson-view').textContent.length > 50, slug, { timeout: 60_000 });
}
async function simRuns(page) {
  await page.waitForFunction(() => document.body.dataset.firstFrame !== undefined, null, { timeout: 60_000 });
  // The hover scenario ends at 5 s, which a slow start may have reached:
  // start it again, then watch the clock.
  await page.locator('#sim-reset').click();
  const t0 = await page.evaluate(() => window.wasmBindings.sim_status().t_s);
  await page.waitForTimeout(1000);
  const t1 = await page.evaluate(() => window.wasmBindings.sim_status().t_s);
  assert(t1 > t0 + 0.3, `the simulated clock went from ${t0} s to ${t1} s in 1 s`);
}
/** The build the page's controlling worker serves, or null. */
const workerVersion = (page) => page.evaluate(() => new Promise((resolve) => {
  const worker = navigator.serviceWorker.controller;
  if (!worker) {
    resolve(null);
    return;
  }
  const channel = new MessageChannel();
  channel.port1.onmessage = (e) => resolve(e.data.version);
  worker.postMessage({ type: 'quadlab-version' }, [channel.port2]);
}));
const pageVersion = (page) => page.evaluate(() => document.querySelector('meta[name="quadlab-version"]').content);

let port = 0;
for (const backend of BACKENDS) {
  let server = await serve(siteA, port);
  port = server.port;
  const base = `http://127.0.0.1:${port}/course/`;
  const browser = await launch(backend.args);
  const { page, problems, context } = await newPage(browser);

  await check(`${backend.name}: the site under /course/ loads, a deep lesson link opens, the fixture's lessons are listed`, async () => {
    await page.goto(`${base}#/lessons/hover-by-hand`);
    await page.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 60_000 });
    assert((await lessonText(page)).includes(FIRST_TEXT), `lesson text: ${(await lessonText(page)).slice(0, 200)}`);
    await page.evaluate(() => { window.location.hash = '#/lessons'; });
    await page.waitForFunction(() => document.querySelectorAll('#lesson-list-items li.lesson-item').length > 0, null, { timeout: 30_000 });
    const titles = await page.locator('#lesson-list-items li.lesson-item').allTextContents();
    assert(titles.length === 2, `listed ${titles.length} lessons: ${titles.join(' | ')}`);
    assert(titles[0].includes('Hover by hand') && titles[1].includes('Tilt and thrust'), titles.join(' | '));
    const all = await page.locator('#lesson-list-items').textContent();
    assert(!all.includes('Frames and the rotation matrix'), 'the repository\'s lessons are listed');
    const status = await page.locator('#status-backend').textContent();
    assert(status.includes(`Graphics: ${backend.expect}`), `status line says '${status}'`);
  });
  await check(`${backend.name}: a deep Simulator link runs, and the printable pages are there`, async () => {
    await page.goto(`${base}#/sim?v=1&scenario=hover`);
    await simRuns(page);
    const printable = await context.request.get(`${base}lessons/index.html`);
    assert(printable.ok() && (await printable.text()).includes('Tilt and thrust'), 'printable index');
    assert(problems.length === 0, problems.join('; '));
  });
  await check(`${backend.name}: the worker takes the first visit's page over; with the server stopped a reload runs the app, the Simulator and a lesson, and the footer says offline`, async () => {
    // No reload needed after the first visit: the first build's worker
    // takes over the page that installed it.
    await page.waitForFunction(() => navigator.serviceWorker.controller !== null, null, { timeout: 60_000 });
    assert(await workerVersion(page) === versionA, `the worker serves ${await workerVersion(page)}`);
    await server.stop();
    await page.reload();
    await page.waitForFunction(() => /offline: running from this browser's copy/.test(document.getElementById('status-offline')?.textContent ?? ''), null, { timeout: 30_000 });
    assert(await workerVersion(page) === versionA, 'the page is not served by the first build\'s worker');
    assert(await pageVersion(page) === versionA, `page version ${await pageVersion(page)}`);
    await simRuns(page);
    // The Lessons module was not loaded in this page yet: from the worker too.
    await openLesson(page, 'tilt-and-thrust');
    assert((await lessonText(page)).includes('vertical share of the thrust'), 'offline lesson text');
    // The printable pages, opened offline in another tab.
    const printable = await context.newPage();
    await printable.goto(`${base}lessons/index.html`);
    assert((await printable.textContent('body')).includes('Tilt and thrust'), 'offline printable index');
    await printable.close();
    // The page's look at the server's sw.js fails offline, as it should.
    const unexpected = problems.filter((p) => !/\/course\/sw\.js \(net::ERR_CONNECTION_REFUSED\)$/.test(p)
      && p !== 'console error: Failed to load resource: net::ERR_CONNECTION_REFUSED');
    problems.length = 0;
    assert(unexpected.length === 0, unexpected.join('; '));
  });
  await check(`${backend.name}: a second build published: the open page offers the reload, and after it every file is the second build's and the lesson shows the new text`, async () => {
    server = await serve(siteB, port);
    // The network is back: the browser tells the page, which looks at the
    // server's sw.js at once (and every minute anyway).
    await page.evaluate(() => window.dispatchEvent(new Event('online')));
    await page.waitForSelector('#app-update-reload', { timeout: 120_000 });
    const text = await page.locator('#app-update').textContent();
    assert(/A new version is available/.test(text), `the bar says '${text}'`);
    const bodies = [];
    page.on('response', (r) => bodies.push(r.body().then(
      (body) => ({ url: r.url(), status: r.status(), body }),
      (e) => ({ url: r.url(), status: r.status(), error: String(e) }))));
    await Promise.all([
      page.waitForEvent('load', { timeout: 60_000 }),
      page.locator('#app-update-reload').click(),
    ]);
    // The page was on a lesson (the offline check's last), and comes back there.
    await page.waitForFunction(() => window.wasmBindings !== undefined, null, { timeout: 60_000 });
    assert(await pageVersion(page) === versionB, `page version ${await pageVersion(page)} after the reload`);
    assert(await workerVersion(page) === versionB, `the worker serves ${await workerVersion(page)}`);
    await openLesson(page, 'hover-by-hand');
    assert((await lessonText(page)).includes('Second build of the fixture course'), 'the new lesson text is not shown');
    await page.evaluate(() => { window.location.hash = '#/sim?v=1&scenario=hover'; });
    await simRuns(page);
    const caches = await page.evaluate(() => caches.keys());
    assert(caches.length === 1 && caches[0].endsWith(versionB), `caches: ${caches.join(', ')}`);
    // Every file the page loaded after the reload: the second build's bytes.
    const loaded = await Promise.all(bodies);
    const mixed = [];
    let compared = 0;
    for (const r of loaded) {
      const url = new URL(r.url);
      if (!url.pathname.startsWith('/course/')) continue;
      let rel = url.pathname.slice('/course/'.length);
      if (rel === '' || rel.endsWith('/')) rel += 'index.html';
      if (r.error) {
        mixed.push(`${rel}: ${r.error}`);
        continue;
      }
      let want = null;
      try {
        want = readFileSync(path.join(siteB, rel));
      } catch {
        mixed.push(`${rel}: not a file of the second build (HTTP ${r.status})`);
        continue;
      }
      if (!want.equals(r.body)) mixed.push(`${rel}: not the second build's bytes (HTTP ${r.status})`);
      else compared += 1;
    }
    assert(mixed.length === 0, mixed.join('; '));
    assert(compared >= 4, `only ${compared} files compared: ${loaded.map((r) => r.url).join(', ')}`);
    console.log(`  (${compared} files after the reload, all the second build's)`);
    assert(problems.length === 0, problems.join('; '));
  });
  await context.close();
  await browser.close();
  await server.stop();
}
summary('dist');
