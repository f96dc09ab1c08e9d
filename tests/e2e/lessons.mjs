// End-to-end test of the Lessons area on the release build, in headless
// Chromium on each backend of BACKENDS: the Lessons module loads only on
// the first #/lessons route (with a message while it loads, and an error
// with a retry if it fails); every lesson page reached from the list (so new lessons
// are covered), its MathML, widgets and exercises, the 3D scene widgets drawn by
// the app's wgpu renderer (and their fallback); progress across a reload,
// export → import, a malformed import, the preview of a broken lesson file,
// and the static pages. Usage: node lessons.mjs BASE_URL.
import { BACKENDS, launch, newPage, fail, check as checkNamed, assert, summary } from './lib.mjs';
import { readFileSync } from 'node:fs';

const base = (process.argv[2] ?? '').replace(/\/$/, '');
if (!base) {
  console.error('usage: node lessons.mjs BASE_URL');
  process.exit(2);
}
/** Prefix of every check name: the backend under test. */
let where = '';
const check = (name, fn) => checkNamed(`${where}${name}`, fn);

const BROKEN = `+++
title = "Broken"
summary = "A lesson with mistakes"
order = 77
prerequisites = ["no-such-lesson"]
equations = [1]
code = []
+++

# Broken <script>window.__pwned = 1</script>

Bad math $\\foo$ and a [link](lesson:nowhere).

<img src=x onerror="window.__pwned = 2">

\`\`\`widget spinning-top
speed = 3
\`\`\`

\`\`\`widget rotation-matrix
theta = 30
\`\`\`
`;

for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { page, problems, context } = await newPage(browser);

  where = `${backend.name}: `;
  const waitForBackend = (p) => p.waitForFunction(
    () => /Graphics: (WebGPU|WebGL2|unavailable)/.test(document.getElementById('status-backend')?.textContent ?? ''),
    null, { timeout: 60_000 });

  await check('#/sim does not fetch the lessons module; the first #/lessons does', async () => {
    const ctx = await browser.newContext();
    const p = await ctx.newPage();
    const fetched = [];
    p.on('request', (r) => { if (/quadlab-lessons/.test(r.url())) fetched.push(r.url()); });
    await p.goto(`${base}/#/sim`);
    await waitForBackend(p);
    await p.waitForTimeout(500);
    assert(fetched.length === 0, `lessons module fetched on #/sim: ${fetched}`);
    assert(await p.evaluate(() => window.quadlabLessons === undefined && window.wasmBindings.lessons_exercise_answer === undefined),
      'the lessons code is in the main module');
    await p.evaluate(() => { location.hash = '#/lessons'; });
    await p.waitForFunction(() => document.querySelectorAll('#lesson-list-items li.lesson-item').length > 0, null, { timeout: 60_000 });
    assert(fetched.some((u) => /quadlab-lessons\.js$/.test(u)) && fetched.some((u) => /quadlab-lessons_bg\.wasm$/.test(u)),
      `lessons module not fetched: ${fetched}`);
    assert(await p.evaluate(() => document.activeElement?.id) === 'lessons-title', 'focus did not move to the Lessons heading');
    assert(await p.locator('#lessons-loading').isHidden(), 'the loading line stays after the load');
    await p.evaluate(() => { location.hash = '#/sim'; });
    await p.evaluate(() => { location.hash = '#/lessons/frames-and-rotation'; });
    await p.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 10_000 });
    assert(fetched.filter((u) => /_bg\.wasm$/.test(u)).length === 1, `lessons module fetched again: ${fetched}`);
    await ctx.close();
  });

  await check('while the lessons load the page says so; a failed load says why and retries', async () => {
    const ctx = await browser.newContext();
    const p = await ctx.newPage();
    let release;
    const held = new Promise((r) => { release = r; });
    await p.route('**/quadlab-lessons_bg.wasm', async (route) => { await held; await route.abort(); });
    await p.goto(`${base}/#/lessons`);
    await p.waitForFunction(() => /Loading lessons/.test(document.getElementById('lessons-loading').textContent), null, { timeout: 60_000 });
    assert(await p.locator('#lessons-loading').isVisible(), 'loading line hidden');
    release();
    await p.waitForFunction(() => /could not load/.test(document.getElementById('lessons-loading').textContent), null, { timeout: 30_000 });
    assert(await p.locator('#lessons-retry').isVisible(), 'no retry button after a failed load');
    assert(await p.locator('#lessons-app').isHidden(), 'an unloaded lessons page is shown');
    await p.unroute('**/quadlab-lessons_bg.wasm');
    await p.locator('#lessons-retry').focus();
    await p.keyboard.press('Enter');
    await p.waitForFunction(() => document.querySelectorAll('#lesson-list-items li.lesson-item').length > 0, null, { timeout: 60_000 });
    assert(await p.locator('#lessons-retry').isHidden() && await p.locator('#lessons-loading').isHidden(), 'error still shown after the retry');
    await ctx.close();
  });


  async function openList() {
    await page.goto(`${base}/#/lessons`);
    await page.waitForFunction(() => document.querySelectorAll('#lesson-list-items li.lesson-item').length > 0, null, { timeout: 60_000 });
  }

  /** What a widget shows: its output's text and its figures' accessible labels. */
  const widgetOutput = (widget) =>
    widget.evaluate((w) => {
      const out = w.querySelector('.widget-output');
      const labels = [...out.querySelectorAll('[aria-label]')].map((e) => e.getAttribute('aria-label'));
      return `${out.textContent}|${labels.join('|')}|${w.querySelector('.widget-error').textContent}`;
    });

  /**
   * Waits until the 3D scene `canvas` (a locator) has its answer from the
   * renderer (data-renderer set, no aria-busy), asserts it is the wgpu
   * picture, and measures its pixels (getImageData on the 2D canvas): body
   * orange (all of it and in the central half), the axis colours, and the
   * pixels changed since the last measure of the same canvas.
   */
  async function sceneStats(p, canvas) {
    await p.waitForFunction((c) => c.hasAttribute('data-renderer') && !c.hasAttribute('aria-busy'),
      await canvas.elementHandle(), { timeout: 60_000 });
    const s = await canvas.evaluate((c) => {
      const { width, height } = c;
      const data = c.getContext('2d').getImageData(0, 0, width, height).data;
      let body = 0, bodyCentre = 0, red = 0, green = 0, blue = 0, changed = null;
      const kept = c.__keptPixels;
      if (kept && kept.length === data.length) changed = 0;
      for (let y = 0; y < height; y++) {
        for (let x = 0; x < width; x++) {
          const i = (y * width + x) * 4;
          const r = data[i], g = data[i + 1], b = data[i + 2];
          if (r > 120 && r > g + 30 && g > b + 20) {
            body++;
            if (x > width / 4 && x < (3 * width) / 4 && y > height / 4 && y < (3 * height) / 4) bodyCentre++;
          }
          if (r > 200 && g < 110 && b < 110) red++;
          if (g > 180 && r < 120 && b < 120) green++;
          if (b > 200 && r < 140 && g < 170) blue++;
          if (changed !== null && (Math.abs(r - kept[i]) > 8 || Math.abs(g - kept[i + 1]) > 8 || Math.abs(b - kept[i + 2]) > 8)) changed++;
        }
      }
      c.__keptPixels = data;
      const note = c.closest('figure')?.querySelector('.view-note');
      return {
        renderer: c.dataset.renderer, backend: c.dataset.backend, label: c.getAttribute('aria-label'),
        note: note && !note.hidden ? note.textContent : '', width, height, body, bodyCentre, red, green, blue, changed,
      };
    });
    assert(s.renderer === 'wgpu', `the scene is drawn as '${s.renderer}', not by wgpu: ${s.note}`);
    assert(s.backend === backend.expect, `scene drawn on ${s.backend}, expected ${backend.expect}`);
    assert(s.body > 30 && s.bodyCentre > 30, `no body orange near the centre: ${JSON.stringify(s)}`);
    assert(s.red > 10 && s.green > 10 && s.blue > 10, `axis colours missing: ${JSON.stringify(s)}`);
    assert(!/2D projection/.test(s.label) && /x red, y green, z blue/.test(s.label), `label: ${s.label}`);
    assert(s.note === '', `a note is shown with the 3D picture: ${s.note}`);
    return s;
  }

  let slugs = [];
  /** Slugs of the lessons with a 3D scene widget, and how many scenes were checked. */
  const sceneSlugs = [];
  let scenesChecked = 0;
  await check('the list links to every built-in lesson', async () => {
    await openList();
    slugs = await page.evaluate(() =>
      [...document.querySelectorAll('#lesson-list-items li.lesson-item a[href^="#/lessons/"]')]
        .filter((a) => a.closest('.lesson-item-title'))
        .map((a) => a.getAttribute('href').replace('#/lessons/', '')));
    assert(slugs.length >= 2, `only ${slugs.length} lessons listed`);
    const text = await page.locator('#lesson-list-items').textContent();
    assert(/Eq\. \(1\)/.test(text), `equations missing from the list: ${text.slice(0, 200)}`);
    assert(/not read yet/.test(text), 'progress missing from the list');
  });

  const exerciseCounts = {};
  for (const slug of slugs) {
    await check(`#/lessons/${slug}: math, widgets and exercises`, async () => {
      await page.goto(`${base}/#/lessons/${slug}`);
      await page.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 30_000 });
      const maths = await page.locator('#lesson-view math').count();
      assert(maths > 0, 'no <math> elements');
      const alt = await page.locator('#lesson-view math').first().getAttribute('alttext');
      assert(alt && alt.length > 0, 'MathML without alttext');
      const widgets = page.locator('#lesson-view .widget[data-widget]');
      const nw = await widgets.count();
      for (let i = 0; i < nw; i++) {
        const w = widgets.nth(i);
        const name = await w.getAttribute('data-widget');
        await page.waitForFunction((el) => el.classList.contains('mounted'), await w.elementHandle(), { timeout: 10_000 });
        const scene = w.locator('figure.view-scene canvas');
        const hasScene = (await scene.count()) > 0;
        if (hasScene) {
          await sceneStats(page, scene.first());
          if (!sceneSlugs.includes(slug)) sceneSlugs.push(slug);
        }
        const before = await widgetOutput(w);
        assert(before.replace(/\|/g, '').trim().length > 0, `widget ${name} shows nothing`);
        // Change one input, by keyboard on the first slider if there is one, else the first select.
        const slider = w.locator('input[type="range"]').first();
        if (await slider.count()) {
          await slider.focus();
          const v0 = await slider.inputValue();
          await page.keyboard.press(Number(v0) > 0 ? 'ArrowLeft' : 'ArrowRight');
          for (let k = 0; k < 9; k++) await page.keyboard.press(Number(v0) > 0 ? 'ArrowLeft' : 'ArrowRight');
        } else {
          const select = w.locator('select').first();
          assert(await select.count(), `widget ${name} has no input`);
          const options = await select.locator('option').evaluateAll((os) => os.map((o) => o.value));
          const current = await select.inputValue();
          await select.selectOption(options.find((o) => o !== current));
        }
        if (hasScene) {
          const s = await sceneStats(page, scene.first());
          assert(s.changed > 100, `widget ${name}: the 3D picture did not follow the input (${s.changed} pixels changed)`);
          scenesChecked++;
        }
        const after = await widgetOutput(w);
        assert(after !== before, `widget ${name}: changing an input did not change its output (${before})`);
        assert(!/Cannot compute/.test(after), `widget ${name}: ${after}`);
      }
      const forms = page.locator('#lesson-view form.exercise');
      const nf = await forms.count();
      exerciseCounts[slug] = nf;
      for (let i = 0; i < nf; i++) {
        const form = forms.nth(i);
        const index = Number(await form.getAttribute('data-index'));
        const tolerance = Number(await form.getAttribute('data-tolerance'));
        const right = await page.evaluate(([s, k]) => window.quadlabLessons.lessons_exercise_answer(s, k), [slug, index]);
        assert(Number.isFinite(right), `exercise ${i}: answer ${right}`);
        const input = form.locator('input[name="answer"]');
        const result = form.locator('.exercise-result');
        await input.fill(String(right + 10 * tolerance + 1));
        await form.locator('button[type="submit"]').click();
        await page.waitForFunction((el) => el.classList.contains('wrong'), await result.elementHandle(), { timeout: 5_000 });
        if (await form.locator('.exercise-hint').count()) {
          assert(await form.locator('.exercise-hint').isVisible(), `exercise ${i}: no hint after a wrong answer`);
        }
        await input.fill(String(right));
        await input.press('Enter');
        await page.waitForFunction((el) => el.classList.contains('right'), await result.elementHandle(), { timeout: 5_000 });
        assert(/Right/.test(await result.textContent()), `exercise ${i}: ${await result.textContent()}`);
      }
    });
  }

  /** The text boxes of an SVG: every pair apart and every box inside the drawing. */
  const svgLabelProblems = (svg) => svg.evaluate((root) => {
    const view = root.viewBox.baseVal;
    // Each label's box in the drawing's own units, after its transform (the
    // Bode plot's axis names are rotated): getBBox is in the label's units.
    const toRoot = root.getScreenCTM().inverse();
    const boxOf = (t) => {
      const b = t.getBBox();
      const m = toRoot.multiply(t.getScreenCTM());
      const corners = [[b.x, b.y], [b.x + b.width, b.y], [b.x, b.y + b.height], [b.x + b.width, b.y + b.height]]
        .map(([x, y]) => new DOMPoint(x, y).matrixTransform(m));
      const xs = corners.map((p) => p.x), ys = corners.map((p) => p.y);
      const x = Math.min(...xs), y = Math.min(...ys);
      return { x, y, width: Math.max(...xs) - x, height: Math.max(...ys) - y };
    };
    const boxes = [...root.querySelectorAll('text')].map((t) => ({ text: t.textContent, b: boxOf(t) }));
    const problems = [];
    for (const { text, b } of boxes) {
      if (b.x < view.x - 0.5 || b.y < view.y - 0.5 || b.x + b.width > view.x + view.width + 0.5 || b.y + b.height > view.y + view.height + 0.5) {
        problems.push(`'${text}' leaves the drawing`);
      }
    }
    for (let i = 0; i < boxes.length; i++) {
      for (let j = i + 1; j < boxes.length; j++) {
        const a = boxes[i].b, c = boxes[j].b;
        if (a.x < c.x + c.width && c.x < a.x + a.width && a.y < c.y + c.height && c.y < a.y + a.height) {
          problems.push(`'${boxes[i].text}' overlaps '${boxes[j].text}'`);
        }
      }
    }
    return problems;
  });

  await check('the Bode plot marks its margins with units, apart, and they follow the gain', async () => {
    await page.goto(`${base}/#/lessons/loop-analysis`);
    await page.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 30_000 });
    const w = page.locator('#lesson-view .widget[data-widget="bode"]').first();
    await page.waitForFunction((el) => el.classList.contains('mounted'), await w.elementHandle(), { timeout: 10_000 });
    const read = async () => ({
      wc: await w.locator('.bode-wc').textContent(),
      pm: await w.locator('.bode-pm').textContent(),
      gm: await w.locator('.bode-gm').textContent(),
      w180: await w.locator('.bode-w180').textContent(),
    });
    const before = await read();
    assert(/^ωc = [\d.]+ rad\/s$/.test(before.wc) && /^PM = [\d.]+°$/.test(before.pm), JSON.stringify(before));
    assert(/^GM = [\d.]+ dB$/.test(before.gm) && /^ω180 = [\d.]+ rad\/s$/.test(before.w180), JSON.stringify(before));
    const svg = w.locator('figure.view-bode svg');
    let problems = await svgLabelProblems(svg);
    assert(problems.length === 0, problems.join('; '));
    const id = await w.getAttribute('id');
    await page.locator(`#${id}-kp`).fill('0.2');
    await page.waitForFunction(([el, pm]) => el.querySelector('.bode-pm')?.textContent !== pm,
      [await w.elementHandle(), before.pm], { timeout: 10_000 });
    const after = await read();
    const num = (t) => Number(t.replace(/[^\d.]/g, ''));
    assert(num(after.pm) < num(before.pm) - 3, `PM ${before.pm} → ${after.pm}`);
    assert(num(after.wc) > num(before.wc), `ωc ${before.wc} → ${after.wc}`);
    assert(num(after.gm) < num(before.gm), `GM ${before.gm} → ${after.gm}`);
    assert((await w.locator('.widget-output').textContent()).includes(after.pm.replace('PM = ', '')), 'the margin values below the plot did not follow');
    problems = await svgLabelProblems(svg);
    assert(problems.length === 0, `after the change: ${problems.join('; ')}`);
    // No hold: no phase crossover, so no gain margin is drawn.
    await page.locator(`#${id}-period`).fill('0');
    await page.waitForFunction((el) => el.querySelector('.bode-gm') === null, await w.elementHandle(), { timeout: 10_000 });
  });

  await check('the linearisation table has its caption above, units per entry, and is not squeezed', async () => {
    await page.goto(`${base}/#/lessons/linearisation-and-underactuation`);
    await page.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 30_000 });
    const w = page.locator('#lesson-view .widget[data-widget="linearisation"]').first();
    await page.waitForFunction((el) => el.classList.contains('mounted'), await w.elementHandle(), { timeout: 10_000 });
    const r = await w.evaluate((el) => {
      const table = el.querySelector('table.view-unit-matrix');
      const caption = table.querySelector('caption').getBoundingClientRect();
      const firstRow = table.querySelector('tr').getBoundingClientRect();
      const cell = [...table.querySelectorAll('td')].find((td) => /rad\/\(kg m²\)/.test(td.textContent));
      const lineHeight = parseFloat(getComputedStyle(table).lineHeight) || 20;
      // The column headers (a row header is as tall as its row, whose
      // entries carry their unit on a second line).
      const heads = [...table.querySelector('tr').querySelectorAll('th')].map((th) => th.getBoundingClientRect().height);
      return { captionAbove: caption.bottom <= firstRow.top + 1, captionHeight: caption.height, lineHeight,
        cell: cell?.textContent, tallestHead: Math.max(...heads) };
    });
    assert(r.captionAbove, 'the caption is not above the table');
    assert(r.captionHeight < 2 * r.lineHeight, `the caption is squeezed: ${r.captionHeight} px for a ${r.lineHeight} px line`);
    assert(r.tallestHead < 2 * r.lineHeight, `a header wraps: ${r.tallestHead} px`);
    assert(/^205\.9/.test(r.cell ?? ''), `the ṗ/τx entry: ${r.cell}`);
    const id = await w.getAttribute('id');
    await page.locator(`#${id}-ixx`).fill('0.008');
    await page.waitForFunction((el) => [...el.querySelectorAll('td')].some((td) => /^125rad/.test(td.textContent)), await w.elementHandle(), { timeout: 10_000 });
  });

  await check('every 3D scene widget is drawn by the wgpu renderer and follows its input', async () => {
    // Five in the lessons today: rotation-matrix (twice), tilted-hover, euler-rates, dh-chain.
    assert(scenesChecked >= 5, `only ${scenesChecked} scene widgets checked`);
    console.log(`     (${scenesChecked} scene widgets on ${backend.expect}, in ${sceneSlugs.join(', ')})`);
  });

  await check('scene_widget_render: bad input is refused with a reason; the newest request wins', async () => {
    await page.goto(`${base}/#/lessons/${sceneSlugs[0]}`);
    await page.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 30_000 });
    const r = await page.evaluate(async () => {
      const render = window.wasmBindings.scene_widget_render;
      const canvas = (w, h) => {
        const c = document.createElement('canvas');
        c.width = w; c.height = h;
        document.body.appendChild(c);
        return c;
      };
      const refused = async (...args) => render(...args).then(() => 'accepted', (e) => String(e.message ?? e));
      const id = [1, 0, 0, 0, 1, 0, 0, 0, 1, 0.2, 0, 0];
      const out = {
        euler: await refused(canvas(8, 8), [0, 0], []),
        frames: await refused(canvas(8, 8), [0, 0, 0], id.slice(0, 11)),
        nan: await refused(canvas(8, 8), [0, 0, 0], [...id.slice(0, 9), NaN, 0, 0]),
        notCanvas: await refused({}, [0, 0, 0], []),
        notArray: await refused(canvas(8, 8), 'x', []),
      };
      // Five quick requests on one canvas: the three in the middle are
      // overtaken while they wait, the last one is drawn.
      const c = canvas(160, 120);
      const results = await Promise.all([0, 0.5, 1.0, 1.5, 2.0].map((yaw) => render(c, [0, 0, yaw], id)));
      out.rendered = results.map((x) => x.rendered);
      out.last = results[4];
      const reference = canvas(160, 120);
      await render(reference, [0, 0, 2.0], id);
      const a = c.getContext('2d').getImageData(0, 0, 160, 120).data;
      const b = reference.getContext('2d').getImageData(0, 0, 160, 120).data;
      out.differ = a.filter((v, i) => v !== b[i]).length;
      // A canvas no longer in the page is not drawn.
      const gone = canvas(8, 8);
      gone.remove();
      out.gone = await render(gone, [0, 0, 0], []);
      return out;
    });
    assert(/3 numbers/.test(r.euler), `euler: ${r.euler}`);
    assert(/12 numbers per frame/.test(r.frames), `frames: ${r.frames}`);
    assert(/\(frames\[9\]\) is not a finite number/.test(r.nan), `nan: ${r.nan}`);
    assert(/HTMLCanvasElement/.test(r.notCanvas), `not a canvas: ${r.notCanvas}`);
    assert(/array of numbers/.test(r.notArray), `not an array: ${r.notArray}`);
    assert(r.rendered[4] === true && r.rendered.slice(1, 4).every((x) => x === false), `rendered: ${r.rendered}`);
    assert(r.last.backend === backend.expect && r.last.width === 160 && r.last.height === 120, JSON.stringify(r.last));
    assert(r.last.device === 'view', `the widgets did not share the 3D view's device: ${r.last.device}`);
    assert(r.differ === 0, `the last picture is not the newest request's (${r.differ} bytes differ)`);
    assert(r.gone.rendered === false && /no longer in the document/.test(r.gone.reason), JSON.stringify(r.gone));
  });

  await check('a scene the renderer cannot draw falls back to the 2D projection and says why', async () => {
    const w = page.locator('#lesson-view .widget.mounted:has(figure.view-scene)').first();
    const canvas = w.locator('figure.view-scene canvas');
    await sceneStats(page, canvas);
    await page.evaluate(() => {
      window.__realBindings = window.wasmBindings;
      window.wasmBindings = { scene_widget_render: () => Promise.reject(new Error('stubbed GPU failure')) };
    });
    const field = w.locator('input[type="number"]').first();
    await field.fill(String(Number(await field.inputValue()) + 15));
    await page.waitForFunction((c) => c.dataset.renderer === 'projection' && !c.hasAttribute('aria-busy'), await canvas.elementHandle(), { timeout: 10_000 });
    const note = w.locator('figure.view-scene .view-note');
    assert(await note.isVisible(), 'no visible note');
    assert(/stubbed GPU failure/.test(await note.textContent()), await note.textContent());
    assert(/2D projection/.test(await canvas.getAttribute('aria-label')), await canvas.getAttribute('aria-label'));
    await page.evaluate(() => { window.wasmBindings = window.__realBindings; });
    await field.fill(String(Number(await field.inputValue()) - 15));
    await sceneStats(page, canvas);
  });

  await check('a lesson opened directly (no #/sim first) draws its scenes with wgpu too', async () => {
    const { context: ctx, page: p, problems: errors } = await newPage(browser);
    await p.goto(`${base}/#/lessons/${sceneSlugs[sceneSlugs.length - 1]}`);
    await p.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 60_000 });
    const scenes = p.locator('#lesson-view figure.view-scene canvas');
    assert(await scenes.count() > 0, 'no scene widget');
    for (let i = 0; i < await scenes.count(); i++) await sceneStats(p, scenes.nth(i));
    assert(errors.length === 0, errors.join('\n'));
    await ctx.close();
  });

  await check('without the 3D view on the page the widgets open a device of their own', async () => {
    const { context: ctx, page: p, problems: errors } = await newPage(browser);
    await p.route((url) => new URL(url).pathname === '/', async (route) => {
      const response = await route.fetch();
      const html = (await response.text()).replace(/<canvas id="view3d-canvas"[\s\S]*?<\/canvas>/, '');
      await route.fulfill({ response, body: html });
    });
    await p.goto(`${base}/#/lessons/${sceneSlugs[0]}`);
    await p.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 60_000 });
    assert(await p.locator('#view3d-canvas').count() === 0, 'the view canvas is still there');
    const scene = p.locator('#lesson-view figure.view-scene canvas').first();
    await sceneStats(p, scene);
    const device = await scene.evaluate(async (c) => (await window.wasmBindings.scene_widget_render(c, [0, 0, 0], [])).device);
    assert(device === 'own', `device: ${device}`);
    assert(errors.length === 0, errors.join('\n'));
    await ctx.close();
  });

  await check('progress shows in the list and survives a reload', async () => {
    await openList();
    await page.reload();
    await page.waitForFunction(() => document.querySelectorAll('#lesson-list-items li.lesson-item').length > 0);
    for (const slug of slugs) {
      const text = await page.locator(`#lesson-list-items li[data-slug="${slug}"] .lesson-progress`).textContent();
      assert(/✓ read/.test(text), `${slug}: '${text}'`);
      const n = exerciseCounts[slug];
      if (n) assert(text.includes(`exercises solved ${n}/${n}`), `${slug}: '${text}'`);
    }
  });

  await check('export → clear → import restores progress; a malformed file changes nothing', async () => {
    const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#progress-export').click()]);
    const path = await download.path();
    const exported = JSON.parse(readFileSync(path, 'utf8'));
    assert(exported.format === 'quadlab-lessons-progress' && exported.version === 1, JSON.stringify(exported));
    assert(slugs.every((s) => exported.read.includes(s)), `exported: ${JSON.stringify(exported.read)}`);
    await page.evaluate(() => localStorage.clear());
    await page.reload();
    await page.waitForFunction(() => document.querySelectorAll('#lesson-list-items li.lesson-item').length > 0);
    const cleared = await page.locator('#lesson-list-items').textContent();
    assert(!/✓ read/.test(cleared), 'progress not cleared');
    await page.setInputFiles('#progress-import', path);
    await page.waitForFunction(() => /Progress imported/.test(document.getElementById('lessons-message').textContent));
    const restored = await page.locator(`#lesson-list-items li[data-slug="${slugs[0]}"] .lesson-progress`).textContent();
    assert(/✓ read/.test(restored), `after import: '${restored}'`);
    await page.setInputFiles('#progress-import', {
      name: 'bad.json', mimeType: 'application/json', buffer: Buffer.from('{"format":"quadlab-lessons-progress","version":1,"read":["<img src=x onerror=alert(1)>"],"solved":{}}'),
    });
    await page.waitForFunction(() => /Import failed, nothing changed/.test(document.getElementById('lessons-message').textContent));
    const still = await page.locator(`#lesson-list-items li[data-slug="${slugs[0]}"] .lesson-progress`).textContent();
    assert(/✓ read/.test(still), `a malformed import changed progress: '${still}'`);
    assert(await page.locator('#lesson-list-items img').count() === 0, 'imported text became HTML');
  });


  await check('a broken lesson file in the preview lists its problems; the page stays usable', async () => {
    await openList();
    await page.setInputFiles('#lesson-file', { name: '77-broken.md', mimeType: 'text/markdown', buffer: Buffer.from(BROKEN) });
    await page.waitForFunction(() => !document.getElementById('lesson-preview').hidden, null, { timeout: 10_000 });
    const listed = await page.locator('#lesson-preview-problems li').allTextContents();
    const expect = [
      /^77-broken\.md:5:18: unknown prerequisite lesson `no-such-lesson`$/,
      /^77-broken\.md:12:11: bad LaTeX/,
      /^77-broken\.md:12:\d+: broken link: no lesson `nowhere`$/,
      /^77-broken\.md:16:11: unknown widget `spinning-top`/,
    ];
    for (const re of expect) assert(listed.some((l) => re.test(l)), `no problem matching ${re} in:\n${listed.join('\n')}`);
    assert(await page.evaluate(() => window.__pwned === undefined), 'raw HTML in the file ran');
    assert(await page.locator('#lesson-preview-body script, #lesson-preview-body img').count() === 0, 'raw HTML injected');
    // The good widget in the broken file still works.
    const w = page.locator('#lesson-preview-body .widget.mounted').first();
    assert(await w.count() === 1, 'the preview did not mount its valid widget');
    // Navigating away closes the preview; built-in lessons still work.
    await page.goto(`${base}/#/lessons/${slugs[0]}`);
    await page.waitForFunction(() => !document.getElementById('lesson-view').hidden && document.getElementById('lesson-preview').hidden);
    assert(await page.locator('#lesson-view math').count() > 0, 'built-in lesson broken after a preview');
  });

  await check('hostile math in a previewed lesson runs no script; deep nesting is an error, the worker survives', async () => {
    // Issue 14: math-core copied \\operatorname's text through unescaped
    // (it takes no `_` and drops spaces, so the payloads set window.pwned
    // and use `/` between attributes).
    const payloads = [
      '\\operatorname{<script>window.pwned=1</script>}',
      '\\operatorname{</mo></math><script>window.pwned=2</script>}',
      '\\operatorname{<svg/onload=window.pwned=3>}',
      '\\operatorname*{<img/src=x/onerror=window.pwned=4>}',
      '\\operatorname{<svg><animate/onbegin=window.pwned=5>}',
    ];
    const deep = '\\frac{1}{'.repeat(3000) + '1' + '}'.repeat(3000);
    const hostile = `+++
title = "Hostile"
summary = "Math that tries to run script"
order = 78
prerequisites = []
equations = [1]
code = []
+++

${payloads.map((p) => `Inline $${p}$ and display\n\n$$${p}$$\n`).join('\n')}

Deep $${deep}$ math.
`;
    await openList();
    await page.setInputFiles('#lesson-file', { name: '78-hostile.md', mimeType: 'text/markdown', buffer: Buffer.from(hostile) });
    await page.waitForFunction(() => !document.getElementById('lesson-preview').hidden
      && document.querySelectorAll('#lesson-preview-problems li').length > 0, null, { timeout: 20_000 });
    // Give any injected handler (onload, onerror) time to fire.
    await page.waitForTimeout(500);
    assert(await page.evaluate(() => window.pwned === undefined), `hostile math ran script: pwned = ${await page.evaluate(() => window.pwned)}`);
    assert(await page.locator('#lesson-preview-body script, #lesson-preview-body svg, #lesson-preview-body img, #lesson-preview-body iframe').count() === 0, 'hostile math became markup');
    const listed = await page.locator('#lesson-preview-problems li').allTextContents();
    assert(listed.filter((l) => /allow-list/.test(l)).length >= payloads.length, `not every payload reported:\n${listed.join('\n')}`);
    assert(listed.some((l) => /^78-hostile\.md:\d+:\d+: formula too long/.test(l)), `deep formula not reported:\n${listed.join('\n')}`);
    // The worker is alive: a second preview still renders.
    await page.setInputFiles('#lesson-file', { name: '79-fine.md', mimeType: 'text/markdown', buffer: Buffer.from(hostile.replace(/order = 78/, 'order = 79').split('Inline')[0] + 'Fine $x^2$.\n') });
    await page.waitForFunction(() => /No problems/.test(document.getElementById('lesson-preview-summary')?.textContent ?? ''), null, { timeout: 20_000 });
    assert(await page.locator('#lesson-preview-body math').count() === 1, 'the preview worker did not survive the hostile file');
    await page.locator('#lesson-preview-close').click();
  });

  await check('drag-and-drop previews a valid lesson with a working exercise', async () => {
    await openList();
    const text = readFileSync(new URL('../../lessons/README.md', import.meta.url), 'utf8');
    const example = text.split('<!-- example-lesson:start -->')[1].split('<!-- example-lesson:end -->')[0]
      .replace(/^[\s\S]*?`````markdown\n/, '').replace(/`````[\s\S]*$/, '');
    await page.evaluate((body) => {
      const dt = new DataTransfer();
      dt.items.add(new File([body], '99-tilt-and-lift.md', { type: 'text/markdown' }));
      const zone = document.getElementById('lesson-drop');
      zone.dispatchEvent(new DragEvent('dragover', { dataTransfer: dt, bubbles: true, cancelable: true }));
      zone.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
    }, example);
    await page.waitForFunction(() => !document.getElementById('lesson-preview').hidden, null, { timeout: 10_000 });
    const summary = await page.locator('#lesson-preview-summary').textContent();
    assert(/No problems/.test(summary), `the README example has problems: ${summary} ${await page.locator('#lesson-preview-problems').textContent()}`);
    assert(await page.locator('#lesson-preview-body math').count() > 0, 'no math in the preview');
    const form = page.locator('#lesson-preview-body form.exercise').first();
    await form.locator('input[name="answer"]').fill(String(Math.cos(Math.PI / 6)));
    await form.locator('button[type="submit"]').click();
    await page.waitForFunction((el) => el.classList.contains('right'), await form.locator('.exercise-result').elementHandle());
    await page.locator('#lesson-preview-close').click();
    assert(await page.locator('#lesson-list').isVisible(), 'closing the preview did not bring the list back');
  });

  await check('lessons 22–24: the widgets answer their inputs as the lessons say', async () => {
    const open = async (slug) => {
      await page.goto(`${base}/#/lessons/${slug}`);
      await page.waitForFunction(() => !document.getElementById('lesson-view').hidden, null, { timeout: 30_000 });
    };
    /** The widget named `name`, once mounted, and a wait for its output to match `re`. */
    const widgetNamed = async (name) => {
      const w = page.locator(`#lesson-view .widget[data-widget="${name}"]`).first();
      assert(await w.count() === 1, `no widget ${name}`);
      await page.waitForFunction((el) => el.classList.contains('mounted'), await w.elementHandle(), { timeout: 10_000 });
      const shows = async (re, what) => {
        await page.waitForFunction(([el, src]) => new RegExp(src).test(el.querySelector('.widget-output').textContent),
          [await w.elementHandle(), re.source], { timeout: 30_000 }).catch(() => {});
        const out = await w.locator('.widget-output').textContent();
        assert(re.test(out), `${name}: ${what}: ${out.slice(0, 400)}`);
      };
      return { w, shows };
    };
    await open('sampling-and-calibration');
    const alias = await widgetNamed('aliasing');
    await alias.shows(/✗ fails: Shannon/, '95 Hz at 10 ms is above the Nyquist frequency');
    await alias.w.locator('input[type="number"]').first().fill('20');
    await alias.shows(/✓ holds: Shannon/, '20 Hz at 10 ms is below it');
    const cal = await widgetNamed('gyro-calibration');
    await cal.shows(/✓ holds: calibrated/, 'a still board calibrates');
    await cal.w.locator('select').first().selectOption('every-window');
    await cal.shows(/✗ fails: calibrated/, 'a board knocked in every window is a fault');
    await open('lagrangian-steps');
    const steps = await widgetNamed('euler-lagrange-steps');
    await steps.shows(/✓ holds: eq\. \(19\) with this C follows/, 'the derived M and C');
    await steps.w.locator('select').first().selectOption('printed');
    await steps.shows(/✗ fails: eq\. \(19\) with this C follows/, 'the printed M and C');
    await open('fig8-and-fig9');
    const fig = await widgetNamed('fig8-fig9');
    await fig.shows(/Fig\. 8: overshoot[\s\S]*Fig\. 9: 2 % settling time/, 'both figures measured');
    const before = await fig.w.locator('.widget-output').textContent();
    await fig.w.locator('input[type="number"]').nth(1).fill('30');
    await page.waitForFunction(([el, b]) => el.querySelector('.widget-output').textContent !== b,
      [await fig.w.elementHandle(), before], { timeout: 60_000 }).catch(() => {});
    assert(await fig.w.locator('.widget-output').textContent() !== before, 'fig8-fig9: a 30° margin changed nothing');
    // Printed without JavaScript: the static pages of the three lessons.
    const ctx = await browser.newContext({ javaScriptEnabled: false });
    const p = await ctx.newPage();
    for (const slug of ['sampling-and-calibration', 'fig8-and-fig9', 'lagrangian-steps']) {
      const res = await p.goto(`${base}/lessons/${slug}.html`);
      assert(res.ok(), `lessons/${slug}.html: HTTP ${res.status()}`);
      await p.emulateMedia({ media: 'print' });
      assert(await p.locator('math').count() > 0, `${slug}: no MathML in the static page`);
      assert(await p.locator('.widget .widget-fallback').first().isVisible(), `${slug}: print hides the widget fallback`);
      assert(await p.locator('form.exercise, .exercise').count() > 0, `${slug}: no exercise in the static page`);
    }
    await ctx.close();
  });

  await check('an unknown lesson says so and shows the list', async () => {
    await page.goto(`${base}/#/lessons/no-such-lesson`);
    await page.waitForFunction(() => !document.getElementById('lesson-missing').hidden);
    assert(/no lesson “no-such-lesson”/.test(await page.locator('#lesson-missing').textContent()), 'message');
    assert(await page.locator('#lesson-list').isVisible(), 'list hidden');
  });

  await check('static pages: readable without the wasm, with MathML and print styles', async () => {
    const ctx = await browser.newContext({ javaScriptEnabled: false });
    const p = await ctx.newPage();
    const res = await p.goto(`${base}/lessons/index.html`);
    assert(res.ok(), `lessons/index.html: HTTP ${res.status()}`);
    const links = await p.locator('a[href$=".html"]').count();
    assert(links === slugs.length, `${links} static links for ${slugs.length} lessons`);
    const page1 = await p.goto(`${base}/lessons/${slugs[0]}.html`);
    assert(page1.ok(), 'first static page missing');
    assert(await p.locator('math').count() > 0, 'no MathML in the static page');
    await p.emulateMedia({ media: 'print' });
    if (await p.locator('.widget').count()) {
      assert(await p.locator('.widget .widget-fallback').first().isVisible(), 'print hides the widget fallback');
    }
    await ctx.close();
  });

  await check('the simulator page does not load the math font', async () => {
    const ctx = await browser.newContext();
    const p = await ctx.newPage();
    const fonts = [];
    p.on('request', (r) => { if (/latinmodern/.test(r.url())) fonts.push(r.url()); });
    await p.goto(`${base}/#/sim`);
    await p.waitForFunction(() => /Graphics: (WebGPU|WebGL2|unavailable)/.test(document.getElementById('status-backend')?.textContent ?? ''), null, { timeout: 60_000 });
    await p.waitForTimeout(500);
    assert(fonts.length === 0, `font requested on the simulator page: ${fonts}`);
    await p.goto(`${base}/#/lessons/${slugs[0]}`);
    await p.waitForFunction(() => document.fonts.check('16px "Latin Modern Math"') && !document.getElementById('lesson-view').hidden, null, { timeout: 10_000 }).catch(() => {});
    await p.waitForTimeout(500);
    assert(fonts.length > 0, 'the lesson page did not load the math font');
    await ctx.close();
  });

  await check('no console errors', async () => {
    assert(problems.length === 0, problems.join('\n'));
  });

  await context.close();
  await browser.close();
}
summary('e2e lessons');
