import { launch, newPage } from './lib.mjs';
const b = await launch(['--enable-unsafe-webgpu', ...(process.env.XARGS||'').split(' ').filter(Boolean)]);
const { page } = await newPage(b);
page.on('console', m => console.log(m.type(), m.text()));
await page.goto(process.argv[2]);
await page.waitForTimeout(3000); await page.screenshot({path: '/tmp/js.png'});
await b.close();
