// page.test.mjs: the web page (client/web) in headless Chromium against the real hoidini-server and
// its embedded model: the page loads with its vendored three.js; a job submitted from the form runs
// to completion with a moving progress bar; the viewer draws the sample and the timeline scrubs it;
// a broken mesh shows the server's message at the field; a textured OBJ dropped with its MTL and
// image uploads with its texture; Cancel ends a running job; a reload keeps
// the job list; every request stays on the server's origin and the console stays clean; with an
// API key the page asks for it. The cases run in order and share one server and one page; one job
// runs at a time, on one thread.
//   node --test tests/web/      ($HOIDINI_SERVER: the binary; default build/bin/hoidini-server)
//   HOIDINI_WEB_SCREENSHOT=docs/web-page.png node --test tests/web/   also saves the page with the
//                                                                    finished job (1280 x 800)
import assert from 'node:assert/strict';
import { readFileSync, statSync } from 'node:fs';
import { resolve } from 'node:path';
import { after, before, test } from 'node:test';
import {
  canvasStats,
  eventually,
  launchBrowser,
  startServer,
  texturedBoxObj,
  thumbDifference,
  vendorFiles,
} from './helpers.mjs';

const VIEWPORT = { width: 1280, height: 800 };
const SCREENSHOT = process.env.HOIDINI_WEB_SCREENSHOT ? resolve(process.env.HOIDINI_WEB_SCREENSHOT) : null;
const FRAMES = 60; // the quick job's; its hand reaches the mug from frame 41 on (seed 3)
const BROKEN_OBJ = Buffer.from('this is not a mesh\nv one two three\n');

let server, browser, page;
const requests = []; // every URL the page asked for
const consoleErrors = []; // {text, url} of console errors and uncaught exceptions
const jobIds = {}; // the jobs the cases made: {done, cancelled}

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  page = await browser.newPage({ viewport: VIEWPORT });
  page.on('request', (request) => requests.push(request.url()));
  page.on('console', (message) => {
    if (message.type() === 'error') consoleErrors.push({ text: message.text(), url: message.location().url });
  });
  page.on('pageerror', (error) => consoleErrors.push({ text: String(error), url: '' }));
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

// ---- helpers of the cases ----

async function api(path) {
  const response = await fetch(server.base + path);
  return { status: response.status, body: await response.json().catch(() => null) };
}

/** Fills the form's fields by their labels (inputs, or selects such as `Duration unit`). */
async function fillForm(fields) {
  for (const [label, value] of Object.entries(fields)) {
    const control = page.getByLabel(label, { exact: true });
    if (await control.evaluate((node) => node.tagName === 'SELECT')) await control.selectOption(value);
    else await control.fill(value);
  }
}

/** Submits the form; resolves with the new job's id (the page routes to #jobs/<id>). */
async function submit() {
  const before = page.url();
  await page.getByRole('button', { name: 'Generate' }).click();
  await page.waitForURL((url) => url.href !== before && /#jobs\/[a-z0-9]+$/.test(url.hash));
  return page.url().split('#jobs/')[1];
}

const card = (id) => page.locator(`.job[data-job-id="${id}"]`);
const cardState = (id) => card(id).getAttribute('data-state');

async function setTimeline(frame) {
  await page.locator('#timeline').fill(String(frame));
  return canvasStats(page, '#viewer-canvas');
}

// ---- the cases ----

test('the page loads from the server with exactly the vendored three.js files', async () => {
  await page.goto(`${server.base}/`);
  await eventually(() => page.locator('#library option').count(), { what: 'the library in the form' });
  assert.match(await page.locator('#server-info').textContent(), /hoidini-server .* model embedded/);
  await eventually(() => page.locator('#preview').evaluate((c) => c.width > 0), { what: 'the preview' });
  const vendored = new Set(
    requests
      .filter((url) => url.includes('/vendor/'))
      .map((url) => new URL(url).pathname.replace(/^\/vendor\//, '')),
  );
  const listed = vendorFiles().filter((path) => !path.endsWith('LICENSE'));
  assert.deepEqual(
    [...vendored].sort(),
    [...listed].sort(),
    'vendor.txt lists exactly what the page imports',
  );
  assert.equal((await fetch(`${server.base}/vendor/three/LICENSE`)).status, 200);
  for (const hidden of [
    '/package.json',
    '/package-lock.json',
    '/vendor.txt',
    '/node_modules/three/package.json',
    '/vendor/three/package.json',
  ]) {
    assert.equal((await fetch(server.base + hidden)).status, 404, `${hidden} is not served`);
  }
});

test('a job submitted from the form runs to completion with a moving progress bar', async () => {
  await page.getByRole('button', { name: 'lift the mug with the right hand' }).click();
  await page.locator('summary', { hasText: 'Advanced' }).click();
  await fillForm({
    'Duration unit': 'frames',
    Duration: String(FRAMES),
    Seed: '3',
    'Steps, phase 1': '4',
    'Steps, phase 2': '4',
    'Grasp refinement steps': '0',
    'Noise candidates': '1',
  });
  const id = await submit();
  jobIds.done = id;
  const seen = [];
  await eventually(
    async () => {
      const value = await card(id)
        .locator('progress')
        .evaluate((p) => p.value)
        .catch(() => null);
      if (value !== null && value !== seen.at(-1)) seen.push(value);
      return (await cardState(id)) === 'SUCCEEDED';
    },
    { timeoutMs: 90000, intervalMs: 50, what: 'the job to succeed' },
  );
  assert.ok(seen.filter((v) => v > 0 && v < 1).length >= 2, `progress values seen: ${seen}`);
  assert.deepEqual(
    seen,
    [...seen].sort((a, b) => a - b),
    `the bar only moves forward: ${seen}`,
  );
  assert.equal(seen.at(-1), 1);
  assert.match(await card(id).locator('.job-progress-text').textContent(), /done in/);
  assert.equal(await card(id).locator('.loss-plot').isVisible(), true, 'the loss plot is drawn');
  assert.equal((await api(`/v1/jobs/${id}`)).body.state, 'SUCCEEDED');
});

test('the viewer draws the sample, the timeline scrubs it, and the contacts show', async () => {
  await page.locator('#viewer[data-state="ready"]').waitFor({ timeout: 60000 });
  await page.locator('#viewer-canvas').focus();
  await page.keyboard.press('Space'); // the viewer plays on load; space pauses
  assert.equal(await page.locator('#play').getAttribute('aria-pressed'), 'false');
  const last = Number(await page.locator('#timeline').getAttribute('max'));
  assert.equal(last, FRAMES - 1);
  const first = await setTimeline(0);
  assert.ok(
    first.distinctColours > 50 && first.lumaStdDev > 5,
    `a blank canvas: ${JSON.stringify(first).slice(0, 80)}`,
  );
  const end = await setTimeline(last);
  assert.ok(thumbDifference(first, end) > 0.2, `frame ${last} looks like frame 0`);
  assert.equal(await page.locator('#frame-label').textContent(), `${last} / ${last}`);
  assert.match(await page.locator('#result').textContent(), /Metrics.*penetration_mm/s);

  const { body: sample } = await api(`/v1/jobs/${jobIds.done}/samples/0.json`);
  const on = sample.contacts.on.map((frame) => frame.filter(Boolean).length);
  const contact = on.indexOf(Math.max(...on));
  assert.ok(on[contact] > 0, 'the sample has contacts');
  assert.equal(first.redPixels, 0, 'no anchor is on at frame 0');
  const touching = await setTimeline(contact);
  assert.equal(await page.locator('#contact-label').textContent(), `${on[contact]} contact anchors on`);
  assert.ok(touching.redPixels > 0, `no anchor marker drawn at frame ${contact}`);

  const [download] = await Promise.all([
    page.waitForEvent('download'),
    page.locator('#download-glb').click(),
  ]);
  assert.equal(download.suggestedFilename(), `${jobIds.done}_sample_0.glb`);
  const { body: job } = await api(`/v1/jobs/${jobIds.done}`);
  assert.equal(statSync(await download.path()).size, Number(job.result.samples[0].glbSizeBytes));
  if (SCREENSHOT) {
    await page.locator('#job-form').evaluate((form) => {
      form.closest('.panel').scrollTop = 0;
    });
    await page.screenshot({ path: SCREENSHOT });
  }
});

test("a broken mesh upload shows the server's message at the field", async () => {
  const answer = await fetch(`${server.base}/v1/meshes`, {
    method: 'POST',
    body: BROKEN_OBJ,
    headers: { 'Content-Type': 'model/obj' },
  });
  const { error } = await answer.json();
  assert.equal(answer.status, 400);
  await page.getByLabel('My own mesh').check();
  await page
    .locator('#mesh-file')
    .setInputFiles({ name: 'broken.obj', mimeType: 'model/obj', buffer: BROKEN_OBJ });
  const fieldError = page.locator('#mesh-field > .field-error');
  await eventually(async () => (await fieldError.textContent()).includes(error.message), {
    what: `"${error.message}" at the mesh field`,
  });
  assert.equal(await page.locator('#mesh-file').getAttribute('aria-invalid'), 'true');
  await page.getByLabel('From the library').check();
});

test('a textured OBJ dropped with its MTL and image uploads as one mesh with its texture', async () => {
  // A box whose six faces each map the whole image; the image is any PNG (this repository's own).
  const png = readFileSync(resolve(import.meta.dirname, '../../docs/web-page.png'));
  const { obj, mtl } = texturedBoxObj('picture.png');
  await page.getByLabel('My own mesh').check();
  await page.locator('#mesh-file').setInputFiles([
    { name: 'box.obj', mimeType: 'model/obj', buffer: Buffer.from(obj) },
    { name: 'box.mtl', mimeType: 'text/plain', buffer: Buffer.from(mtl) },
    { name: 'picture.png', mimeType: 'image/png', buffer: png },
  ]);
  const status = page.locator('#mesh-status');
  await eventually(async () => /box\.obj: .*1 texture/.test(await status.textContent()), {
    what: 'the upload summary with its texture',
  });
  await page.getByLabel('From the library').check();
});

test('Cancel ends a running job', async () => {
  await fillForm({ Duration: '60', 'Steps, phase 1': '200', 'Steps, phase 2': '200' });
  const id = await submit();
  jobIds.cancelled = id;
  await eventually(
    async () =>
      (await cardState(id)) === 'RUNNING' &&
      /phase/.test(await card(id).locator('.job-progress-text').textContent()),
    { what: 'the job to run' },
  );
  await card(id)
    .getByRole('button', { name: /^Cancel/ })
    .click();
  await eventually(async () => (await cardState(id)) === 'CANCELLED', { what: 'the job to be cancelled' });
  assert.equal((await api(`/v1/jobs/${id}`)).body.state, 'CANCELLED');
  assert.equal(
    await card(id)
      .getByRole('button', { name: /^Delete/ })
      .isEnabled(),
    true,
  );
});

test('a reload keeps the job list, and a permalink opens its job', async () => {
  await page.reload();
  await eventually(async () => (await page.locator('.job').count()) === 2, {
    what: 'two jobs after the reload',
  });
  assert.equal(await cardState(jobIds.done), 'SUCCEEDED');
  assert.equal(await cardState(jobIds.cancelled), 'CANCELLED');
  assert.equal(
    await page.locator('.job').first().getAttribute('data-job-id'),
    jobIds.cancelled,
    'newest first',
  );
  assert.match(await page.locator('#viewer-message').textContent(), /ended CANCELLED/);
  await card(jobIds.done).locator('a.job-title').click();
  assert.ok(page.url().endsWith(`#jobs/${jobIds.done}`));
  await page.locator('#viewer[data-state="ready"]').waitFor({ timeout: 60000 });
  assert.equal(await card(jobIds.done).getAttribute('class'), 'job selected');
});

test('every request stayed on the server, and the console has no errors', async () => {
  const origin = new URL(server.base).origin;
  const away = requests.filter(
    (url) => !url.startsWith(`${origin}/`) && !url.startsWith('data:') && !url.startsWith(`blob:${origin}/`),
  );
  assert.deepEqual(away, [], 'requests that left the server');
  // The one expected error: Chromium logs the 400 answer to the broken mesh's upload.
  const expected = (e) => e.url.startsWith(`${origin}/v1/meshes`) && /status of 400/.test(e.text);
  const unexpected = consoleErrors.filter((e) => !expected(e));
  assert.deepEqual(unexpected, []);
});

test('with an API key, the page asks for it, then works', async () => {
  const keyed = await startServer(['--api-key', 'web-test-key']);
  const context = await browser.newContext({ viewport: VIEWPORT });
  try {
    const keyPage = await context.newPage();
    await keyPage.goto(`${keyed.base}/`);
    const input = keyPage.getByLabel('Key for this server');
    await input.waitFor({ state: 'visible' });
    assert.match(await keyPage.locator('#api-key-message').textContent(), /needs an API key/);
    await input.fill('web-test-key');
    await keyPage.getByRole('button', { name: 'Save' }).click();
    await eventually(() => keyPage.locator('#library option').count(), { what: 'the library after the key' });
    assert.equal(
      await keyPage.evaluate(() => JSON.parse(localStorage.getItem('hoidini.apiKey'))),
      'web-test-key',
    );
  } finally {
    await context.close();
    await keyed.stop();
  }
});
