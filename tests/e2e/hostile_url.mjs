// End-to-end check of hostile browser input (issue 14): permalinks whose
// `#/sim?…` state carries markup, script URLs, huge or broken values and
// a broken custom file, and progress files that are not progress. Each
// leaves the app running (the simulator still steps, the lessons list is
// still there), shows a message as text, and runs no script: no
// `window.__pwned`. Natively the same paths are fuzzed by `fuzz/`
// (`fuzz_url_state`, `fuzz_imported_progress`).
// Usage: node hostile_url.mjs BASE_URL (cargo xtask test --only e2e).
import { BACKENDS, launch, newPage, check, assert, summary } from './lib.mjs';

const base = (process.argv[2] ?? '').replace(/\/$/, '');
if (!base) {
  console.error('usage: node hostile_url.mjs BASE_URL');
  process.exit(2);
}

const PWN = 'window.__pwned=1';
const enc = encodeURIComponent;
const HOSTILE_URLS = [
  `#/sim?v=1&scenario=${enc(`<img src=x onerror=${PWN}>`)}`,
  `#/sim?v=1&model=${enc(`<script>${PWN}</script>`)}&mass=${enc(`"><svg/onload=${PWN}>`)}`,
  `#/sim?v=1&${enc(`<img src=x onerror=${PWN}>`)}=1&dt=nan&duration=1e308`,
  `#/sim?v=1&scenario=custom&file=${'!'.repeat(64)}`,
  // A custom file that decodes, but is a hostile scenario.
  `#/sim?v=1&scenario=custom&file=${Buffer.from(`dt = 0.001\nduration = 1\nmodel = "<img src=x onerror=${PWN}>"\n`).toString('base64url')}`,
  `#/sim?v=${'9'.repeat(5000)}&scenario=${'x'.repeat(20000)}`,
  `#/sim?v=1&%ZZ=%&&&=&mass=%E0%A4%A`,
  `#/sim?v=1&scenario=javascript:${enc(PWN)}`,
];

const HOSTILE_PROGRESS = [
  `{"format":"<img src=x onerror=${PWN}>","version":1,"read":[],"solved":{}}`,
  `{"format":"quadlab-lessons-progress","version":1,"read":["<script>${PWN}</script>"],"solved":{}}`,
  `{"format":"quadlab-lessons-progress","version":1,"read":[],"solved":{"a":[4294967295]}}`,
  '['.repeat(5000) + ']'.repeat(5000),
  `{"format":"quadlab-lessons-progress","version":1,"read":["${'a'.repeat(300000)}"],"solved":{}}`,
  '\u0000\uffff not json',
];

const pwned = (page) => page.evaluate(() => window.__pwned);

for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { context, page, problems } = await newPage(browser);

  await check(`${backend.name}: hostile permalinks show a notice as text and the simulator still runs`, async () => {
    for (const hash of HOSTILE_URLS) {
      await page.goto(`${base}/${hash}`);
      await page.waitForFunction(() => window.wasmBindings?.sim_status !== undefined, null, { timeout: 60_000 });
      await page.waitForFunction(() => (document.getElementById('sim-notice')?.textContent ?? '').length > 0, null, { timeout: 10_000 });
      const notice = await page.locator('#sim-notice').textContent();
      assert(notice.length > 0 && notice.length < 20_000, `${hash.slice(0, 80)}: notice of ${notice.length} chars`);
      assert((await page.locator('#sim-notice img, #sim-notice svg, #sim-notice script').count()) === 0,
        `${hash.slice(0, 80)}: link text injected as HTML`);
      const t0 = (await page.evaluate(() => window.wasmBindings.sim_status())).t_s;
      await page.waitForFunction((t0) => window.wasmBindings.sim_status().t_s > t0, t0, { timeout: 20_000 });
      assert((await pwned(page)) === undefined, `${hash.slice(0, 80)}: script ran`);
    }
  });

  await check(`${backend.name}: hostile progress files are refused as text, nothing changes, no script runs`, async () => {
    await page.goto(`${base}/#/lessons`);
    await page.waitForFunction(() => document.querySelectorAll('#lesson-list-items li.lesson-item').length > 0, null, { timeout: 60_000 });
    const before = await page.locator('#lesson-list-items').textContent();
    for (const [i, text] of HOSTILE_PROGRESS.entries()) {
      await page.evaluate(() => { document.getElementById('lessons-message').textContent = ''; });
      await page.setInputFiles('#progress-import', {
        name: `hostile-${i}.json`, mimeType: 'application/json', buffer: Buffer.from(text),
      });
      await page.waitForFunction(() => /Import failed, nothing changed/.test(document.getElementById('lessons-message').textContent), null, { timeout: 10_000 });
      const message = await page.locator('#lessons-message').textContent();
      assert(message.length < 2_000, `file ${i}: message of ${message.length} chars`);
      assert((await page.locator('#lessons-message img, #lessons-message script, #lesson-list-items img').count()) === 0,
        `file ${i}: imported text became HTML`);
      assert((await page.locator('#lesson-list-items').textContent()) === before, `file ${i} changed progress`);
      assert((await pwned(page)) === undefined, `file ${i}: script ran`);
    }
  });

  await check(`${backend.name}: no page errors`, async () => {
    const errors = problems.filter((p) => !p.includes('WebGL'));
    assert(errors.length === 0, errors.join('\n'));
  });
  await context.close();
  await browser.close();
}
summary('hostile_url');
