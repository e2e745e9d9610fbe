// node render_glb.mjs FILE.glb OUT.png [cols rows [front|side|hand]] -> a contact sheet of the GLB's animation,
// rendered by three.js in headless Chromium (Debian's /usr/bin/chromium, driven by playwright-core).
import { createServer } from 'node:http';
import { readFileSync, existsSync } from 'node:fs';
import { dirname, join, extname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
const [glb, out, cols = '4', rows = '2', view = 'front'] = process.argv.slice(2);
if (!['front', 'side', 'hand'].includes(view)) {
  console.error(`render-glb: view must be front, side or hand, not ${view}`);
  process.exit(2);
}
const types = { '.html': 'text/html', '.js': 'text/javascript', '.glb': 'model/gltf-binary' };
const server = createServer((req, res) => {
  const url = new URL(req.url, 'http://localhost').pathname;
  let file = null;
  if (url === '/file.glb') file = glb;
  else if (url.startsWith('/three/')) file = join(here, 'node_modules', url);
  else file = join(here, 'render', url === '/' ? 'index.html' : url);
  if (!file || !existsSync(file)) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { 'content-type': types[extname(file)] ?? 'application/octet-stream' });
  res.end(readFileSync(file));
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const port = server.address().port;
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
         '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 800 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(`http://127.0.0.1:${port}/index.html?glb=/file.glb&cols=${cols}&rows=${rows}&view=${encodeURIComponent(view)}`);
  await page.waitForFunction(() => window.ready === true || false, null, { timeout: 60000 }).catch(() => {
    throw new Error(`the page did not finish rendering: ${errors.join('; ')}`);
  });
  await page.locator('#sheet').screenshot({ path: out });
} finally {
  await browser.close();
  server.close();
}
