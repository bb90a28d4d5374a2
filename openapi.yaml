openapi: 3.1.0
info:
  title: powderbed
  version: 0.1.0
  summary: Packing of a poured powder layer by exact sequential deposition of spheres.
  description: |
    A job API after OGC API - Processes - Part 1: Core 1.0. POST a job specification to
    `/jobs` (or `{"inputs": <job>}` to `/processes/deposition/execution`), follow it with
    `GET /jobs/{jobId}` or the event stream `GET /jobs/{jobId}/events`, then fetch its
    results. Every error is an RFC 9457 problem document (`application/problem+json`).
    When bearer tokens are configured every endpoint but `/health` needs
    `Authorization: Bearer <token>`.
  license:
    name: MIT
servers:
  - url: http://127.0.0.1:8080
security:
  - {}
  - bearer: []
tags:
  - name: discovery
  - name: jobs
  - name: results
  - name: studies
  - name: operations

paths:
  /:
    get:
      tags: [discovery]
      operationId: landingPage
      summary: Landing page (JSON), or the web page's new-job form (HTML) by negotiation
      parameters:
        - $ref: "#/components/parameters/PageFormat"
      responses:
        "200":
          description: Links to the API definition, conformance, processes and jobs.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/LandingPage"}
            text/html:
              schema: {$ref: "#/components/schemas/PageShell"}
        "400": {$ref: "#/components/responses/PageBadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
  /conformance:
    get:
      tags: [discovery]
      operationId: conformance
      summary: Conformance classes implemented
      responses:
        "200":
          description: The conformance classes.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Conformance"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
  /processes:
    get:
      tags: [discovery]
      operationId: processes
      summary: The processes offered (`deposition`, one job; `study`, a family of jobs or a fit)
      responses:
        "200":
          description: The process list.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ProcessList"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
  /processes/deposition:
    get:
      tags: [discovery]
      operationId: processDescription
      summary: The deposition process, its inputs described by JSON Schema
      responses:
        "200":
          description: The process description; `jobSchema` is the JSON Schema of a job.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Process"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
  /processes/study:
    get:
      tags: [discovery]
      operationId: studyProcessDescription
      summary: The study process, its inputs described by JSON Schema
      responses:
        "200":
          description: |
            The process description; `studySchema` is the JSON Schema of a study request
            (`Study`), `jobSchema` that of its `base` job.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Process"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
  /processes/study/execution:
    post:
      tags: [studies]
      operationId: executeStudy
      summary: Create a study (OGC execute request, always asynchronous)
      description: |
        `{"inputs": STUDY}`: answered as `POST /studies` is, the problems located under
        `/inputs`. Other members of the request (OWSLib's `"response": "document"`) are
        ignored, as is `Prefer`: a study always runs asynchronously.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/StudyExecute"}
      responses:
        "201":
          description: The study is stored and its first jobs queued.
          headers:
            Location:
              description: "`/studies/{studyId}`"
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/StudyStatus"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/InvalidStudy"}
        "507": {$ref: "#/components/responses/InsufficientStorage"}
  /processes/deposition/execution:
    post:
      tags: [jobs]
      operationId: execute
      summary: Create a job (OGC execute request, always asynchronous)
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/Execute"}
      responses:
        "201": {$ref: "#/components/responses/Created"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Unavailable"}
        "507": {$ref: "#/components/responses/InsufficientStorage"}
  /jobs:
    get:
      tags: [jobs]
      operationId: listJobs
      summary: List jobs, newest first (the web page's jobs list by negotiation)
      parameters:
        - $ref: "#/components/parameters/PageFormat"
        - name: status
          in: query
          description: Comma-separated statuses to keep (`succeeded` is read as `successful`).
          schema:
            type: string
            pattern: "^((accepted|running|successful|succeeded|failed|dismissed)(,(accepted|running|successful|succeeded|failed|dismissed))*)?$"
            examples: ["running,accepted"]
        - name: limit
          in: query
          schema: {type: integer, minimum: 1, maximum: 1000, default: 20}
        - name: after
          in: query
          description: Continue after this job (from the `next` link).
          schema: {type: string, format: uuid}
      responses:
        "200":
          description: One page of jobs; a `next` link when there are more.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/JobList"}
            text/html:
              schema: {$ref: "#/components/schemas/PageShell"}
        "400": {$ref: "#/components/responses/PageBadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "503": {$ref: "#/components/responses/Unavailable"}
    post:
      tags: [jobs]
      operationId: createJob
      summary: Create a job from a job specification
      description: The job is stored before the 201 is sent.
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/Job"}
            example:
              psd: {kind: monodisperse, diameter_um: 10}
              box: {x_um: 200, y_um: 200}
              particles: 20000
              seed: 1
          multipart/form-data:
            schema:
              type: object
              description: |
                The job and its explicit drops as the CSV file `powderbed run --drops` reads
                (`curl -F job=@job.json -F drops=@drops.csv`). The job is checked on its own
                (it needs no `particles` or `box.z_um`: its drops stop it), then the CSV
                against it, every bad row at `/drops/ROW/FIELD`; the drops are stored as the
                job's `drops` array.
              required: [job]
              additionalProperties: false
              properties:
                job: {$ref: "#/components/schemas/Job"}
                drops:
                  type: string
                  description: "CSV: the header `diameter_um,x_um,y_um`, then one row per sphere in drop order."
              dependentSchemas:
                # Drops in one place: a job sent with a drops file carries none itself.
                drops: {properties: {job: {not: {required: [drops]}}}}
            encoding:
              job: {contentType: application/json}
              drops: {contentType: text/csv}
      responses:
        "201": {$ref: "#/components/responses/Created"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Unavailable"}
        "507": {$ref: "#/components/responses/InsufficientStorage"}
  /jobs/{jobId}:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [jobs]
      operationId: getStatus
      summary: The job's status document (the web page's job page by negotiation)
      parameters:
        - $ref: "#/components/parameters/PageFormat"
        - name: If-None-Match
          in: header
          schema: {type: string}
      responses:
        "200":
          description: The status document.
          headers:
            ETag: {$ref: "#/components/headers/WeakETag"}
            Retry-After: {$ref: "#/components/headers/RetryAfter"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/StatusInfo"}
            text/html:
              schema: {$ref: "#/components/schemas/PageShell"}
        "304":
          description: Unchanged since the ETag given in `If-None-Match`.
          headers:
            ETag: {$ref: "#/components/headers/WeakETag"}
        "400": {$ref: "#/components/responses/PageBadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "404": {$ref: "#/components/responses/PageNoSuchJob"}
        "503": {$ref: "#/components/responses/Unavailable"}
    delete:
      tags: [jobs]
      operationId: dismiss
      summary: Dismiss a queued or running job; remove a finished one with its files
      description: |
        A queued job is dismissed at once; a running one is recorded as dismissed at once and
        its worker stops at the engine's next cancellation check (at most 1,000 spheres
        later); a finished job is removed with its results (later requests answer 404).
      responses:
        "200":
          description: The status document, status `dismissed`.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/StatusInfo"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "404": {$ref: "#/components/responses/NoSuchJob"}
        "503": {$ref: "#/components/responses/Unavailable"}
  /jobs/{jobId}/events:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [jobs]
      operationId: jobEvents
      summary: Server-Sent Events of the job's status and progress
      description: |
        Events: `status` (data: StatusInfo) first and on every change of state; `progress`
        (data: ProgressEvent) at most 4 per second while running; then the terminal event
        `successful`, `failed` or `dismissed` (data: StatusInfo), and the stream closes.
        `id:` is the job's version. A client reconnecting with `Last-Event-ID` gets a fresh
        snapshot. Keep-alive comments every 15 s. Works with `curl -N`.
      parameters:
        - name: Last-Event-ID
          in: header
          schema: {type: string}
      responses:
        "200":
          description: The event stream.
          headers:
            X-Accel-Buffering:
              schema: {type: string, const: "no"}
          content:
            text/event-stream:
              itemSchema: {$ref: "#/components/schemas/Event"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "404": {$ref: "#/components/responses/NoSuchJob"}
  /jobs/{jobId}/results:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [results]
      operationId: getResults
      summary: The run summary inline, with links to every result
      responses:
        "200":
          description: The summary (the CLI's summary.json) and links.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Results"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "404": {$ref: "#/components/responses/NotReady"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/Gone"}
  /jobs/{jobId}/results/packing:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [results]
      operationId: getPacking
      summary: Every sphere, as CSV (default), JSON, VTK XML PolyData, LAMMPS dump or extended XYZ
      description: |
        Chosen by `?f=csv|json|vtp|lammps|xyz`, else by `Accept` (`text/csv` or
        `application/json`). Every format lists the spheres in drop order with id, radius,
        rest kind and contact count (docs/figures.md): `vtp` is VTK XML PolyData (binary
        base64 arrays, one vertex cell per sphere; micrometres) for ParaView; `lammps` one
        LAMMPS/LIGGGHTS dump snapshot in SI metres (`units si`), box flags `pp pp fm`
        (walls `ff ff fm`); `xyz` extended XYZ in micrometres with `Lattice`, `Properties`
        and `pbc`. CSV and JSON are written with the job; the other three are made on the
        first request (from the stored CSV, by a child `powderbed export`) and then stored,
        and come as `Content-Disposition: attachment; filename="<jobID>.vtp|dump|xyz"`.
        Streamed from the stored file, with `Content-Length` and a strong ETag (weak when
        the client accepts gzip, since the body may then be compressed on the fly).
      parameters:
        - name: f
          in: query
          description: Output format; overrides `Accept`. Any other value is a 400 naming these.
          schema: {type: string, enum: [csv, json, vtp, lammps, xyz, f32]}
        - name: max
          in: query
          description: |
            `f=f32` only: at most this many spheres. A larger bed comes as every k-th sphere
            in drop order (k = ceil(spheres / max), spread evenly over the bed), its header
            saying `spheres`, `bed_spheres` and `stride`; deterministic, so cached like the
            whole file (strong ETag, Content-Length). With another format: 400.
          schema: {type: integer, minimum: 1}
        - name: If-None-Match
          in: header
          schema: {type: string}
      responses:
        "200":
          description: The packing (the CSV is byte for byte the CLI's packing.csv; the others are `powderbed export`'s files).
          headers:
            ETag: {$ref: "#/components/headers/StrongETag"}
            Content-Length: {schema: {type: integer}}
            Content-Disposition: {schema: {type: string}}
          content:
            text/csv:
              schema: {type: string}
            application/json:
              schema: {$ref: "#/components/schemas/PackingJson"}
            application/xml:
              schema: {type: string, description: "VTK XML PolyData (`f=vtp`)"}
            text/plain:
              schema: {type: string, description: "LAMMPS dump (`f=lammps`) or extended XYZ (`f=xyz`)"}
            application/octet-stream:
              schema:
                type: string
                format: binary
                description: |
                  `f=f32`: `PBF1`, a u32 (little-endian) header length H, H bytes of JSON
                  header (`spheres`, `bed_spheres`, `stride`, `box_um`, `boundary`,
                  `d_min_um`, `d_max_um`, `record_bytes` 20, `fields`, `rest_kinds`), then one
                  20-byte record per sphere: x, y, z, radius as float32, rest as u8, a zero
                  byte, contacts as u16, all little-endian (src/export/f32.rs).
        "304": {description: Unchanged.}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotReady"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/Gone"}
        "503": {$ref: "#/components/responses/RenderFailed"}
  /jobs/{jobId}/results/porosity:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [results]
      operationId: getPorosity
      summary: Porosity profiles, JSON (default) or CSV along one axis
      parameters:
        - $ref: "#/components/parameters/Format"
        - name: axis
          in: query
          description: The profile for CSV output.
          schema: {type: string, enum: [z, x], default: z}
        - name: If-None-Match
          in: header
          schema: {type: string}
      responses:
        "200":
          description: The porosity document (the CLI's porosity.json) or one profile CSV.
          headers:
            ETag: {$ref: "#/components/headers/StrongETag"}
            Content-Length: {schema: {type: integer}}
          content:
            application/json:
              schema: {type: object}
            text/csv:
              schema: {type: string}
        "304": {description: Unchanged.}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotReady"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/Gone"}
  /jobs/{jobId}/results/job:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [results]
      operationId: getJobAsRun
      summary: The job as it ran, with its seed (the run directory's job.json)
      description: Posted back to `/jobs`, it makes the same bed, byte for byte.
      responses:
        "200":
          description: The job specification.
          headers:
            ETag: {$ref: "#/components/headers/StrongETag"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "304": {description: Unchanged.}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotReady"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/Gone"}
  /jobs/{jobId}/results/layers:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [results]
      operationId: getLayers
      summary: A spread job's layers, one row a layer, JSON (default) or CSV
      description: |
        The run directory's `layers.json` (an array of rows), or with `?f=csv` or
        `Accept: text/csv` its `layers.csv`, the same bytes as `powderbed run` writes for the
        job and seed (docs/model.md 8). A job without `spread` has no layers: 404 with type
        `urn:powderbed:problem:no-layers`.
      parameters:
        - $ref: "#/components/parameters/Format"
        - name: If-None-Match
          in: header
          schema: {type: string}
      responses:
        "200":
          description: The layers.
          headers:
            ETag: {$ref: "#/components/headers/StrongETag"}
            Content-Length: {schema: {type: integer}}
          content:
            application/json:
              schema: {type: array, items: {$ref: "#/components/schemas/Layer"}}
            text/csv:
              schema: {type: string}
        "304": {description: Unchanged.}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NoLayers"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/Gone"}
  /jobs/{jobId}/results/figures:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [results]
      operationId: listFigures
      summary: The figures of a finished job, each with its options and links
      responses:
        "200":
          description: Every figure of the job (psd, view, section, porosity-x, porosity-z, surface, segments; a spread job also layers).
          content:
            application/json:
              schema: {$ref: "#/components/schemas/FigureList"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "404": {$ref: "#/components/responses/NotReady"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/Gone"}
  /jobs/{jobId}/results/figures/{file}:
    parameters:
      - $ref: "#/components/parameters/JobId"
      - name: file
        in: path
        required: true
        description: "`NAME.svg` or `NAME.png`, NAME one of the figures (see docs/figures.md)."
        schema:
          type: string
          pattern: "^(psd|view|section|porosity-x|porosity-z|surface|segments|layers)\\.(svg|png)$"
    get:
      tags: [results]
      operationId: getFigure
      summary: One figure as SVG or PNG (1600 px wide), drawn on first request and stored
      description: |
        Drawn by a child `powderbed figures DIR --only NAME` on the first request for these
        options, stored in the job's directory (a restart keeps it), then served like the
        other result files (ETag, gzip). With default options the bytes are those
        `powderbed figures DIR` writes. Options that do not apply to the figure are ignored.
      parameters:
        - name: color
          in: query
          description: "`view`: colouring of the spheres."
          schema: {type: string, enum: [diameter, rest, height], default: diameter}
        - name: azimuth
          in: query
          description: "`view`: azimuth of the camera about z, degrees (0: looking along +y)."
          schema: {type: number, default: 30}
        - name: elevation
          in: query
          description: "`view`: elevation of the camera above the horizon, degrees."
          schema: {type: number, minimum: 0, maximum: 90, default: 30}
        - name: y
          in: query
          description: "`section`: the plane y, micrometres, in [0, Ly] (default the job's profile_y, else Ly/2)."
          schema: {type: number, minimum: 0}
        - name: If-None-Match
          in: header
          schema: {type: string}
      responses:
        "200":
          description: The figure.
          headers:
            ETag: {$ref: "#/components/headers/StrongETag"}
            Content-Length: {schema: {type: integer}}
          content:
            image/svg+xml:
              schema: {type: string}
            image/png:
              schema: {type: string, format: binary}
        "304": {description: Unchanged.}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "404":
          description: |
            No such figure (type `urn:powderbed:problem:no-such-figure`, `detail` names every
            figure), the job has not finished (`result-not-ready`), or no such job.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/Gone"}
        "503": {$ref: "#/components/responses/RenderFailed"}
  /processes/deposition/preview:
    post:
      tags: [jobs]
      operationId: previewJob
      summary: A job's problems, size curves and estimated cost, without submitting it
      description: |
        The body is a job, as for `POST /jobs`; nothing is stored. The answer lists every
        problem a submission would be refused for (`problems`, the `errors` of a 422, or the
        one pointer of a 400 for JSON of the wrong shape), the size distribution's number and
        volume curves when `psd` is valid on its own, and, when the job is valid apart from
        the memory and work limits, its sphere count, peak memory and run time (work over
        `reference_spheres_per_s`). Cheap: the web page calls it as the user types.
      requestBody:
        required: true
        description: |
          A job as the user has typed it so far: any JSON value. A job that a submission
          would refuse is still previewed (its problems are the answer, even for a body that
          is not an object), so the body's schema is deliberately not `Job`.
        content:
          application/json:
            schema: {}
      responses:
        "200":
          description: The preview.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Preview"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
  /assets/{version}/{path}:
    get:
      tags: [operations]
      operationId: asset
      summary: The web page's files (ES modules, style sheet, three.js), embedded in the binary
      description: |
        `version` is a hash of every asset of this build (the page's HTML names it); `path`
        may contain slashes (`vendor/three/three.module.js`). Served without a token (they
        hold no data), with a strong ETag, `Cache-Control: public, max-age=31536000,
        immutable`, and a gzip variant (its own strong tag) when the client accepts gzip.
        Another version or an unknown path: 404 `urn:powderbed:problem:no-such-asset`.
      security:
        - {}
      parameters:
        - name: version
          in: path
          required: true
          schema: {type: string, pattern: "^[0-9a-f]{16}$"}
        - name: path
          in: path
          required: true
          schema: {type: string}
        - name: If-None-Match
          in: header
          schema: {type: string}
      responses:
        "200":
          description: The file.
          headers:
            ETag: {$ref: "#/components/headers/StrongETag"}
            Cache-Control: {schema: {type: string}}
          content:
            text/javascript: {schema: {type: string}}
            text/css: {schema: {type: string}}
            application/json: {schema: {type: object}}
            text/plain: {schema: {type: string}}
        "304": {description: Unchanged.}
        "404":
          description: No such asset in this build (type `urn:powderbed:problem:no-such-asset`).
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
  /studies:
    post:
      tags: [studies]
      operationId: createStudy
      summary: Submit a study (a grid over one or two fields of a job, or a fit)
      description: |
        `{"base": JOB, "vary": [AXIS] or [AXIS, AXIS], "seeds": k, "measures": [...]}` or
        `{"base": JOB, "fit": {"field", "range", "scale", "measure", "target", "tolerance",
        "seeds", "max_evaluations"}}` (docs/studies.md). Every point is admitted as a job
        is, and the study as a whole is held to `max_study_jobs`, before anything is stored;
        each point-seed then runs as an ordinary job of the queue, linked to the study.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/Study"}
      responses:
        "201":
          description: The study is stored and its first jobs queued.
          headers:
            Location:
              description: "`/studies/{studyId}`"
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/StudyStatus"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "413": {$ref: "#/components/responses/PayloadTooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/InvalidStudy"}
        "507": {$ref: "#/components/responses/InsufficientStorage"}
  /studies/{studyId}:
    parameters:
      - $ref: "#/components/parameters/StudyId"
    get:
      tags: [studies]
      operationId: getStudy
      summary: A study's status, its progress over all its jobs, links to them
      responses:
        "200":
          description: The study's status.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/StudyStatus"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NoSuchStudy"}
    delete:
      tags: [studies]
      operationId: dismissStudy
      summary: Dismiss an unfinished study with every unfinished job of it; remove a finished one with its jobs and results
      responses:
        "200":
          description: The study's last status (`dismissed`).
          content:
            application/json:
              schema: {$ref: "#/components/schemas/StudyStatus"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NoSuchStudy"}
  /studies/{studyId}/events:
    parameters:
      - $ref: "#/components/parameters/StudyId"
    get:
      tags: [studies]
      operationId: getStudyEvents
      summary: "Server-Sent Events: `status` on every change, then the terminal event"
      responses:
        "200":
          description: The event stream.
          content:
            text/event-stream:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NoSuchStudy"}
  /studies/{studyId}/results:
    parameters:
      - $ref: "#/components/parameters/StudyId"
    get:
      tags: [studies]
      operationId: getStudyResults
      summary: Links to a successful study's files
      responses:
        "200":
          description: The links.
          content:
            application/json:
              schema:
                type: object
                required: [studyID, links]
                properties:
                  studyID: {type: string}
                  links: {$ref: "#/components/schemas/Links"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NoSuchStudy"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/JobDismissed"}
  /studies/{studyId}/results/study:
    parameters:
      - $ref: "#/components/parameters/StudyId"
    get:
      tags: [studies]
      operationId: getStudyTable
      summary: The study's table, JSON (default) or CSV (`?f=csv` or `Accept`)
      parameters:
        - $ref: "#/components/parameters/Format"
      responses:
        "200":
          description: "The table: a row a point; the columns each varied field (by its pointer), `seeds`, `MEASURE_mean` and `MEASURE_std` for each measure, `jobs`."
          content:
            application/json:
              schema: {type: object}
            text/csv:
              schema: {type: string}
        "304": {description: Unchanged.}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NoSuchStudy"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/JobDismissed"}
  /studies/{studyId}/results/{file}:
    parameters:
      - $ref: "#/components/parameters/StudyId"
      - name: file
        in: path
        required: true
        schema: {type: string, enum: [study.csv, study.json, fit.json]}
    get:
      tags: [studies]
      operationId: getStudyFile
      summary: "`study.csv`, `study.json` (the same rows, with the resolved request) or a fit's `fit.json` (`value`, `achieved_mean`, `achieved_std`, `reached`, `span`)"
      responses:
        "200":
          description: The file.
          content:
            application/json:
              schema: {type: object}
            text/csv:
              schema: {type: string}
        "304": {description: Unchanged.}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NoSuchStudy"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/JobDismissed"}
  /studies/{studyId}/results/figures/{file}:
    parameters:
      - $ref: "#/components/parameters/StudyId"
      - name: file
        in: path
        required: true
        schema: {type: string, enum: [study.svg, study.png]}
    get:
      tags: [studies]
      operationId: getStudyFigure
      summary: Each measure against the varied field, with error bars
      responses:
        "200":
          description: The figure.
          content:
            image/svg+xml:
              schema: {type: string}
            image/png:
              schema: {type: string, format: binary}
        "304": {description: Unchanged.}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NoSuchStudy"}
        "409": {$ref: "#/components/responses/JobFailed"}
        "410": {$ref: "#/components/responses/JobDismissed"}
  /health:
    get:
      tags: [operations]
      operationId: health
      summary: Liveness (never needs a token)
      security: [{}]
      responses:
        "200":
          description: The process answers.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Health"}
  /ready:
    get:
      tags: [operations]
      operationId: ready
      summary: "Readiness: the job store (the database) answers, every worker thread is alive and the results volume is above min_free_disk_mb"
      description: |
        503 (type `urn:powderbed:problem:not-ready`) while the results volume's free space is
        below `min_free_disk_mb`, with `detail` "free disk X below min_free_disk_mb Y": the
        service takes no job then (POST /jobs answers 507, queued jobs wait).
      responses:
        "200":
          description: Ready.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Ready"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "503": {$ref: "#/components/responses/Unavailable"}
  /metrics:
    get:
      tags: [operations]
      operationId: metrics
      summary: Prometheus metrics
      description: |
        `powderbed_jobs{status}`, `powderbed_queue_depth` (accepted jobs in the store: with
        PostgreSQL, of every replica), `powderbed_workers_busy`,
        `powderbed_spheres_placed_total`, `powderbed_jobs_submitted_total`,
        `powderbed_jobs_finished_total{status}`, `powderbed_jobs_rejected_total{reason}`
        (`queue_full`, `disk`), `powderbed_results_expired_total` (jobs whose results this
        replica removed by the retention policy),
        `powderbed_job_attempts_total` (jobs started here, reruns included),
        `powderbed_jobs_requeued_total{reason}` (`shutdown`, `lease_expired`),
        `powderbed_leases_renewed_total`, `powderbed_leases_expired_total` (dead attempts
        this replica requeued or failed), `powderbed_leases_lost_total` (jobs stopped here
        because their lease had expired),
        `powderbed_http_request_duration_seconds{method,route,status}` (histogram).
      responses:
        "200":
          description: Prometheus text format 0.0.4.
          content:
            text/plain:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}
        "503": {$ref: "#/components/responses/Unavailable"}
  /openapi.yaml:
    get:
      tags: [operations]
      operationId: openapi
      summary: This document
      responses:
        "200":
          description: The API definition.
          content:
            application/yaml:
              schema: {type: object, description: "An OpenAPI 3.1 document."}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "406": {$ref: "#/components/responses/NotAcceptable"}

components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer

  parameters:
    StudyId:
      name: studyId
      in: path
      required: true
      description: The study's id (a UUID v7); anything else answers 404.
      schema: {type: string}
    JobId:
      name: jobId
      in: path
      required: true
      description: The job's id (a UUID v7); anything else answers 404.
      schema: {type: string}
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      description: |
        A retried POST with the same key and the same body returns the same job (201,
        `Idempotent-Replayed: true`); the same key with another body is a 422.
      schema: {type: string, minLength: 1, maxLength: 255}
    PageFormat:
      name: f
      in: query
      description: |
        `html`: the web page; `json`: the API's document. Without it, `Accept` decides: the
        page when it names `text/html` (or `application/xhtml+xml`) above `application/json`,
        as browsers do; JSON otherwise (`*/*`, `application/json`, none). The page's HTML is
        a static shell without data, served without a token. Any other value: 400.
      schema: {type: string, enum: [html, json]}
    Format:
      name: f
      in: query
      description: Output format; overrides `Accept`.
      schema: {type: string, enum: [csv, json]}

  headers:
    WeakETag:
      description: Weak validator from the job's version, e.g. `W/"0193...-7"`.
      schema: {type: string}
    StrongETag:
      description: Strong validator of the stored file (weak when gzip is accepted).
      schema: {type: string}
    RetryAfter:
      description: Seconds until polling again is useful (unfinished jobs, 503).
      schema: {type: integer}

  responses:
    Created:
      description: The job is stored and queued.
      headers:
        Location:
          description: "`/jobs/{jobId}`"
          schema: {type: string}
        ETag: {$ref: "#/components/headers/WeakETag"}
        Retry-After: {$ref: "#/components/headers/RetryAfter"}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/StatusInfo"}
      links:
        status:
          operationId: getStatus
          parameters: {jobId: "$response.body#/jobID"}
          description: The job's status document (poll it until the job has finished).
        events:
          operationId: jobEvents
          parameters: {jobId: "$response.body#/jobID"}
          description: The job's status and progress as Server-Sent Events.
        results:
          operationId: getResults
          parameters: {jobId: "$response.body#/jobID"}
          description: The summary and links to every result, once the job is successful (404 result-not-ready before).
        packing:
          operationId: getPacking
          parameters: {jobId: "$response.body#/jobID"}
          description: Every sphere, once the job is successful.
        porosity:
          operationId: getPorosity
          parameters: {jobId: "$response.body#/jobID"}
          description: The porosity profiles, once the job is successful.
        figures:
          operationId: listFigures
          parameters: {jobId: "$response.body#/jobID"}
          description: The figures, once the job is successful.
        dismiss:
          operationId: dismiss
          parameters: {jobId: "$response.body#/jobID"}
          description: Dismiss the job (or, once finished, remove it with its files).
    BadRequest:
      description: |
        A body that is not JSON (type `urn:powderbed:problem:malformed-json`, `detail` with the
        line and column), or a query string, header or path parameter that does not parse
        (`urn:powderbed:problem:bad-request`: a repeated parameter, an unknown value, a bad
        multipart body).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Unauthorized:
      description: Tokens are configured and none (or a wrong one) was sent.
      headers:
        WWW-Authenticate: {schema: {type: string}}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    NoSuchJob:
      description: Unknown job or malformed id (type `.../ogcapi-processes-1/1.0/no-such-job`).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    PageBadRequest:
      description: |
        An `f` other than `html` or `json`, or (as for the JSON document) a query that does
        not parse. A browser asking for the page gets the page's shell with this status; it
        shows the problem.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
        text/html:
          schema: {$ref: "#/components/schemas/PageShell"}
    PageNoSuchJob:
      description: |
        Unknown job or malformed id (type `.../ogcapi-processes-1/1.0/no-such-job`); a browser
        asking for the page gets the page's shell with this status, which shows the problem.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
        text/html:
          schema: {$ref: "#/components/schemas/PageShell"}
    NotReady:
      description: |
        The job has not finished (type `.../ogcapi-processes-1/1.0/result-not-ready`), or
        no such job (`no-such-job`).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    NoLayers:
      description: |
        The job spreads no layers (type `urn:powderbed:problem:no-layers`: it has no
        `spread`), its results are not ready (`.../result-not-ready`), or no such job
        (`no-such-job`).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    JobFailed:
      description: The job failed; `detail` is its error.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    JobDismissed:
      description: The job was dismissed; it has no results.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Gone:
      description: |
        The job has no results any more: it was dismissed (type
        `urn:powderbed:problem:job-dismissed`), or the retention policy removed its result
        files (type `urn:powderbed:problem:results-expired`, `retention_hours` or
        `max_results_mb`; `detail` says when and which setting). The job's status document
        stays, with the time in `expired`.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    InsufficientStorage:
      description: |
        The results volume is short of space (type
        `urn:powderbed:problem:insufficient-storage`): its free space is below
        `min_free_disk_mb` or below the job's estimated results (`detail` gives both
        figures). Nothing was stored; retry after `Retry-After` seconds, once space is freed
        (by DELETE of finished jobs or by the retention policy).
      headers:
        Retry-After: {$ref: "#/components/headers/RetryAfter"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    NotAcceptable:
      description: |
        The `Accept` header admits no media type this resource answers with (type
        `urn:powderbed:problem:not-acceptable`; `detail` lists the types there are). A `POST`
        or `DELETE` refused so has no effect.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    PayloadTooLarge:
      description: The body is over `body_limit_bytes` (default 65536).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    UnsupportedMediaType:
      description: The body is not `application/json` (nor, for `POST /jobs`, `multipart/form-data`).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Invalid:
      description: |
        The body is JSON but not a valid job (type `urn:powderbed:problem:invalid-job`):
        `errors` lists every problem, each at the JSON pointer of its field, both of the
        shape (an unknown or missing field, a wrong type, a value outside the schema's range)
        and of the values (the rules across fields: bounds in order, the box against the
        largest diameter, the deployment's sphere and memory limits). For
        `/processes/deposition/execution` the pointers are into the request (`/inputs/...`).
        An `Idempotency-Key` reused with another body is a 422 too
        (`urn:powderbed:problem:idempotency-key-reused`).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    InvalidStudy:
      description: The study has problems, each at its JSON pointer in the study.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    NoSuchStudy:
      description: No study has this id.
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Unavailable:
      description: Queue full, shutting down, or the store unreachable or unwritable.
      headers:
        Retry-After: {$ref: "#/components/headers/RetryAfter"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}

    RenderFailed:
      description: |
        A viewer format or figure could not be made (type `urn:powderbed:problem:render-failed`;
        `detail` says why, e.g. the renderer's exit status and message). Retry later.
      headers:
        Retry-After: {$ref: "#/components/headers/RetryAfter"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}

  schemas:
    Link:
      type: object
      required: [href]
      properties:
        href: {type: string}
        rel: {type: string}
        type: {type: string}
        title: {type: string}
    Links:
      type: array
      items: {$ref: "#/components/schemas/Link"}

    Problem:
      description: RFC 9457 problem details.
      type: object
      required: [type, title, status, detail]
      properties:
        type: {type: string, format: uri-reference}
        title: {type: string}
        status: {type: integer, minimum: 400, maximum: 599}
        detail: {type: string}
        instance: {type: string}
        errors:
          description: For an invalid job, every problem with its JSON pointer (RFC 6901).
          type: array
          items:
            type: object
            required: [pointer, detail]
            properties:
              pointer: {type: string}
              detail: {type: string}

    # BEGIN generated: jobspec::job_json_schema() (tests/server/openapi.rs checks it;
    # POWDERBED_BLESS=1 cargo test --test api openapi rewrites it)
    Job:
      additionalProperties: false
      anyOf:
      - required:
        - particles
      - properties:
          box:
            required:
            - z_um
      - required:
        - drops
      - required:
        - spread
      description: 'A poured powder layer: spheres drawn from psd dropped into box until particles or box.z_um is reached.'
      examples:
      - box:
          x_um: 200
          y_um: 200
        particles: 2000
        psd:
          diameter_um: 10
          kind: monodisperse
        seed: 1
      - boundary: walls
        box:
          x_um: 200
          y_um: 200
        particles: 1000
        psd:
          basis: number
          kind: uniform
          max_um: 15
          min_um: 5
      - adhesion: true
        box:
          x_um: 150
          y_um: 150
          z_um: 30
        psd:
          kind: normal
          max_um: 15
          mean_um: 10
          min_um: 5
          std_um: 2
      - adhesion:
          bond_threshold: 1
          density_kg_m3: 8000
          enabled: true
          gap_nm: 100
          hamaker_j: 1e-19
        analysis:
          bin_um: 2
          profile_y_um: 100
          segment_um: 40
        boundary: periodic
        box:
          x_um: 250
          y_um: 250
        particles: 3000
        psd:
          basis: volume
          kind: lognormal
          max_um: 16
          median_um: 8
          min_um: 1
          sigma: 0.5
        seed: 42
      - box:
          x_um: 200
          y_um: 200
        particles: 1500
        psd:
          d10_um: 4
          d50_um: 8
          d90_um: 14
          kind: percentiles
          max_um: 20
          min_um: 2
      - box:
          x_um: 200
          y_um: 200
        particles: 1500
        psd:
          bins:
          - fraction: 0.4
            max_um: 8
            min_um: 4
          - fraction: 0.6
            max_um: 12
            min_um: 8
          kind: table
      - box:
          x_um: 200
          y_um: 200
        particles: 1500
        psd:
          kind: cumulative
          points:
          - d_um: 3
            passing_pct: 0
          - d_um: 8
            passing_pct: 50
          - d_um: 16
            passing_pct: 100
      - box:
          x_um: 200
          y_um: 200
        particles: 1500
        psd:
          components:
          - fraction: 0.8
            psd:
              diameter_um: 12
              kind: monodisperse
          - fraction: 0.2
            psd:
              kind: uniform
              max_um: 3
              min_um: 2
          kind: mixture
      - boundary: walls
        box:
          x_um: 60
          y_um: 60
        drops:
        - diameter_um: 10
          x_um: 30
          y_um: 30
        - diameter_um: 10
          x_um: 33
          y_um: 30
        - diameter_um: 8
          x_um: 20
          y_um: 40
        psd:
          diameter_um: 10
          kind: monodisperse
      properties:
        adhesion:
          description: 'false or absent: none; true: the defaults; an object: the given parameters.'
          oneOf:
          - type: boolean
          - type: 'null'
          - additionalProperties: false
            properties:
              bond_threshold:
                default: 1.0
                description: A sphere sticks when the sum of its contacts' Bond numbers reaches this.
                minimum: 0
                type: number
              density_kg_m3:
                default: 8000.0
                description: Particle density, kg/m^3.
                exclusiveMinimum: 0
                type: number
              enabled:
                default: true
                type: boolean
              gap_nm:
                default: 100.0
                description: Surface gap of the force law, nanometres.
                exclusiveMinimum: 0
                type: number
              hamaker_j:
                default: 1e-19
                description: Hamaker constant, J.
                exclusiveMinimum: 0
                type: number
            type: object
        analysis:
          additionalProperties: false
          properties:
            bin_um:
              description: Profile bin width, micrometres (default d_max / 4).
              exclusiveMinimum: 0
              type: number
            profile_y_um:
              description: y of the reported row of segments, in [0, box.y_um] (default box.y_um / 2).
              minimum: 0
              type: number
            segment_um:
              description: Segment cube edge, micrometres (default 4 d_max).
              exclusiveMinimum: 0
              type: number
          type: object
        boundary:
          default: periodic
          enum:
          - periodic
          - walls
        box:
          additionalProperties: false
          description: 'Domain, micrometres. Periodic: each side > 4 d_max; walls: > d_max.'
          properties:
            x_um:
              description: Side along x, micrometres.
              exclusiveMinimum: 0
              type: number
            y_um:
              description: Side along y, micrometres.
              exclusiveMinimum: 0
              type: number
            z_um:
              description: Layer height to fill, micrometres.
              exclusiveMinimum: 0
              type: number
          required:
          - x_um
          - y_um
          type: object
        drops:
          description: 'Explicit drops in order, instead of sampling from psd: each diameter in (0, d_max of psd]; periodic: x in [0, box.x_um), y in [0, box.y_um); walls: the centre a radius from each wall. At most max_particles drops; particles, if given, must equal their number.'
          items:
            additionalProperties: false
            properties:
              diameter_um:
                description: Diameter, micrometres.
                exclusiveMinimum: 0
                type: number
              x_um:
                description: Drop point x, micrometres.
                minimum: 0
                type: number
              y_um:
                description: Drop point y, micrometres.
                minimum: 0
                type: number
            required:
            - diameter_um
            - x_um
            - y_um
            type: object
          minItems: 1
          type: array
        particles:
          description: Spheres to drop (at most the deployment's max_particles; with drops, their number).
          maximum: 18446744073709551615
          minimum: 1
          type: integer
        psd:
          description: Particle size distribution, tagged by kind.
          oneOf:
          - additionalProperties: false
            description: Every sphere of one diameter.
            properties:
              basis:
                default: volume
                description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                enum:
                - volume
                - number
                title: Basis of fractions
              diameter_um:
                description: Diameter, micrometres.
                exclusiveMinimum: 0
                title: Diameter
                type: number
                x-order: 0
              kind:
                const: monodisperse
            required:
            - kind
            - diameter_um
            title: Monodisperse (one diameter)
            type: object
          - additionalProperties: false
            description: Density uniform in d between the bounds.
            properties:
              basis:
                default: volume
                description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                enum:
                - volume
                - number
                title: Basis of fractions
              kind:
                const: uniform
              max_um:
                description: Upper truncation bound, micrometres.
                exclusiveMinimum: 0
                title: Largest diameter
                type: number
                x-order: 1
              min_um:
                description: Lower truncation bound, micrometres.
                exclusiveMinimum: 0
                title: Smallest diameter
                type: number
                x-order: 0
            required:
            - kind
            - min_um
            - max_um
            title: Uniform in d
            type: object
          - additionalProperties: false
            description: Normal in d, truncated to [min_um, max_um].
            properties:
              basis:
                default: volume
                description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                enum:
                - volume
                - number
                title: Basis of fractions
              kind:
                const: normal
              max_um:
                description: Upper truncation bound, micrometres.
                exclusiveMinimum: 0
                title: Largest diameter
                type: number
                x-order: 3
              mean_um:
                description: Mean, micrometres.
                exclusiveMinimum: 0
                title: Mean
                type: number
                x-order: 0
              min_um:
                description: Lower truncation bound, micrometres.
                exclusiveMinimum: 0
                title: Smallest diameter
                type: number
                x-order: 2
              std_um:
                description: Standard deviation, micrometres.
                exclusiveMinimum: 0
                title: Standard deviation
                type: number
                x-order: 1
            required:
            - kind
            - mean_um
            - std_um
            - min_um
            - max_um
            title: Normal, truncated
            type: object
          - additionalProperties: false
            description: Normal in ln d, truncated; bounds default to median exp(-+4 sigma).
            properties:
              basis:
                default: volume
                description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                enum:
                - volume
                - number
                title: Basis of fractions
              kind:
                const: lognormal
              max_um:
                description: Upper truncation bound, micrometres.
                exclusiveMinimum: 0
                title: Largest diameter
                type: number
                x-order: 3
              median_um:
                description: Median, micrometres.
                exclusiveMinimum: 0
                title: Median
                type: number
                x-order: 0
              min_um:
                description: Lower truncation bound, micrometres.
                exclusiveMinimum: 0
                title: Smallest diameter
                type: number
                x-order: 2
              sigma:
                description: Standard deviation of ln d.
                exclusiveMinimum: 0
                title: σ of ln d
                type: number
                x-order: 1
            required:
            - kind
            - median_um
            - sigma
            title: Lognormal
            type: object
          - additionalProperties: false
            description: A truncated lognormal fitted to d10, d50, d90 (least squares in ln d).
            properties:
              basis:
                default: volume
                description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                enum:
                - volume
                - number
                title: Basis of fractions
              d10_um:
                description: 10th percentile, micrometres.
                exclusiveMinimum: 0
                title: d10
                type: number
                x-order: 0
              d50_um:
                description: Median, micrometres.
                exclusiveMinimum: 0
                title: d50
                type: number
                x-order: 1
              d90_um:
                description: 90th percentile, micrometres.
                exclusiveMinimum: 0
                title: d90
                type: number
                x-order: 2
              kind:
                const: percentiles
              max_um:
                description: Upper truncation bound, micrometres.
                exclusiveMinimum: 0
                title: Largest diameter
                type: number
                x-order: 4
              min_um:
                description: Lower truncation bound, micrometres.
                exclusiveMinimum: 0
                title: Smallest diameter
                type: number
                x-order: 3
            required:
            - kind
            - d10_um
            - d50_um
            - d90_um
            title: Percentiles d10, d50, d90
            type: object
          - additionalProperties: false
            description: Bins with density uniform in d inside each; fractions sum to 1 within 1e-6.
            properties:
              basis:
                default: volume
                description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                enum:
                - volume
                - number
                title: Basis of fractions
              bins:
                examples:
                - - fraction: 0.2
                    max_um: 5
                    min_um: 1
                  - fraction: 0.5
                    max_um: 10
                    min_um: 5
                  - fraction: 0.3
                    max_um: 16
                    min_um: 10
                items:
                  additionalProperties: false
                  properties:
                    fraction:
                      maximum: 1
                      minimum: 0
                      title: Fraction
                      type: number
                      x-order: 2
                    max_um:
                      description: Upper edge, micrometres (> min_um).
                      exclusiveMinimum: 0
                      title: To
                      type: number
                      x-order: 1
                    min_um:
                      description: Lower edge, micrometres.
                      exclusiveMinimum: 0
                      title: From
                      type: number
                      x-order: 0
                  required:
                  - min_um
                  - max_um
                  - fraction
                  type: object
                maxItems: 10000
                minItems: 1
                title: Size bins (one per row; fractions sum to 1)
                type: array
                x-order: 0
              kind:
                const: table
            required:
            - kind
            - bins
            title: Table of size bins
            type: object
          - additionalProperties: false
            description: Cumulative passing curve, linear in d between points, from 0 % to 100 %.
            properties:
              basis:
                default: volume
                description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                enum:
                - volume
                - number
                title: Basis of fractions
              kind:
                const: cumulative
              points:
                examples:
                - - d_um: 1
                    passing_pct: 0
                  - d_um: 5
                    passing_pct: 20
                  - d_um: 8
                    passing_pct: 50
                  - d_um: 12
                    passing_pct: 85
                  - d_um: 16
                    passing_pct: 100
                items:
                  additionalProperties: false
                  properties:
                    d_um:
                      description: Diameter, micrometres, strictly increasing.
                      exclusiveMinimum: 0
                      title: Diameter
                      type: number
                      x-order: 0
                    passing_pct:
                      maximum: 100
                      minimum: 0
                      title: Passing
                      type: number
                      x-order: 1
                  required:
                  - d_um
                  - passing_pct
                  type: object
                maxItems: 10000
                minItems: 2
                title: Points of the passing curve (0 % to 100 %)
                type: array
                x-order: 0
            required:
            - kind
            - points
            title: Cumulative curve (certificate)
            type: object
          - additionalProperties: false
            description: 'A blend: each component any other kind, its fraction on basis (volume: a blend''s recipe, by mass or volume; number: by count); fractions in [0, 1] summing to 1 within 1e-6, 0 allowed. Drawn by number from the sum of the components'' number densities.'
            properties:
              basis:
                default: volume
                description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                enum:
                - volume
                - number
                title: Basis of fractions
              components:
                examples:
                - - fraction: 0.7
                    psd:
                      kind: lognormal
                      median_um: 12
                      sigma: 0.25
                  - fraction: 0.3
                    psd:
                      kind: lognormal
                      median_um: 3
                      sigma: 0.25
                items:
                  additionalProperties: false
                  properties:
                    fraction:
                      description: The component's share of the blend on the mixture's basis; 0 allowed.
                      maximum: 1
                      minimum: 0
                      title: Fraction
                      type: number
                      x-order: 0
                    psd:
                      description: 'The component''s size distribution: any kind but mixture.'
                      oneOf:
                      - additionalProperties: false
                        description: Every sphere of one diameter.
                        properties:
                          basis:
                            default: volume
                            description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                            enum:
                            - volume
                            - number
                            title: Basis of fractions
                          diameter_um:
                            description: Diameter, micrometres.
                            exclusiveMinimum: 0
                            title: Diameter
                            type: number
                            x-order: 0
                          kind:
                            const: monodisperse
                        required:
                        - kind
                        - diameter_um
                        title: Monodisperse (one diameter)
                        type: object
                      - additionalProperties: false
                        description: Density uniform in d between the bounds.
                        properties:
                          basis:
                            default: volume
                            description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                            enum:
                            - volume
                            - number
                            title: Basis of fractions
                          kind:
                            const: uniform
                          max_um:
                            description: Upper truncation bound, micrometres.
                            exclusiveMinimum: 0
                            title: Largest diameter
                            type: number
                            x-order: 1
                          min_um:
                            description: Lower truncation bound, micrometres.
                            exclusiveMinimum: 0
                            title: Smallest diameter
                            type: number
                            x-order: 0
                        required:
                        - kind
                        - min_um
                        - max_um
                        title: Uniform in d
                        type: object
                      - additionalProperties: false
                        description: Normal in d, truncated to [min_um, max_um].
                        properties:
                          basis:
                            default: volume
                            description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                            enum:
                            - volume
                            - number
                            title: Basis of fractions
                          kind:
                            const: normal
                          max_um:
                            description: Upper truncation bound, micrometres.
                            exclusiveMinimum: 0
                            title: Largest diameter
                            type: number
                            x-order: 3
                          mean_um:
                            description: Mean, micrometres.
                            exclusiveMinimum: 0
                            title: Mean
                            type: number
                            x-order: 0
                          min_um:
                            description: Lower truncation bound, micrometres.
                            exclusiveMinimum: 0
                            title: Smallest diameter
                            type: number
                            x-order: 2
                          std_um:
                            description: Standard deviation, micrometres.
                            exclusiveMinimum: 0
                            title: Standard deviation
                            type: number
                            x-order: 1
                        required:
                        - kind
                        - mean_um
                        - std_um
                        - min_um
                        - max_um
                        title: Normal, truncated
                        type: object
                      - additionalProperties: false
                        description: Normal in ln d, truncated; bounds default to median exp(-+4 sigma).
                        properties:
                          basis:
                            default: volume
                            description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                            enum:
                            - volume
                            - number
                            title: Basis of fractions
                          kind:
                            const: lognormal
                          max_um:
                            description: Upper truncation bound, micrometres.
                            exclusiveMinimum: 0
                            title: Largest diameter
                            type: number
                            x-order: 3
                          median_um:
                            description: Median, micrometres.
                            exclusiveMinimum: 0
                            title: Median
                            type: number
                            x-order: 0
                          min_um:
                            description: Lower truncation bound, micrometres.
                            exclusiveMinimum: 0
                            title: Smallest diameter
                            type: number
                            x-order: 2
                          sigma:
                            description: Standard deviation of ln d.
                            exclusiveMinimum: 0
                            title: σ of ln d
                            type: number
                            x-order: 1
                        required:
                        - kind
                        - median_um
                        - sigma
                        title: Lognormal
                        type: object
                      - additionalProperties: false
                        description: A truncated lognormal fitted to d10, d50, d90 (least squares in ln d).
                        properties:
                          basis:
                            default: volume
                            description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                            enum:
                            - volume
                            - number
                            title: Basis of fractions
                          d10_um:
                            description: 10th percentile, micrometres.
                            exclusiveMinimum: 0
                            title: d10
                            type: number
                            x-order: 0
                          d50_um:
                            description: Median, micrometres.
                            exclusiveMinimum: 0
                            title: d50
                            type: number
                            x-order: 1
                          d90_um:
                            description: 90th percentile, micrometres.
                            exclusiveMinimum: 0
                            title: d90
                            type: number
                            x-order: 2
                          kind:
                            const: percentiles
                          max_um:
                            description: Upper truncation bound, micrometres.
                            exclusiveMinimum: 0
                            title: Largest diameter
                            type: number
                            x-order: 4
                          min_um:
                            description: Lower truncation bound, micrometres.
                            exclusiveMinimum: 0
                            title: Smallest diameter
                            type: number
                            x-order: 3
                        required:
                        - kind
                        - d10_um
                        - d50_um
                        - d90_um
                        title: Percentiles d10, d50, d90
                        type: object
                      - additionalProperties: false
                        description: Bins with density uniform in d inside each; fractions sum to 1 within 1e-6.
                        properties:
                          basis:
                            default: volume
                            description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                            enum:
                            - volume
                            - number
                            title: Basis of fractions
                          bins:
                            examples:
                            - - fraction: 0.2
                                max_um: 5
                                min_um: 1
                              - fraction: 0.5
                                max_um: 10
                                min_um: 5
                              - fraction: 0.3
                                max_um: 16
                                min_um: 10
                            items:
                              additionalProperties: false
                              properties:
                                fraction:
                                  maximum: 1
                                  minimum: 0
                                  title: Fraction
                                  type: number
                                  x-order: 2
                                max_um:
                                  description: Upper edge, micrometres (> min_um).
                                  exclusiveMinimum: 0
                                  title: To
                                  type: number
                                  x-order: 1
                                min_um:
                                  description: Lower edge, micrometres.
                                  exclusiveMinimum: 0
                                  title: From
                                  type: number
                                  x-order: 0
                              required:
                              - min_um
                              - max_um
                              - fraction
                              type: object
                            maxItems: 10000
                            minItems: 1
                            title: Size bins (one per row; fractions sum to 1)
                            type: array
                            x-order: 0
                          kind:
                            const: table
                        required:
                        - kind
                        - bins
                        title: Table of size bins
                        type: object
                      - additionalProperties: false
                        description: Cumulative passing curve, linear in d between points, from 0 % to 100 %.
                        properties:
                          basis:
                            default: volume
                            description: What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3).
                            enum:
                            - volume
                            - number
                            title: Basis of fractions
                          kind:
                            const: cumulative
                          points:
                            examples:
                            - - d_um: 1
                                passing_pct: 0
                              - d_um: 5
                                passing_pct: 20
                              - d_um: 8
                                passing_pct: 50
                              - d_um: 12
                                passing_pct: 85
                              - d_um: 16
                                passing_pct: 100
                            items:
                              additionalProperties: false
                              properties:
                                d_um:
                                  description: Diameter, micrometres, strictly increasing.
                                  exclusiveMinimum: 0
                                  title: Diameter
                                  type: number
                                  x-order: 0
                                passing_pct:
                                  maximum: 100
                                  minimum: 0
                                  title: Passing
                                  type: number
                                  x-order: 1
                              required:
                              - d_um
                              - passing_pct
                              type: object
                            maxItems: 10000
                            minItems: 2
                            title: Points of the passing curve (0 % to 100 %)
                            type: array
                            x-order: 0
                        required:
                        - kind
                        - points
                        title: Cumulative curve (certificate)
                        type: object
                      title: Size distribution
                      x-order: 1
                  required:
                  - fraction
                  - psd
                  type: object
                maxItems: 16
                minItems: 1
                title: Components (fractions sum to 1)
                type: array
                x-order: 0
              kind:
                const: mixture
            required:
            - kind
            - components
            title: Mixture of powders (blend)
            type: object
        seed:
          maximum: 18446744073709551615
          minimum: 0
          type: integer
        spread:
          additionalProperties: false
          description: 'Layers spread by a recoater (docs/model.md 7): each layer poured until the surface stands overfill_um above the blade everywhere, struck off at the blade, its unsupported spheres released; with melt, consolidated before the next. Refuses box.z_um and drops; particles, if given, caps the drops.'
          properties:
            first_gap_um:
              description: The first layer's gap above the floor, micrometres (default layer_um).
              exclusiveMinimum: 0
              type: number
            layer_um:
              description: t, the platform step per layer, micrometres.
              exclusiveMinimum: 0
              type: number
            layers:
              default: 1
              description: k, the number of layers.
              maximum: 10000
              minimum: 1
              type: integer
            melt:
              default: true
              description: Consolidate each layer into a flat solid before the next.
              type: boolean
            overfill_um:
              description: How far above the blade the pour reaches everywhere, micrometres (default d_max).
              minimum: 0
              type: number
            solid_fraction:
              default: 1
              description: The consolidated layer's density relative to the solid.
              exclusiveMinimum: 0
              maximum: 1
              type: number
            strike:
              default: top
              description: 'top: remove every sphere whose top is above the blade; centre: every sphere whose centre is.'
              enum:
              - top
              - centre
          required:
          - layer_um
          type: object
      required:
      - psd
      - box
      title: powderbed job
      type: object
    # END generated
    Execute:
      type: object
      required: [inputs]
      properties:
        inputs: {$ref: "#/components/schemas/Job"}
    StudyExecute:
      type: object
      required: [inputs]
      properties:
        inputs: {$ref: "#/components/schemas/Study"}
    # BEGIN generated: study::study_json_schema() (tests/server/openapi.rs checks it;
    # POWDERBED_BLESS=1 cargo test --test api openapi rewrites it)
    Study:
      additionalProperties: false
      description: 'A family of jobs over one or two numeric fields of `base` (`vary`: a grid), or the search of one field for a target (`fit`). Every point-seed runs as an ordinary job; a study runs at most `max_study_jobs` jobs (1000 by default).'
      oneOf:
      - required:
        - vary
      - required:
        - fit
      properties:
        base:
          $ref: '#/components/schemas/Job'
          description: The job every point starts from; its seed is the study's base seed.
        fit:
          additionalProperties: false
          description: Finds the value of `field` in `range` at which the seed-averaged `measure` meets `target` within `tolerance` (Illinois bracketing; docs/studies.md).
          properties:
            field:
              description: A JSON pointer to a numeric field of the base job, e.g. `/adhesion/gap_nm`; the second fraction of a two-component mixture follows the first (1 minus it).
              examples:
              - /adhesion/gap_nm
              - /box/layer_height_um
              - /psd/components/0/fraction
              pattern: ^/
              type: string
            max_evaluations:
              default: 12
              minimum: 2
              type: integer
            measure:
              enum:
              - particles
              - d_max_um
              - d_min_um
              - d_mean_number_um
              - d_mean_volume_um
              - packing_fraction_bulk
              - porosity_bulk
              - porosity_apparent
              - surface_height_mean_um
              - surface_roughness_um
              - segments_mean_porosity
              - coordination_mean
              - coordination_bulk
              - substrate_um
              - spread.phi_last
              - spread.gap_last_um
              - spread.gap_limit_um
              - spread.layers_to_95pct
            range:
              items:
                type: number
              maxItems: 2
              minItems: 2
              type: array
            scale:
              default: linear
              description: How the values are spaced (a range) and how the figure's x axis is drawn.
              enum:
              - linear
              - log
            seeds:
              default: 1
              minimum: 1
              type: integer
            target:
              type: number
            tolerance:
              exclusiveMinimum: 0
              type: number
          required:
          - field
          - range
          - measure
          - target
          - tolerance
          title: Fit
          type: object
        measures:
          items:
            enum:
            - particles
            - d_max_um
            - d_min_um
            - d_mean_number_um
            - d_mean_volume_um
            - packing_fraction_bulk
            - porosity_bulk
            - porosity_apparent
            - surface_height_mean_um
            - surface_roughness_um
            - segments_mean_porosity
            - coordination_mean
            - coordination_bulk
            - substrate_um
            - spread.phi_last
            - spread.gap_last_um
            - spread.gap_limit_um
            - spread.layers_to_95pct
          minItems: 1
          type: array
          uniqueItems: true
        seed_policy:
          default: common
          enum:
          - common
          - distinct
        seeds:
          default: 1
          description: 'Seeds a point: the base seed plus 0..k-1 (`common`).'
          minimum: 1
          type: integer
        vary:
          items:
            additionalProperties: false
            description: 'A varied field: its values, or a range of `steps` values from `from` to `to`.'
            oneOf:
            - required:
              - values
            - required:
              - from
              - to
              - steps
            properties:
              field:
                description: A JSON pointer to a numeric field of the base job, e.g. `/adhesion/gap_nm`; the second fraction of a two-component mixture follows the first (1 minus it).
                examples:
                - /adhesion/gap_nm
                - /box/layer_height_um
                - /psd/components/0/fraction
                pattern: ^/
                type: string
              from:
                type: number
              scale:
                default: linear
                description: How the values are spaced (a range) and how the figure's x axis is drawn.
                enum:
                - linear
                - log
              steps:
                minimum: 2
                type: integer
              to:
                type: number
              values:
                items:
                  type: number
                minItems: 1
                type: array
            required:
            - field
            title: Axis
            type: object
          maxItems: 2
          minItems: 1
          type: array
      required:
      - base
      title: Study
      type: object
    # END generated

    StudyStatus:
      type: object
      required: [studyID, processID, type, status, message, progress, jobs, created, updated, links]
      properties:
        studyID: {type: string}
        processID: {type: string, const: study}
        type: {type: string, enum: [study]}
        status: {type: string, enum: [accepted, running, successful, failed, dismissed]}
        message: {type: string}
        progress: {type: integer, minimum: 0, maximum: 100}
        jobs:
          description: Its jobs stored so far, by status.
          type: object
          additionalProperties: {type: integer}
        created: {type: string, format: date-time}
        updated: {type: string, format: date-time}
        links: {$ref: "#/components/schemas/Links"}
    StatusInfo:
      description: OGC API - Processes statusInfo, with powderbed's progress members.
      type: object
      required: [jobID, processID, type, status, message, progress, placed, total,
                 created, started, finished, updated, eta_s, seed, attempts, links]
      properties:
        jobID: {type: string, format: uuid}
        processID: {type: string, const: deposition}
        type: {type: string, const: process}
        status:
          type: string
          enum: [accepted, running, successful, failed, dismissed]
        message: {type: string}
        progress: {type: integer, minimum: 0, maximum: 100}
        placed: {type: integer, minimum: 0, description: Spheres placed so far.}
        total: {type: integer, minimum: 0, description: Spheres the job will drop.}
        total_is_estimate: {type: boolean}
        mean_height_um: {type: [number, "null"]}
        spheres_per_s: {type: [number, "null"]}
        created: {type: string, format: date-time}
        started: {type: [string, "null"], format: date-time}
        finished: {type: [string, "null"], format: date-time}
        updated: {type: string, format: date-time}
        eta_s: {type: [number, "null"], description: Seconds left at the current rate.}
        seed: {type: integer, minimum: 0, description: The effective seed (named or drawn).}
        attempts: {type: integer, minimum: 0, description: "Times the job was started; a job whose process keeps ending with the service's is failed after max_attempts."}
        expired:
          type: [string, "null"]
          format: date-time
          description: When the retention policy (`retention_hours`, `max_results_mb`) removed the job's result files; its results then answer 410. Null while they are kept.
        links: {$ref: "#/components/schemas/Links"}
    Event:
      description: |
        One Server-Sent Event of a job's stream (OpenAPI 3.2 `itemSchema`): `data` is JSON,
        a StatusInfo for `status` and the terminal events, a ProgressEvent for `progress`.
      type: object
      required: [event, id, data]
      properties:
        event: {type: string, enum: [status, progress, successful, failed, dismissed]}
        id: {type: string, pattern: "^[0-9]+$", description: The job's version.}
        data: {type: string, contentMediaType: application/json}
        retry: {type: integer, minimum: 0}
    ProgressEvent:
      description: Data of an SSE `progress` event.
      type: object
      required: [placed, total, progress]
      properties:
        placed: {type: integer, minimum: 0}
        total: {type: integer, minimum: 0}
        progress: {type: integer, minimum: 0, maximum: 100}
        mean_height_um: {type: [number, "null"]}
        spheres_per_s: {type: [number, "null"]}
        eta_s: {type: [number, "null"]}
    JobList:
      type: object
      required: [jobs, links]
      properties:
        jobs:
          type: array
          items: {$ref: "#/components/schemas/StatusInfo"}
        links: {$ref: "#/components/schemas/Links"}

    FigureList:
      type: object
      required: [jobID, figures, links]
      properties:
        jobID: {type: string, format: uuid}
        figures:
          type: array
          items:
            type: object
            required: [name, title, options, links]
            properties:
              name: {type: string, enum: [psd, view, section, porosity-x, porosity-z, surface, segments, layers]}
              title: {type: string}
              options:
                description: The query options that change this figure.
                type: array
                items: {type: string, enum: [color, azimuth, elevation, y]}
              links: {$ref: "#/components/schemas/Links"}
        links: {$ref: "#/components/schemas/Links"}
    Results:
      type: object
      required: [jobID, summary, links]
      properties:
        jobID: {type: string, format: uuid}
        summary: {$ref: "#/components/schemas/Summary"}
        links: {$ref: "#/components/schemas/Links"}
    Summary:
      description: The run summary, the CLI's summary.json.
      type: object
      required: [engine_version, seed, particles, elapsed_s, timings_s]
      properties:
        engine_version: {type: string}
        seed: {type: integer}
        particles: {type: integer}
        boundary: {type: string}
        porosity_bulk: {type: [number, "null"]}
        porosity_apparent: {type: [number, "null"]}
        surface_height_mean_um: {type: number}
        surface_roughness_um: {type: number}
        elapsed_s: {type: number, description: Seconds of the deposition.}
        timings_s:
          description: Wall-clock seconds of each phase of the job.
          type: object
          required: [deposition, analysis, write]
          properties:
            deposition: {type: number, minimum: 0}
            analysis: {type: number, minimum: 0}
            write: {type: number, minimum: 0, description: Every result file but summary.json.}
        spheres_per_s: {type: [number, "null"]}
        substrate_um:
          type: number
          description: |
            A spread job's final substrate in the machine's frame, micrometres (0 without
            melting); every `z` of the packing is measured from it. Absent for a poured bed.
        spread:
          description: A spread job's layers in brief (`results/layers` has them all). Absent for a poured bed.
          type: object
          required: [layers, phi_last, gap_last_um, gap_limit_um, layers_to_95pct, capped]
          properties:
            layers: {type: integer, minimum: 0, description: Layers spread.}
            phi_last: {type: number, description: "The mean `phi` of the last three layers (of all, when fewer)."}
            gap_last_um: {type: number, description: "The last layer's gap `h_k`: the effective layer thickness, micrometres."}
            gap_limit_um:
              type: [number, "null"]
              description: "`layer_um * solid_fraction / phi_last`, the gap the layers tend to with melting; null when `phi_last` is 0."
            layers_to_95pct:
              type: [integer, "null"]
              description: The first layer whose gap is within 5 % of `gap_limit_um`; null when none is, or without melting.
            capped: {type: boolean, description: "The job's `particles` ran out before the last layer was covered."}
    Layer:
      description: |
        One spread layer (docs/model.md 8): lengths in micrometres in the machine's frame;
        the size figures are of the layer's kept spheres (`d*`) and of its drops (`feed_d*`),
        by volume, null when there are none.
      type: object
      required: [layer, blade_um, substrate_um, gap_um, solid_um, phi, dropped, removed, released,
        kept, coverage, roughness_um, d10_um, d50_um, d90_um, feed_d10_um, feed_d50_um, feed_d90_um]
      properties:
        layer: {type: integer, minimum: 1}
        blade_um: {type: number}
        substrate_um: {type: number}
        gap_um: {type: number, description: "`h_n`, the gap between the substrate and the blade."}
        solid_um: {type: number, description: "`s_n`, the kept spheres' volume over the bed's area."}
        phi: {type: number, description: "`s_n / h_n`, the layer's own packing fraction."}
        dropped: {type: integer}
        removed: {type: integer}
        released: {type: integer}
        kept: {type: integer}
        coverage: {type: number}
        roughness_um: {type: number}
        d10_um: {type: [number, "null"]}
        d50_um: {type: [number, "null"]}
        d90_um: {type: [number, "null"]}
        feed_d10_um: {type: [number, "null"]}
        feed_d50_um: {type: [number, "null"]}
        feed_d90_um: {type: [number, "null"]}
    PackingJson:
      type: object
      required: [spheres]
      properties:
        substrate_um:
          type: number
          description: A spread bed's substrate in the machine's frame, micrometres; absent for a poured bed.
        spheres:
          type: array
          items:
            type: object
            required: [id, x_um, y_um, z_um]
            properties:
              id: {type: integer}
              x_um: {type: number}
              y_um: {type: number}
              z_um: {type: number}
              layer: {type: integer, minimum: 1, description: "A spread bed's layer of the sphere; absent for a poured bed."}

    LandingPage:
      type: object
      required: [title, links]
      properties:
        title: {type: string}
        description: {type: string}
        links: {$ref: "#/components/schemas/Links"}
    Conformance:
      type: object
      required: [conformsTo]
      properties:
        conformsTo:
          type: array
          items: {type: string}
    ProcessSummary:
      type: object
      required: [id, version, jobControlOptions, links]
      properties:
        id: {type: string}
        title: {type: string}
        description: {type: string}
        version: {type: string}
        jobControlOptions:
          type: array
          items: {type: string}
        outputTransmission:
          type: array
          items: {type: string}
        links: {$ref: "#/components/schemas/Links"}
    ProcessList:
      type: object
      required: [processes, links]
      properties:
        processes:
          type: array
          items: {$ref: "#/components/schemas/ProcessSummary"}
        links: {$ref: "#/components/schemas/Links"}
    Process:
      allOf:
        - $ref: "#/components/schemas/ProcessSummary"
        - type: object
          required: [inputs, outputs, jobSchema]
          properties:
            inputs:
              type: object
              additionalProperties:
                type: object
                required: [schema]
                properties:
                  title: {type: string}
                  schema: {type: object}
                  minOccurs: {type: integer}
                  maxOccurs: {type: integer}
            outputs: {type: object}
            jobSchema: {type: object, description: JSON Schema of a job.}
            studySchema: {type: object, description: "The study process's: JSON Schema of a study request."}

    PageShell:
      type: string
      description: |
        The web page's HTML shell (the same bytes for every page path; `Cache-Control:
        no-cache`): its ES modules read the API's JSON documents.
    Preview:
      type: object
      required: [valid, problems, psd, estimate]
      properties:
        valid: {type: boolean, description: "No problems: POST /jobs would accept the job."}
        problems:
          type: array
          items:
            type: object
            required: [pointer, detail]
            properties:
              pointer: {type: string}
              detail: {type: string}
        psd:
          description: The size distribution, when `psd` is valid on its own.
          oneOf:
            - type: "null"
            - type: object
              required: [d_min_um, d_max_um, mean_diameter_um, d_um, number_pct, volume_pct, number, volume]
              properties:
                d_min_um: {type: number}
                d_max_um: {type: number}
                mean_diameter_um: {type: number}
                d_um: {type: array, items: {type: number}, description: "121 diameters, evenly spaced."}
                number_pct: {type: array, items: {type: number}, description: "% of spheres at or below each diameter."}
                volume_pct: {type: array, items: {type: number}, description: "% of the volume at or below each diameter."}
                number: {$ref: "#/components/schemas/Quantiles"}
                volume: {$ref: "#/components/schemas/Quantiles"}
        estimate:
          description: Size and cost, when the job is valid apart from the memory and work limits.
          oneOf:
            - type: "null"
            - type: object
              required: [spheres, spheres_is_estimate, peak_memory_bytes, memory_limit_bytes, work_spheres, seconds, reference_spheres_per_s]
              properties:
                spheres: {type: integer, minimum: 1}
                spheres_is_estimate: {type: boolean}
                peak_memory_bytes: {type: integer}
                memory_limit_bytes: {type: integer}
                work_spheres: {type: number}
                seconds: {type: number}
                reference_spheres_per_s: {type: number}
    Quantiles:
      type: object
      required: [d10_um, d50_um, d90_um]
      properties:
        d10_um: {type: number}
        d50_um: {type: number}
        d90_um: {type: number}
    Health:
      type: object
      required: [status]
      properties:
        status: {type: string, const: ok}
    Ready:
      type: object
      required: [status, workers, busy, queued, database, replica, limits]
      properties:
        status: {type: string, const: ready}
        workers: {type: integer}
        busy: {type: integer}
        queued: {type: integer, description: "accepted jobs waiting in the store (every replica's)"}
        database: {type: string, enum: [sqlite, postgres]}
        replica: {type: string, description: "this process's name in the job store (replica_id)"}
        limits: {$ref: "#/components/schemas/ReadyLimits"}
    ReadyLimits:
      type: object
      description: |
        The job memory this replica admits, resolved at start-up. Under an address-space limit
        the service inherited (`ulimit -v`, systemd `LimitAS=`, `prlimit --as`, a container's
        rlimits), `max_job_memory_mb` is lowered so that a job and its process's headroom fit
        under it; a job whose estimate exceeds `max_job_memory_bytes` is refused with a 422
        naming its field.
      required: [max_job_memory_bytes, job_address_space_bytes, inherited_address_space_bytes, lowered_by_inherited_limit]
      properties:
        max_job_memory_bytes: {type: integer, description: "largest estimated peak memory of one job admitted, bytes"}
        job_address_space_bytes: {type: integer, description: "address-space limit of each job's process, bytes (never above the inherited one)"}
        inherited_address_space_bytes:
          type: [integer, "null"]
          description: "the hard address-space limit (RLIMIT_AS) the service inherited, bytes; null: unlimited"
        lowered_by_inherited_limit: {type: boolean, description: "whether max_job_memory_bytes is below the setting's because of the inherited limit"}
