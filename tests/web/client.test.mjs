// client.test.mjs: client/web/hoidini-client.js in Node against the real hoidini-server and its
// embedded model (started by helpers.mjs: `--port 0 --data-dir <tmp> --threads-per-job 1`), one job
// at a time: a watch that survives `kill -9` and a restart of the server (reconnecting with
// Last-Event-ID, through refused connections) and ends at `completed`; a finished job's watch, the
// replay from Last-Event-ID 0 and the 204 past the end; 429 TOO_MANY_STREAMS (`--max-streams 1`)
// waited out; the error envelopes of a real 404, 400 and 401 (`--api-key`), which watchJob does not
// retry; an abort; mesh uploads typed by their format, or a form with their files; the other
// requests, and a port nobody listens on. recordFetch() notes the headers the client sends; every
// answer is the server's. Then the SSE parser's corners, on streams built here.
//   node --test tests/web/client.test.mjs   ($HOIDINI_SERVER: the binary; default build/bin/hoidini-server)
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { HoidiniClient, HoidiniError, readEventStream } from '../../client/web/hoidini-client.js';
import { REPO, eventually, freePort, recordFetch, startServer, texturedBoxObj } from './helpers.mjs';

const MUG = { prompt: 'pick up the mug', object: { library: 'mug' } };
/** Plain sampling of 40 frames: well under a second. */
const QUICK_JOB = { ...MUG, mode: 'inference_only', frames: 40, seed: '3' };
/** DNO with 4 + 4 steps: about 3 s, with progress events all along (the restart's job). */
const SHORT_DNO_JOB = {
  ...MUG,
  frames: 40,
  seed: '3',
  dno: { steps: [4, 4], graspRefine: 0, contactCandidates: 1 },
};
/** DNO with 200 + 200 steps: over a minute, so always cancelled. */
const LONG_JOB = {
  ...MUG,
  frames: 60,
  seed: '3',
  dno: { steps: [200, 200], graspRefine: 0, contactCandidates: 1 },
};
const TET_OBJ = 'v 0 0 0\nv 100 0 0\nv 0 100 0\nv 0 0 100\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n'; // 100 mm
const BROKEN_OBJ = 'this is not a mesh\nv one two three\n';
const STREAM_RETRY_MS = 3000; // the server's `retry: 3000`
const REQUEST_ID = /^[0-9a-f]{16}$/; // the server's own X-Request-Id

let server, client; // the shared server of the cases that need no flags

before(async () => {
  server = await startServer();
  client = new HoidiniClient({ baseUrl: `${server.base}/` }); // a trailing slash is dropped
});

after(async () => {
  await server?.stop();
});

/** The rejection of `promise` (it must reject). */
async function rejection(promise) {
  return promise.then(
    (value) => assert.fail(`resolved with ${JSON.stringify(value)}`),
    (error) => error,
  );
}

/** Waits for a job to end (without a watch, so that the case's own watches stay its own). */
async function waitDone(base, id) {
  const direct = new HoidiniClient({ baseUrl: base });
  return eventually(
    async () => {
      const job = await direct.getJob(id);
      return job.done && job;
    },
    { timeoutMs: 60000, what: `job ${id} ending` },
  );
}

/** Cancels a job (unless it already ended) and waits until it is over. */
async function cancelAndWait(base, id) {
  const direct = new HoidiniClient({ baseUrl: base });
  await direct.cancelJob(id).catch((error) => {
    if (error.reason !== 'JOB_ALREADY_TERMINAL') throw error;
  });
  return waitDone(base, id);
}

async function openStreams(base) {
  const text = await (await fetch(`${base}/metrics`)).text();
  return Number(text.match(/^hoidini_sse_streams (\d+)$/m)[1]);
}

const streamRequests = (spy) => spy.requests.filter((r) => r.path.endsWith(':streamEvents'));

test(
  'watchJob reconnects with Last-Event-ID after the server is killed and restarted, and ends at completed',
  { timeout: 90000 },
  async () => {
    const port = await freePort();
    const dataDir = mkdtempSync(join(tmpdir(), 'hoidini-web-restart-'));
    const servers = [await startServer([], { port, dataDir })];
    const spy = recordFetch();
    try {
      const watcher = new HoidiniClient({ baseUrl: servers[0].base, apiKey: '' });
      const job = await watcher.submitJob(SHORT_DNO_JOB);
      const events = []; // {id, event, data, connection}: connection counts the retries before it
      const retries = []; // [reason or null, delayMs]
      let killing = null;
      const watching = watcher.watchJob(
        job.id,
        (e) => {
          events.push({ ...e, connection: retries.length });
          if (e.event === 'progress' && !killing) killing = servers[0].kill(); // mid-run, as a crash
        },
        { onRetry: (error, delayMs) => retries.push([error?.reason ?? null, delayMs]) },
      );
      let gaveUp = null;
      watching.catch((error) => {
        gaveUp = error;
      });
      // The stream drops; the next try finds the port closed (nothing listens during the restart).
      await eventually(
        () => {
          if (gaveUp) throw gaveUp;
          return retries.length >= 2;
        },
        { timeoutMs: 30000, what: 'two retries' },
      );
      await killing;
      servers.push(await startServer([], { port, dataDir })); // same port, same data folder
      const final = await watching;

      assert.equal(final.id, job.id);
      assert.equal(final.state, 'SUCCEEDED');
      assert.equal(final.attempts, 2, 'the restored job ran again');
      assert.ok(retries.length >= 2);
      for (const retry of retries) assert.deepEqual(retry, ['NETWORK_ERROR', STREAM_RETRY_MS]);

      const before = events.filter((e) => e.connection === 0);
      const afterRestart = events.filter((e) => e.connection > 0);
      assert.ok(before.some((e) => e.event === 'progress'));
      assert.ok(afterRestart.length >= 1);
      assert.equal(events.at(-1).event, 'completed');
      assert.deepEqual(events.at(-1).data, final);
      assert.equal(events.filter((e) => e.event === 'completed').length, 1);
      const ids = events.map((e) => BigInt(e.id));
      for (let i = 1; i < ids.length; i += 1) assert.ok(ids[i] > ids[i - 1], `no event repeated: ${ids}`);
      // The restored job's ids lie above all it had (docs/http-api.md, Events).
      assert.ok(BigInt(afterRestart[0].id) > 1000000n * 1000000n, `restored id ${afterRestart[0].id}`);

      // The first connection asked for the snapshot; every reconnection after the last event seen.
      const streams = streamRequests(spy);
      assert.ok(streams.length >= 3, `${streams.length} stream requests`);
      assert.equal(streams[0].headers['last-event-id'], undefined);
      for (const reconnect of streams.slice(1))
        assert.equal(reconnect.headers['last-event-id'], before.at(-1).id);
      assert.deepEqual(
        streams.map((r) => r.path),
        streams.map(() => `/v1/jobs/${job.id}:streamEvents`),
      );

      const again = await new HoidiniClient({ baseUrl: servers[1].base }).getJob(job.id);
      assert.deepEqual([again.state, again.attempts], ['SUCCEEDED', 2]);
    } finally {
      spy.restore();
      for (const s of servers) await s.stop();
      rmSync(dataDir, { recursive: true, force: true });
    }
  },
);

test(
  "a finished job's watch ends at once; Last-Event-ID 0 replays it all; past its end, 204 gives null",
  { timeout: 30000 },
  async () => {
    const job = await client.submitJob(QUICK_JOB);
    const live = [];
    const final = await client.watchJob(job.id, (e) => live.push(e), { lastEventId: '0' });
    assert.equal(final.state, 'SUCCEEDED');
    assert.deepEqual(
      live.map((e) => e.id),
      live.map((e, i) => String(i + 1)),
      'from Last-Event-ID 0: every event, from id 1',
    );
    assert.deepEqual([live[0].event, live[0].data.state], ['state', 'QUEUED']);
    assert.ok(live.some((e) => e.event === 'state' && e.data.state === 'RUNNING'));
    assert.equal(live.at(-1).event, 'completed');
    const lastId = live.at(-1).id;

    const spy = recordFetch();
    try {
      const snapshot = [];
      assert.deepEqual(await client.watchJob(job.id, (e) => snapshot.push(e)), final);
      assert.deepEqual(
        snapshot.map((e) => [e.id, e.event]),
        [[lastId, 'completed']],
        'no Last-Event-ID: the snapshot of the finished job, under its last id',
      );

      const replay = [];
      assert.deepEqual(await client.watchJob(job.id, (e) => replay.push(e), { lastEventId: '0' }), final);
      assert.deepEqual(replay, live);

      const retries = [];
      const onRetry = (...args) => retries.push(args);
      const none = [];
      assert.equal(
        await client.watchJob(job.id, (e) => none.push(e), { lastEventId: lastId, onRetry }),
        null,
      );
      assert.equal(
        await client.watchJob(job.id, (e) => none.push(e), { lastEventId: '999999', onRetry }),
        null,
      );
      assert.deepEqual([none, retries], [[], []]);
      assert.deepEqual(
        streamRequests(spy).map((r) => r.headers['last-event-id']),
        [undefined, '0', lastId, '999999'],
      );
    } finally {
      spy.restore();
    }
  },
);

test(
  '429 TOO_MANY_STREAMS: a second watch waits the Retry-After and proceeds once the first ends',
  { timeout: 60000 },
  async () => {
    const limited = await startServer(['--max-streams', '1', '--http-threads', '8']);
    const watcher = new HoidiniClient({ baseUrl: limited.base });
    let job = null;
    try {
      job = await watcher.submitJob(LONG_JOB);
      const first = new AbortController();
      const firstEvents = [];
      const holding = watcher.watchJob(job.id, (e) => firstEvents.push(e), { signal: first.signal });
      await eventually(() => firstEvents.length > 0, { what: 'the first watch reading' });

      const retries = [];
      const secondEvents = [];
      let retriedAt = 0;
      let firstEventAt = 0;
      let cancelling = null;
      const second = watcher.watchJob(
        job.id,
        (e) => {
          if (!secondEvents.length) firstEventAt = Date.now();
          secondEvents.push(e);
          cancelling ??= watcher.cancelJob(job.id); // it reads: end the job, and so the watch
        },
        {
          onRetry: (error, delayMs) => {
            retries.push({ error, delayMs });
            retriedAt = Date.now();
            first.abort(); // frees the one stream
          },
        },
      );
      await assert.rejects(holding, { name: 'AbortError' });
      const final = await second;
      await cancelling;

      assert.equal(retries.length, 1);
      const { error, delayMs } = retries[0];
      assert.ok(error instanceof HoidiniError);
      assert.deepEqual(
        [error.httpStatus, error.status, error.reason, error.retryAfterSeconds],
        [429, 'RESOURCE_EXHAUSTED', 'TOO_MANY_STREAMS', 5],
      );
      assert.match(error.message, /At most 1 streams/);
      assert.equal(delayMs, 5000);
      assert.ok(firstEventAt - retriedAt >= 4900, `waited ${firstEventAt - retriedAt} ms`);
      assert.deepEqual([secondEvents[0].event, secondEvents[0].data.state], ['state', 'RUNNING']);
      assert.equal(secondEvents.at(-1).event, 'completed');
      assert.equal(final.state, 'CANCELLED');
    } finally {
      if (job) await cancelAndWait(limited.base, job.id);
      await limited.stop();
    }
  },
);

test(
  'error envelopes: a real 404, 400 and 401 reject with HoidiniError, which watchJob does not retry',
  { timeout: 30000 },
  async () => {
    const spy = recordFetch();
    const keyed = await startServer(['--api-key', 'client-test-key']);
    try {
      const retries = [];
      const onRetry = (...args) => retries.push(args);

      const missing = await rejection(client.watchJob('nosuchjob0000', () => {}, { onRetry }));
      assert.ok(missing instanceof HoidiniError);
      assert.match(missing.requestId, REQUEST_ID);
      assert.deepEqual(
        { ...missing, requestId: 'checked' },
        {
          name: 'HoidiniError',
          httpStatus: 404,
          code: 404,
          status: 'NOT_FOUND',
          reason: 'JOB_NOT_FOUND',
          fieldViolations: [],
          retryAfterSeconds: null,
          requestId: 'checked',
        },
      );
      assert.match(missing.message, /nosuchjob0000/);

      const invalid = await rejection(client.submitJob({ ...QUICK_JOB, frames: -1 }));
      assert.deepEqual(
        [invalid.httpStatus, invalid.code, invalid.status, invalid.reason],
        [400, 400, 'INVALID_ARGUMENT', 'INVALID_ARGUMENT'],
      );
      assert.deepEqual(invalid.fieldViolations, [
        { field: 'frames', description: 'must be in [1, 4000], got -1' },
      ]);

      const keyless = new HoidiniClient({ baseUrl: keyed.base });
      const refused = await rejection(keyless.watchJob('nosuchjob0000', () => {}, { onRetry }));
      assert.deepEqual(
        [refused.httpStatus, refused.status, refused.reason, refused.fieldViolations],
        [401, 'UNAUTHENTICATED', 'API_KEY_INVALID', []],
      );
      keyless.apiKey = 'wrong-key';
      assert.equal((await rejection(keyless.listJobs())).reason, 'API_KEY_INVALID');
      keyless.apiKey = 'client-test-key';
      assert.deepEqual(await keyless.listJobs(), { jobs: [], nextPageToken: '' });
      assert.equal(
        (await rejection(keyless.watchJob('nosuchjob0000', () => {}, { onRetry }))).httpStatus,
        404,
      );

      assert.deepEqual(retries, [], 'no retry after 404 or 401');
      const asked = spy.requests.filter((r) => r.path !== '/metrics');
      assert.deepEqual(
        asked.map((r) => [r.method, r.path, r.headers.authorization]),
        [
          ['GET', '/v1/jobs/nosuchjob0000:streamEvents', undefined],
          ['POST', '/v1/jobs', undefined],
          ['GET', '/v1/jobs/nosuchjob0000:streamEvents', undefined],
          ['GET', '/v1/jobs', 'Bearer wrong-key'],
          ['GET', '/v1/jobs', 'Bearer client-test-key'],
          ['GET', '/v1/jobs/nosuchjob0000:streamEvents', 'Bearer client-test-key'],
        ],
        'each refused watch asked once',
      );
    } finally {
      spy.restore();
      await keyed.stop();
    }
  },
);

test(
  'aborting the signal ends a watch that waits for events; the job runs on',
  { timeout: 60000 },
  async () => {
    const job = await client.submitJob(LONG_JOB);
    try {
      const controller = new AbortController();
      const events = [];
      const watching = client.watchJob(
        job.id,
        (e) => {
          events.push(e);
          if (events.length === 1) setTimeout(() => controller.abort(), 300);
        },
        { signal: controller.signal, lastEventId: '0' },
      );
      await assert.rejects(watching, { name: 'AbortError' });
      assert.ok(events.length >= 1 && !events.some((e) => e.event === 'completed'));
      await eventually(async () => (await openStreams(server.base)) === 0, {
        timeoutMs: 5000,
        what: 'the server closing the aborted stream',
      });
      assert.ok(!(await client.getJob(job.id)).done, 'a disconnect does not cancel');
    } finally {
      await cancelAndWait(server.base, job.id);
    }
  },
);

test(
  'uploadMesh sends the file typed by its format, or a form with its files; a broken mesh is 400 INVALID_MESH',
  { timeout: 30000 },
  async () => {
    const spy = recordFetch();
    try {
      const tet = await client.uploadMesh(new File([TET_OBJ], 'Tet.OBJ'), { units: 'millimetres' });
      assert.deepEqual(
        [tet.format, tet.units, tet.vertices, tet.faces, tet.scale],
        ['obj', 'millimetres', 4, 4, 0.001],
      );
      assert.match(tet.id, /^[0-9a-f]{16}-obj-millimetres$/);
      for (const size of tet.sizeMetres) assert.ok(Math.abs(size - 0.1) < 1e-6, `size ${tet.sizeMetres}`);

      const mugBytes = readFileSync(join(REPO, 'assets/objects/mug.ply'));
      const mug = await client.uploadMesh(new Blob([mugBytes]), { format: 'ply' }); // a Blob has no name
      assert.deepEqual([mug.format, mug.units, mug.sizeBytes], ['ply', 'metres', String(mugBytes.length)]);

      const broken = await rejection(client.uploadMesh(new File([BROKEN_OBJ], 'broken.obj')));
      assert.deepEqual(
        [broken.httpStatus, broken.status, broken.reason],
        [400, 'INVALID_ARGUMENT', 'INVALID_MESH'],
      );
      assert.equal(broken.fieldViolations.length, 1);
      assert.equal(broken.fieldViolations[0].field, 'body');
      assert.ok(broken.fieldViolations[0].description);

      const untyped = await rejection(client.uploadMesh(new File([TET_OBJ], 'tet'))); // no extension
      assert.deepEqual([untyped.httpStatus, untyped.reason], [415, 'UNSUPPORTED_MEDIA_TYPE']);
      assert.deepEqual(untyped.fieldViolations, [
        { field: 'format', description: 'must be one of obj, ply, stl, off, gltf, glb' },
      ]);

      // A textured OBJ with its MTL and image: one multipart form; without the image, a note.
      const box = texturedBoxObj('picture.png');
      const png = new File([readFileSync(join(REPO, 'docs/web-page.png'))], 'picture.png');
      const [obj, mtl] = [new File([box.obj], 'box.obj'), new File([box.mtl], 'box.mtl')];
      const textured = await client.uploadMesh(obj, { files: [mtl, png] });
      assert.deepEqual([textured.format, textured.textures, textured.textureNotes], ['obj', 1, []]);
      const plain = await client.uploadMesh(obj, { files: [mtl] });
      assert.deepEqual([plain.format, plain.textures, plain.textureNotes.length], ['obj', 0, 1]);
      assert.match(plain.textureNotes[0], /picture\.png/);
      assert.notEqual(plain.id, textured.id);

      assert.deepEqual(
        spy.requests.map((r) => [r.method, r.path, r.headers['content-type']]),
        [
          ['POST', '/v1/meshes?format=obj&units=millimetres', 'model/obj'],
          ['POST', '/v1/meshes?format=ply', 'model/x-ply'],
          ['POST', '/v1/meshes?format=obj', 'model/obj'],
          ['POST', '/v1/meshes', 'application/octet-stream'],
          ['POST', '/v1/meshes?format=obj', undefined], // fetch types the form with its boundary
          ['POST', '/v1/meshes?format=obj', undefined],
        ],
      );
      assert.ok(
        spy.requests.slice(0, 4).every((r) => r.body instanceof Blob),
        'the file itself is the body',
      );
      const form = spy.requests[4].body;
      assert.ok(form instanceof FormData);
      assert.deepEqual(
        [...form.entries()].map(([field, file]) => [field, file.name]),
        [
          ['mesh', 'box.obj'],
          ['files', 'box.mtl'],
          ['files', 'picture.png'],
        ],
      );
    } finally {
      spy.restore();
    }
  },
);

test(
  'requests: submitJob, getJob, listJobs with a filter and pages, cancelJob, deleteJob',
  { timeout: 60000 },
  async () => {
    const spy = recordFetch();
    let long = null;
    try {
      const a = await client.submitJob(QUICK_JOB);
      assert.deepEqual([a.state, a.done, a.request.frames, a.request.seed], ['QUEUED', false, 40, '3']);
      await waitDone(server.base, a.id);
      const b = await client.submitJob({ ...QUICK_JOB, seed: '4' });
      await waitDone(server.base, b.id);

      const got = await client.getJob(a.id);
      assert.deepEqual([got.id, got.state, got.result.samples.length], [a.id, 'SUCCEEDED', 1]);

      const page1 = await client.listJobs({ state: 'SUCCEEDED', pageSize: 1 });
      assert.deepEqual(
        page1.jobs.map((j) => j.id),
        [b.id],
        'newest first',
      );
      assert.equal(page1.nextPageToken, b.id);
      const page2 = await client.listJobs({
        state: 'SUCCEEDED',
        pageSize: 1,
        pageToken: page1.nextPageToken,
      });
      assert.deepEqual(
        page2.jobs.map((j) => j.id),
        [a.id],
      );

      long = await client.submitJob(LONG_JOB);
      await eventually(async () => (await client.getJob(long.id)).state === 'RUNNING', {
        what: 'the long job running',
      });
      const running = await client.listJobs({ state: 'RUNNING' });
      assert.deepEqual([running.jobs.map((j) => j.id), running.nextPageToken], [[long.id], '']);
      const cancelled = await client.cancelJob(long.id);
      assert.ok(['CANCELLING', 'CANCELLED'].includes(cancelled.state), cancelled.state);
      const ended = await client.watchJob(long.id, () => {});
      assert.deepEqual([ended.state, ended.error.status], ['CANCELLED', 'CANCELLED']);

      const terminal = await rejection(client.cancelJob(b.id));
      assert.deepEqual(
        [terminal.httpStatus, terminal.status, terminal.reason],
        [400, 'FAILED_PRECONDITION', 'JOB_ALREADY_TERMINAL'],
      );
      assert.equal(await client.deleteJob(a.id), undefined);
      assert.equal((await rejection(client.getJob(a.id))).reason, 'JOB_NOT_FOUND');

      const sent = spy.requests.filter((r) => r.method !== 'GET');
      assert.deepEqual(
        sent.map((r) => [r.method, r.path, r.headers['content-type'] ?? null]),
        [
          ['POST', '/v1/jobs', 'application/json'],
          ['POST', '/v1/jobs', 'application/json'],
          ['POST', '/v1/jobs', 'application/json'],
          ['POST', `/v1/jobs/${long.id}:cancel`, 'application/json'],
          ['POST', `/v1/jobs/${b.id}:cancel`, 'application/json'],
          ['DELETE', `/v1/jobs/${a.id}`, null],
        ],
      );
      assert.deepEqual(JSON.parse(sent[0].body), QUICK_JOB);
      assert.equal(sent[3].body, '{}');
      const lists = spy.requests.filter((r) => r.path.startsWith('/v1/jobs?'));
      assert.deepEqual(
        lists.map((r) => r.path),
        [
          '/v1/jobs?filter=state%3DSUCCEEDED&pageSize=1',
          `/v1/jobs?filter=state%3DSUCCEEDED&pageSize=1&pageToken=${b.id}`,
          '/v1/jobs?filter=state%3DRUNNING',
        ],
      );
      assert.ok(
        spy.requests.every((r) => r.headers.authorization === undefined),
        'no key, no header',
      );
    } finally {
      spy.restore();
      if (long) await cancelAndWait(server.base, long.id);
    }
  },
);

test(
  'no answer: a port nobody listens on is HoidiniError 0 NETWORK_ERROR; a watch retries until aborted',
  { timeout: 30000 },
  async () => {
    const nobody = new HoidiniClient({ baseUrl: `http://127.0.0.1:${await freePort()}` });
    const gone = await rejection(nobody.info());
    assert.ok(gone instanceof HoidiniError);
    assert.deepEqual([gone.httpStatus, gone.status, gone.reason], [0, 'UNAVAILABLE', 'NETWORK_ERROR']);
    assert.ok(gone.cause, 'the fetch failure is kept');

    const controller = new AbortController();
    const retries = [];
    const watching = nobody.watchJob('nosuchjob0000', () => {}, {
      signal: controller.signal,
      onRetry: (error, delayMs) => {
        retries.push([error.reason, delayMs]);
        controller.abort(); // while it waits to try again
      },
    });
    await assert.rejects(watching, { name: 'AbortError' });
    assert.deepEqual(retries, [['NETWORK_ERROR', STREAM_RETRY_MS]]);
  },
);

test('readEventStream: multi-line data, unnamed events, fields without a value, ids kept', async () => {
  const text = 'data: a\ndata:b\n\nevent: x\ndata\n\nid: 7\n: c\nevent: y\n\ndata: z\n\n';
  const body = new Blob([text]).stream();
  const records = [];
  for await (const record of readEventStream(body)) records.push(record);
  assert.deepEqual(records, [
    { id: null, event: 'message', data: 'a\nb' },
    { id: null, event: 'x', data: '' },
    { comment: 'c' },
    { id: '7', event: 'message', data: 'z' }, // an event without data is not dispatched; its type is dropped
  ]);
});

test('readEventStream: a CRLF split between two chunks is one line end', async () => {
  const chunks = ['data: a\r', '\ndata: b\r\n\r', '\n'].map((c) => new TextEncoder().encode(c));
  const body = new ReadableStream({
    pull(controller) {
      if (chunks.length) controller.enqueue(chunks.shift());
      else controller.close();
    },
  });
  const records = [];
  for await (const record of readEventStream(body)) records.push(record);
  assert.deepEqual(records, [{ id: null, event: 'message', data: 'a\nb' }]);
});
