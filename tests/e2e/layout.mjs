// End-to-end check that the lesson widgets look right at a 1280 px window,
// on the release build, in headless Chromium on each backend of BACKENDS:
// for every lesson the app's list links to (so new lessons and new widget
// kinds are covered without editing this file), in the initial state and
// again after one input of every widget changed, it fails on
// - two text labels of one SVG whose boxes overlap by more than 1 px,
// - a text label reaching more than 1 px outside its SVG's visible box (or
//   an SVG wider than its widget),
// - a squeezed table: its caption (a <caption>, or the element that labels
//   it through aria-labelledby) or a header cell wrapping onto more than 2
//   lines, or any cell whose content is wider than the cell.
// One page load per lesson. Usage: node layout.mjs BASE_URL.
import { BACKENDS, launch, newPage, check as checkNamed, assert, summary } from './lib.mjs';

const base = (process.argv[2] ?? '').replace(/\/$/, '');
if (!base) {
  console.error('usage: node layout.mjs BASE_URL');
  process.exit(2);
}
let where = '';
const check = (name, fn) => checkNamed(`${where}${name}`, fn);

/**
 * Runs in the page: the layout problems under `#lesson-view`, each
 * `{ kind, text }`, and how many SVGs, text labels and tables it looked at.
 */
function measureLayout() {
  const root = document.getElementById('lesson-view');
  const problems = [];
  const where = (el) => {
    const w = el.closest('.widget');
    return w ? `widget ${w.getAttribute('data-widget')}` : 'lesson body';
  };
  const px = (v) => v.toFixed(1);
  /** Lines an element's text takes (its line boxes, told apart by their top). */
  const lines = (el) => {
    const range = document.createRange();
    range.selectNodeContents(el);
    const size = parseFloat(getComputedStyle(el).fontSize) || 16;
    const tops = [...range.getClientRects()].filter((r) => r.width > 0 && r.height > 0)
      .map((r) => r.top).sort((a, b) => a - b);
    let n = 0, last = -Infinity;
    for (const t of tops) {
      if (t - last > size * 0.6) n++;
      last = t;
    }
    return n;
  };
  let svgs = 0, labels = 0, tables = 0;
  for (const svg of root.querySelectorAll('svg')) {
    const box = svg.getBoundingClientRect();
    if (box.width === 0 || box.height === 0) continue; // not shown (e.g. a print fallback)
    svgs++;
    const texts = [...svg.querySelectorAll('text')]
      .map((t) => ({ text: t.textContent.trim(), r: t.getBoundingClientRect() }))
      .filter((t) => t.text && t.r.width > 0);
    labels += texts.length;
    for (const t of texts) {
      const out = Math.max(box.left - t.r.left, t.r.right - box.right, box.top - t.r.top, t.r.bottom - box.bottom);
      if (out > 1) {
        problems.push({ kind: 'clipped', text: `${where(svg)}: "${t.text}" reaches ${px(out)} px outside its SVG` });
      }
    }
    for (let i = 0; i < texts.length; i++) {
      for (let j = i + 1; j < texts.length; j++) {
        const a = texts[i].r, b = texts[j].r;
        const w = Math.min(a.right, b.right) - Math.max(a.left, b.left);
        const h = Math.min(a.bottom, b.bottom) - Math.max(a.top, b.top);
        if (w > 1 && h > 1) {
          problems.push({ kind: 'overlap', text: `${where(svg)}: "${texts[i].text}" and "${texts[j].text}" overlap by ${px(w)} × ${px(h)} px` });
        }
      }
    }
    const holder = (svg.closest('.widget') ?? root).getBoundingClientRect();
    if (box.left < holder.left - 1 || box.right > holder.right + 1) {
      problems.push({ kind: 'clipped', text: `${where(svg)}: an SVG ${px(box.width)} px wide does not fit its ${px(holder.width)} px box` });
    }
  }
  for (const table of root.querySelectorAll('table')) {
    if (table.getBoundingClientRect().width === 0) continue;
    tables++;
    const captions = [table.querySelector(':scope > caption'),
      ...(table.getAttribute('aria-labelledby') ?? '').split(/\s+/).filter(Boolean).map((id) => document.getElementById(id))]
      .filter(Boolean);
    for (const c of captions) {
      const n = lines(c);
      if (n > 2) {
        problems.push({ kind: 'squeezed', text: `${where(table)}: the caption "${c.textContent.trim()}" wraps onto ${n} lines in ${px(c.getBoundingClientRect().width)} px` });
      }
    }
    for (const cell of table.querySelectorAll('th, td')) {
      if (cell.scrollWidth > cell.clientWidth + 1) {
        problems.push({ kind: 'squeezed', text: `${where(table)}: the cell "${cell.textContent.trim()}" needs ${cell.scrollWidth} px, has ${cell.clientWidth} px` });
      }
      if (cell.tagName === 'TH' && lines(cell) > 2) {
        problems.push({ kind: 'squeezed', text: `${where(table)}: the header "${cell.textContent.trim()}" wraps onto ${lines(cell)} lines` });
      }
    }
  }
  return { problems, svgs, labels, tables };
}

/**
 * Runs in the page: changes one input of every mounted widget (the first
 * number field, by a fifth of its range, else the first select to another
 * choice) with the events a person's edit fires. Returns the names of the
 * widgets it changed and of those it could not.
 */
function changeOneInputPerWidget() {
  const changed = [], unchanged = [];
  for (const w of document.querySelectorAll('#lesson-view .widget.mounted')) {
    const name = w.getAttribute('data-widget');
    const fire = (el) => {
      el.dispatchEvent(new Event('input', { bubbles: true }));
      el.dispatchEvent(new Event('change', { bubbles: true }));
    };
    const field = w.querySelector('.widget-controls input[type="number"]');
    const select = w.querySelector('.widget-controls select');
    if (field) {
      const v = Number(field.value), min = Number(field.min), max = Number(field.max);
      const step = (max - min) / 5;
      let next = v + step <= max ? v + step : v - step;
      next = Number(next.toPrecision(4));
      field.value = String(next);
      fire(field);
      if (w.querySelector('.widget-error').textContent) {
        // That value is not accepted with the others; go the other way.
        field.value = String(Number((v + step <= max ? v - step : v + step).toPrecision(4)));
        fire(field);
      }
      changed.push(name);
    } else if (select && select.options.length > 1) {
      select.selectedIndex = (select.selectedIndex + 1) % select.options.length;
      fire(select);
      changed.push(name);
    } else {
      unchanged.push(name);
    }
  }
  return { changed, unchanged };
}

for (const backend of BACKENDS) {
  const browser = await launch(backend.args);
  const { page, problems: pageProblems, context } = await newPage(browser, { width: 1280, height: 900 });
  where = `${backend.name}: `;

  let slugs = [];
  await check('the lessons list links to lessons', async () => {
    await page.goto(`${base}/#/lessons`);
    await page.waitForFunction(() => document.querySelectorAll('#lesson-list-items li.lesson-item').length > 0, null, { timeout: 60_000 });
    slugs = await page.evaluate(() =>
      [...document.querySelectorAll('#lesson-list-items li.lesson-item a[href^="#/lessons/"]')]
        .filter((a) => a.closest('.lesson-item-title'))
        .map((a) => a.getAttribute('href').replace('#/lessons/', '')));
    assert(slugs.length >= 2, `only ${slugs.length} lessons listed`);
  });

  const counts = { overlap: 0, clipped: 0, squeezed: 0 };
  let svgs = 0, labels = 0, tables = 0, widgetsChanged = 0;
  for (const slug of slugs) {
    await check(`#/lessons/${slug}: labels apart and inside their drawings, tables at their natural width`, async () => {
      // A stale marker in the view, so that the wait below cannot see the
      // previous lesson (the page replaces the view's content and mounts
      // its widgets in one go on the hash change).
      await page.evaluate(() => {
        const stale = document.createElement('i');
        stale.id = 'layout-stale';
        document.getElementById('lesson-view').appendChild(stale);
      });
      await page.goto(`${base}/#/lessons/${slug}`);
      await page.waitForFunction(() => {
        const view = document.getElementById('lesson-view');
        return !view.hidden && !document.getElementById('layout-stale')
          && [...view.querySelectorAll('.widget[data-widget]')].every((w) => w.classList.contains('mounted'));
      }, null, { timeout: 30_000 });
      await page.evaluate(() => document.fonts.ready);
      const found = [];
      const initial = await page.evaluate(measureLayout);
      found.push(...initial.problems.map((p) => ({ ...p, text: `initially, ${p.text}` })));
      const { changed, unchanged } = await page.evaluate(changeOneInputPerWidget);
      assert(unchanged.length === 0, `widgets without an input to change: ${unchanged.join(', ')}`);
      widgetsChanged += changed.length;
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const after = await page.evaluate(measureLayout);
      found.push(...after.problems.map((p) => ({ ...p, text: `after an input, ${p.text}` })));
      svgs += initial.svgs + after.svgs;
      labels += initial.labels + after.labels;
      tables += initial.tables + after.tables;
      for (const p of found) counts[p.kind]++;
      assert(found.length === 0, `${found.length} layout problem(s):\n       ${found.map((p) => p.text).join('\n       ')}`);
    });
  }

  await check('the check looked at drawings, labels, tables and changed widgets', async () => {
    console.log(`     (${slugs.length} lessons, ${svgs} SVGs with ${labels} labels and ${tables} tables measured, ${widgetsChanged} widgets changed; ` +
      `problems: ${counts.overlap} overlapping, ${counts.clipped} clipped, ${counts.squeezed} squeezed)`);
    assert(svgs > 0 && labels > 0 && tables > 0 && widgetsChanged > 0, 'nothing was measured');
  });

  await check('no console errors', async () => {
    assert(pageProblems.length === 0, pageProblems.join('\n'));
  });

  await context.close();
  await browser.close();
}
summary('e2e layout');
