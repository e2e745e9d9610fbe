// hoidini-client.js: a client of the hoidini-server HTTP API (docs/http-api.md, api/openapi.yaml) as
// one ES module without dependencies, for browsers and Node 18+ (it needs fetch and ReadableStream).
//
// Contract:
// - `new HoidiniClient({baseUrl, apiKey})`; `baseUrl` '' means the page's own origin. The key, when
//   set, is sent as `Authorization: Bearer KEY` on every request; `client.apiKey` may be changed.
// - Every method returns a Promise. An answer that is not 2xx rejects with a HoidiniError, which
//   carries the HTTP status and the error envelope's code, status, message, reason, field
//   violations and retry delay. A request that gets no answer rejects with a HoidiniError of
//   httpStatus 0 and reason NETWORK_ERROR. An aborted request rejects with the AbortError of fetch.
// - Bodies are the API's proto3 JSON as they come: 64-bit integers are decimal strings.
// - watchJob reads `:streamEvents` with fetch (EventSource cannot send the key), reconnects with
//   Last-Event-ID after a dropped connection, and resolves with the final Job.

const RPC_TYPE = 'type.googleapis.com/google.rpc.';

/** Content-Type of each mesh format (docs/http-api.md, "Meshes"). */
export const MESH_CONTENT_TYPES = Object.freeze({
  obj: 'model/obj',
  ply: 'model/x-ply',
  stl: 'model/stl',
  off: 'model/off',
  gltf: 'model/gltf+json',
  glb: 'model/gltf-binary',
});

/** HTTP statuses after which watchJob tries again (0: no answer at all). */
const RETRIABLE_STATUSES = new Set([0, 429, 502, 503, 504]);
const DEFAULT_RETRY_MS = 3000;

/** A refused or failed request: the server's error envelope, or a network failure. */
export class HoidiniError extends Error {
  constructor({
    httpStatus,
    code = httpStatus,
    status = null,
    message,
    reason = null,
    fieldViolations = [],
    retryAfterSeconds = null,
    requestId = null,
  }) {
    super(message);
    this.name = 'HoidiniError';
    this.httpStatus = httpStatus; // the HTTP status, 0 when no answer came
    this.code = code; // the envelope's code (the HTTP status)
    this.status = status; // google.rpc name: INVALID_ARGUMENT, NOT_FOUND, ...
    this.reason = reason; // ErrorInfo reason: INVALID_MESH, JOB_NOT_FOUND, ...
    this.fieldViolations = fieldViolations; // [{field, description}]
    this.retryAfterSeconds = retryAfterSeconds;
    this.requestId = requestId; // X-Request-Id, to find the request in the server's log
  }

  /** Reads a non-2xx Response (an envelope or, from a proxy, anything else). */
  static async fromResponse(response) {
    const text = await response.text().catch(() => '');
    const envelope = parseJson(text)?.error;
    const details = Array.isArray(envelope?.details) ? envelope.details : [];
    const detail = (type) => details.find((d) => d['@type'] === RPC_TYPE + type);
    return new HoidiniError({
      httpStatus: response.status,
      code: envelope?.code ?? response.status,
      status: envelope?.status ?? null,
      message: envelope?.message || `HTTP ${response.status} ${response.statusText}`.trim(),
      reason: detail('ErrorInfo')?.reason ?? null,
      fieldViolations: details
        .filter((d) => d['@type'] === RPC_TYPE + 'BadRequest')
        .flatMap((d) => d.fieldViolations ?? []),
      retryAfterSeconds: retryAfter(response, detail('RetryInfo')),
      requestId: response.headers.get('X-Request-Id'),
    });
  }

  static network(cause) {
    const error = new HoidiniError({
      httpStatus: 0,
      status: 'UNAVAILABLE',
      reason: 'NETWORK_ERROR',
      message: `The server did not answer (${cause?.message ?? cause})`,
    });
    error.cause = cause;
    return error;
  }
}

export class HoidiniClient {
  constructor({ baseUrl = '', apiKey = '' } = {}) {
    this.baseUrl = baseUrl.replace(/\/+$/, '');
    this.apiKey = apiKey;
  }

  /** GET /v1/info: version, model, limits, retention, authRequired. */
  info() {
    return this.#json('GET', '/v1/info');
  }

  /** GET /v1/objects: the library, [{name, kind, description, dimensionsMetres, heldOut}]. */
  async listObjects() {
    return (await this.#json('GET', '/v1/objects')).objects;
  }

  /** GET /v1/objects/{name}.glb: the library object's mesh (metres, glTF's Y up) as a Blob. */
  downloadObject(name) {
    return this.#blob(`/v1/objects/${encodeURIComponent(name)}.glb`);
  }

  /** POST /v1/jobs: submits a generation request; resolves with the QUEUED Job. */
  submitJob(request) {
    return this.#json('POST', '/v1/jobs', { json: request });
  }

  /**
   * POST /v1/meshes with the file itself as the body, or, when `files` are given (a textured OBJ's
   * MTL and images), as a multipart form of the mesh and its files. The format is `format`, else the
   * file name's extension; `units` is auto, metres, centimetres or millimetres. Resolves with the
   * mesh's description (its `textures` count, `textureNotes`), whose `id` a request names as
   * {"object": {"meshId": id}}.
   */
  uploadMesh(file, { format = extensionOf(file.name), units = null, files = [] } = {}) {
    const query = new URLSearchParams();
    if (format) query.set('format', format); // none known: the server names the missing format
    if (units) query.set('units', units);
    const path = `/v1/meshes${query.toString() ? `?${query}` : ''}`;
    if (!files.length) {
      const type = MESH_CONTENT_TYPES[format] ?? 'application/octet-stream';
      return this.#json('POST', path, { body: file, headers: { 'Content-Type': type } });
    }
    const form = new FormData();
    form.append('mesh', file, file.name);
    for (const f of files) form.append('files', f, f.name);
    return this.#json('POST', path, { body: form }); // fetch sets the multipart type and boundary
  }

  /** GET /v1/jobs/{id}. */
  getJob(id) {
    return this.#json('GET', jobPath(id));
  }

  /** GET /v1/jobs, newest first: {jobs, nextPageToken} ('' on the last page). */
  listJobs({ state = null, pageSize = null, pageToken = null } = {}) {
    const query = new URLSearchParams();
    if (state) query.set('filter', `state=${state}`);
    if (pageSize) query.set('pageSize', String(pageSize));
    if (pageToken) query.set('pageToken', pageToken);
    const suffix = query.toString() ? `?${query}` : '';
    return this.#json('GET', `/v1/jobs${suffix}`);
  }

  /** POST /v1/jobs/{id}:cancel; resolves with the Job (CANCELLING or CANCELLED). */
  cancelJob(id) {
    return this.#json('POST', `${jobPath(id)}:cancel`, { json: {} });
  }

  /** DELETE /v1/jobs/{id} of a finished job. */
  async deleteJob(id) {
    await this.#json('DELETE', jobPath(id));
  }

  /** A SUCCEEDED job's sample k (0, 1, ... or '0_phase0') as a Blob: 'glb' or 'json'. */
  async downloadSample(id, k, format = 'glb') {
    if (format !== 'glb' && format !== 'json')
      throw new TypeError(`format must be glb or json, got ${format}`);
    return this.#blob(`${jobPath(id)}/samples/${encodeURIComponent(k)}.${format}`);
  }

  /**
   * Follows a job's Server-Sent Events until it ends. `onEvent({id, event, data})` gets every event:
   * `state` and `completed` carry a Job, `progress` the progress object, `error` a google.rpc.Status
   * (the server drains; the watch then reconnects). Options:
   * - `signal`: an AbortSignal that ends the watch (the Promise then rejects with its AbortError);
   * - `lastEventId`: start after this event; '0' replays the job's events kept on the server;
   * - `onRetry(error, delayMs)`: told before each reconnection (error is null when the stream ended).
   * Resolves with the final Job (the `completed` event), or null when the server answers 204 (the
   * job ended and `lastEventId` was its last event).
   */
  async watchJob(id, onEvent, { signal, lastEventId = null, onRetry = null } = {}) {
    const stream = { lastEventId, retryMs: DEFAULT_RETRY_MS };
    for (;;) {
      let failure = null;
      try {
        const outcome = await this.#readJobStream(id, stream, onEvent, signal);
        if (outcome.done) return outcome.job;
      } catch (error) {
        if (!(error instanceof HoidiniError) || !RETRIABLE_STATUSES.has(error.httpStatus)) throw error;
        failure = error;
      }
      const retryAfter = failure?.retryAfterSeconds ?? null;
      const delayMs = retryAfter === null ? stream.retryMs : retryAfter * 1000;
      onRetry?.(failure, delayMs);
      await sleep(delayMs, signal);
    }
  }

  /** One connection of watchJob: {done: true, job} at the end, {done: false} when it dropped. */
  async #readJobStream(id, stream, onEvent, signal) {
    const headers = { Accept: 'text/event-stream' };
    if (stream.lastEventId !== null) headers['Last-Event-ID'] = String(stream.lastEventId);
    const response = await this.#fetch('GET', `${jobPath(id)}:streamEvents`, { headers, signal });
    if (response.status === 204) return { done: true, job: null };
    const records = readEventStream(response.body);
    try {
      for (;;) {
        const next = await records.next().catch((error) => {
          throw signal?.aborted ? error : HoidiniError.network(error);
        });
        if (next.done) return { done: false };
        const record = next.value;
        if (record.retry !== undefined) stream.retryMs = record.retry;
        if (record.event === undefined) continue;
        if (record.id !== null) stream.lastEventId = record.id;
        const event = { id: record.id, event: record.event, data: parseJson(record.data) ?? record.data };
        onEvent(event);
        if (event.event === 'completed') return { done: true, job: event.data };
      }
    } finally {
      await records.return();
    }
  }

  async #json(method, path, options) {
    const text = await (await this.#fetch(method, path, options)).text();
    return text ? JSON.parse(text) : {};
  }

  async #blob(path) {
    return (await this.#fetch('GET', path)).blob();
  }

  /** fetch with the key; resolves with a 2xx Response, rejects with a HoidiniError otherwise. */
  async #fetch(method, path, { json, body, headers = {}, signal } = {}) {
    const all = { ...headers };
    if (this.apiKey) all.Authorization = `Bearer ${this.apiKey}`;
    if (json !== undefined) {
      all['Content-Type'] = 'application/json';
      body = JSON.stringify(json);
    }
    let response;
    try {
      response = await fetch(this.baseUrl + path, { method, headers: all, body, signal });
    } catch (error) {
      throw signal?.aborted ? error : HoidiniError.network(error);
    }
    if (!response.ok) throw await HoidiniError.fromResponse(response);
    return response;
  }
}

/**
 * Reads a text/event-stream body (a ReadableStream of bytes) as the HTML standard's parser does.
 * Yields one record per dispatched event, {id, event, data}: `id` the last id seen on the stream
 * (null before any), `event` its type ('message' when unnamed), `data` its data lines joined with
 * '\n'; {retry: ms} for a retry field; {comment} for a comment line (`: ping`).
 */
export async function* readEventStream(body) {
  const reader = body.pipeThrough(new TextDecoderStream()).getReader();
  const block = { id: null, event: '', data: [] };
  let buffer = '';
  try {
    for (;;) {
      const { value, done } = await reader.read();
      if (done) return;
      buffer += value;
      const lines = buffer.split(/\r\n|\r(?!$)|\n/); // a '\r' at the end may be half of a '\r\n'
      buffer = lines.pop(); // the unfinished line
      for (const line of lines) {
        const record = parseLine(line, block);
        if (record) yield record;
      }
    }
  } finally {
    reader.cancel().catch(() => {});
  }
}

/** Applies one line to the event being built; returns a record to yield, or null. */
function parseLine(line, block) {
  if (line === '') {
    if (block.data.length === 0) {
      block.event = '';
      return null;
    }
    const record = { id: block.id, event: block.event || 'message', data: block.data.join('\n') };
    block.event = '';
    block.data = [];
    return record;
  }
  if (line.startsWith(':')) return { comment: line.slice(1).trimStart() };
  const colon = line.indexOf(':');
  const field = colon < 0 ? line : line.slice(0, colon);
  const value = colon < 0 ? '' : line.slice(colon + 1).replace(/^ /, '');
  if (field === 'data') block.data.push(value);
  else if (field === 'event') block.event = value;
  else if (field === 'id' && !value.includes('\0')) block.id = value;
  else if (field === 'retry' && /^\d+$/.test(value)) return { retry: Number(value) };
  return null;
}

function jobPath(id) {
  return `/v1/jobs/${encodeURIComponent(id)}`;
}

function extensionOf(name = '') {
  const dot = name.lastIndexOf('.');
  return dot < 0 ? null : name.slice(dot + 1).toLowerCase();
}

function parseJson(text) {
  try {
    return JSON.parse(text);
  } catch {
    return null;
  }
}

/** Seconds from RetryInfo's retryDelay ("5s") or the Retry-After header; null without either. */
function retryAfter(response, retryInfo) {
  const delay = parseFloat(retryInfo?.retryDelay ?? response.headers.get('Retry-After'));
  return Number.isFinite(delay) ? delay : null;
}

function sleep(ms, signal) {
  return new Promise((resolve, reject) => {
    signal?.throwIfAborted();
    const timer = setTimeout(() => {
      signal?.removeEventListener('abort', abort);
      resolve();
    }, ms);
    function abort() {
      clearTimeout(timer);
      reject(signal.reason);
    }
    signal?.addEventListener('abort', abort, { once: true });
  });
}
