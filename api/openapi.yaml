openapi: 3.1.0
# The HTTP API of hoidini-server (server/). The source of truth is the code: the routes in
# server/routes_*.cpp, the job JSON in server/job.cpp (Job::to_json_locked, progress_json_locked),
# the error envelope in server/http_reply.cpp, the result summary in server/worker.cpp, mesh
# descriptions in server/mesh_store.cpp, /v1/info in server/routes_system.cpp and the request body
# in api/generation_request.cpp (request_from_json). docs/http-api.md is the human reference.
# tests/openapi/lint.sh lints this file; tests/server validates real responses against the schemas.
info:
  title: hoidini-server
  version: 0.1.0
  summary: Text prompt + object mesh -> human-object interaction animation, as long-running jobs.
  description: |
    A job service in the style of Google's AIP-151 long-running operations: `POST /v1/jobs` returns
    at once with a queued Job; clients poll `GET /v1/jobs/{id}`, long-poll `:wait` or follow
    `:streamEvents` (Server-Sent Events) until `done` is true, then download the samples.
    Bodies are proto3 JSON: lowerCamelCase keys, RFC 3339 UTC times with milliseconds, 64-bit
    integers as decimal strings, `null` for unset. Every non-2xx JSON answer is the google.rpc
    error envelope (`Error`). See docs/http-api.md.
  license:
    name: See the project's LICENSE file
    identifier: LicenseRef-hoidini
servers:
  - url: http://127.0.0.1:8080
    description: the default bind address (--host 127.0.0.1 --port 8080)
security:
  # Only when the server was started with --api-key, --api-key-file or $HOIDINI_API_KEY; without
  # keys nothing is checked. Either header works; X-Api-Key wins when both are sent.
  - bearerAuth: []
  - apiKeyHeader: []
tags:
  - name: system
    description: health, readiness, metrics, server information, the object library
  - name: jobs
    description: generation jobs (long-running operations)
  - name: results
    description: the files of a SUCCEEDED job
  - name: meshes
    description: 'uploaded object meshes, referenced by jobs as {"object": {"meshId": ID}}'
  - name: web
    description: the web page (docs/web-client.md)

paths:
  /:
    get:
      tags: [web]
      operationId: getWebPage
      summary: The web page
      description: |
        The page of client/web (docs/web-client.md). Its other files are served at their paths under
        `/` and the pinned three.js modules under `/vendor/`, each with an ETag and `Cache-Control:
        no-cache`; a path with no file answers 404 NOT_FOUND. No authentication (the page asks for a key
        when the API needs one). 404 when the server has no web root.
      security: []
      responses:
        "200":
          description: index.html
          headers:
            ETag: {schema: {type: string}}
          content:
            text/html: {schema: {type: string}}
        "304": {description: Not modified (If-None-Match)}
        4XX: {$ref: "#/components/responses/HttpRefused"}
  /healthz:
    get:
      tags: [system]
      operationId: getHealth
      summary: Liveness
      description: Always 200 while the process serves HTTP (also while the model loads). No authentication.
      security: []
      responses:
        "200":
          description: The process is alive.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Health"}
              example: {status: SERVING}
        4XX: {$ref: "#/components/responses/HttpRefused"}
  /readyz:
    get:
      tags: [system]
      operationId: getReadiness
      summary: Readiness
      description: |
        200 once the model is loaded and the workers run; 503 while it loads (`STARTING`) and after
        SIGTERM (`DRAINING`). A full queue does not make the server unready. No authentication.
      security: []
      responses:
        "200":
          description: Ready to take jobs.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Health"}
              example: {status: SERVING}
        "503":
          description: Not ready (this body is a Health, not the error envelope).
          headers:
            Retry-After: {$ref: "#/components/headers/RetryAfter"}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Health"}
              example: {status: NOT_SERVING, reason: STARTING}
        4XX: {$ref: "#/components/responses/HttpRefused"}
  /metrics:
    get:
      tags: [system]
      operationId: getMetrics
      summary: Prometheus metrics
      description: |
        The text exposition format (`text/plain; version=0.0.4; charset=utf-8`). Needs a key when
        the server has keys, unless it was started with --metrics-public.
      security:
        - bearerAuth: []
        - apiKeyHeader: []
        - {}
      responses:
        "200":
          description: Every hoidini_ metric (docs/http-api.md#metrics).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            text/plain:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /v1/info:
    get:
      tags: [system]
      operationId: getInfo
      summary: Server information and limits
      responses:
        "200":
          description: The version, the model, the worker setup, the request limits and the retention policy.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Info"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /v1/objects:
    get:
      tags: [system]
      operationId: listObjects
      summary: The object library
      description: 'The library objects a request may name as {"object": {"library": NAME}}.'
      responses:
        "200":
          description: Every library object.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ObjectList"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "503": {$ref: "#/components/responses/Unavailable"}
  /v1/objects/{name}.glb:
    get:
      tags: [system]
      operationId: getObjectGlb
      summary: A library object's mesh as a GLB
      description: |
        The object's mesh for viewers: metres, in glTF's frame (Y up), at its rest pose, with an
        ETag of its bytes (If-None-Match with it answers 304) and `Cache-Control: public, max-age=86400`.
      parameters:
        - name: name
          in: path
          required: true
          description: A name of GET /v1/objects.
          schema: {type: string, pattern: "^[a-z0-9_]{1,64}$"}
        - $ref: "#/components/parameters/IfNoneMatch"
      responses:
        "200":
          description: The GLB.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control:
              description: public, max-age=86400
              schema: {type: string}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            model/gltf-binary:
              schema: {type: string, contentMediaType: model/gltf-binary}
        "304": {$ref: "#/components/responses/NotModified"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404":
          description: OBJECT_NOT_FOUND (no library object of that name), or NOT_FOUND for a name outside [a-z0-9_]{1,64}.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /v1/jobs:
    post:
      tags: [jobs]
      operationId: createJob
      summary: Submit a generation job
      description: |
        Validates the request (every bad field is reported at once) and queues it; returns the QUEUED
        Job once its record is on disk. An unset seed is drawn here, so a rerun after a restart
        gives the same bytes. With a `requestId` (body) or an `Idempotency-Key` header, a repeat of
        the same body returns the existing job (200, in whatever state it is now); another body
        under the same id is 409 REQUEST_ID_REUSED. The Content-Type is not checked; the body must
        carry a Content-Length (chunked bodies are refused with 411).
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
        - $ref: "#/components/parameters/RequestIdHeader"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/GenerationRequest"}
            example:
              prompt: lift the mug
              object: {library: mug}
              mode: inference_only
              frames: 40
              seed: "3"
      responses:
        "200":
          description: The job (new, or the existing one of this requestId).
          headers:
            Location:
              description: The job's path, /v1/jobs/{id}.
              schema: {type: string}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400":
          description: INVALID_JSON (the body is not a JSON object, or nests deeper than 32 levels) or INVALID_ARGUMENT (with a BadRequest detail naming every bad field).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "409":
          description: REQUEST_ID_REUSED (the requestId was used with another body).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "411": {$ref: "#/components/responses/LengthRequired"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "429":
          description: QUEUE_FULL, with a RetryInfo detail and Retry-After.
          headers:
            Retry-After: {$ref: "#/components/headers/RetryAfter"}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "503": {$ref: "#/components/responses/Unavailable"}
      callbacks:
        jobCompleted:
          "{$request.body#/notify/url}":
            post:
              summary: The completion webhook
              description: |
                Sent once, when the job reaches SUCCEEDED, FAILED or CANCELLED, to the request's
                notify.url (a host on the --webhook-allow list), by the server's one webhook thread:
                up to 3 tries 10 s each, 1 s then 4 s apart; a failure is logged and changes
                nothing. The body is the final Job (the data of the `completed` event). Verify
                X-Hoidini-Signature: `t=<unix seconds>,sha256=<hex HMAC-SHA256(secret, "<t>.<body>")>`,
                the secret being --webhook-secret.
              security: []
              parameters:
                - name: X-Hoidini-Signature
                  in: header
                  required: true
                  schema: {type: string, pattern: "^t=[0-9]+,sha256=[0-9a-f]{64}$"}
                - name: X-Hoidini-Job
                  in: header
                  required: true
                  description: The job's id.
                  schema: {$ref: "#/components/schemas/ResourceId"}
              requestBody:
                required: true
                content:
                  application/json:
                    schema: {$ref: "#/components/schemas/Job"}
              responses:
                "200":
                  description: Delivered (any 2xx status counts).
                4XX:
                  description: Not delivered; tried again (as is a 5xx status or no answer), up to 3 tries in all.
    get:
      tags: [jobs]
      operationId: listJobs
      summary: List jobs
      description: |
        Newest first (acceptance order). Jobs removed by retention are left out. The page token is
        the last id of the previous page; an empty nextPageToken means the last page.
      parameters:
        - name: pageSize
          in: query
          description: Jobs per page; 0 or absent means 50, values above 1000 are read as 1000. Decimal digits only (at most 6).
          schema: {type: integer, minimum: 0, maximum: 999999}
        - name: pageToken
          in: query
          description: The nextPageToken of the previous page (a job id this server holds).
          schema: {type: string}
        - name: filter
          in: query
          description: |
            `state=<STATE>`. Send the `=` inside the value percent-encoded (`filter=state%3DRUNNING`):
            cpp-httplib 0.11.4 cuts an unencoded one, and `?filter=state=RUNNING` is refused with 400.
          schema:
            type: string
            pattern: "^state=(QUEUED|RUNNING|CANCELLING|SUCCEEDED|FAILED|CANCELLED)$"
      responses:
        "200":
          description: A page of jobs.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/JobList"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /v1/jobs/{id}:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [jobs]
      operationId: getJob
      summary: Get a job
      responses:
        "200":
          description: The job.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/JobNotFound"}
    delete:
      tags: [jobs]
      operationId: deleteJob
      summary: Delete a finished job
      description: |
        Removes a terminal job's record and files (its requestId can then be used again). A job that
        is not terminal is refused (JOB_NOT_TERMINAL: cancel it first). A job removed by retention
        can still be deleted (its tombstone goes).
      responses:
        "200":
          description: Deleted.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Empty"}
              example: {}
        "400":
          description: JOB_NOT_TERMINAL.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404":
          description: JOB_NOT_FOUND.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
  /v1/jobs/{id}:cancel:
    parameters:
      - $ref: "#/components/parameters/JobId"
    post:
      tags: [jobs]
      operationId: cancelJob
      summary: Cancel a job
      description: |
        QUEUED -> CANCELLED at once; RUNNING -> CANCELLING (then CANCELLED within a step, or
        SUCCEEDED/FAILED if it finished first). On a CANCELLING or CANCELLED job it changes nothing
        and answers 200. SUCCEEDED and FAILED jobs are refused (JOB_ALREADY_TERMINAL). The body is
        ignored but the request needs a Content-Length (send `Content-Length: 0` or `{}`).
      responses:
        "200":
          description: The job after the cancel.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400":
          description: JOB_ALREADY_TERMINAL.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/JobNotFound"}
        "411": {$ref: "#/components/responses/LengthRequired"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
  /v1/jobs/{id}:wait:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [jobs]
      operationId: waitJob
      summary: Long-poll a job
      description: |
        Answers the job once it is terminal, when the timeout passes, or when the server starts to
        drain, whichever is first (200 in each case: look at `done`). Counts against --max-streams
        together with the event streams.
      parameters:
        - name: timeout
          in: query
          description: A duration, `30s`, `1.5s` or `30` (seconds); default 30s, at most 60s (longer values are cut to 60s).
          schema:
            type: string
            pattern: "^[0-9.eE+-]{1,12}s?$"
            default: 30s
      responses:
        "200":
          description: The job, done or not.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/JobNotFound"}
        "429": {$ref: "#/components/responses/TooManyStreams"}
  /v1/jobs/{id}:streamEvents:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [jobs]
      operationId: streamJobEvents
      summary: Follow a job as Server-Sent Events
      description: |
        A `text/event-stream` (WHATWG Server-Sent Events). The stream opens with `retry: 3000`, then:

        * without `Last-Event-ID` (or with one no longer in the job's ring of its last 1024 events):
          one `state` event holding the job's snapshot (a `Job`) under the newest event id, or a
          `completed` event when the job is already terminal (then the stream ends);
        * with a `Last-Event-ID` still in the ring: every event after it, replayed;

        then every new event as it happens:

        | event | data | when |
        |---|---|---|
        | `state` | Job | the job was accepted (id 1) or changed state (QUEUED -> RUNNING -> CANCELLING) |
        | `progress` | JobProgress | while RUNNING, at most about 5 per second, and on every phase change and the last step |
        | `log` | JobLog | as the job starts running, one per warning of its result, before its first `progress` |
        | `completed` | Job (done: true) | once, on entering SUCCEEDED, FAILED or CANCELLED; the stream then ends |
        | `error` | `{"code": 14, "status": "UNAVAILABLE", "message": "Server shutting down"}` | the server drains; the stream then ends (no `id:` line) |

        Every event but `error` has `id: <seq>`, the job's event number (from 1, increasing; the
        numbering starts again at a server restart). A `: ping` comment is written when nothing
        was sent for the heartbeat interval (--heartbeat, 15 s). A request for a terminal job whose
        `Last-Event-ID` is at least its last event's id gets 204 (EventSource then stops
        reconnecting). Disconnecting does not cancel the job.
      parameters:
        - name: Last-Event-ID
          in: header
          description: The id of the last event the client saw (decimal); other values are ignored.
          schema: {type: string, pattern: "^[0-9]{1,18}$"}
      responses:
        "200":
          description: The event stream.
          headers:
            Cache-Control:
              description: no-cache
              schema: {type: string}
            X-Accel-Buffering:
              description: "no"
              schema: {type: string}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            text/event-stream:
              schema:
                type: string
                description: "Events: `id: N`, `event: state|progress|log|completed|error`, `data: <one line of JSON>`, a blank line."
                contentSchema:
                  description: "An event's `data` line: a Job (state, completed), a JobProgress (progress) or a JobLog (log)."
                  oneOf: [{$ref: "#/components/schemas/Job"}, {$ref: "#/components/schemas/JobProgress"}, {$ref: "#/components/schemas/JobLog"}]
              example: |
                retry: 3000

                id: 2
                event: state
                data: {"attempts":1,"done":false,"state":"RUNNING",...}

                id: 3
                event: progress
                data: {"done":7,"elapsedSeconds":0.47,"etaSeconds":0.61,"fraction":0.4375,"loss":null,"name":"jobs/rq6f34o4crlho8506i0islepre","phase":"phase0","segment":0,"segments":2,"state":"RUNNING","step":7,"steps":8,"total":16}

                id: 7
                event: completed
                data: {"attempts":1,"done":true,"state":"SUCCEEDED",...}
        "204":
          description: The job is terminal and the client has seen its last event.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/JobNotFound"}
        "429": {$ref: "#/components/responses/TooManyStreams"}

  /v1/jobs/{id}/samples/{k}.json:
    parameters:
      - $ref: "#/components/parameters/JobId"
      - $ref: "#/components/parameters/SampleIndex"
    get:
      tags: [results]
      operationId: getSampleJson
      summary: A sample as animation JSON
      description: |
        Sample k of a SUCCEEDED job in the animation JSON of docs/animation-json.md, as a download
        (Content-Disposition `attachment; filename="<id>_sample_<k>.json"`), with an ETag of its
        bytes; If-None-Match with that ETag answers 304.
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
      responses:
        "200":
          description: The sample.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
            Content-Disposition: {$ref: "#/components/headers/ContentDisposition"}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Animation"}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/JobNotSucceeded"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/ResultNotFound"}
  /v1/jobs/{id}/samples/{k}.glb:
    parameters:
      - $ref: "#/components/parameters/JobId"
      - $ref: "#/components/parameters/SampleIndex"
    get:
      tags: [results]
      operationId: getSampleGlb
      summary: A sample as a glTF binary
      description: |
        Sample k of a SUCCEEDED job as a GLB (the skinned body, the object and their animation), as
        a download (`<id>_sample_<k>.glb`), with an ETag; If-None-Match with it answers 304.
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
      responses:
        "200":
          description: The GLB.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
            Content-Disposition: {$ref: "#/components/headers/ContentDisposition"}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            model/gltf-binary:
              schema: {type: string, contentMediaType: model/gltf-binary}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/JobNotSucceeded"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/ResultNotFound"}
  /v1/jobs/{id}/losses.csv:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [results]
      operationId: getLosses
      summary: The job's loss log
      description: The losses.csv of docs/file-formats.md (a header line only for plain sampling), as a download, with an ETag.
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
      responses:
        "200":
          description: The CSV.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
            Content-Disposition: {$ref: "#/components/headers/ContentDisposition"}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            text/csv:
              schema: {type: string}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/JobNotSucceeded"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/ResultNotFound"}

  /v1/jobs/{id}/run.json:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [results]
      operationId: getRunSummary
      summary: The job's run summary
      description: run.json of the result folder (docs/generate.md#outputs) - the provenance's fields, every output's metrics and the timings - with an ETag.
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
      responses:
        "200":
          description: The summary.
          headers:
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema:
                type: object
                required: [version, model, request, seed, metrics, timings]
                properties:
                  metrics:
                    type: array
                    items:
                      type: object
                      required: [output, metrics]
                      properties:
                        output: {type: string}
                        metrics: {type: object}
                  timings: {type: object}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/JobNotSucceeded"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/ResultNotFound"}

  /v1/meshes:
    post:
      tags: [meshes]
      operationId: uploadMesh
      summary: Upload an object mesh
      description: |
        Stores a mesh for later jobs ({"object": {"meshId": ID}}). The body is the file itself, or a
        multipart/form-data form with the file in the field `mesh` and the files it refers to (a
        textured OBJ's MTL and images) in fields `files`. The format is `?format=`, else
        the Content-Type (model/obj, model/stl, application/sla, model/x-ply, application/ply,
        model/ply, model/off, model/gltf-binary, model/gltf+json), else the multipart file name's
        extension. The mesh is loaded and checked as the command line does (readable, not empty,
        finite, of a plausible size: 1 cm .. 3 m after the units). The id is the FNV-1a hash of the
        bytes and of the companion files,
        the format and an explicit unit (`82ed83102fc44009-ply`, `82ed83102fc44009-ply-metres`), so
        the same upload gives the same id and description.
      parameters:
        - name: format
          in: query
          schema: {$ref: "#/components/schemas/MeshFormat"}
        - name: units
          in: query
          description: auto (default) guesses millimetres or centimetres for a mesh that is implausibly large in metres.
          schema: {$ref: "#/components/schemas/MeshUnits"}
      requestBody:
        required: true
        content:
          model/obj:
            schema: {type: string, contentMediaType: model/obj}
          model/stl:
            schema: {type: string, contentMediaType: model/stl}
          application/sla:
            schema: {type: string, contentMediaType: application/sla}
          model/x-ply:
            schema: {type: string, contentMediaType: model/x-ply}
          application/ply:
            schema: {type: string, contentMediaType: application/ply}
          model/ply:
            schema: {type: string, contentMediaType: model/ply}
          model/off:
            schema: {type: string, contentMediaType: model/off}
          model/gltf-binary:
            schema: {type: string, contentMediaType: model/gltf-binary}
          model/gltf+json:
            schema: {type: string, contentMediaType: model/gltf+json}
          application/octet-stream:
            schema:
              type: string
              contentMediaType: application/octet-stream
              description: Any other Content-Type needs ?format=.
          multipart/form-data:
            schema:
              type: object
              required: [mesh]
              properties:
                mesh:
                  type: string
                  contentMediaType: application/octet-stream
                  description: The mesh file; its name's extension gives the format when ?format= is absent.
                files:
                  type: array
                  maxItems: 16
                  description: |
                    The files the mesh refers to (an OBJ's MTL and its PNG/JPEG images), one form field
                    `files` each, matched by base name; nothing else is read. Names: 1-128 of
                    A-Z a-z 0-9 . _ - and space, not starting with a dot.
                  items: {type: string, contentMediaType: application/octet-stream}
      responses:
        "200":
          description: The stored mesh's description.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Mesh"}
        "400":
          description: INVALID_MESH (empty, unreadable or implausible; no `mesh` field in a form) or INVALID_ARGUMENT (bad ?units=).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "411": {$ref: "#/components/responses/LengthRequired"}
        "413":
          description: PAYLOAD_TOO_LARGE (the body is over --max-body-bytes) or MESH_TOO_LARGE (the mesh is over --max-mesh-bytes).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "415":
          description: UNSUPPORTED_MEDIA_TYPE (the format is unknown or not given).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
  /v1/meshes/{id}:
    get:
      tags: [meshes]
      operationId: getMesh
      summary: Describe an uploaded mesh
      parameters:
        - name: id
          in: path
          required: true
          description: The mesh id that POST /v1/meshes returned.
          schema: {$ref: "#/components/schemas/ResourceId"}
      responses:
        "200":
          description: The mesh's description.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Mesh"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404":
          description: MESH_NOT_FOUND (or NOT_FOUND for an id outside the id pattern).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}

components:
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: "Authorization: Bearer KEY, KEY one of --api-key, --api-key-file's lines or $HOIDINI_API_KEY."
    apiKeyHeader:
      type: apiKey
      in: header
      name: X-Api-Key
      description: The same keys in the X-Api-Key header (it wins over Authorization when both are sent).

  parameters:
    JobId:
      name: id
      in: path
      required: true
      description: The job's id (26 characters of [a-z0-9] for the jobs this server makes).
      schema: {$ref: "#/components/schemas/ResourceId"}
    SampleIndex:
      name: k
      in: path
      required: true
      description: The sample's index, 0 .. samples - 1 (one to four digits); with keepPhases also K_phase0 and K_phase1, its phase-0 and phase-1 outputs.
      schema: {type: string, pattern: "^[0-9]{1,4}(_phase[01])?$"}
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      description: The requestId when the body has none (the body's requestId wins). At most 128 printable ASCII characters.
      schema: {type: string, maxLength: 128}
    RequestIdHeader:
      name: X-Request-Id
      in: header
      description: A correlation id, echoed back and logged when it is 1..128 printable ASCII characters (else the server makes one).
      schema: {type: string, maxLength: 128}
    IfNoneMatch:
      name: If-None-Match
      in: header
      description: An ETag this route gave before; when it is still the file's, the answer is 304.
      schema: {type: string}

  headers:
    XRequestId:
      description: The request's correlation id (the client's X-Request-Id, or a fresh 16-hex-digit one). Not sent on errors made before routing (411, 413 and unmatched routes).
      schema: {type: string}
    RetryAfter:
      description: Seconds to wait before retrying.
      schema: {type: string, pattern: "^[0-9]+$"}
    ETag:
      description: A strong ETag of the file's bytes (a quoted FNV-1a hash).
      schema: {type: string}
    CacheControl:
      description: private, max-age=3600
      schema: {type: string}
    ContentDisposition:
      description: attachment; filename="<job id>_<file>"
      schema: {type: string}

  responses:
    HttpRefused:
      description: |
        cpp-httplib refused the request before any route ran (any path): BAD_REQUEST (400, a
        malformed request line or an unknown method; 414, a URI over 8 KiB).
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    BadRequest:
      description: INVALID_ARGUMENT, with a BadRequest detail naming the bad parameters.
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Unauthorized:
      description: API_KEY_INVALID (the server has keys and the request offered none of them).
      headers:
        WWW-Authenticate:
          description: Bearer
          schema: {type: string}
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
          example:
            error:
              code: 401
              message: "A valid API key is required (Authorization: Bearer KEY or X-Api-Key)"
              status: UNAUTHENTICATED
              details:
                - {"@type": type.googleapis.com/google.rpc.ErrorInfo, reason: API_KEY_INVALID, domain: hoidini.local, metadata: {}}
    JobNotFound:
      description: JOB_NOT_FOUND (no such job, or deleted) or JOB_EXPIRED (retention removed its results); NOT_FOUND for an id outside the id pattern.
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    ResultNotFound:
      description: JOB_NOT_FOUND, JOB_EXPIRED, or RESULT_NOT_FOUND (the job has no such sample or file).
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    JobNotSucceeded:
      description: JOB_NOT_SUCCEEDED (results exist only once the job has SUCCEEDED).
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    NotModified:
      description: The If-None-Match ETag is the file's.
      headers:
        ETag: {$ref: "#/components/headers/ETag"}
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
    LengthRequired:
      description: LENGTH_REQUIRED (a POST without Content-Length, or with Transfer-Encoding).
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    PayloadTooLarge:
      description: PAYLOAD_TOO_LARGE (Content-Length above --max-body-bytes, or not a plain decimal).
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    TooManyStreams:
      description: TOO_MANY_STREAMS (--max-streams event streams and waits are open), with RetryInfo and Retry-After.
      headers:
        Retry-After: {$ref: "#/components/headers/RetryAfter"}
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Unavailable:
      description: NOT_READY (the model is still loading), SHUTTING_DOWN (the server drains) or STORAGE_UNAVAILABLE (the job's record cannot be written), with RetryInfo and Retry-After.
      headers:
        Retry-After: {$ref: "#/components/headers/RetryAfter"}
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}

  schemas:
    # ---------- shared pieces ----------
    ResourceId:
      description: A job or mesh id (server/job_store.h valid_id).
      type: string
      pattern: "^[a-z0-9][a-z0-9-]{1,63}$"
    Int64String:
      description: A 64-bit integer as a decimal string (proto3 JSON).
      type: string
      pattern: "^[0-9]+$"
    Timestamp:
      description: RFC 3339 UTC with milliseconds.
      type: string
      format: date-time
      pattern: "^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}\\.[0-9]{3}Z$"
    JobState:
      type: string
      enum: [QUEUED, RUNNING, CANCELLING, SUCCEEDED, FAILED, CANCELLED]
      description: |
        QUEUED -> RUNNING -> SUCCEEDED | FAILED; QUEUED -> CANCELLED; RUNNING -> CANCELLING ->
        CANCELLED (or SUCCEEDED / FAILED when it finished first). SUCCEEDED, FAILED and CANCELLED
        are terminal and never change.
    Mode:
      type: string
      enum: [hoidini, inference_only, phase2_only, single_phase, nn_contacts, classifier_guidance]
    MeshFormat:
      type: string
      enum: [obj, ply, stl, "off", gltf, glb]
    MeshUnits:
      type: string
      enum: [auto, metres, centimetres, millimetres]
    Vec2:
      type: array
      items: {type: number}
      minItems: 2
      maxItems: 2
    Vec3:
      type: array
      items: {type: number}
      minItems: 3
      maxItems: 3
    Quaternion:
      description: (x, y, z, w), not all zero.
      type: array
      items: {type: number}
      minItems: 4
      maxItems: 4
    FieldViolation:
      type: object
      additionalProperties: false
      required: [field, description]
      properties:
        field:
          type: string
          description: The field's path in the request (`frames`, `dno.steps[1]`, `goals[0].frame`, `object.mesh.data`); a parameter's name for query parameters.
        description: {type: string}

    # ---------- the request ----------
    GenerationRequest:
      description: |
        The POST /v1/jobs body (api/generation_request.cpp request_from_json;
        docs/file-formats.md#generation-request-json). Unknown keys are violations; `null` reads as
        unset everywhere. The limits on frames, samples, DNO steps, the prompt and inline meshes are
        the server's (GET /v1/info `limits`); requests are also checked against the model and the
        library (a library name, a scene that fits the object).
      type: object
      additionalProperties: false
      required: [prompt, object]
      properties:
        prompt:
          type: string
          minLength: 1
          description: At most limits.maxPromptBytes (1000) bytes of UTF-8.
        object: {$ref: "#/components/schemas/ObjectChoice"}
        scene:
          description: The scene, each value optional (unset, the canonical scene). The scene file's keys in lowerCamelCase.
          anyOf:
            - {$ref: "#/components/schemas/Scene"}
            - {type: "null"}
        tableHeight:
          type: [number, "null"]
          minimum: 0.3
          maximum: 1.5
          description: Replaces the scene's table height (m).
        goals:
          type: [array, "null"]
          description: Object poses to reach (optimised in DNO phase 1; not applied by inference_only).
          items: {$ref: "#/components/schemas/Goal"}
        frames:
          type: [integer, "null"]
          minimum: 1
          default: 115
          description: Output frames at 20 fps, the start included; at most limits.maxFrames.
        samples:
          type: [integer, "null"]
          minimum: 1
          default: 1
          description: Samples generated as one batch; at most limits.maxSamples.
        seed:
          description: A non-negative 64-bit integer, as a decimal string (proto3) or a JSON number; unset, the server draws one at acceptance (the echo shows it).
          anyOf:
            - {type: string, pattern: "^[0-9]{1,20}$"}
            - {type: integer, minimum: 0, maximum: 18446744073709551615}
            - {type: "null"}
        mode:
          description: The generation mode (docs/dno.md); default hoidini.
          anyOf:
            - {$ref: "#/components/schemas/Mode"}
            - {type: "null"}
        guidance:
          type: [number, "null"]
          minimum: 0
          maximum: 20
          default: 3
          description: The classifier-free guidance scale.
        dno:
          anyOf:
            - {$ref: "#/components/schemas/DnoOptions"}
            - {type: "null"}
        keepPhases:
          type: [boolean, "null"]
          default: false
          description: Also keep each sample's phase-0 (and phase-1) output (not in inference_only).
        requestId:
          type: [string, "null"]
          maxLength: 128
          description: An idempotency key of at most 128 printable ASCII characters (the Idempotency-Key header is the alternative); not part of the request echo.
        notify:
          description: A completion webhook (docs/http-api.md#webhooks); refused (a violation of notify.url) unless the URL's host is on the server's --webhook-allow list. Not part of the request echo; the Job shows it.
          anyOf:
            - {$ref: "#/components/schemas/Notify"}
            - {type: "null"}
    Notify:
      type: object
      additionalProperties: false
      required: [url]
      properties:
        url:
          type: string
          maxLength: 2000
          pattern: "^https?://[A-Za-z0-9.-]{1,253}(:[0-9]{1,5})?(/[!-~]*)?$"
          description: http or https, host[:port] on the --webhook-allow list.
    ObjectChoice:
      description: Exactly one of a library object, a stored mesh and an inline mesh (a key present with null counts as present).
      oneOf:
        - type: object
          additionalProperties: false
          required: [library]
          properties:
            library: {type: string, description: "A name of GET /v1/objects."}
        - type: object
          additionalProperties: false
          required: [meshId]
          properties:
            meshId: {type: string, description: "An id that POST /v1/meshes returned."}
        - type: object
          additionalProperties: false
          required: [mesh]
          properties:
            mesh: {$ref: "#/components/schemas/InlineMesh"}
    InlineMesh:
      type: object
      additionalProperties: false
      required: [format, data]
      properties:
        format: {$ref: "#/components/schemas/MeshFormat"}
        data:
          type: string
          contentEncoding: base64
          description: The file's bytes in base64; at most limits.maxMeshBytes decoded.
        units:
          anyOf:
            - {$ref: "#/components/schemas/MeshUnits"}
            - {type: "null"}
    Scene:
      type: object
      additionalProperties: false
      properties:
        table:
          type: [object, "null"]
          additionalProperties: false
          properties:
            center: {anyOf: [{$ref: "#/components/schemas/Vec2"}, {type: "null"}]}
            size:
              description: Each side in [0.1, 5] m.
              anyOf: [{$ref: "#/components/schemas/Vec2"}, {type: "null"}]
            height: {type: [number, "null"], description: "m, in [0.3, 1.5]."}
            yawDeg: {type: [number, "null"]}
        object:
          type: [object, "null"]
          description: Exactly one of translation (with quaternion) and onTable (with yawDeg).
          additionalProperties: false
          properties:
            translation: {anyOf: [{$ref: "#/components/schemas/Vec3"}, {type: "null"}]}
            quaternion: {anyOf: [{$ref: "#/components/schemas/Quaternion"}, {type: "null"}]}
            onTable: {anyOf: [{$ref: "#/components/schemas/Vec2"}, {type: "null"}]}
            yawDeg: {type: [number, "null"]}
        start:
          type: [object, "null"]
          additionalProperties: false
          properties:
            position:
              description: The pelvis above (x, y); not under the table.
              anyOf: [{$ref: "#/components/schemas/Vec2"}, {type: "null"}]
            yawDeg: {type: [number, "null"], description: "0 faces +y."}
    Goal:
      type: object
      additionalProperties: false
      required: [frame, translation]
      properties:
        frame: {type: integer, minimum: 0, description: "An output frame, below frames."}
        translation: {$ref: "#/components/schemas/Vec3"}
        quaternion: {anyOf: [{$ref: "#/components/schemas/Quaternion"}, {type: "null"}]}
    DnoOptions:
      description: DNO options; unset ones are the model profile's (docs/dno.md).
      type: object
      additionalProperties: false
      properties:
        steps:
          description: DNO steps of phase 1 and phase 2, each in [1, limits.maxDnoSteps].
          type: [array, "null"]
          items: {type: integer, minimum: 1}
          minItems: 2
          maxItems: 2
        lr:
          description: Peak learning rates of phase 1 and phase 2, each in (0, 10].
          type: [array, "null"]
          items: {type: number, exclusiveMinimum: 0, maximum: 10}
          minItems: 2
          maxItems: 2
        cgScale: {type: [number, "null"], minimum: 0, maximum: 100, default: 2}
        contactRefit: {type: [integer, "null"], minimum: 0, description: "Phase 2's contact refit interval in steps, 0 for none."}
        graspRefine: {type: [integer, "null"], minimum: 0, description: "Phase 3's steps, 0 for none."}
        contactCandidates: {type: [integer, "null"], minimum: 1, maximum: 64}
        objectRest: {type: [boolean, "null"]}

    # ---------- jobs ----------
    RequestEcho:
      description: The accepted request as the job runs it (api::GenerationRequest::to_json), the seed resolved, an uploaded or inline mesh described instead of its bytes.
      type: object
      additionalProperties: false
      required: [prompt, object, scene, tableHeight, goals, frames, samples, seed, mode, guidance, dno, keepPhases]
      properties:
        prompt: {type: string}
        object:
          oneOf:
            - type: object
              additionalProperties: false
              required: [library]
              properties:
                library: {type: string}
            - type: object
              additionalProperties: false
              required: [mesh]
              properties:
                mesh:
                  type: object
                  additionalProperties: false
                  required: [name, format, units, scale, fnv1a64]
                  properties:
                    name: {type: string, description: "The mesh id (an upload) or mesh-<hash>.<format> (inline)."}
                    format: {$ref: "#/components/schemas/MeshFormat"}
                    units: {$ref: "#/components/schemas/MeshUnits"}
                    scale: {type: number}
                    fnv1a64: {type: string, pattern: "^[0-9a-f]{16}$"}
                    unitsNote: {type: string, description: "Present when the units were guessed."}
        scene:
          type: [object, "null"]
          description: The scene values that were set (lowerCamelCase), null when none.
        tableHeight: {type: [number, "null"]}
        goals:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [frame, translation, quaternion]
            properties:
              frame: {type: integer}
              translation: {$ref: "#/components/schemas/Vec3"}
              quaternion: {anyOf: [{$ref: "#/components/schemas/Quaternion"}, {type: "null"}]}
        frames: {type: integer}
        samples: {type: integer}
        seed: {$ref: "#/components/schemas/Int64String"}
        mode: {$ref: "#/components/schemas/Mode"}
        guidance: {type: number}
        dno:
          type: object
          additionalProperties: false
          required: [steps, lr, cgScale, contactRefit, graspRefine, contactCandidates, objectRest]
          properties:
            steps: {type: [array, "null"], items: {type: integer}, minItems: 2, maxItems: 2}
            lr: {type: [array, "null"], items: {type: number}, minItems: 2, maxItems: 2}
            cgScale: {type: number}
            contactRefit: {type: [integer, "null"]}
            graspRefine: {type: [integer, "null"]}
            contactCandidates: {type: [integer, "null"]}
            objectRest: {type: [boolean, "null"]}
        keepPhases: {type: boolean}
    JobError:
      description: The google.rpc.Status of a FAILED or CANCELLED job (rpc codes, not HTTP ones).
      type: object
      additionalProperties: false
      required: [code, status, message, fieldViolations]
      properties:
        code:
          type: integer
          enum: [1, 3, 4, 8, 13, 14]
          description: 1 CANCELLED (by the client), 3 INVALID_ARGUMENT (found at run time), 4 DEADLINE_EXCEEDED (--job-timeout), 13 INTERNAL.
        status:
          type: string
          enum: [CANCELLED, INVALID_ARGUMENT, DEADLINE_EXCEEDED, RESOURCE_EXHAUSTED, INTERNAL, UNAVAILABLE]
        message: {type: string}
        fieldViolations:
          type: array
          items: {$ref: "#/components/schemas/FieldViolation"}
    Job:
      description: |
        A job (AIP-151 Operation-like: `done` plus `error` or `result`). Every key is always
        present; unset values are null.
      type: object
      additionalProperties: false
      required: [name, id, state, done, createTime, startTime, updateTime, endTime, expireTime, requestId,
                 notify, attempts, request, queuePosition, startEstimateSeconds, progress, error, result]
      properties:
        name: {type: string, pattern: "^jobs/[a-z0-9][a-z0-9-]{1,63}$"}
        id: {$ref: "#/components/schemas/ResourceId"}
        state: {$ref: "#/components/schemas/JobState"}
        done: {type: boolean, description: "True in SUCCEEDED, FAILED and CANCELLED."}
        createTime: {$ref: "#/components/schemas/Timestamp"}
        startTime:
          description: When the current (last) attempt started; null until it runs, and again while a restarted job waits to rerun.
          anyOf: [{$ref: "#/components/schemas/Timestamp"}, {type: "null"}]
        updateTime: {$ref: "#/components/schemas/Timestamp"}
        endTime:
          description: When it reached its terminal state.
          anyOf: [{$ref: "#/components/schemas/Timestamp"}, {type: "null"}]
        expireTime:
          description: endTime + the retention TTL; the results may go earlier when the job or byte caps are reached.
          anyOf: [{$ref: "#/components/schemas/Timestamp"}, {type: "null"}]
        requestId: {type: [string, "null"]}
        notify:
          description: The completion webhook the request asked for, null when none.
          anyOf:
            - {$ref: "#/components/schemas/Notify"}
            - {type: "null"}
        attempts: {type: integer, minimum: 0, description: "Runs started (a restart runs an interrupted job again)."}
        request: {$ref: "#/components/schemas/RequestEcho"}
        queuePosition:
          type: [integer, "null"]
          description: While QUEUED, 0 for the next job to start; null otherwise. (The `state` event written at acceptance, id 1, shows -1.)
        startEstimateSeconds:
          type: [number, "null"]
          minimum: 0
          description: |
            While QUEUED, the seconds until it should start, as estimated at the last change of the
            queue (a job accepted, started, finished or cancelled): the running jobs end when their own
            progress says (a job not yet stepping, the mean recent job less its time so far) and each job
            ahead takes the first free worker for the mean recent job. Null otherwise.
        progress:
          description: While RUNNING or CANCELLING; null otherwise.
          anyOf: [{$ref: "#/components/schemas/JobProgress"}, {type: "null"}]
        error:
          description: Set when FAILED or CANCELLED.
          anyOf: [{$ref: "#/components/schemas/JobError"}, {type: "null"}]
        result:
          description: Set when SUCCEEDED (null again once retention removed the files).
          anyOf: [{$ref: "#/components/schemas/JobResult"}, {type: "null"}]
    JobProgress:
      description: |
        Where a job is: the `progress` of a RUNNING or CANCELLING Job and the data of `progress`
        events. Before the first step only `name` and `state` are there; from then on every step
        field is.
      type: object
      additionalProperties: false
      required: [name, state]
      dependentRequired:
        phase: [segment, segments, step, steps, done, total, fraction, elapsedSeconds, etaSeconds, loss]
      properties:
        name: {type: string, pattern: "^jobs/[a-z0-9][a-z0-9-]{1,63}$"}
        state: {$ref: "#/components/schemas/JobState"}
        queuePosition: {type: integer, description: "Only in state QUEUED."}
        startEstimateSeconds: {type: number, minimum: 0, description: "Only in state QUEUED: as the Job's."}
        phase:
          type: string
          enum: [phase0, phase1, phase2, single, guidance, phase3]
          description: phase0 plain sampling, phase1 object DNO, phase2 human DNO, single single-phase DNO, guidance classifier guidance, phase3 grasp refinement.
        segment: {type: integer, minimum: 0}
        segments: {type: integer, minimum: 0}
        step: {type: integer, minimum: 0, description: "The step within the phase's segment."}
        steps: {type: integer, minimum: 0}
        done: {type: integer, minimum: 0, description: "Steps done over every phase."}
        total: {type: integer, minimum: 0}
        fraction: {type: number, minimum: 0, maximum: 1, description: "The share of the job's work done: its steps weighted by their cost (a plain-sampling step 1/16 of a DNO step, a phase-3 step 1/8); done / total for a job of one kind of step."}
        elapsedSeconds: {type: number, minimum: 0, description: "Since this attempt started."}
        etaSeconds:
          type: [number, "null"]
          description: The time since the attempt's first step per work done since then, times the work left; null before the second step.
        loss:
          type: [number, "null"]
          description: The mean over samples of the step's task loss; null in plain sampling.
    JobLog:
      description: |
        The data of a `log` event: one of the job's warnings (JobResult.warnings: how the prompt was
        read, unknown words, the goals the prompt gave, options the mode ignores), sent as it starts.
      type: object
      additionalProperties: false
      required: [name, seq, severity, message]
      properties:
        name: {type: string, pattern: "^jobs/[a-z0-9][a-z0-9-]{1,63}$"}
        seq: {type: integer, minimum: 1, description: "The event's id."}
        severity: {type: string, enum: [INFO, WARNING]}
        message: {type: string}
    JobResult:
      description: The result summary of a SUCCEEDED job (server/worker.cpp result_summary); the files hold the rest.
      type: object
      additionalProperties: false
      required: [samples, lossesUri, warnings, promptReading, seed, timings, sizeBytes]
      properties:
        samples:
          type: array
          description: Per output, sample_<k> and, with keepPhases, sample_<k>_phase0 / _phase1.
          items:
            type: object
            additionalProperties: false
            required: [name, sample, jsonUri, glbUri, glbSizeBytes, frames, metrics]
            properties:
              name: {type: string, pattern: "^sample_[0-9]+(_phase[01])?$"}
              sample: {type: integer, minimum: 0}
              jsonUri: {type: string, description: "/v1/jobs/{id}/samples/{k}.json"}
              glbUri: {type: string, description: "/v1/jobs/{id}/samples/{k}.glb"}
              glbSizeBytes: {$ref: "#/components/schemas/Int64String"}
              frames: {type: integer, minimum: 1}
              metrics:
                type: [object, "null"]
                description: The quality metrics of docs/animation-json.md (`penetration_mm`, `floating_mm`, `interaction`, `plausibility`, `recognition`, ...).
        lossesUri: {type: string}
        warnings: {type: array, items: {type: string}}
        promptReading:
          anyOf:
            - type: object
              additionalProperties: false
              required: [text, replaced, dropped, unknown, understood]
              properties:
                text: {type: string, description: "What the text encoder got."}
                replaced:
                  type: array
                  description: "[piece, replacement] pairs."
                  items: {type: array, items: {type: string}, minItems: 2, maxItems: 2}
                dropped: {type: array, items: {type: string}}
                unknown: {type: array, items: {type: string}}
                understood:
                  type: object
                  additionalProperties: false
                  required: [action, actions, object, hand, end, relocate, direction, distance_m, degree]
                  properties:
                    action: {type: string, description: "The first action word's action."}
                    actions: {type: array, items: {type: string}, description: "Every action asked for, in order."}
                    object: {type: string}
                    hand: {type: string}
                    end: {type: string}
                    relocate: {type: boolean, description: "The prompt asks to move the object to another spot."}
                    direction: {type: string, description: "left, right, away, toward (the person's frame), or empty."}
                    distance_m:
                      type: [number, "null"]
                      description: "The distance the prompt names, in metres: a move's, or how high a lift goes."
                    degree: {type: string, enum: ["", little, high], description: "How much: a little, a bit, slightly; high, overhead."}
            - {type: "null"}
        seed:
          description: The seed used, as a decimal string (proto3 int64), like request.seed.
          anyOf:
            - {type: string, pattern: "^[0-9]{1,20}$"}
            - {type: "null"}
        timings:
          type: object
          description: Seconds (prepare_s, condition_s, sampling_s, phases {<phase>_s}, export_s, total_s).
          properties:
            phases:
              type: object
              additionalProperties: {type: number}
          additionalProperties: {type: number}
        sizeBytes: {$ref: "#/components/schemas/Int64String"}
    JobList:
      type: object
      additionalProperties: false
      required: [jobs, nextPageToken]
      properties:
        jobs:
          type: array
          items: {$ref: "#/components/schemas/Job"}
        nextPageToken: {type: string, description: '"" on the last page.'}
    Empty:
      type: object
      maxProperties: 0

    # ---------- errors ----------
    Error:
      description: |
        The envelope of every non-2xx JSON answer (google.rpc.Status over HTTP, AIP-193). `code` is
        the HTTP status; details[0] is always an ErrorInfo whose `reason` says what happened.
      type: object
      additionalProperties: false
      required: [error]
      properties:
        error:
          type: object
          additionalProperties: false
          required: [code, message, status, details]
          properties:
            code: {type: integer, minimum: 400, maximum: 599}
            message: {type: string}
            status:
              type: string
              enum: [INVALID_ARGUMENT, FAILED_PRECONDITION, UNAUTHENTICATED, PERMISSION_DENIED, NOT_FOUND,
                     UNIMPLEMENTED, ALREADY_EXISTS, RESOURCE_EXHAUSTED, CANCELLED, UNAVAILABLE, DEADLINE_EXCEEDED,
                     INTERNAL]
            details:
              type: array
              minItems: 1
              prefixItems:
                - {$ref: "#/components/schemas/ErrorInfo"}
              items:
                anyOf:
                  - {$ref: "#/components/schemas/BadRequest"}
                  - {$ref: "#/components/schemas/RetryInfo"}
    ErrorReason:
      type: string
      enum:
        - INVALID_ARGUMENT
        - INVALID_JSON
        - INVALID_MESH
        - JOB_ALREADY_TERMINAL
        - JOB_NOT_SUCCEEDED
        - JOB_NOT_TERMINAL
        - BAD_REQUEST
        - API_KEY_INVALID
        - JOB_NOT_FOUND
        - JOB_EXPIRED
        - MESH_NOT_FOUND
        - OBJECT_NOT_FOUND
        - RESULT_NOT_FOUND
        - NOT_FOUND
        - METHOD_NOT_ALLOWED
        - REQUEST_ID_REUSED
        - LENGTH_REQUIRED
        - PAYLOAD_TOO_LARGE
        - MESH_TOO_LARGE
        - UNSUPPORTED_MEDIA_TYPE
        - QUEUE_FULL
        - TOO_MANY_STREAMS
        - INTERNAL
        - NOT_READY
        - SHUTTING_DOWN
        - STORAGE_UNAVAILABLE
    ErrorInfo:
      type: object
      additionalProperties: false
      required: ["@type", reason, domain, metadata]
      properties:
        "@type": {const: type.googleapis.com/google.rpc.ErrorInfo}
        reason: {$ref: "#/components/schemas/ErrorReason"}
        domain: {const: hoidini.local}
        metadata:
          type: object
          additionalProperties: {type: string}
    BadRequest:
      type: object
      additionalProperties: false
      required: ["@type", fieldViolations]
      properties:
        "@type": {const: type.googleapis.com/google.rpc.BadRequest}
        fieldViolations:
          type: array
          minItems: 1
          items: {$ref: "#/components/schemas/FieldViolation"}
    RetryInfo:
      type: object
      additionalProperties: false
      required: ["@type", retryDelay]
      properties:
        "@type": {const: type.googleapis.com/google.rpc.RetryInfo}
        retryDelay: {type: string, pattern: "^[0-9]+s$"}

    # ---------- meshes, system ----------
    Mesh:
      description: An uploaded mesh's description (server/mesh_store.cpp mesh_description); coordinates in metres, Z up.
      type: object
      additionalProperties: false
      required: [id, name, format, sizeBytes, vertices, faces, boundsMin, boundsMax, sizeMetres, units, scale, unitsNote,
                 yUpConverted]
      properties:
        id: {$ref: "#/components/schemas/ResourceId"}
        name: {type: string, pattern: "^meshes/[a-z0-9][a-z0-9-]{1,63}$"}
        format: {$ref: "#/components/schemas/MeshFormat"}
        sizeBytes: {$ref: "#/components/schemas/Int64String"}
        vertices: {type: integer, minimum: 1}
        faces: {type: integer, minimum: 1}
        boundsMin: {$ref: "#/components/schemas/Vec3"}
        boundsMax: {$ref: "#/components/schemas/Vec3"}
        sizeMetres: {$ref: "#/components/schemas/Vec3"}
        units:
          type: string
          enum: [metres, centimetres, millimetres]
          description: The units the file was read in (auto resolved).
        scale: {type: number, exclusiveMinimum: 0, description: "File coordinates x scale = metres."}
        unitsNote: {type: [string, "null"], description: "Why auto chose other units than metres."}
        yUpConverted: {type: boolean, description: "A glTF's Y-up coordinates were turned to Z up."}
        textures:
          type: integer
          minimum: 0
          description: Base-colour images the result's GLB will carry (a textured glTF/GLB; an upload has no separate files).
        textureNotes:
          type: array
          items: {type: string}
          description: Textures that could not be used and why (the object is then shown plain).
    Info:
      type: object
      additionalProperties: false
      required: [version, ready, draining, model, profile, workers, threadsPerJob, queueCapacity, queued, running,
                 authRequired, limits, retention]
      properties:
        version: {type: string}
        ready: {type: boolean}
        draining: {type: boolean}
        model: {type: [string, "null"], description: "<model file>@<FNV-1a hash>; null while loading."}
        profile:
          type: [string, "null"]
          enum: [embedded, paper, null]
        workers: {type: integer, minimum: 1}
        threadsPerJob: {type: integer, minimum: 1}
        queueCapacity: {type: integer, minimum: 0}
        queued: {type: integer, minimum: 0}
        running: {type: integer, minimum: 0}
        authRequired: {type: boolean}
        limits:
          type: object
          additionalProperties: false
          required: [maxPromptBytes, maxFrames, maxSamples, maxDnoSteps, maxMeshBytes, maxBodyBytes, maxStreams,
                     jobTimeoutSeconds, meshFormats]
          properties:
            maxPromptBytes: {type: integer}
            maxFrames: {type: integer}
            maxSamples: {type: integer}
            maxDnoSteps: {type: integer}
            maxMeshBytes: {$ref: "#/components/schemas/Int64String"}
            maxBodyBytes: {$ref: "#/components/schemas/Int64String"}
            maxStreams: {type: integer}
            jobTimeoutSeconds: {type: number}
            meshFormats:
              type: array
              items: {$ref: "#/components/schemas/MeshFormat"}
        retention:
          type: object
          additionalProperties: false
          required: [ttl, maxJobs, maxBytes, tombstoneTtl, meshTtl]
          properties:
            ttl: {type: string, pattern: "^[0-9]+s$", description: "A duration in whole seconds (\"86400s\")."}
            maxJobs: {type: integer}
            maxBytes: {$ref: "#/components/schemas/Int64String"}
            tombstoneTtl: {type: string, pattern: "^[0-9]+s$", description: "How long after its end an expired job still answers JOB_EXPIRED; then it is forgotten (JOB_NOT_FOUND)."}
            meshTtl: {type: string, pattern: "^[0-9]+s$", description: "How long an uploaded mesh is kept after its last use (an upload, or a job naming it)."}
    ObjectList:
      type: object
      additionalProperties: false
      required: [objects]
      properties:
        objects:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [name, kind, description, dimensionsMetres, heldOut]
            properties:
              name: {type: string}
              kind: {type: string}
              description: {type: string}
              dimensionsMetres: {$ref: "#/components/schemas/Vec3"}
              heldOut: {type: boolean, description: "Not among the objects the model was trained on."}
    Health:
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status:
          type: string
          enum: [SERVING, NOT_SERVING]
        reason:
          type: string
          enum: [STARTING, DRAINING]
          description: Only with NOT_SERVING (/readyz).
    Animation:
      description: A sample in the animation JSON of docs/animation-json.md (checked loosely here).
      type: object
      required: [format, version, fps, frames, coordinates, body, root_translation, joint_rotations, joint_positions,
                 object, contacts, metrics, provenance]
      properties:
        format: {const: hoidini-animation}
        version: {type: integer}
        fps: {type: number}
        frames: {type: integer}
        coordinates: {type: object}
        body: {type: object}
        root_translation: {type: array}
        joint_rotations: {type: object}
        joint_positions: {type: array}
        object: {type: [object, "null"]}
        contacts: {type: [object, "null"]}
        metrics: {type: object}
        provenance: {type: object}
