// client.test.mjs: client/web/hoidini-client.js in Node against a scripted fake server on
// loopback: what the real server does not do on demand (drop a stream mid-way, answer 429 or a
// proxy's 502), the SSE parser's corners, and how requests and errors look on the wire. No model.
//   node --test tests/web/client.test.mjs
import assert from 'node:assert/strict';
import { createServer } from 'node:http';
import { after, before, test } from 'node:test';
import { HoidiniClient, HoidiniError, readEventStream } from '../../client/web/hoidini-client.js';

const JOB = { id: 'j1', state: 'RUNNING', done: false };
const DONE = { ...JOB, state: 'SUCCEEDED', done: true };

let server, base;
let answers = []; // one function (req, res, body) per expected request, in order
const seen = []; // {method, url, headers, body} of every request

before(async () => {
  server = createServer(async (req, res) => {
    const chunks = [];
    for await (const chunk of req) chunks.push(chunk);
    const body = Buffer.concat(chunks);
    seen.push({ method: req.method, url: req.url, headers: req.headers, body });
    const answer = answers.shift();
    if (answer) answer(req, res, body);
    else {
      res.writeHead(500);
      res.end('no answer scripted');
    }
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  base = `http://127.0.0.1:${server.address().port}`;
});

after(() => server.close());

function script(...list) {
  answers = list;
  seen.length = 0;
}

function sse(res) {
  res.writeHead(200, { 'Content-Type': 'text/event-stream' });
  return res;
}

function event(id, name, data) {
  return `id: ${id}\nevent: ${name}\ndata: ${JSON.stringify(data)}\n\n`;
}

function envelope(res, code, status, reason, extra = {}, headers = {}) {
  const details = [
    { '@type': 'type.googleapis.com/google.rpc.ErrorInfo', reason, domain: 'hoidini.local', metadata: {} },
    ...(extra.details ?? []),
  ];
  res.writeHead(code, { 'Content-Type': 'application/json', 'X-Request-Id': 'req-7', ...headers });
  res.end(
    JSON.stringify({ error: { code, status, message: extra.message ?? `${reason} happened`, details } }),
  );
}

test('watchJob reconnects with Last-Event-ID after a dropped connection, and ends at completed', async () => {
  script(
    (req, res) => {
      sse(res).write('retry: 20\r\n\r\n');
      res.write(event(1, 'state', JOB).replaceAll('\n', '\r\n'));
      res.write(': ping\n\n');
      for (const ch of event(2, 'progress', { fraction: 0.5, loss: 0.1 })) res.write(ch); // a byte at a time
      setTimeout(() => res.destroy(), 50); // the connection drops
    },
    (req, res) => sse(res).end(event(3, 'completed', DONE)),
  );
  const client = new HoidiniClient({ baseUrl: `${base}/`, apiKey: 'k' });
  const events = [];
  const retries = [];
  const job = await client.watchJob('j1', (e) => events.push(e), {
    onRetry: (error, ms) => retries.push([error?.reason, ms]),
  });
  assert.deepEqual(job, DONE);
  assert.deepEqual(
    events.map((e) => [e.id, e.event]),
    [
      ['1', 'state'],
      ['2', 'progress'],
      ['3', 'completed'],
    ],
  );
  assert.deepEqual(events[1].data, { fraction: 0.5, loss: 0.1 });
  assert.deepEqual(retries, [['NETWORK_ERROR', 20]]);
  assert.equal(seen[0].url, '/v1/jobs/j1:streamEvents');
  assert.equal(seen[0].headers['last-event-id'], undefined);
  assert.equal(seen[1].headers['last-event-id'], '2');
  assert.equal(seen[1].headers.authorization, 'Bearer k');
});

test('a stream that ends without completed is read again, and a 204 ends the watch with null', async () => {
  script(
    (req, res) => sse(res).end(`retry: 10\n\n${event(5, 'progress', { fraction: 1 })}`),
    (req, res) => {
      res.writeHead(204);
      res.end();
    },
  );
  const retries = [];
  const job = await new HoidiniClient({ baseUrl: base }).watchJob('j1', () => {}, {
    lastEventId: '0',
    onRetry: (error, ms) => retries.push([error, ms]),
  });
  assert.equal(job, null);
  assert.deepEqual(retries, [[null, 10]]);
  assert.equal(seen[0].headers['last-event-id'], '0');
  assert.equal(seen[1].headers['last-event-id'], '5');
});

test('429 TOO_MANY_STREAMS is tried again after its Retry-After', async () => {
  script(
    (req, res) =>
      envelope(
        res,
        429,
        'RESOURCE_EXHAUSTED',
        'TOO_MANY_STREAMS',
        {
          details: [{ '@type': 'type.googleapis.com/google.rpc.RetryInfo', retryDelay: '0.05s' }],
        },
        { 'Retry-After': '5' },
      ),
    (req, res) => sse(res).end(event(1, 'completed', DONE)),
  );
  const retries = [];
  const job = await new HoidiniClient({ baseUrl: base }).watchJob('j1', () => {}, {
    onRetry: (error, ms) => retries.push([error.reason, ms]),
  });
  assert.deepEqual(job, DONE);
  assert.deepEqual(retries, [['TOO_MANY_STREAMS', 50]], 'RetryInfo comes before the header');
});

test('an error envelope rejects with a HoidiniError, which watchJob does not retry', async () => {
  script((req, res) => envelope(res, 404, 'NOT_FOUND', 'JOB_NOT_FOUND', { message: "No job 'j1'" }));
  const error = await new HoidiniClient({ baseUrl: base })
    .watchJob('j1', () => {})
    .then(
      () => null,
      (e) => e,
    );
  assert.ok(error instanceof HoidiniError);
  assert.deepEqual(
    { ...error },
    {
      name: 'HoidiniError',
      httpStatus: 404,
      code: 404,
      status: 'NOT_FOUND',
      reason: 'JOB_NOT_FOUND',
      fieldViolations: [],
      retryAfterSeconds: null,
      requestId: 'req-7',
    },
  );
  assert.equal(error.message, "No job 'j1'");
  assert.equal(seen.length, 1);
});

test('aborting the signal ends a watch that waits for events', async () => {
  script((req, res) => sse(res).write(event(1, 'state', JOB)));
  const controller = new AbortController();
  const watching = new HoidiniClient({ baseUrl: base }).watchJob('j1', () => controller.abort(), {
    signal: controller.signal,
  });
  await assert.rejects(watching, { name: 'AbortError' });
});

test('uploadMesh sends the file itself, typed by its format; violations are read', async () => {
  const bytes = new Uint8Array([112, 108, 121, 10]);
  script(
    (req, res) => {
      res.writeHead(200, { 'Content-Type': 'application/json' });
      res.end('{"id":"m-ply"}');
    },
    (req, res) =>
      envelope(res, 400, 'INVALID_ARGUMENT', 'INVALID_MESH', {
        message: 'The mesh cannot be used',
        details: [
          {
            '@type': 'type.googleapis.com/google.rpc.BadRequest',
            fieldViolations: [{ field: 'body', description: 'cannot read' }],
          },
        ],
      }),
  );
  const client = new HoidiniClient({ baseUrl: base });
  assert.deepEqual(await client.uploadMesh(new File([bytes], 'Cup.PLY')), { id: 'm-ply' });
  assert.equal(seen[0].url, '/v1/meshes');
  assert.equal(seen[0].headers['content-type'], 'model/x-ply');
  assert.deepEqual([...seen[0].body], [...bytes]);
  const error = await client
    .uploadMesh(new File([bytes], 'cup.obj'), { units: 'millimetres' })
    .catch((e) => e);
  assert.equal(seen[1].url, '/v1/meshes?units=millimetres');
  assert.equal(seen[1].headers['content-type'], 'model/obj');
  assert.equal(error.reason, 'INVALID_MESH');
  assert.deepEqual(error.fieldViolations, [{ field: 'body', description: 'cannot read' }]);
});

test('requests: JSON bodies, the list query, the cancel body, a proxy error, no answer', async () => {
  const ok = (text) => (req, res) => {
    res.writeHead(200, { 'Content-Type': 'application/json' });
    res.end(text);
  };
  script(ok('{"id":"j1"}'), ok('{"jobs":[],"nextPageToken":""}'), ok('{"id":"j1"}'), ok('{}'), (req, res) => {
    res.writeHead(502, 'Bad Gateway', { 'Content-Type': 'text/html' });
    res.end('<h1>oops</h1>');
  });
  const client = new HoidiniClient({ baseUrl: base });
  await client.submitJob({ prompt: 'lift the mug', object: { library: 'mug' } });
  assert.deepEqual(await client.listJobs({ state: 'RUNNING', pageSize: 10, pageToken: 'abc' }), {
    jobs: [],
    nextPageToken: '',
  });
  await client.cancelJob('j1');
  await client.deleteJob('j1');
  const proxy = await client.getJob('j1').catch((e) => e);
  assert.deepEqual(
    seen.map((r) => `${r.method} ${r.url}`),
    [
      'POST /v1/jobs',
      'GET /v1/jobs?filter=state%3DRUNNING&pageSize=10&pageToken=abc',
      'POST /v1/jobs/j1:cancel',
      'DELETE /v1/jobs/j1',
      'GET /v1/jobs/j1',
    ],
  );
  assert.equal(seen[0].headers['content-type'], 'application/json');
  assert.equal(JSON.parse(seen[0].body).prompt, 'lift the mug');
  assert.equal(seen[2].headers['content-length'], '2');
  assert.equal(seen[0].headers.authorization, undefined, 'no key, no header');
  assert.deepEqual([proxy.httpStatus, proxy.reason, proxy.message], [502, null, 'HTTP 502 Bad Gateway']);
  const gone = await new HoidiniClient({ baseUrl: 'http://127.0.0.1:1' }).info().catch((e) => e);
  assert.deepEqual([gone.httpStatus, gone.reason], [0, 'NETWORK_ERROR']);
});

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
