openapi: 3.1.0
info:
  title: twinpath
  version: 0.1.0
  summary: Danger-aware path planning for construction-site robots.
  description: |
    Sessions hold a site (BIM geometry as obstacles), per-obstacle Beta beliefs
    about danger, and the potential field they weight. Post direct danger scores
    or prompts to fuse evidence; plan with Multi-Heuristic A* and compare with the
    A* baseline; render cost maps.

    Every error is RFC 9457 `application/problem+json` with a stable `code`.
    When the server has API keys (`TWINPATH_API_KEYS`), `/v1/*` needs
    `Authorization: Bearer <key>`; `/healthz`, `/openapi.yaml` and `/metrics`
    stay open.
  license:
    name: MIT OR Apache-2.0
servers:
  - url: http://127.0.0.1:8080
security:
  - {}
  - bearer: []
tags:
  - name: operations
  - name: sessions
  - name: evidence
  - name: planning
  - name: maps
  - name: live
  - name: viewer

paths:
  /:
    get:
      tags: [viewer]
      operationId: viewer
      summary: The viewer, a page for people.
      description: |
        A browser client of this API, embedded in the binary: pick or create a
        session, upload a site, see it drawn to scale with each obstacle coloured
        by its posterior mean, tap a start and a goal to plan (with the A*
        baseline beside it), fuse prompts, retract readings, and watch every
        change live through the event stream. `/?session=<id>` opens a session,
        `&start=x,y&goal=x,y` plans at once. The page itself needs no key; it
        asks for one and sends it as `Authorization: Bearer` on its `/v1` calls.
        Served with `Content-Security-Policy: default-src 'self'` (nothing from
        elsewhere, no inline code).
      security: [{}]
      responses:
        "200":
          description: The viewer's page.
          headers:
            Content-Security-Policy:
              schema: {type: string}
              description: "`default-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'`."
          content:
            text/html:
              schema: {type: string}
  /viewer/{name}:
    get:
      tags: [viewer]
      operationId: viewerAsset
      summary: A file of the viewer (its script modules, style sheet and icon).
      security: [{}]
      parameters:
        - name: name
          in: path
          required: true
          schema: {type: string, enum: [index.html, viewer.css, viewer.js, api.js, map.js, icon.svg]}
      responses:
        "200":
          description: The file.
          content:
            text/html:
              schema: {type: string}
            text/css:
              schema: {type: string}
            text/javascript:
              schema: {type: string}
            image/svg+xml:
              schema: {type: string}
        "404":
          description: "`not_found`: the viewer has no such file."
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
  /healthz:
    get:
      tags: [operations]
      operationId: healthz
      summary: Liveness.
      security: [{}]
      responses:
        "200":
          description: The service is up.
          content:
            application/json:
              schema:
                type: object
                required: [status]
                properties:
                  status: {const: ok}
  /openapi.yaml:
    get:
      tags: [operations]
      operationId: openapi
      summary: This document.
      security: [{}]
      responses:
        "200":
          description: The contract.
          content:
            application/yaml:
              schema: {type: string}
  /metrics:
    get:
      tags: [operations]
      operationId: metrics
      summary: Prometheus metrics.
      description: |
        `twinpath_http_requests_total{method,route,status}`,
        `twinpath_http_request_duration_seconds{method,route}`,
        `twinpath_plans_total{algorithm}`, `twinpath_plan_expansions`,
        `twinpath_sensor_calls_total{sensor}`, `twinpath_sensor_failures_total{sensor}`,
        `twinpath_sessions`, and with a data directory `twinpath_journal_append_seconds` (histogram: one append, flush included under `always`) and `twinpath_journal_flush_failures_total`.
      security: [{}]
      responses:
        "200":
          description: Prometheus text exposition format.
          content:
            text/plain:
              schema: {type: string}

  /v1/sessions:
    get:
      tags: [sessions]
      operationId: listSessions
      summary: Every session a page at a time, newest first.
      description: |
        Each session as `GET /v1/sessions/{id}` reports it: name, creation time,
        settings, site summary (or null) and observation count. Newest first, by
        creation time then id. Cursor pagination: unless it is the last page,
        the answer's `next` is the path of the page after it, also sent as
        `Link: <next>; rel="next"`; follow it until there is no `next`.
        Sessions created meanwhile are not on later pages (they are newer than
        the cursor); deleted ones are simply not there. Listing does not count
        as using a session: no idle time is reset.
      parameters:
        - name: limit
          in: query
          required: false
          schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
          description: Most sessions in the page (at most `TWINPATH_MAX_PAGE_SIZE`, default 1,000); out of range is 422 `invalid_value`, not a number 400 `malformed_query`.
        - name: after
          in: query
          required: false
          schema: {type: string}
          description: 'A cursor from a `next` link (`{created_at},{id}` of the last session seen); the page starts after that session. Not of that form: 400 `malformed_query`.'
      responses:
        "200":
          description: A page of the sessions.
          headers:
            Link:
              schema: {type: string}
              description: '`<next>; rel="next"`, unless this is the last page.'
          content:
            application/json:
              schema:
                type: object
                required: [sessions]
                properties:
                  sessions:
                    type: array
                    items: {$ref: "#/components/schemas/Session"}
                  next:
                    type: string
                    description: 'The path of the next page, e.g. `/v1/sessions?after=2026-05-04T10:00:00.000Z,3f1c…&limit=100`; absent on the last page.'
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}
    post:
      tags: [sessions]
      operationId: createSession
      summary: Create a session, optionally with settings and a site.
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: false
        content:
          application/json:
            schema: {$ref: "#/components/schemas/SessionCreate"}
      responses:
        "201":
          description: Created (or, for a repeated Idempotency-Key, the first answer again).
          headers:
            Location:
              schema: {type: string}
              description: The session's URL.
            Idempotent-Replayed:
              schema: {type: string, enum: ["true"]}
              description: Present when this answer repeats the first one for its Idempotency-Key.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}
        "429":
          description: "`session_limit`: the server holds its limit of sessions (`TWINPATH_MAX_SESSIONS`); delete one or wait for idle ones to expire."
          headers:
            Retry-After:
              schema: {type: integer, minimum: 1}
              description: Seconds until idle sessions are next swept (60), after which a retry may find room.
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}

  /v1/sessions/{id}:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [sessions]
      operationId: readSession
      summary: Read a session.
      responses:
        "200":
          description: The session.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "503": {$ref: "#/components/responses/Timeout"}
        "409": {$ref: "#/components/responses/NotCaughtUp"}
    delete:
      tags: [sessions]
      operationId: deleteSession
      summary: Delete a session.
      responses:
        "204": {description: Deleted.}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "503": {$ref: "#/components/responses/Timeout"}
        "409": {$ref: "#/components/responses/NotCaughtUp"}

  /v1/sessions/{id}/site:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    put:
      tags: [sessions]
      operationId: uploadSite
      summary: Upload or replace the site.
      description: |
        Native site JSON (`application/json`), a GeoJSON FeatureCollection
        (`application/geo+json`), an IFC file (`model/ifc`,
        `application/x-step`; a bad one is 422 `invalid_ifc`), or a Nav2 map as a base occupancy layer,
        alone or under semantic obstacles (`application/zip` or
        `multipart/form-data`), by `Content-Type` or by the `format` query.
        A bad map is 422 `invalid_map`; a broken multipart body 400
        `malformed_multipart`.
        The observation history is kept and replayed onto the new site for
        every obstacle id the new site still has.
      parameters:
        - name: format
          in: query
          description: The body's format, for clients that cannot set Content-Type; wins over it.
          schema: {type: string, enum: [native, geojson, nav2, ifc]}
        - name: resolution
          in: query
          description: Cell size in metres; wins over the document's.
          schema: {type: number, exclusiveMinimum: 0}
        - name: robot_radius
          in: query
          description: Robot radius in metres; wins over the document's.
          schema: {type: number, minimum: 0}
        - name: storey
          in: query
          description: "IFC: the storey to cut, by name or elevation in metres; by default the one nearest 0 that holds elements."
          schema: {type: string}
        - name: band_low
          in: query
          description: "IFC: bottom of the robot's height band above the storey, metres (default 0.05)."
          schema: {type: number}
        - name: band_high
          in: query
          description: "IFC: top of the band, metres (default 1.8)."
          schema: {type: number}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/Site"}
          application/geo+json:
            schema: {$ref: "#/components/schemas/SiteGeoJson"}
          model/ifc:
            schema:
              type: string
              format: binary
              description: "An IFC2X3 or IFC4 STEP file (also as application/x-step)."
          application/zip:
            schema:
              type: string
              format: binary
              description: "A Nav2 map: its YAML (map.yaml, or the only .yaml), the image it names (PGM or PNG), and optionally a site of semantic obstacles over it (a .json or .geojson)."
          multipart/form-data:
            schema:
              type: object
              required: [map, image]
              properties:
                map: {type: string, description: The Nav2 map YAML.}
                image: {type: string, format: binary, description: The PGM or PNG it names.}
                site: {type: string, description: Native site JSON or GeoJSON of obstacles over the map.}
      responses:
        "200":
          description: The site as read.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SiteUploaded"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "415":
          description: "`unsupported_media_type`: not native JSON, GeoJSON, IFC or a Nav2 map."
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}
        "409": {$ref: "#/components/responses/NotCaughtUp"}

  /v1/sessions/{id}/site.geojson:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [sessions]
      operationId: exportSiteGeoJson
      summary: The site as GeoJSON, each obstacle with its current belief.
      description: |
        A FeatureCollection that `PUT .../site` reads back as the same site:
        rectangles as their corners, circles as 128-vertex polygons;
        properties `id`, `family`, `name`, `description`, `kind`, `gain` (the
        base gain λ⁰), `prior`, and the current `alpha`, `beta`, `mean` and
        `current_gain`.
      responses:
        "200":
          description: The site.
          content:
            application/geo+json:
              schema: {$ref: "#/components/schemas/SiteGeoJson"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "503": {$ref: "#/components/responses/Timeout"}

  /v1/sessions/{id}/nav2/map.yaml:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [maps]
      operationId: nav2MapYaml
      summary: The grid as a Nav2 map server YAML, naming map.pgm.
      responses:
        "200":
          description: "`image`, `mode: trinary`, `resolution`, `origin` (the lower-left pixel), `negate`, `occupied_thresh`, `free_thresh`."
          content:
            application/yaml:
              schema: {type: string}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "503": {$ref: "#/components/responses/Timeout"}

  /v1/sessions/{id}/nav2/map.pgm:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [maps]
      operationId: nav2MapPgm
      summary: "The cells the solid footprints cover, as a trinary PGM (0 occupied, 254 free), first row the largest y; no robot radius: Nav2's inflation layer adds it."
      responses:
        "200":
          description: A binary (P5) PGM, one pixel per cell.
          content:
            image/x-portable-graymap:
              schema: {type: string, format: binary}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "503": {$ref: "#/components/responses/Timeout"}

  /v1/sessions/{id}/nav2/costmap.pgm:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [maps]
      operationId: nav2CostmapPgm
      summary: The cost field on Nav2's costmap scale (0 free, 1-252 graded by the potential, 254 lethal).
      responses:
        "200":
          description: A binary (P5) PGM, one pixel per cell, first row the largest y.
          content:
            image/x-portable-graymap:
              schema: {type: string, format: binary}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "503": {$ref: "#/components/responses/Timeout"}

  /v1/sessions/{id}/obstacles:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [evidence]
      operationId: listObstacles
      summary: Every obstacle with its belief and gain.
      responses:
        "200":
          description: The obstacles, in site order.
          content:
            application/json:
              schema:
                type: object
                required: [obstacles]
                properties:
                  obstacles:
                    type: array
                    items: {$ref: "#/components/schemas/Obstacle"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "503": {$ref: "#/components/responses/Timeout"}

  /v1/sessions/{id}/observations:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    post:
      tags: [evidence]
      operationId: postScores
      summary: Fuse direct danger scores.
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/DirectScores"}
      responses:
        "201":
          description: Fused (or, for a repeated Idempotency-Key, the first answer again).
          headers:
            Location:
              schema: {type: string}
            Idempotent-Replayed:
              schema: {type: string, enum: ["true"]}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Observation"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}
    get:
      tags: [evidence]
      operationId: listObservations
      summary: The history a page at a time, oldest first, prompts and direct scores alike.
      description: |
        Cursor pagination: a page holds at most `limit` observations whose ids
        follow `after` (the id of the last observation seen; 0 or absent: from
        the start). Unless it is the last page, the answer's `next` is the path
        of the page after it, also sent as `Link: <next>; rel="next"`; follow it
        until there is no `next`. Observations retracted meanwhile are simply
        not there, new ones come at the end: each observation held is seen
        once. A page is copied alone, never the whole history.
      parameters:
        - name: limit
          in: query
          required: false
          schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
          description: Most observations in the page (at most `TWINPATH_MAX_PAGE_SIZE`, default 1,000); out of range is 422 `invalid_value`, not a number 400 `malformed_query`.
        - name: after
          in: query
          required: false
          schema: {type: integer, minimum: 0, default: 0}
          description: The id of the last observation seen; the page starts after it.
      responses:
        "200":
          description: A page of the history.
          headers:
            Link:
              schema: {type: string}
              description: '`<next>; rel="next"`, unless this is the last page.'
          content:
            application/json:
              schema:
                type: object
                required: [observations]
                properties:
                  observations:
                    type: array
                    items: {$ref: "#/components/schemas/Observation"}
                  next:
                    type: string
                    description: 'The path of the next page, e.g. `/v1/sessions/{id}/observations?after=123&limit=100`; absent on the last page.'
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}
        "409": {$ref: "#/components/responses/NotCaughtUp"}

  /v1/sessions/{id}/observations/{oid}:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
      - name: oid
        in: path
        required: true
        schema: {type: string}
        description: Observation id (an integer).
    delete:
      tags: [evidence]
      operationId: retractObservation
      summary: Retract one observation exactly.
      responses:
        "204": {description: Retracted; every belief is as if it had never been fused.}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "503": {$ref: "#/components/responses/Timeout"}
        "409": {$ref: "#/components/responses/NotCaughtUp"}

  /v1/sessions/{id}/prompts:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    post:
      tags: [evidence]
      operationId: postPrompt
      summary: Ask a danger sensor about a site prompt and fuse its reading.
      description: With an `Idempotency-Key`, a retry (even one sent while the first is still with the sensor) waits for the first and answers it again; the sensor is called once.
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/PromptRequest"}
      responses:
        "201":
          description: Read and fused (or, for a repeated Idempotency-Key, the first answer again).
          headers:
            Location:
              schema: {type: string}
            Idempotent-Replayed:
              schema: {type: string, enum: ["true"]}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Observation"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "422": {$ref: "#/components/responses/Invalid"}
        "502":
          description: "`sensor_unavailable` (the model server could not be reached, or kept answering 429 or 5xx until the retries ran out, or refused the request) or `sensor_bad_answer` (it answered with no readable scores: no JSON, a score that is not a number, a refusal, output cut off at the token limit). No belief changed."
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "503": {$ref: "#/components/responses/Timeout"}
        "504":
          description: "`sensor_timeout`: every attempt outlasted the sensor's time limit; no belief changed."
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}

  /v1/sessions/{id}/plans:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    post:
      tags: [planning]
      operationId: plan
      summary: Plan a path, with its metrics and optionally the A* baseline.
      parameters:
        - name: format
          in: query
          description: "`geojson` answers a FeatureCollection of LineStrings (the plan, then the baseline) for dashboards."
          schema: {type: string, enum: [json, geojson], default: json}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/PlanRequest"}
      responses:
        "200":
          description: The path.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/PlanAnswer"}
            application/geo+json:
              schema: {$ref: "#/components/schemas/PlanGeoJson"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}

  /v1/sessions/{id}/costmap.png:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [planning]
      operationId: costmap
      summary: A cost-map layer as PNG, north up, optionally with paths drawn.
      description: |
        One pixel per cell times `scale`. With `start` and `goal`, the planned
        path (blue) and the A* baseline (black) are drawn. The colour scale's
        ends are in the `X-Twinpath-Scale-Min`/`-Max` headers and the PNG's text
        chunks `twinpath:scale_min`/`twinpath:scale_max`.
      parameters:
        - name: layer
          in: query
          schema: {type: string, enum: [occupancy, distance, repulsive, combined], default: combined}
        - name: scale
          in: query
          schema: {type: integer, minimum: 1, maximum: 32, default: 1}
        - name: start
          in: query
          schema: {type: string, examples: ["7.8,11.25"]}
          description: "X,Y in metres; with `goal`."
        - name: goal
          in: query
          schema: {type: string, examples: ["11.86,11.66"]}
          description: "X,Y in metres; with `start`."
      responses:
        "200":
          description: The image.
          headers:
            X-Twinpath-Scale-Min: {schema: {type: string}}
            X-Twinpath-Scale-Max: {schema: {type: string}}
          content:
            image/png:
              schema: {type: string, contentEncoding: binary}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}

  /v1/sessions/{id}/events:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [live]
      operationId: sessionEvents
      summary: The session's changes, live, as server-sent events.
      description: |
        A `text/event-stream` (WHATWG HTML §9.2) that stays open: one event per
        change committed to the session, in the order they were made, from the
        moment the stream opens. Open it first, then read the state, and no
        change is missed. Event types and their `data` (JSON):

        - `observation`: an observation was fused (a prompt or direct scores);
          the data is the observation, as its POST answered.
        - `retraction`: an observation was retracted; `{"id": <its id>}`.
        - `site`: the site was uploaded or replaced; `{"site": SiteSummary,
          "replayed": n}` (observations replayed onto it).
        - `deleted`: the session was deleted (or expired); `{"id": <session
          id>}`. The last event: the stream ends after it.
        - `reset`: sent first when `Last-Event-ID` names an event no longer
          kept (the session keeps its newest `TWINPATH_EVENTS_REPLAY` events,
          default 128), one from before a restart, or one of another session;
          `{"detail": ...}`. What was missed is gone: read the state again.
          Its `id` is the newest event's, so the stream goes on from there.

        Every event has an `id`; send the last one seen back as the
        `Last-Event-ID` header (as `EventSource` does by itself) and the stream
        resumes after it with no gap. Ids are opaque (`{stream}-{n}`). Ageing
        evidence (a `half_life_s`) changes beliefs with time, not by events.

        The stream opens with a comment and `retry: 2000`; a quiet stream sends
        a comment line (`: heartbeat`) every `TWINPATH_EVENTS_HEARTBEAT_SECS`
        (default 15, at most half of `TWINPATH_KEEP_ALIVE_SECS`), which keeps
        the connection open. It ends when the server shuts down; reconnect with
        the last id. An open stream keeps its session from expiring. At most
        `TWINPATH_EVENTS_MAX_SUBSCRIBERS` streams (default 16) are open on one
        session at once; past it 503 `too_many_subscribers`.

        Same keys as all of `/v1`: a browser reads the stream with `fetch`, the
        key in the `Authorization` header, never in the URL.
      parameters:
        - name: Last-Event-ID
          in: header
          required: false
          schema: {type: string}
          description: The `id` of the last event seen; the stream resumes after it.
      responses:
        "200":
          description: The stream, open until the session is deleted or the server stops.
          content:
            text/event-stream:
              schema:
                description: 'One event of the stream (comment lines, the heartbeats, are not events), e.g. `id: 3f2a9c0b17de-4`, `event: observation`, `data: {...}`, then a blank line. `data` is JSON, by `event`.'
                type: object
                required: [event, id, data]
                properties:
                  id: {type: string, description: "Send the last one seen back as `Last-Event-ID`."}
                  retry: {type: integer, minimum: 0}
                  event: {type: string, enum: [observation, retraction, site, deleted, reset]}
                  data: {type: string, contentMediaType: application/json}
                oneOf:
                  - properties:
                      event: {const: observation}
                      data: {contentSchema: {$ref: "#/components/schemas/Observation"}}
                  - properties:
                      event: {const: retraction}
                      data: {contentSchema: {$ref: "#/components/schemas/RetractionEvent"}}
                  - properties:
                      event: {const: site}
                      data: {contentSchema: {$ref: "#/components/schemas/SiteEvent"}}
                  - properties:
                      event: {const: deleted}
                      data: {contentSchema: {$ref: "#/components/schemas/DeletedEvent"}}
                  - properties:
                      event: {const: reset}
                      data: {contentSchema: {$ref: "#/components/schemas/ResetEvent"}}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "503":
          description: "`too_many_subscribers`: the session has `TWINPATH_EVENTS_MAX_SUBSCRIBERS` streams open; a place frees when one closes (a client gone without closing is noticed at its next heartbeat). Or `timeout`, `overloaded`."
          headers:
            Retry-After:
              description: Seconds to wait before retrying (one heartbeat period).
              schema: {type: integer, minimum: 1}
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "409": {$ref: "#/components/responses/NotCaughtUp"}

components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer

  parameters:
    SessionId:
      name: id
      in: path
      required: true
      schema: {type: string}
      description: Session id.
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      required: false
      schema: {type: string, minLength: 1, maxLength: 255, pattern: "^[!-~]+$"}
      description: |
        A client-chosen key naming this request (method, path and body). A repeat
        with the same key and request answers the first answer (status and body)
        and changes nothing, waiting if the first is still running; the same key
        with another request is 422 `idempotency_key_reused`. Answers that changed
        state are remembered per session (per server for session creation) for
        `TWINPATH_IDEMPOTENCY_TTL_SECS` (24 h), at most
        `TWINPATH_IDEMPOTENCY_MAX_KEYS`, and survive a restart with a data
        directory. A request that fails changed nothing; its key is released.
        A key that is empty, longer than 255 or not visible ASCII is 400
        `invalid_idempotency_key`.
    MinSeq:
      name: min_seq
      in: query
      required: false
      schema: {type: integer, minimum: 0, format: int64}
      description: |
        Answer only once this replica has applied the session's change with
        this sequence (the `X-Twinpath-Seq` of an earlier answer, from any
        replica): a client that wrote on one replica and reads on another
        sees its write. Waits at most `TWINPATH_MIN_SEQ_WAIT_MS` (2 s), then
        409 `not_caught_up`. Every answer about a session carries
        `X-Twinpath-Seq`, the session's sequence when it was sent; with
        `--store nats://...`, while NATS is out of reach, reads also carry
        `X-Twinpath-Stale-Seconds`.

  responses:
    NotCaughtUp:
      description: "`not_caught_up`: the request asked for `min_seq`, and this replica had not applied that change of the session within `TWINPATH_MIN_SEQ_WAIT_MS` (alone, without `--store`, it is answered at once). Nothing was done; `Retry-After: 1`: retry, here or on the replica that answered the write."
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Malformed:
      description: "`malformed_json` (the body is not the JSON this route takes; `pointer` names the field), `malformed_query` or `invalid_idempotency_key`."
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Unauthorized:
      description: "`unauthorized`: missing or wrong API key."
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    NotFound:
      description: "`unknown_session`, `unknown_observation` or `not_found`."
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    NoSite:
      description: "`no_site`: the session has no site yet. Or `not_caught_up`: the request asked for `min_seq`, and this replica had not applied that change of the session within `TWINPATH_MIN_SEQ_WAIT_MS` (at once without `--store`); nothing was done, `Retry-After: 1`."
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    TooLarge:
      description: "`payload_too_large` (body over `TWINPATH_MAX_BODY_BYTES`) or `prompt_too_long` (over `TWINPATH_MAX_PROMPT_BYTES`)."
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Invalid:
      description: |
        Well-formed but not acceptable: `invalid_value` (a score of 1.5, trust −1,
        w1 < 1), `invalid_site` (naming the obstacle or field), `grid_too_large`,
        `too_many_obstacles`, `unknown_obstacle`, `start_outside`, `goal_outside`,
        `start_blocked`, `goal_blocked`, `no_path`, `empty_prompt`, `image_too_large`,
        `sensor_not_configured`, `idempotency_key_reused`, `history_full` (the
        session holds `TWINPATH_MAX_OBSERVATIONS` observations: retract some or
        start a new session).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Timeout:
      description: "`timeout` (the request took longer than `TWINPATH_REQUEST_TIMEOUT_SECS`; its work was cancelled), `overloaded` (the work queue, the session's half of it, or the render memory budget is full; nothing was done: retry after `Retry-After` seconds) or `storage_unavailable` (with a data directory, the change could not be written to disk and was not made)."
      headers:
        Retry-After:
          description: "With `overloaded`: seconds to wait before retrying."
          schema: {type: integer, minimum: 1}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}

  schemas:
    Problem:
      type: object
      description: RFC 9457 problem details.
      required: [type, title, status, detail, code]
      properties:
        type: {type: string}
        title: {type: string}
        status: {type: integer}
        detail: {type: string}
        code:
          type: string
          description: Stable machine code; the README's error table says when each is answered.
          enum:
            - malformed_json
            - malformed_query
            - bad_request
            - malformed_multipart
            - invalid_idempotency_key
            - unauthorized
            - unknown_session
            - unknown_observation
            - not_found
            - method_not_allowed
            - no_site
            - not_caught_up
            - payload_too_large
            - prompt_too_long
            - unsupported_media_type
            - invalid_ifc
            - invalid_map
            - invalid_value
            - invalid_site
            - grid_too_large
            - too_many_obstacles
            - unknown_obstacle
            - start_outside
            - goal_outside
            - start_blocked
            - goal_blocked
            - no_path
            - empty_prompt
            - image_too_large
            - sensor_not_configured
            - idempotency_key_reused
            - history_full
            - session_limit
            - sensor_unavailable
            - sensor_bad_answer
            - timeout
            - overloaded
            - too_many_subscribers
            - storage_unavailable
            - sensor_timeout
            - internal
        pointer:
          type: string
          description: JSON path of the fault in the request body.

    Prior:
      type: object
      required: [alpha, beta]
      additionalProperties: false
      properties:
        alpha: {type: number, minimum: 0.001, maximum: 1000000}
        beta: {type: number, minimum: 0.001, maximum: 1000000}

    Algorithm:
      type: string
      enum: [mha, astar, dijkstra]
    CostModel:
      type: string
      enum: [per_metre, per_cell]
    Heuristic:
      type: string
      enum: [guided, potential]
      description: "MHA*'s informed heuristic: guided h1 = h0 + F (goal-directed, the default) or potential h1 = F (the paper's). Either keeps the w1·w2 bound."
    Connectivity:
      type: integer
      enum: [4, 8]

    Settings:
      type: object
      required: [trust, prior, algorithm, gamma, w1, w2, heuristic, cost_model, connectivity, influence_radius, half_life_s]
      properties:
        trust: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        prior: {$ref: "#/components/schemas/Prior"}
        algorithm: {$ref: "#/components/schemas/Algorithm"}
        gamma: {type: number, minimum: 0}
        w1: {type: number, minimum: 1}
        w2: {type: number, minimum: 1}
        heuristic: {$ref: "#/components/schemas/Heuristic"}
        cost_model: {$ref: "#/components/schemas/CostModel"}
        connectivity: {$ref: "#/components/schemas/Connectivity"}
        influence_radius: {type: number, exclusiveMinimum: 0}
        half_life_s: {type: [number, "null"], exclusiveMinimum: 0, description: "Half-life of readings that name none, seconds; null: evidence never ages."}

    SettingsPatch:
      type: object
      additionalProperties: false
      description: "Defaults: trust 5, prior Beta(1,1), algorithm mha, gamma 3, w1 1, w2 2, heuristic guided, cost_model per_metre, connectivity 8, influence_radius 0.6, no half_life_s (evidence never ages)."
      properties:
        trust: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        prior: {$ref: "#/components/schemas/Prior"}
        algorithm: {$ref: "#/components/schemas/Algorithm"}
        gamma: {type: number, minimum: 0}
        w1: {type: number, minimum: 1}
        w2: {type: number, minimum: 1}
        heuristic: {$ref: "#/components/schemas/Heuristic"}
        cost_model: {$ref: "#/components/schemas/CostModel"}
        connectivity: {$ref: "#/components/schemas/Connectivity"}
        influence_radius: {type: number, exclusiveMinimum: 0}
        half_life_s: {type: number, exclusiveMinimum: 0, maximum: 3200000000, description: "Readings that name no half-life weigh N·2^(−age/half_life_s)."}

    SessionCreate:
      type: object
      additionalProperties: false
      properties:
        name: {type: string}
        settings: {$ref: "#/components/schemas/SettingsPatch"}
        site: {$ref: "#/components/schemas/Site"}

    Session:
      type: object
      required: [id, name, created_at, settings, site, observations]
      properties:
        id: {type: string}
        name: {type: [string, "null"]}
        created_at: {type: string, format: date-time}
        settings: {$ref: "#/components/schemas/Settings"}
        site:
          oneOf:
            - type: "null"
            - $ref: "#/components/schemas/SiteSummary"
        observations:
          type: integer
          minimum: 0
          description: Observations in the history.

    SiteEvent:
      type: object
      description: "`data` of a `site` event."
      required: [site, replayed]
      properties:
        site: {$ref: "#/components/schemas/SiteSummary"}
        replayed: {type: integer, minimum: 0, description: Observations replayed onto the new site.}
    RetractionEvent:
      type: object
      description: "`data` of a `retraction` event."
      required: [id]
      properties:
        id: {type: integer, minimum: 1, description: The observation retracted.}
    DeletedEvent:
      type: object
      description: "`data` of a `deleted` event, the last of a stream."
      required: [id]
      properties:
        id: {type: string, description: The session.}
    ResetEvent:
      type: object
      description: "`data` of a `reset` event: events were missed; read the state again."
      required: [detail]
      properties:
        detail: {type: string}

    Position:
      type: array
      items: {type: number}
      minItems: 2
      maxItems: 2
    Ring:
      type: array
      items: {$ref: "#/components/schemas/Position"}
      minItems: 3

    Footprint:
      description: GeoJSON Polygon/MultiPolygon in site metres, or a Rectangle or Circle shorthand.
      oneOf:
        - type: object
          required: [type, center, size]
          additionalProperties: false
          properties:
            type: {const: Rectangle}
            center: {$ref: "#/components/schemas/Position"}
            size: {$ref: "#/components/schemas/Position"}
            angle_deg: {type: number, default: 0}
        - type: object
          required: [type, center, radius]
          additionalProperties: false
          properties:
            type: {const: Circle}
            center: {$ref: "#/components/schemas/Position"}
            radius: {type: number, exclusiveMinimum: 0}
        - type: object
          required: [type, coordinates]
          additionalProperties: false
          properties:
            type: {const: Polygon}
            coordinates:
              type: array
              minItems: 1
              items: {$ref: "#/components/schemas/Ring"}
        - type: object
          required: [type, coordinates]
          additionalProperties: false
          properties:
            type: {const: MultiPolygon}
            coordinates:
              type: array
              minItems: 1
              items:
                type: array
                minItems: 1
                items: {$ref: "#/components/schemas/Ring"}

    ObstacleInput:
      type: object
      required: [id, family, footprint]
      additionalProperties: false
      properties:
        id: {type: string, minLength: 1}
        family: {type: string}
        name: {type: string}
        description: {type: string}
        ifc_class: {type: string, description: "The IFC class it was imported as, e.g. IfcWallStandardCase."}
        kind: {type: string, enum: [solid, zone], default: solid}
        gain: {type: number, minimum: 0, default: 1}
        prior: {$ref: "#/components/schemas/Prior"}
        footprint: {$ref: "#/components/schemas/Footprint"}

    Site:
      type: object
      description: Native site JSON (design.md). `bounds` defaults to the obstacles' extent plus 1 m.
      required: [obstacles]
      additionalProperties: false
      properties:
        name: {type: string}
        resolution: {type: number, exclusiveMinimum: 0, default: 0.05}
        robot_radius: {type: number, minimum: 0, default: 0.15}
        bounds:
          type: object
          required: [min, max]
          additionalProperties: false
          properties:
            min: {$ref: "#/components/schemas/Position"}
            max: {$ref: "#/components/schemas/Position"}
        obstacles:
          type: array
          items: {$ref: "#/components/schemas/ObstacleInput"}

    SiteSummary:
      type: object
      required: [name, resolution, robot_radius, bounds, grid, obstacles, blocked_cells]
      properties:
        name: {type: string}
        resolution: {type: number}
        robot_radius: {type: number}
        bounds:
          type: object
          required: [min, max]
          properties:
            min: {$ref: "#/components/schemas/Position"}
            max: {$ref: "#/components/schemas/Position"}
        grid:
          type: object
          required: [width, height, cells]
          properties:
            width: {type: integer, minimum: 1}
            height: {type: integer, minimum: 1}
            cells: {type: integer, minimum: 1}
        obstacles: {type: integer, minimum: 0}
        blocked_cells: {type: integer, minimum: 0}

    SiteUploaded:
      allOf:
        - $ref: "#/components/schemas/SiteSummary"
        - type: object
          required: [replayed]
          properties:
            replayed:
              type: integer
              minimum: 0
              description: Observations replayed onto the new site.
            ifc:
              type: object
              description: "An IFC upload's storeys, the one cut, elements whose geometry could not be cut (by GlobalId), and how many had no part in the band."
              required: [storey, storeys, warnings, outside_band]
              properties:
                storey: {oneOf: [{type: "null"}, {$ref: "#/components/schemas/IfcStorey"}]}
                storeys:
                  type: array
                  items: {$ref: "#/components/schemas/IfcStorey"}
                warnings:
                  type: array
                  items:
                    type: object
                    required: [global_id, class, reason]
                    properties:
                      global_id: {type: string}
                      class: {type: string}
                      reason: {type: string}
                outside_band: {type: integer, minimum: 0}

    IfcStorey:
      type: object
      required: [name, elevation, elements]
      properties:
        name: {type: string}
        elevation: {type: number}
        elements: {type: integer, minimum: 0}

    Obstacle:
      type: object
      required: [id, family, name, description, ifc_class, kind, base_gain, alpha, beta, mean, variance, credible_interval_90, gain]
      properties:
        id: {type: string}
        family: {type: string}
        name: {type: string}
        description: {type: [string, "null"]}
        ifc_class: {type: [string, "null"], description: "The IFC class it was imported as; null for other sources."}
        kind: {type: string, enum: [solid, zone]}
        base_gain: {type: number, minimum: 0}
        alpha: {type: number, exclusiveMinimum: 0}
        beta: {type: number, exclusiveMinimum: 0}
        mean: {type: number, minimum: 0, maximum: 1}
        variance: {type: number, minimum: 0}
        credible_interval_90:
          type: array
          items: {type: number, minimum: 0, maximum: 1}
          minItems: 2
          maxItems: 2
        gain: {type: number, minimum: 0, description: "λ = mean · base_gain"}

    DirectScores:
      type: object
      required: [scores]
      additionalProperties: false
      properties:
        scores:
          type: object
          description: Danger score in [0, 1] per obstacle id.
          minProperties: 1
          additionalProperties: {type: number, minimum: 0, maximum: 1}
        trust: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        half_life_s: {type: [number, "null"], exclusiveMinimum: 0, maximum: 3200000000, description: "This reading's half-life, seconds (else the session's)."}
        source: {type: string}

    PromptRequest:
      type: object
      required: [text]
      additionalProperties: false
      properties:
        text: {type: string, minLength: 1}
        trust: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        sensor: {type: string, enum: [lexicon, llm]}
        samples: {type: integer, minimum: 1, maximum: 16}
        half_life_s: {type: [number, "null"], exclusiveMinimum: 0, maximum: 3200000000, description: "This reading's half-life, seconds (else the session's)."}
        source: {type: string}

    BeliefSnapshot:
      type: object
      required: [alpha, beta, mean]
      properties:
        alpha: {type: number}
        beta: {type: number}
        mean: {type: number, minimum: 0, maximum: 1}

    Observation:
      type: object
      required: [id, kind, text, sensor, source, trust, scores, updates, ignored, missing, created_at]
      properties:
        id: {type: integer, minimum: 1}
        kind: {type: string, enum: [scores, prompt]}
        text: {type: [string, "null"]}
        sensor: {type: string, description: "`direct` for posted scores, else the sensor's name."}
        source: {type: [string, "null"]}
        trust: {type: number}
        half_life_s: {type: number, exclusiveMinimum: 0, description: "Present when the reading ages: it weighs N·2^(−age/half_life_s). `updates` show its effect at age 0."}
        scores:
          type: object
          additionalProperties: {type: number, minimum: 0, maximum: 1}
        score_sd:
          type: object
          additionalProperties: {type: number, minimum: 0}
        updates:
          type: array
          items:
            type: object
            required: [obstacle, score, before, after]
            properties:
              obstacle: {type: string}
              score: {type: number, minimum: 0, maximum: 1}
              before: {$ref: "#/components/schemas/BeliefSnapshot"}
              after: {$ref: "#/components/schemas/BeliefSnapshot"}
        ignored:
          type: array
          items: {type: string}
          description: Ids the sensor named that the site does not have.
        missing:
          type: array
          items: {type: string}
          description: Obstacles given no score; left as they were.
        note: {type: string}
        reasons:
          type: object
          description: Why the sensor gave each score, per obstacle id.
          additionalProperties: {type: string}
        audit:
          type: object
          description: "The language-model call behind a prompt (never the key)."
          required: [model, latency_ms, attempts, answers]
          properties:
            model: {type: string}
            latency_ms: {type: number, minimum: 0}
            attempts: {type: integer, minimum: 1}
            answers:
              type: array
              description: The raw text of each answer, one per sample.
              items: {type: string}
        created_at: {type: string, format: date-time}

    SiteGeoJson:
      type: object
      required: [type, features]
      properties:
        type: {const: FeatureCollection}
        name: {type: string}
        resolution: {type: number, exclusiveMinimum: 0}
        robot_radius: {type: number, minimum: 0}
        bbox:
          type: array
          items: {type: number}
          minItems: 4
          maxItems: 4
        features:
          type: array
          items:
            type: object
            required: [type, geometry]
            properties:
              type: {const: Feature}
              id: {type: [string, number]}
              geometry:
                type: object
                required: [type, coordinates]
                properties:
                  type: {type: string, enum: [Polygon, MultiPolygon]}
                  coordinates: {type: array}
              properties:
                type: object
                properties:
                  id: {type: [string, number]}
                  family: {type: string}
                  name: {type: string}
                  description: {type: string}
                  ifc_class: {type: string}
                  kind: {type: string, enum: [solid, zone]}
                  gain: {type: number, minimum: 0}
                  prior: {$ref: "#/components/schemas/Prior"}
                  alpha: {type: number}
                  beta: {type: number}
                  mean: {type: number}
                  current_gain: {type: number}

    PlanGeoJson:
      type: object
      required: [type, features]
      properties:
        type: {const: FeatureCollection}
        features:
          type: array
          minItems: 1
          maxItems: 2
          items:
            type: object
            required: [type, geometry, properties]
            properties:
              type: {const: Feature}
              geometry:
                type: object
                required: [type, coordinates]
                properties:
                  type: {const: LineString}
                  coordinates:
                    type: array
                    items: {$ref: "#/components/schemas/Position"}
              properties:
                type: object
                required: [role, algorithm, metrics]
                properties:
                  role: {type: string, enum: [plan, baseline]}
                  algorithm: {$ref: "#/components/schemas/Algorithm"}
                  metrics: {$ref: "#/components/schemas/Metrics"}

    PlanRequest:
      type: object
      required: [start, goal]
      additionalProperties: false
      properties:
        start: {$ref: "#/components/schemas/Position"}
        goal: {$ref: "#/components/schemas/Position"}
        algorithm: {$ref: "#/components/schemas/Algorithm"}
        gamma: {type: number, minimum: 0}
        w1: {type: number, minimum: 1}
        w2: {type: number, minimum: 1}
        heuristic: {$ref: "#/components/schemas/Heuristic"}
        cost_model: {$ref: "#/components/schemas/CostModel"}
        connectivity: {$ref: "#/components/schemas/Connectivity"}
        baseline:
          type: boolean
          default: false
          description: Also plan the A* baseline (γ = 0, w1 = w2 = 1).

    Metrics:
      type: object
      required: [length, min_clearance, mean_clearance, cost, expansions, millis, suboptimality_bound]
      properties:
        length: {type: number, minimum: 0, description: metres}
        min_clearance: {type: [number, "null"], description: "metres to the nearest footprint; null without obstacles"}
        mean_clearance: {type: [number, "null"]}
        cost: {type: number, minimum: 0}
        expansions: {type: integer, minimum: 0}
        millis: {type: number, minimum: 0}
        suboptimality_bound: {type: number, minimum: 1}

    Path:
      type: object
      required: [path, metrics]
      properties:
        path:
          type: array
          minItems: 1
          items: {$ref: "#/components/schemas/Position"}
          description: Cell centres from start to goal, metres.
        metrics: {$ref: "#/components/schemas/Metrics"}

    PlanAnswer:
      allOf:
        - $ref: "#/components/schemas/Path"
        - type: object
          required: [algorithm]
          properties:
            algorithm: {$ref: "#/components/schemas/Algorithm"}
            baseline: {$ref: "#/components/schemas/Path"}
