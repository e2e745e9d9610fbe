// helpers.mjs: what the web tests need around them: the real hoidini-server on loopback (as
// tests/server/helpers.py starts it: `--port 0 --data-dir DIR --threads-per-job 1`, plus `--web-root
// client/web`; $HOIDINI_SERVER names another binary and $HOIDINI_WEB_ROOT another page folder, an
// installed share/hoidini/web say), on a port and a data folder of the test's choosing when it
// restarts one; a free loopback port; a recorder of the requests fetch() makes and a textured box
// OBJ (the client test's); Debian's Chromium ($HOIDINI_CHROMIUM) driven by playwright-core from tests/js/node_modules, and
// pixel statistics (the page test's).
import { spawn } from 'node:child_process';
import { createServer } from 'node:net';
import { mkdtempSync, rmSync, openSync, readFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { createInterface } from 'node:readline';
import { fileURLToPath } from 'node:url';

export const REPO = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
export const WEB_ROOT = process.env.HOIDINI_WEB_ROOT || join(REPO, 'client/web');
const SERVER = process.env.HOIDINI_SERVER || join(REPO, 'build/bin/hoidini-server');
const CHROMIUM = process.env.HOIDINI_CHROMIUM || '/usr/bin/chromium';
const PLAYWRIGHT = join(REPO, 'tests/js/node_modules/playwright-core/index.mjs');

/** The vendor.txt paths (relative to client/web/node_modules), comments left out. */
export function vendorFiles() {
  return readFileSync(join(WEB_ROOT, 'vendor.txt'), 'utf8')
    .split('\n')
    .map((line) => line.trim())
    .filter((line) => line && !line.startsWith('#'));
}

/**
 * Starts hoidini-server with the page and waits for /readyz. Resolves with {base, stop(), kill(),
 * stderr()}: stop() ends it with SIGTERM (SIGKILL after 10 s) and removes its temporary folder;
 * kill() ends it with SIGKILL at once, as a crash would, and keeps the folder until stop().
 * `port` 0 takes a free one. The data folder is a fresh one in the temporary folder, or `dataDir`,
 * which stop() leaves in place (a restart starts a second server on the same port and folder).
 */
export async function startServer(flags = [], { readyTimeoutMs = 60000, port = 0, dataDir = null } = {}) {
  if (!existsSync(SERVER)) {
    throw new Error(`hoidini-server not found at ${SERVER} (build it, or set HOIDINI_SERVER)`);
  }
  const dir = mkdtempSync(join(tmpdir(), 'hoidini-web-'));
  const stderrPath = join(dir, 'server.stderr');
  const env = { ...process.env };
  delete env.HOIDINI_API_KEY; // a key in the caller's environment would turn authentication on
  const argv = ['--port', String(port), '--data-dir', dataDir ?? join(dir, 'data'), '--threads-per-job', '1'];
  const child = spawn(SERVER, [...argv, '--web-root', WEB_ROOT, ...flags], {
    stdio: ['ignore', 'pipe', openSync(stderrPath, 'a')],
    env,
  });
  const stderr = () => (existsSync(stderrPath) ? readFileSync(stderrPath, 'utf8') : '');
  const exited = new Promise((done) => {
    child.once('exit', (code, signal) => done({ code, signal }));
    child.once('error', (error) => done({ code: error.message, signal: null })); // could not start
  });
  const stop = async () => {
    if (child.exitCode === null && child.signalCode === null) {
      child.kill('SIGTERM');
      const timer = setTimeout(() => child.kill('SIGKILL'), 10000);
      await exited;
      clearTimeout(timer);
    }
    rmSync(dir, { recursive: true, force: true });
  };
  const kill = async () => {
    if (child.exitCode === null && child.signalCode === null) child.kill('SIGKILL');
    await exited;
  };
  try {
    const base = await listeningBase(child, exited, readyTimeoutMs);
    await waitReady(base, exited, readyTimeoutMs);
    return { base, stop, kill, stderr };
  } catch (error) {
    const log = stderr().slice(-4000);
    await stop();
    throw new Error(`${error.message}\nserver stderr:\n${log}`);
  }
}

/** A loopback port that was free a moment ago: bound with port 0, then closed. */
export function freePort() {
  return new Promise((done, fail) => {
    const probe = createServer();
    probe.once('error', fail);
    probe.listen(0, '127.0.0.1', () => {
      const { port } = probe.address();
      probe.close(() => done(port));
    });
  });
}

/**
 * Records the requests made through the global fetch() (which hoidini-client.js calls) while
 * passing each on, unchanged, to the real fetch: it answers nothing itself. Returns {requests,
 * restore()}; each request is {method, url, path, headers, body}, the headers as an object with
 * lower-case names. Requests to /readyz (the helpers' own polling) are left out.
 */
export function recordFetch() {
  const original = globalThis.fetch;
  const requests = [];
  globalThis.fetch = (input, init = {}) => {
    const url = new URL(String(input));
    if (url.pathname !== '/readyz') {
      const headers = Object.fromEntries(new Headers(init.headers ?? {}));
      requests.push({
        method: init.method ?? 'GET',
        url: url.href,
        path: url.pathname + url.search,
        headers,
        body: init.body,
      });
    }
    return original(input, init);
  };
  return {
    requests,
    restore: () => {
      globalThis.fetch = original;
    },
  };
}

/**
 * A textured box (8 x 6 x 10 cm, its base at z 0) as OBJ text whose six faces each map the whole
 * image, and its MTL, which names `image`: {obj, mtl}; the OBJ names the MTL `box.mtl`.
 */
export function texturedBoxObj(image) {
  const v = [];
  for (const z of [0, 0.1])
    for (const y of [-0.03, 0.03]) for (const x of [-0.04, 0.04]) v.push(`v ${x} ${y} ${z}`);
  const quads = [
    [1, 3, 4, 2],
    [5, 6, 8, 7],
    [1, 2, 6, 5],
    [3, 7, 8, 4],
    [1, 5, 7, 3],
    [2, 4, 8, 6],
  ];
  const faces = quads.map((q) => `f ${q.map((i, k) => `${i}/${k + 1}`).join(' ')}`);
  const obj = ['mtllib box.mtl', 'usemtl skin', ...v, 'vt 0 0', 'vt 1 0', 'vt 1 1', 'vt 0 1', ...faces].join(
    '\n',
  );
  return { obj, mtl: `newmtl skin\nKd 1 1 1\nmap_Kd ${image}\n` };
}

/** The base URL from the server's first stdout line, `listening on http://HOST:PORT`. */
function listeningBase(child, exited, timeoutMs) {
  const lines = createInterface({ input: child.stdout });
  const line = new Promise((done) => lines.once('line', done));
  return withTimeout(
    Promise.race([
      line.then((text) => {
        const match = text.match(/^listening on (http:\/\/(127\.0\.0\.1|localhost|\[::1\]):\d+)$/);
        if (!match) throw new Error(`hoidini-server printed ${JSON.stringify(text)} first`);
        return match[1];
      }),
      exited.then(({ code }) => {
        throw new Error(`hoidini-server exited (${code}) before listening`);
      }),
    ]),
    timeoutMs,
    'hoidini-server printed no "listening on" line',
  );
}

async function waitReady(base, exited, timeoutMs) {
  let gone = null;
  exited.then((status) => {
    gone = status;
  });
  const deadline = Date.now() + timeoutMs;
  while (Date.now() < deadline) {
    if (gone) throw new Error(`hoidini-server exited (${gone.code}) before it was ready`);
    const ok = await fetch(`${base}/readyz`).then(
      (r) => r.ok,
      () => false,
    );
    if (ok) return;
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`hoidini-server not ready within ${timeoutMs} ms`);
}

/** `promise`, or a rejection with `message` after `ms`. */
async function withTimeout(promise, ms, message) {
  let timer;
  const expiry = new Promise((_, reject) => {
    timer = setTimeout(() => reject(new Error(message)), ms);
  });
  try {
    return await Promise.race([promise, expiry]);
  } finally {
    clearTimeout(timer);
  }
}

/** Headless Chromium with software WebGL (SwiftShader), as tests/js/render_glb.mjs runs it. */
export async function launchBrowser() {
  if (!existsSync(PLAYWRIGHT)) throw new Error('tests/js/node_modules is missing: run scripts/install-deps');
  const { chromium } = await import(PLAYWRIGHT);
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: [
      '--no-sandbox',
      '--disable-gpu',
      '--use-angle=swiftshader',
      '--enable-unsafe-swiftshader',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
      '--no-first-run',
    ],
  });
}

/**
 * Pixel statistics of a WebGL canvas (drawn with preserveDrawingBuffer) after two more animation
 * frames: {distinctColours, lumaStdDev, redPixels, thumb}: redPixels counts the contact anchors'
 * red (#e03131), thumb is a 32 x 20 grid of mean lumas (0..255) for comparing two pictures.
 */
export function canvasStats(page, selector) {
  return page.evaluate(async (sel) => {
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    const source = document.querySelector(sel);
    const copy = document.createElement('canvas');
    [copy.width, copy.height] = [source.width, source.height];
    const ctx = copy.getContext('2d');
    ctx.drawImage(source, 0, 0);
    const { data, width, height } = ctx.getImageData(0, 0, copy.width, copy.height);
    const colours = new Set();
    const thumb = new Array(32 * 20).fill(0);
    const counts = new Array(32 * 20).fill(0);
    let sum = 0,
      sumSq = 0,
      red = 0;
    for (let y = 0; y < height; y += 1) {
      for (let x = 0; x < width; x += 1) {
        const i = 4 * (y * width + x);
        const luma = 0.299 * data[i] + 0.587 * data[i + 1] + 0.114 * data[i + 2];
        if (data[i] > 170 && data[i + 1] < 90 && data[i + 2] < 90) red += 1;
        sum += luma;
        sumSq += luma * luma;
        colours.add(((data[i] >> 3) << 10) | ((data[i + 1] >> 3) << 5) | (data[i + 2] >> 3));
        const cell = Math.floor((y * 20) / height) * 32 + Math.floor((x * 32) / width);
        thumb[cell] += luma;
        counts[cell] += 1;
      }
    }
    const n = width * height;
    return {
      distinctColours: colours.size,
      lumaStdDev: Math.sqrt(sumSq / n - (sum / n) ** 2),
      redPixels: red,
      thumb: thumb.map((t, i) => t / counts[i]),
    };
  }, selector);
}

/** The mean absolute difference of two thumbs (0..255). */
export function thumbDifference(a, b) {
  return a.thumb.reduce((total, v, i) => total + Math.abs(v - b.thumb[i]), 0) / a.thumb.length;
}

/** Polls `probe` (async) until it gives a truthy value (not 0, '', null or false); resolves with it. */
export async function eventually(
  probe,
  { timeoutMs = 30000, intervalMs = 100, what = 'the condition' } = {},
) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const value = await probe();
    if (value) return value;
    if (Date.now() > deadline) throw new Error(`${what} did not happen within ${timeoutMs} ms`);
    await new Promise((r) => setTimeout(r, intervalMs));
  }
}
