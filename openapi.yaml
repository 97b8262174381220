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
    identifier: MIT OR Apache-2.0
servers:
  - url: http://127.0.0.1:8080
security:
  - {}
  - bearer: []
tags:
  - name: operations
    description: Liveness, metrics and this contract, open without a key.
  - name: sessions
    description: Sessions and their sites (native JSON, GeoJSON, IFC, Nav2 maps).
  - name: evidence
    description: Obstacles' beliefs, and the danger scores and prompts fused into them.
  - name: planning
    description: Paths with the A* baseline beside them, and cost-map pictures.
  - name: maps
    description: The grid for Nav2, as a map server's YAML and PGM images.
  - name: live
    description: A session's changes as server-sent events.
  - name: viewer
    description: The embedded browser client.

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
      parameters:
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The viewer's page.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            Content-Security-Policy:
              schema: {type: string}
              description: "`default-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'`."
          content:
            text/html:
              schema: {type: string}
              example: "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>twinpath</title>…"
        "403": {$ref: "#/components/responses/Forbidden"}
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
          example: viewer.css
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The file.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            text/html:
              schema: {type: string}
              example: "<!doctype html>\n<html lang=\"en\">…"
            text/css:
              schema: {type: string}
              example: ":root {\n  color-scheme: light;\n…"
            text/javascript:
              schema: {type: string}
              example: "// The viewer: a client of the public API only.\n…"
            image/svg+xml:
              schema: {type: string}
              example: "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 32 32\">…</svg>"
        "404":
          description: "`not_found`: the viewer has no such file."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "403": {$ref: "#/components/responses/Forbidden"}
  /healthz:
    get:
      tags: [operations]
      operationId: healthz
      summary: Liveness.
      description: >-
        `ok`, or `degraded` while the replicated log (`--store nats://`) is
        out of reach or a session is behind it: the service is up and serves
        reads (marked `X-Twinpath-Stale-Seconds`), and writes answer 503
        `storage_unavailable` until NATS answers again.
      security: [{}]
      parameters:
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The service is up.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema:
                type: object
                required: [status]
                properties:
                  status: {enum: [ok, degraded]}
                  detail: {type: string, description: What is degraded.}
              example: {"status": "ok"}
  /openapi.yaml:
    get:
      tags: [operations]
      operationId: openapi
      summary: This document.
      security: [{}]
      parameters:
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The contract.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/yaml:
              schema:
                type: string
                contentMediaType: application/yaml
                description: This OpenAPI 3.1 document, as YAML text.
              example: |
                openapi: 3.1.0
                info:
                  title: twinpath
                  version: 0.1.0
        "403": {$ref: "#/components/responses/Forbidden"}
  /docs:
    get:
      tags: [operations]
      operationId: docs
      summary: This document as a page to read.
      description: |
        An HTML reference rendered from this document by the server itself
        (no script, nothing fetched from elsewhere): every operation with its
        parameters, bodies, answers and examples, every schema, and every
        problem type at `#problems`.
      security: [{}]
      parameters:
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The page.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            text/html:
              schema: {type: string}
              example: |
                <!doctype html>
                <html lang="en"><head><title>twinpath API</title>
        "403": {$ref: "#/components/responses/Forbidden"}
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
      parameters:
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: Prometheus text exposition format.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            text/plain:
              schema: {type: string}
              example: |
                # TYPE twinpath_sessions gauge
                twinpath_sessions 1
                # TYPE twinpath_plans_total counter
                twinpath_plans_total{algorithm="mha"} 12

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
        `Link: <next>; rel="next"`; follow it until there is no `next`. A page
        also stops early once it holds about `TWINPATH_MAX_PAGE_BYTES` of JSON
        (default 8 MiB; its first session always counts).
        Sessions created meanwhile are not on later pages (they are newer than
        the cursor); deleted ones are simply not there. Listing does not count
        as using a session: no idle time is reset.
      parameters:
        - name: limit
          in: query
          required: false
          schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
          example: 1
          description: Most sessions in the page (at most `TWINPATH_MAX_PAGE_SIZE`, default 1,000); out of range is 422 `invalid_value`, not a number 400 `malformed_query`.
        - name: after
          in: query
          required: false
          schema: {type: string}
          description: 'A cursor from a `next` link (`{created_at},{id}` of the last session seen); the page starts after that session. Not of that form: 400 `malformed_query`.'
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: A page of the sessions.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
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
              example: {
                "sessions": [
                  {
                    "id": "4829713b-60e5-4ff8-8d34-daa13bd236b3",
                    "name": "north wing",
                    "created_at": "2026-12-15T20:07:01.189Z",
                    "settings": {
                      "trust": 5.0,
                      "prior": {"alpha": 1.0, "beta": 1.0},
                      "algorithm": "mha",
                      "gamma": 3.0,
                      "w1": 1.0,
                      "w2": 2.0,
                      "heuristic": "guided",
                      "cost_model": "per_metre",
                      "connectivity": 8,
                      "influence_radius": 0.6,
                      "half_life_s": null,
                      "disagreements": "flag",
                      "unmentioned": "skip",
                      "max_risk": null,
                      "max_detour": 3.0,
                      "keepout": null
                    },
                    "site": null,
                    "observations": 0
                  }
                ],
                "next": "/v1/sessions?after=2026-12-15T20:07:01.189Z,4829713b-60e5-4ff8-8d34-daa13bd236b3&limit=1"
                }
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}
    post:
      tags: [sessions]
      operationId: createSession
      summary: Create a session, optionally with settings and a site.
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
        - $ref: "#/components/parameters/XRequestId"
      requestBody:
        required: false
        content:
          application/json:
            schema: {$ref: "#/components/schemas/SessionCreate"}
            examples:
              named:
                summary: "A session with a name and its own trust; the site comes later."
                value: {"name": "lab", "settings": {"trust": 5}}
              with_site:
                summary: "A session created with its site."
                value: {
                  "name": "bay",
                  "site": {
                    "name": "bay",
                    "resolution": 0.05,
                    "robot_radius": 0.15,
                    "bounds": {"min": [0, 0], "max": [8, 5]},
                    "obstacles": [
                      {
                        "id": "ws-1",
                        "family": "Workstations",
                        "name": "Workstation A",
                        "kind": "solid",
                        "footprint": {
                          "type": "Rectangle",
                          "center": [4, 2.5],
                          "size": [0.8, 0.8],
                          "angle_deg": 0
                        }
                      },
                      {
                        "id": "cement",
                        "family": "Floor-Cement",
                        "kind": "zone",
                        "footprint": {
                          "type": "Polygon",
                          "coordinates": [[[1, 1], [3, 1], [3, 2], [1, 2], [1, 1]]]
                        }
                      }
                    ]
                  }
                  }
      responses:
        "201":
          description: Created (or, for a repeated Idempotency-Key, the first answer again).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            Location:
              schema: {type: string}
              description: The session's URL.
            Idempotent-Replayed:
              schema: {type: string, enum: ["true"]}
              description: Present when this answer repeats the first one for its Idempotency-Key.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
              example: {
                "id": "82295fd0-f1bd-48dc-ab76-e01081d998a3",
                "name": "lab",
                "created_at": "2026-12-15T18:21:12.617Z",
                "settings": {
                  "trust": 5.0,
                  "prior": {"alpha": 1.0, "beta": 1.0},
                  "algorithm": "mha",
                  "gamma": 3.0,
                  "w1": 1.0,
                  "w2": 2.0,
                  "heuristic": "guided",
                  "cost_model": "per_metre",
                  "connectivity": 8,
                  "influence_radius": 0.6,
                  "half_life_s": null,
                  "disagreements": "flag",
                  "unmentioned": "skip",
                  "max_risk": null,
                  "max_detour": 3.0,
                  "keepout": null
                },
                "site": null,
                "observations": 0
                }
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "415": {$ref: "#/components/responses/NotJson"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "422": {$ref: "#/components/responses/Invalid"}
        "503": {$ref: "#/components/responses/Timeout"}
        "429":
          description: "`session_limit`: the server holds its limit of sessions (`TWINPATH_MAX_SESSIONS`); delete one or wait for idle ones to expire."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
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
      parameters:
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The session.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
              example: {
                "id": "82295fd0-f1bd-48dc-ab76-e01081d998a3",
                "name": "lab",
                "created_at": "2026-12-15T18:21:12.617Z",
                "settings": {
                  "trust": 5.0,
                  "prior": {"alpha": 1.0, "beta": 1.0},
                  "algorithm": "mha",
                  "gamma": 3.0,
                  "w1": 1.0,
                  "w2": 2.0,
                  "heuristic": "guided",
                  "cost_model": "per_metre",
                  "connectivity": 8,
                  "influence_radius": 0.6,
                  "half_life_s": null,
                  "disagreements": "flag",
                  "unmentioned": "skip",
                  "max_risk": null,
                  "max_detour": 3.0,
                  "keepout": null
                },
                "site": {
                  "name": "work zone",
                  "resolution": 0.05,
                  "robot_radius": 0.1,
                  "bounds": {"min": [1.915, 5.885], "max": [14.465, 13.82]},
                  "grid": {"width": 251, "height": 159, "cells": 39909},
                  "obstacles": 15,
                  "blocked_cells": 7058
                },
                "observations": 2
                }
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "503": {$ref: "#/components/responses/Timeout"}
        "409": {$ref: "#/components/responses/NotCaughtUp"}
    delete:
      tags: [sessions]
      operationId: deleteSession
      summary: Delete a session.
      parameters:
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "204":
          description: "Deleted."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "503": {$ref: "#/components/responses/Timeout"}
        "409": {$ref: "#/components/responses/NotCaughtUp"}

  /v1/sessions/{id}/site:
    parameters:
      - $ref: "#/components/parameters/SessionId"
    get:
      tags: [sessions]
      operationId: exportSite
      summary: The site as native JSON, as it is, beliefs included.
      description: |
        Every setting explicit (name, resolution, robot radius, bounds) and
        each obstacle with its base `gain` and its current belief as its
        `prior` (`alpha`, `beta`), so that the document uploaded to a new
        session (`PUT .../site`) gives the same site, the same beliefs and
        the same plans. A site over a Nav2 map is 409 `not_exportable`:
        native JSON has no base map (`.../nav2/map.yaml` and `map.pgm` give
        it). Tagged: see `If-None-Match`.
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
        - $ref: "#/components/parameters/XRequestId"
        - $ref: "#/components/parameters/MinSeq"
      responses:
        "200":
          description: The site.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Site"}
              example: {
                "bounds": {"max": [14.465, 13.82], "min": [1.915, 5.885]},
                "name": "work zone",
                "obstacles": [
                  {
                    "description": "Shared workstation in the middle of the work zone",
                    "family": "Workstations",
                    "footprint": {
                      "angle_deg": 0.0,
                      "center": [9.8, 11.23],
                      "size": [0.81, 0.81],
                      "type": "Rectangle"
                    },
                    "gain": 1.0,
                    "id": "ws-1",
                    "kind": "solid",
                    "name": "Workstation cube",
                    "prior": {"alpha": 1.0, "beta": 1.0}
                  },
                  {
                    "family": "Walls",
                    "footprint": {
                      "angle_deg": 0.0,
                      "center": [13.4, 9.79],
                      "size": [0.12, 5.81],
                      "type": "Rectangle"
                    },
                    "gain": 1.0,
                    "id": "wall-2",
                    "kind": "solid",
                    "name": "Basic Wall 2",
                    "prior": {"alpha": 1.0, "beta": 1.0}
                  }
                ],
                "resolution": 0.05,
                "robot_radius": 0.1
                }
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409":
          description: "`no_site`; `not_exportable`: the site lies over a Nav2 map; or `not_caught_up` (see `min_seq`)."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "503": {$ref: "#/components/responses/Timeout"}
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
        A map's pixels are the cells at the map's own resolution (at another,
        a cell is blocked when an occupied pixel overlaps it), inflated by
        `robot_radius` centre to centre as costmap_2d does; solid footprints
        block within `robot_radius + resolution/2`.
        A bad map is 422 `invalid_map`; a broken multipart body 400
        `malformed_multipart`.
        The observation history is kept and replayed onto the new site for
        every obstacle id the new site still has.
      parameters:
        - name: format
          in: query
          description: The body's format, for clients that cannot set Content-Type; wins over it.
          schema: {type: string, enum: [native, geojson, nav2, ifc]}
          example: native
        - name: resolution
          in: query
          description: Cell size in metres; wins over the document's.
          schema: {type: number, exclusiveMinimum: 0}
          example: 0.05
        - name: robot_radius
          in: query
          description: Robot radius in metres; wins over the document's.
          schema: {type: number, minimum: 0}
          example: 0.15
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
        - name: spaces
          in: query
          description: "IFC: whether the storey's spaces (`IfcSpace`) become zones (`kind: zone`, `ifc_class: IfcSpace`, `gain_rule: above_prior`), which cost nothing until evidence raises a room's belief above its prior; `false` leaves them out. Either way each element's `room` names the space it stands in. Default: true."
          schema: {type: boolean, default: true}
          example: false
        - $ref: "#/components/parameters/XRequestId"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/Site"}
            examples:
              native:
                summary: "Native site JSON: a workstation and a cement zone."
                value: {
                  "name": "bay",
                  "resolution": 0.05,
                  "robot_radius": 0.15,
                  "bounds": {"min": [0, 0], "max": [8, 5]},
                  "obstacles": [
                    {
                      "id": "ws-1",
                      "family": "Workstations",
                      "name": "Workstation A",
                      "kind": "solid",
                      "footprint": {"type": "Rectangle", "center": [4, 2.5], "size": [0.8, 0.8], "angle_deg": 0}
                    },
                    {
                      "id": "cement",
                      "family": "Floor-Cement",
                      "kind": "zone",
                      "footprint": {"type": "Polygon", "coordinates": [[[1, 1], [3, 1], [3, 2], [1, 2], [1, 1]]]}
                    }
                  ]
                  }
          application/geo+json:
            schema: {$ref: "#/components/schemas/SiteGeoJson"}
            examples:
              geojson:
                summary: "A GeoJSON FeatureCollection in site metres."
                value: {
                  "type": "FeatureCollection",
                  "name": "bay",
                  "resolution": 0.05,
                  "bbox": [0, 0, 8, 5],
                  "features": [
                    {
                      "type": "Feature",
                      "properties": {"id": "cement", "family": "Floor-Cement", "kind": "zone"},
                      "geometry": {"type": "Polygon", "coordinates": [[[1, 1], [3, 1], [3, 2], [1, 2], [1, 1]]]}
                    }
                  ]
                  }
          model/ifc:
            schema:
              type: string
              format: binary
              contentMediaType: model/ifc
              description: "An IFC2X3 or IFC4 STEP file (also as application/x-step)."
          application/zip:
            schema:
              type: string
              format: binary
              contentMediaType: application/zip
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
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SiteUploaded"}
              examples:
                site:
                  summary: "The work-zone fixture over a session with no site."
                  value: {
                    "name": "work zone",
                    "resolution": 0.05,
                    "robot_radius": 0.1,
                    "bounds": {"min": [1.915, 5.885], "max": [14.465, 13.82]},
                    "grid": {"width": 251, "height": 159, "cells": 39909},
                    "obstacles": 15,
                    "blocked_cells": 7058,
                    "replayed": 0,
                    "dropped": []
                    }
                map_over_obstacles:
                  summary: "A Nav2 map alone over a site of obstacles: what it dropped."
                  value: {
                    "name": "work zone",
                    "resolution": 0.05,
                    "robot_radius": 0.1,
                    "bounds": {"min": [1.915, 5.885], "max": [14.465, 13.82]},
                    "grid": {"width": 251, "height": 159, "cells": 39909},
                    "obstacles": 0,
                    "blocked_cells": 7058,
                    "replayed": 0,
                    "dropped": ["ws-1", "wall-2", "wall-3"],
                    "warnings": [
                      "3 obstacle(s) of the previous site are not in this one and were dropped with their beliefs: ws-1, wall-2, wall-3 (the upload has no obstacles: to keep them over a Nav2 map, send the site with the map, e.g. site.geojson in the zip or a `site` part)"
                    ]
                    }
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "415":
          description: "`unsupported_media_type`: not native JSON, GeoJSON, IFC or a Nav2 map."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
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
        `current_gain`. Coordinates are the site's local metres by default;
        `crs=wgs84` writes WGS 84 longitude and latitude (RFC 7946) for a
        georeferenced site (an IFC model's `IfcMapConversion`, or its
        `IfcSite` reference latitude and longitude), with `bbox` in degrees
        and without `resolution` and `robot_radius`: for GIS tools, not for
        uploading back.
      parameters:
        - name: crs
          in: query
          description: "The coordinates: `local` (site metres, the default) or `wgs84` (longitude, latitude; 409 `not_exportable` for a site that is not georeferenced)."
          schema: {type: string, enum: [local, wgs84]}
        - $ref: "#/components/parameters/IfNoneMatch"
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The site.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content:
            application/geo+json:
              schema: {$ref: "#/components/schemas/SiteGeoJson"}
              example: {
                "bbox": [1.915, 5.885, 14.465, 13.82],
                "features": [
                  {
                    "geometry": {
                      "coordinates": [
                        [
                          [9.395, 10.825],
                          [10.205, 10.825],
                          [10.205, 11.635],
                          [9.395, 11.635],
                          [9.395, 10.825]
                        ]
                      ],
                      "type": "Polygon"
                    },
                    "id": "ws-1",
                    "properties": {
                      "alpha": 10.6197,
                      "beta": 1.38026,
                      "current_gain": 0.884978,
                      "description": "Shared workstation in the middle of the work zone",
                      "family": "Workstations",
                      "gain": 1.0,
                      "id": "ws-1",
                      "kind": "solid",
                      "mean": 0.884978,
                      "name": "Workstation cube"
                    },
                    "type": "Feature"
                  }
                ],
                "name": "work zone",
                "resolution": 0.05,
                "robot_radius": 0.1,
                "type": "FeatureCollection"
                }
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409":
          description: "`no_site`; `not_exportable`: `crs=wgs84` of a site that is not georeferenced; or `not_caught_up` (see `min_seq`)."
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "503": {$ref: "#/components/responses/Timeout"}

  /v1/sessions/{id}/nav2/map.yaml:
    parameters:
      - $ref: "#/components/parameters/SessionId"
      - $ref: "#/components/parameters/MinSeq"
    get:
      tags: [maps]
      operationId: nav2MapYaml
      summary: The grid as a Nav2 map server YAML, naming map.pgm.
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: "`image`, `mode: trinary`, `resolution`, `origin` (the lower-left pixel), `negate`, `occupied_thresh`, `free_thresh`."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content:
            application/yaml:
              schema:
                type: string
                contentMediaType: application/yaml
                contentSchema: {$ref: "#/components/schemas/Nav2MapYaml"}
                description: "The YAML text; parsed, a `Nav2MapYaml`."
              example: |
                image: map.pgm
                mode: trinary
                resolution: 0.05
                origin: [1.9149999999999996, 5.885, 0.0]
                negate: 0
                occupied_thresh: 0.65
                free_thresh: 0.25
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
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
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: A binary (P5) PGM, one pixel per cell.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content:
            image/x-portable-graymap:
              schema: {type: string, format: binary, contentMediaType: image/x-portable-graymap}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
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
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: A binary (P5) PGM, one pixel per cell, first row the largest y.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content:
            image/x-portable-graymap:
              schema: {type: string, format: binary, contentMediaType: image/x-portable-graymap}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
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
      parameters:
        - $ref: "#/components/parameters/IfNoneMatch"
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The obstacles, in site order, their beliefs as of now.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content:
            application/json:
              schema:
                type: object
                required: [obstacles]
                properties:
                  obstacles:
                    type: array
                    items: {$ref: "#/components/schemas/Obstacle"}
              example: {
                "obstacles": [
                  {
                    "id": "ws-1",
                    "family": "Workstations",
                    "name": "Workstation cube",
                    "description": "Shared workstation in the middle of the work zone",
                    "ifc_class": null,
                    "material": null,
                    "room": null,
                    "kind": "solid",
                    "base_gain": 1.0,
                    "gain_rule": "mean",
                    "alpha": 1.0,
                    "beta": 1.0,
                    "mean": 0.5,
                    "variance": 0.0833333,
                    "credible_interval_90": [0.05, 0.95],
                    "gain": 0.5
                  },
                  {
                    "id": "wall-2",
                    "family": "Walls",
                    "name": "Basic Wall 2",
                    "description": null,
                    "ifc_class": null,
                    "material": null,
                    "room": null,
                    "kind": "solid",
                    "base_gain": 1.0,
                    "gain_rule": "mean",
                    "alpha": 1.0,
                    "beta": 1.0,
                    "mean": 0.5,
                    "variance": 0.0833333,
                    "credible_interval_90": [0.05, 0.95],
                    "gain": 0.5
                  }
                ]
                }
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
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
        - $ref: "#/components/parameters/XRequestId"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/DirectScores"}
            examples:
              busy:
                summary: "The workstation is certainly dangerous, said with the session's trust."
                value: {"scores": {"ws-1": 1.0}, "trust": 5, "source": "foreman"}
      responses:
        "201":
          description: Fused (or, for a repeated Idempotency-Key, the first answer again).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            Location:
              schema: {type: string}
            Idempotent-Replayed:
              schema: {type: string, enum: ["true"]}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Observation"}
              example: {
                "id": 1,
                "kind": "scores",
                "text": null,
                "sensor": "direct",
                "source": "foreman",
                "trust": 5.0,
                "scores": {"ws-1": 1.0},
                "updates": [
                  {
                    "obstacle": "ws-1",
                    "score": 1.0,
                    "before": {"alpha": 1.0, "beta": 1.0, "mean": 0.5},
                    "after": {"alpha": 6.0, "beta": 1.0, "mean": 0.857143}
                  }
                ],
                "ignored": [],
                "missing": ["wall-2", "wall-3", "wall-4"],
                "created_at": "2026-12-15T18:21:12.679Z"
                }
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "415": {$ref: "#/components/responses/NotJson"}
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
        once. A page is copied alone, never the whole history. A page is also
        bounded in bytes: once its observations come to about
        `TWINPATH_MAX_PAGE_BYTES` of JSON (default 8 MiB: five readings that
        score every obstacle of a 10,000-obstacle site) it stops early, with
        its `next`, whatever `limit` asked (its first observation always
        counts, however large).
      parameters:
        - name: limit
          in: query
          required: false
          schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
          example: 100
          description: Most observations in the page (at most `TWINPATH_MAX_PAGE_SIZE`, default 1,000); out of range is 422 `invalid_value`, not a number 400 `malformed_query`.
        - name: after
          in: query
          required: false
          schema: {type: integer, minimum: 0, default: 0}
          example: 0
          description: The id of the last observation seen; the page starts after it.
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: A page of the history.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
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
              example: {
                "observations": [
                  {
                    "id": 1,
                    "kind": "scores",
                    "text": null,
                    "sensor": "direct",
                    "source": "foreman",
                    "trust": 5.0,
                    "scores": {"ws-1": 1.0},
                    "updates": [
                      {
                        "obstacle": "ws-1",
                        "score": 1.0,
                        "before": {"alpha": 1.0, "beta": 1.0, "mean": 0.5},
                        "after": {"alpha": 6.0, "beta": 1.0, "mean": 0.857143}
                      }
                    ],
                    "ignored": [],
                    "missing": ["wall-2", "wall-3", "wall-4"],
                    "created_at": "2026-12-15T18:21:12.679Z"
                  }
                ],
                "next": "/v1/sessions/82295fd0-f1bd-48dc-ab76-e01081d998a3/observations?after=1&limit=1"
                }
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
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
        example: "1"
    delete:
      tags: [evidence]
      operationId: retractObservation
      summary: Retract one observation exactly.
      parameters:
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "204":
          description: "Retracted; every belief is as if it had never been fused."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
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
        - $ref: "#/components/parameters/XRequestId"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/PromptRequest"}
            examples:
              busy:
                summary: "What the foreman said, read by the embedded sensor."
                value: {
                  "text": "The work zone is busy today; proceed to your destination.",
                  "source": "foreman"
                  }
      responses:
        "201":
          description: Read and fused (or, for a repeated Idempotency-Key, the first answer again).
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            Location:
              schema: {type: string}
            Idempotent-Replayed:
              schema: {type: string, enum: ["true"]}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Observation"}
              example: {
                "id": 2,
                "kind": "prompt",
                "text": "The work zone is busy today; proceed to your destination.",
                "sensor": "lexicon",
                "source": "foreman",
                "trust": 5.0,
                "scores": {"ws-1": 0.923948, "wall-2": 0.629103},
                "updates": [
                  {
                    "obstacle": "wall-2",
                    "score": 0.629103,
                    "before": {"alpha": 1.0, "beta": 1.0, "mean": 0.5},
                    "after": {"alpha": 4.14551, "beta": 2.85449, "mean": 0.592216}
                  },
                  {
                    "obstacle": "ws-1",
                    "score": 0.923948,
                    "before": {"alpha": 6.0, "beta": 1.0, "mean": 0.857143},
                    "after": {"alpha": 10.6197, "beta": 1.38026, "mean": 0.884978}
                  }
                ],
                "ignored": [],
                "missing": [],
                "reasons": {
                  "ws-1": "\"busy\" +1.3 (site-wide) (base 0.45, workstation)",
                  "wall-2": "\"busy\" +1.3 (site-wide) (base 0.41, wall)"
                },
                "created_at": "2026-12-15T18:21:12.686Z"
                }
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "415": {$ref: "#/components/responses/NotJson"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/NoSite"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "422": {$ref: "#/components/responses/Invalid"}
        "502":
          description: "`sensor_unavailable` (the model server could not be reached, or kept answering 429 or 5xx until the retries ran out, or refused the request) or `sensor_bad_answer` (it answered with no readable scores: no JSON, a score that is not a number, most scores outside [0, 1] (another scale), a refusal, output cut off at the token limit; `answer` then holds the model's raw text, its first 2 KiB). With `samples`, either when a majority of the samples failed. No belief changed."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/problem+json:
              schema: {$ref: "#/components/schemas/Problem"}
        "503": {$ref: "#/components/responses/Timeout"}
        "504":
          description: "`sensor_timeout`: every attempt outlasted the sensor's time limit; the detail says whether the request was sent and no answer came, or the server could not be reached in time. No belief changed."
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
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
      summary: Plan a path, with its metrics, its exposure and optionally the A* baseline.
      description: |
        Every path reports `exposure` (per obstacle whose influence it enters:
        `closest`, `within`, `exposure` = ∫ mean·τ_R(D(s)) ds) and `risk`, their
        sum. Under a `keepout` rule the obstacles believed at least `above`
        dangerous block like walls, `distance` further out. Under a `max_risk`
        budget a plan over it gives way to a detour (`"detour": true`) at most
        `max_detour` times the shortest path's length, or is refused 422
        `route_too_dangerous`.
      parameters:
        - name: format
          in: query
          description: "`geojson` answers a FeatureCollection of LineStrings (the plan, then the baseline) for dashboards."
          schema: {type: string, enum: [json, geojson], default: json}
          example: json
        - $ref: "#/components/parameters/XRequestId"
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/PlanRequest"}
            examples:
              short_hop:
                summary: "A short hop in the work zone, with the A* baseline beside it."
                value: {"start": [7.8, 11.25], "goal": [8.1, 11.25], "baseline": true}
      responses:
        "200":
          description: The path.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/PlanAnswer"}
              example: {
                "path": [
                  [7.79, 11.26],
                  [7.84, 11.26],
                  [7.89, 11.26],
                  [7.94, 11.26],
                  [7.99, 11.26],
                  [8.04, 11.26],
                  [8.09, 11.26]
                ],
                "metrics": {
                  "length": 0.3,
                  "min_clearance": 0.850132,
                  "mean_clearance": 0.871405,
                  "cost": 0.3,
                  "expansions": 6,
                  "millis": 0.009525,
                  "suboptimality_bound": 2.0
                },
                "exposure": [],
                "risk": 0.0,
                "algorithm": "mha",
                "detour": false,
                "keepout": [],
                "baseline": {
                  "path": [
                    [7.79, 11.26],
                    [7.84, 11.26],
                    [7.89, 11.26],
                    [7.94, 11.26],
                    [7.99, 11.26],
                    [8.04, 11.26],
                    [8.09, 11.26]
                  ],
                  "metrics": {
                    "length": 0.3,
                    "min_clearance": 0.850132,
                    "mean_clearance": 0.871405,
                    "cost": 0.3,
                    "expansions": 6,
                    "millis": 0.002733,
                    "suboptimality_bound": 1.0
                  },
                  "exposure": [],
                  "risk": 0.0
                }
                }
            application/geo+json:
              schema: {$ref: "#/components/schemas/PlanGeoJson"}
              example: {
                "features": [
                  {
                    "geometry": {
                      "coordinates": [
                        [7.79, 11.26],
                        [7.84, 11.26],
                        [7.89, 11.26],
                        [7.94, 11.26],
                        [7.99, 11.26],
                        [8.04, 11.26],
                        [8.09, 11.26]
                      ],
                      "type": "LineString"
                    },
                    "properties": {
                      "algorithm": "mha",
                      "metrics": {
                        "cost": 0.3,
                        "expansions": 6,
                        "length": 0.3,
                        "mean_clearance": 0.871405,
                        "millis": 0.009408,
                        "min_clearance": 0.850132,
                        "suboptimality_bound": 2.0
                      },
                      "exposure": [],
                      "risk": 0.0,
                      "role": "plan"
                    },
                    "type": "Feature"
                  },
                  {
                    "geometry": {
                      "coordinates": [
                        [7.79, 11.26],
                        [7.84, 11.26],
                        [7.89, 11.26],
                        [7.94, 11.26],
                        [7.99, 11.26],
                        [8.04, 11.26],
                        [8.09, 11.26]
                      ],
                      "type": "LineString"
                    },
                    "properties": {
                      "algorithm": "astar",
                      "metrics": {
                        "cost": 0.3,
                        "expansions": 6,
                        "length": 0.3,
                        "mean_clearance": 0.871405,
                        "millis": 0.002814,
                        "min_clearance": 0.850132,
                        "suboptimality_bound": 1.0
                      },
                      "exposure": [],
                      "risk": 0.0,
                      "role": "baseline"
                    },
                    "type": "Feature"
                  }
                ],
                "type": "FeatureCollection"
                }
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "415": {$ref: "#/components/responses/NotJson"}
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
      summary: A cost-map layer as PNG, north up, optionally with paths and a legend drawn.
      description: |
        One pixel per cell times `scale`. With `start` and `goal`, the planned
        path (blue) and the A* baseline (black) are drawn as lines at least 3
        pixels wide (the baseline wider, so where both run it shows along the
        planned path's edges), both within the session's keep-out zones, the
        start as a green disc and the goal as a purple square. The cells the
        zones block are drawn magenta (200, 0, 200) on every layer. The colour
        scale's ends are in the `X-Twinpath-Scale-Min`/`-Max` headers and the
        PNG's text chunks `twinpath:scale_min`/`twinpath:scale_max`;
        `legend=true` adds a panel on the right with the layer's colour bar,
        its values, and a key of every colour and mark.
      parameters:
        - name: layer
          in: query
          description: "`occupancy` (blocked black, free white, zones amber), `distance` (clearance to the nearest footprint, metres), `repulsive` (the potential F), `combined` (the per-metre cost factor 1 + γF), `danger` (each obstacle's posterior mean on and near it, fading to 0 at the influence radius, on a fixed 0–1 scale; blocked cells hatched)."
          schema: {type: string, enum: [occupancy, distance, repulsive, combined, danger], default: combined}
          example: danger
        - name: scale
          in: query
          schema: {type: integer, minimum: 1, maximum: 32, default: 1}
          example: 2
        - name: start
          in: query
          schema: {type: string}
          example: "7.8,11.25"
          description: "X,Y in metres; with `goal`."
        - name: goal
          in: query
          schema: {type: string}
          example: "11.86,11.66"
          description: "X,Y in metres; with `start`."
        - name: legend
          in: query
          schema: {type: boolean, default: false}
          example: true
          description: "Add the legend panel (the image is then wider than the grid, and at least as high as the panel)."
        - $ref: "#/components/parameters/IfNoneMatch"
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The image.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
            X-Twinpath-Scale-Min: {schema: {type: string}, example: "0", description: The value at the colour scale's low end.}
            X-Twinpath-Scale-Max: {schema: {type: string}, example: "1", description: The value at its high end.}
            ETag: {$ref: "#/components/headers/ETag"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content:
            image/png:
              schema: {type: string, format: binary, contentMediaType: image/png}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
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
          "replayed": n, "dropped": [ids]}` (observations replayed onto it,
          the old site's obstacles the new one lacks).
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
          example: 3f2a9c0b17de-4
          description: The `id` of the last event seen; the stream resumes after it.
        - $ref: "#/components/parameters/XRequestId"
      responses:
        "200":
          description: The stream, open until the session is deleted or the server stops.
          headers:
            X-Request-Id: {$ref: "#/components/headers/XRequestId"}
          content:
            text/event-stream:
              # One event, as Schemathesis reads a stream: the schema is each event's.
              example: {"id": "3f2a9c0b17de-5", "event": "retraction", "data": "{\"id\":4}"}
              schema:
                description: 'One event of the stream (comment lines, the heartbeats, are not events): on the wire `id: 3f2a9c0b17de-5`, `event: retraction`, `data: {"id":4}`, then a blank line. `data` is JSON, by `event`.'
                type: object
                # Each variant names every member, so that validators which close
                # each subschema to its own members (Redocly's older core, in
                # openapi-typescript) read the example as it is.
                oneOf:
                  - title: ObservationStreamEvent
                    required: [event, id, data]
                    properties:
                      id: {type: string, description: "Send the last one seen back as `Last-Event-ID`."}
                      retry: {type: integer, minimum: 0}
                      event: {const: observation}
                      data: {type: string, contentMediaType: application/json, contentSchema: {$ref: "#/components/schemas/Observation"}}
                  - title: RetractionStreamEvent
                    required: [event, id, data]
                    properties:
                      id: {type: string, description: "Send the last one seen back as `Last-Event-ID`."}
                      retry: {type: integer, minimum: 0}
                      event: {const: retraction}
                      data: {type: string, contentMediaType: application/json, contentSchema: {$ref: "#/components/schemas/RetractionEvent"}}
                  - title: SiteStreamEvent
                    required: [event, id, data]
                    properties:
                      id: {type: string, description: "Send the last one seen back as `Last-Event-ID`."}
                      retry: {type: integer, minimum: 0}
                      event: {const: site}
                      data: {type: string, contentMediaType: application/json, contentSchema: {$ref: "#/components/schemas/SiteEvent"}}
                  - title: DeletedStreamEvent
                    required: [event, id, data]
                    properties:
                      id: {type: string, description: "Send the last one seen back as `Last-Event-ID`."}
                      retry: {type: integer, minimum: 0}
                      event: {const: deleted}
                      data: {type: string, contentMediaType: application/json, contentSchema: {$ref: "#/components/schemas/DeletedEvent"}}
                  - title: ResetStreamEvent
                    required: [event, id, data]
                    properties:
                      id: {type: string, description: "Send the last one seen back as `Last-Event-ID`."}
                      retry: {type: integer, minimum: 0}
                      event: {const: reset}
                      data: {type: string, contentMediaType: application/json, contentSchema: {$ref: "#/components/schemas/ResetEvent"}}
        "400": {$ref: "#/components/responses/Malformed"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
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

  headers:
    XRequestId:
      required: true
      description: "The request's id: the one it was sent with (`x-request-id`), else a new UUID. The request's log lines carry it."
      schema: {type: string, examples: ["5f0c6b1e-8d2a-4c37-9a41-2b7e8c9d0f13"]}
    ETag:
      required: true
      description: |
        A strong entity tag: the first 128 bits of the SHA-256 of the body, in
        hex and quotes. It changes exactly when the answer's bytes do (a new
        site, an observation, a retraction, beliefs ageing between two
        requests). A gzipped answer carries its weak form, `W/"…"`.
      schema: {type: string, examples: ["\"3f1c9a0b5d7e2f4a6b8c0d1e2f3a4b5c\""]}
    CacheControl:
      required: true
      description: "`no-cache`: a cache may keep the answer but asks again (with `If-None-Match`) each time."
      schema: {type: string, const: no-cache}

  parameters:
    XRequestId:
      name: x-request-id
      in: header
      required: false
      description: An id for this request, echoed in the answer's `x-request-id` and in its log lines; without one the server makes a UUID.
      schema: {type: string, minLength: 1, maxLength: 200, pattern: "^[!-~]+$"}
      example: tablet7-req-0042
    IfNoneMatch:
      name: If-None-Match
      in: header
      required: false
      description: "The `ETag` of an answer held: if it still names this answer (weak comparison, RFC 9110 §13.1.2; a list, or `*`), the answer is 304 Not Modified with no body."
      schema: {type: string, examples: ["\"3f1c9a0b5d7e2f4a6b8c0d1e2f3a4b5c\""]}
    SessionId:
      name: id
      in: path
      required: true
      schema: {type: string}
      description: Session id.
      example: 82295fd0-f1bd-48dc-ab76-e01081d998a3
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
        `TWINPATH_IDEMPOTENCY_TTL_SECS` (24 h) whatever the answer's size (a
        key keeps what rebuilds its answer, not its bytes; a key whose
        observation was retracted still answers it), at most
        `TWINPATH_IDEMPOTENCY_MAX_KEYS` (100,000), and survive a restart with a
        data directory or on NATS. A request that fails changed nothing; its key is released.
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
        `--store nats://...`, while NATS is out of reach (or the session has
        a change from the log it cannot apply yet for want of the ones
        before it), reads also carry `X-Twinpath-Stale-Seconds`. A replica
        that does not know the session reads it from the log before it
        answers 404 `unknown_session`, and a `min_seq` the follower has not
        brought within 100 ms is read from the log.

  responses:
    NotModified:
      description: "Not Modified: the answer held (its tag in `If-None-Match`) is still the answer. No body."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
        ETag: {$ref: "#/components/headers/ETag"}
        Cache-Control: {$ref: "#/components/headers/CacheControl"}
    NotCaughtUp:
      description: "`not_caught_up`: the request asked for `min_seq`, and this replica had not applied that change of the session within `TWINPATH_MIN_SEQ_WAIT_MS` (alone, without `--store`, it is answered at once). Nothing was done; `Retry-After: 1`: retry, here or on the replica that answered the write."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Malformed:
      description: "`malformed_json` (the body is not the JSON this route takes; `pointer` names the field), `malformed_query` or `invalid_idempotency_key`."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/malformed_json",
            "title": "The body is not the JSON this endpoint takes",
            "status": 400,
            "detail": "at `/start/1`: invalid type: string \"north\", expected f64 at line 1 column 23",
            "instance": "/v1/sessions/82295fd0-f1bd-48dc-ab76-e01081d998a3/plans",
            "code": "malformed_json",
            "pointer": "/start/1"
            }
    Unauthorized:
      description: "`unauthorized`: missing or wrong API key."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/unauthorized",
            "title": "A valid API key is needed",
            "status": 401,
            "detail": "this server needs `Authorization: Bearer <key>`",
            "instance": "/v1/sessions/82295fd0-f1bd-48dc-ab76-e01081d998a3",
            "code": "unauthorized"
            }
    Forbidden:
      description: "`host_not_allowed`: the `Host` is not one the server answers to (`--allowed-hosts`), as a page rebound by DNS sends; or `origin_not_allowed`: with no API keys set, a change asked by a page of another origin (`Origin` neither this server's nor one of `--cors-origins`)."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/host_not_allowed",
            "title": "The server does not answer to that Host",
            "status": 403,
            "detail": "this server answers to 127.0.0.1, ::1, localhost, not `evil.example:8080`: start it with `--allowed-hosts evil.example` (TWINPATH_ALLOWED_HOSTS) to reach it by that name",
            "instance": "/v1/sessions",
            "code": "host_not_allowed"
            }
    NotJson:
      description: "`unsupported_media_type`: a body sent without a JSON media type (`application/json`, or `application/*+json`); an empty body needs none."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/unsupported_media_type",
            "title": "The body's media type is not one this endpoint reads",
            "status": 415,
            "detail": "the body is sent as `text/plain`; this endpoint reads JSON: send `Content-Type: application/json` (`curl --json`)",
            "instance": "/v1/sessions",
            "code": "unsupported_media_type"
            }
    NotFound:
      description: "`unknown_session`, `unknown_observation` or `not_found`."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/unknown_session",
            "title": "No such session",
            "status": 404,
            "detail": "no session has id `nope`",
            "instance": "/v1/sessions/nope",
            "code": "unknown_session"
            }
    NoSite:
      description: "`no_site`: the session has no site yet. Or `not_caught_up`: the request asked for `min_seq`, and this replica had not applied that change of the session within `TWINPATH_MIN_SEQ_WAIT_MS` (at once without `--store`); nothing was done, `Retry-After: 1`."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/no_site",
            "title": "The session has no site yet",
            "status": 409,
            "detail": "the session has no site yet",
            "instance": "/v1/sessions/82295fd0-f1bd-48dc-ab76-e01081d998a3/obstacles",
            "code": "no_site"
            }
    TooLarge:
      description: "`payload_too_large` (body over `TWINPATH_MAX_BODY_BYTES`) or `prompt_too_long` (over `TWINPATH_MAX_PROMPT_BYTES`)."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/payload_too_large",
            "title": "The body is over the limit",
            "status": 413,
            "detail": "the request body is larger than the server accepts",
            "instance": "/v1/sessions/82295fd0-f1bd-48dc-ab76-e01081d998a3/site",
            "code": "payload_too_large"
            }
    Invalid:
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
      description: |
        Well-formed but not acceptable: `invalid_value` (a score of 1.5, trust −1,
        w1 < 1), `invalid_site` (naming the obstacle or field), `grid_too_large`,
        `too_many_obstacles`, `unknown_obstacle`, `start_outside`, `goal_outside`,
        `start_blocked`, `goal_blocked`, `no_path` (these three with `blocked_by` when
        keep-out zones are responsible), `route_too_dangerous` (every route found exceeds
        the risk budget: with `risk`, `max_risk`, `obstacles`, `path` and, when readings
        age and the route clears, `clears_at`), `empty_prompt`, `image_too_large`,
        `sensor_not_configured`, `idempotency_key_reused`, `history_full` (the
        session holds `TWINPATH_MAX_OBSERVATIONS` observations, or its history
        would pass `TWINPATH_MAX_HISTORY_BYTES`: retract some or start a new
        session).
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/start_blocked",
            "title": "The start is blocked",
            "status": 422,
            "detail": "start (9.8, 11.23) is inside an obstacle or within the robot radius of one",
            "instance": "/v1/sessions/82295fd0-f1bd-48dc-ab76-e01081d998a3/plans",
            "code": "start_blocked"
            }
    Timeout:
      description: "`timeout` (the request took longer than `TWINPATH_REQUEST_TIMEOUT_SECS`; its work was cancelled), `overloaded` (the work queue, the session's half of it, or the render memory budget is full; nothing was done: retry after `Retry-After` seconds) or `storage_unavailable` (with a data directory, the change could not be written to disk and was not made)."
      headers:
        X-Request-Id: {$ref: "#/components/headers/XRequestId"}
        Retry-After:
          description: "With `overloaded`: seconds to wait before retrying."
          schema: {type: integer, minimum: 1}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
          example: {
            "type": "https://twinpath.dev/problems/overloaded",
            "title": "The server is busy: retry after the Retry-After seconds",
            "status": 503,
            "detail": "the work queue is full; nothing was done: retry after 1 s",
            "instance": "/v1/sessions/82295fd0-f1bd-48dc-ab76-e01081d998a3/plans",
            "code": "overloaded"
            }

  schemas:
    Problem:
      type: object
      description: RFC 9457 problem details, with the extension members `code` and `pointer`.
      required: [type, title, status, detail, code]
      properties:
        type:
          type: string
          format: uri
          description: "The problem type: `https://twinpath.dev/problems/{code}`, an identifier (not fetched); every type, its status and title are listed at `/docs#problems`."
          examples: ["https://twinpath.dev/problems/no_path"]
        title:
          type: string
          description: The code's own one-line summary, the same for every answer with that code.
        status: {type: integer, description: The HTTP status of this answer.}
        detail: {type: string, description: "What went wrong this time, for a person."}
        instance:
          type: string
          description: The path of the request this answer is for.
          examples: ["/v1/sessions/0b7c4b5e-1f0a-4d36-9f5e-7a1c2e3d4f50/plans"]
        code:
          type: string
          description: Stable machine code; the error table of docs/api.md says when each is answered.
          enum:
            - malformed_json
            - malformed_query
            - bad_request
            - malformed_multipart
            - invalid_idempotency_key
            - unauthorized
            - host_not_allowed
            - origin_not_allowed
            - unknown_session
            - unknown_observation
            - not_found
            - method_not_allowed
            - no_site
            - not_exportable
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
            - route_too_dangerous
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
          description: "Where in the request body the fault is, as an RFC 6901 JSON pointer (`/start/1`, `/scores/ws-1`); absent when the fault is not in the body or is the whole body."
          examples: ["/start/1"]
        answer:
          type: string
          description: "For `sensor_bad_answer`: the model's raw text, its first 2 KiB (a cut one ends in …), so the reason can be seen without a proxy."
        blocked_by:
          type: array
          items: {type: string}
          description: "With `start_blocked`, `goal_blocked` or `no_path`: the obstacles whose keep-out zones are responsible (absent when the site itself is)."
        risk: {type: number, minimum: 0, description: "With `route_too_dangerous`: the least risk of any route found."}
        max_risk: {type: number, minimum: 0, description: "With `route_too_dangerous`: the budget."}
        obstacles:
          type: array
          items: {$ref: "#/components/schemas/Exposure"}
          description: "With `route_too_dangerous`: the obstacles making up 90% of that risk, most exposed first."
        path:
          type: array
          items: {$ref: "#/components/schemas/Position"}
          description: "With `route_too_dangerous`: the least risky route found, for display (not to drive)."
        keepout:
          type: array
          items: {type: string}
          description: "With `route_too_dangerous`: the obstacles whose keep-out is active."
        clears_at:
          type: string
          format: date-time
          description: "With `route_too_dangerous`, when readings age: the earliest moment (to within a minute) at which the same request meets its budget, nothing new being said. Absent when it does not within 91 days."

    Nav2MapYaml:
      type: object
      description: "A map server's YAML (nav2_map_server), as `GET .../nav2/map.yaml` writes it and a zipped or multipart upload reads it."
      required: [image, mode, resolution, origin, negate, occupied_thresh, free_thresh]
      properties:
        image: {type: string, description: The image file beside it.}
        mode: {type: string, enum: [trinary, scale, raw]}
        resolution: {type: number, exclusiveMinimum: 0, description: Metres a pixel.}
        origin:
          type: array
          description: "x, y (metres) of the lower-left pixel, and yaw (0)."
          items: {type: number}
          minItems: 3
          maxItems: 3
        negate: {type: integer, enum: [0, 1]}
        occupied_thresh: {type: number, minimum: 0, maximum: 1}
        free_thresh: {type: number, minimum: 0, maximum: 1}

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
    DisagreementAction:
      type: string
      enum: [flag, lexicon, skip]
      description: "What a prompt read by the `llm` sensor fuses for an obstacle where the lexicon's score differs from the model's by more than the margin (0.5): `flag` the model's score, listing both (the default); `lexicon` the lexicon's score and reason; `skip` nothing (the obstacle is left as it was, in `missing`)."

    Unmentioned:
      type: string
      enum: [skip, base_rate]
      description: "What a prompt fuses for the obstacles it does not concern (names none of their words and says nothing of the whole site): `skip` nothing, they are listed in `missing` and their beliefs do not move, since silence is not evidence (the default); `base_rate` each one's base rate, as the source paper scores every obstacle of every prompt. The `llm` sensor's omitted obstacles take the lexicon's base rate under `base_rate`."

    MaxRisk:
      type: number
      minimum: 0
      description: "Risk budget: a plan whose risk (the sum of its exposures) is over it gives way to a detour that meets it, or is refused 422 `route_too_dangerous`."
    MaxDetour:
      type: number
      minimum: 1
      maximum: 100
      description: "The longest detour the risk budget may ask for, as a multiple of the shortest path's length. Default: 3."
    Keepout:
      type: object
      required: [above, distance]
      additionalProperties: false
      description: "Every obstacle whose posterior mean is at least `above` blocks, as lethal as a wall, every cell within `distance` of its footprint plus the robot radius (and half a cell, as walls block)."
      properties:
        above: {type: number, minimum: 0, maximum: 1}
        distance: {type: number, minimum: 0, maximum: 10, description: metres}
    Exposure:
      type: object
      required: [id, mean, closest, within, exposure]
      properties:
        id: {type: string}
        mean: {type: number, minimum: 0, maximum: 1, description: "The obstacle's posterior mean, the weight of its kernel."}
        closest: {type: number, minimum: 0, description: "Least distance from the path (the robot's centre) to the footprint, metres."}
        within: {type: number, minimum: 0, description: "Length of path inside the influence radius, metres."}
        exposure: {type: number, minimum: 0, description: "∫ mean · τ_R(D(s)) ds along the path: the field's kernel weighted by the posterior mean, integrated exactly along each segment."}

    Settings:
      type: object
      required: [trust, prior, algorithm, gamma, w1, w2, heuristic, cost_model, connectivity, influence_radius, half_life_s, disagreements, unmentioned, max_risk, max_detour, keepout]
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
        disagreements: {$ref: "#/components/schemas/DisagreementAction"}
        unmentioned: {$ref: "#/components/schemas/Unmentioned"}
        max_risk: {type: [number, "null"], minimum: 0, description: "Risk budget of plans; null: none."}
        max_detour: {type: number, minimum: 1, maximum: 100}
        keepout:
          oneOf:
            - {type: "null", title: NoKeepout}
            - $ref: "#/components/schemas/Keepout"

    SettingsPatch:
      type: object
      additionalProperties: false
      description: "Defaults: trust 5, prior Beta(1,1), algorithm mha, gamma 3, w1 1, w2 2, heuristic guided, cost_model per_metre, connectivity 8, influence_radius 0.6, no half_life_s (evidence never ages), disagreements flag, unmentioned skip, no max_risk, max_detour 3, no keepout."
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
        disagreements: {$ref: "#/components/schemas/DisagreementAction"}
        unmentioned: {$ref: "#/components/schemas/Unmentioned"}
        max_risk: {$ref: "#/components/schemas/MaxRisk"}
        max_detour: {$ref: "#/components/schemas/MaxDetour"}
        keepout: {$ref: "#/components/schemas/Keepout"}

    SessionCreate:
      type: object
      additionalProperties: false
      properties:
        name: {type: string, maxLength: 1024}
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
            - {type: "null", title: NoSite}
            - $ref: "#/components/schemas/SiteSummary"
        observations:
          type: integer
          minimum: 0
          description: Observations in the history.

    SiteEvent:
      type: object
      description: "`data` of a `site` event."
      required: [site, replayed, dropped]
      properties:
        site: {$ref: "#/components/schemas/SiteSummary"}
        replayed: {type: integer, minimum: 0, description: Observations replayed onto the new site.}
        dropped:
          type: array
          items: {type: string}
          description: Ids of the old site's obstacles the new one lacks (their beliefs are gone with them).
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
        - title: FootprintRectangle
          type: object
          required: [type, center, size]
          additionalProperties: false
          properties:
            type: {const: Rectangle}
            center: {$ref: "#/components/schemas/Position"}
            size: {$ref: "#/components/schemas/Position"}
            angle_deg: {type: number, description: "Rotation about the centre, degrees counter-clockwise. Default: 0."}
        - title: FootprintCircle
          type: object
          required: [type, center, radius]
          additionalProperties: false
          properties:
            type: {const: Circle}
            center: {$ref: "#/components/schemas/Position"}
            radius: {type: number, exclusiveMinimum: 0}
        - title: FootprintPolygon
          type: object
          required: [type, coordinates]
          additionalProperties: false
          properties:
            type: {const: Polygon}
            coordinates:
              type: array
              minItems: 1
              items: {$ref: "#/components/schemas/Ring"}
        - title: FootprintMultiPolygon
          type: object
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
        id: {type: string, minLength: 1, maxLength: 256}
        family: {type: string, maxLength: 1024}
        name: {type: string, maxLength: 1024}
        description: {type: string, maxLength: 4096}
        ifc_class: {type: string, maxLength: 1024, description: "The IFC class it was imported as, e.g. IfcWallStandardCase."}
        material: {type: string, maxLength: 1024, description: "Its material's name, e.g. Leichtbeton."}
        room: {type: string, maxLength: 1024, description: "The name of the room it stands in, e.g. Küche 6."}
        kind: {type: string, enum: [solid, zone], description: "`solid` blocks, `zone` only repels. Default: solid."}
        gain: {type: number, minimum: 0, description: "The base gain λ⁰. Default: 1."}
        gain_rule: {type: string, enum: [mean, above_prior], description: "How the belief scales the gain: `mean` (λ = mean · λ⁰) or `above_prior` (λ = λ⁰ · max(0, mean − m₀) / (1 − m₀), m₀ the prior's mean: a room, which costs nothing until raised). Default: mean."}
        prior: {$ref: "#/components/schemas/Prior"}
        footprint: {$ref: "#/components/schemas/Footprint"}

    Site:
      type: object
      description: "Native site JSON. `bounds` defaults to the obstacles' extent plus 1 m. Every text is bounded (in characters, whatever the format it came in): an id 256, a name, family, IFC class, material or room 1,024, a description 4,096; longer is 422 `invalid_site` naming the obstacle and the field."
      required: [obstacles]
      additionalProperties: false
      properties:
        name: {type: string, maxLength: 1024}
        resolution: {type: number, exclusiveMinimum: 0, description: "Cell side, metres. Default: 0.05."}
        robot_radius: {type: number, minimum: 0, description: "Solids and base-map cells are inflated by it, metres. Default: 0.15."}
        bounds:
          type: object
          required: [min, max]
          additionalProperties: false
          properties:
            min: {$ref: "#/components/schemas/Position"}
            max: {$ref: "#/components/schemas/Position"}
        georeference: {$ref: "#/components/schemas/Georeference"}
        obstacles:
          type: array
          items: {$ref: "#/components/schemas/ObstacleInput"}

    Georeference:
      description: "Where the site's metres lie on the Earth (from an IFC model): a map conversion to a projected CRS, or a reference point with true north."
      oneOf:
        - title: GeoreferenceMapConversion
          type: object
          required: [type, epsg, eastings, northings, x_axis, scale]
          additionalProperties: false
          properties:
            type: {const: map_conversion}
            epsg: {type: integer, minimum: 0, maximum: 65535, description: "The map CRS, e.g. 25832 (ETRS89 / UTM 32N)."}
            eastings: {type: number}
            northings: {type: number}
            x_axis: {$ref: "#/components/schemas/Position"}
            scale: {type: number, exclusiveMinimum: 0, description: Map metres per site metre.}
        - title: GeoreferenceReferencePoint
          type: object
          required: [type, latitude, longitude, true_north]
          additionalProperties: false
          properties:
            type: {const: reference_point}
            latitude: {type: number, minimum: -90, maximum: 90}
            longitude: {type: number, minimum: -180, maximum: 180}
            true_north: {$ref: "#/components/schemas/Position"}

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
          required: [replayed, dropped]
          properties:
            replayed:
              type: integer
              minimum: 0
              description: Observations replayed onto the new site.
            dropped:
              type: array
              items: {type: string}
              description: "Ids of the previous site's obstacles that the new one lacks: gone, with their beliefs (a Nav2 map uploaded alone over a site of obstacles drops them all)."
            warnings:
              type: array
              items: {type: string}
              description: What a person should know about the upload, in words (present when there is something).
            ifc:
              type: object
              description: "An IFC upload's storeys, the one cut, elements whose geometry could not be cut (by GlobalId), and how many had no part in the band."
              required: [storey, storeys, warnings, outside_band]
              properties:
                storey: {oneOf: [{type: "null", title: NoStorey}, {$ref: "#/components/schemas/IfcStorey"}]}
                storeys:
                  type: array
                  items: {$ref: "#/components/schemas/IfcStorey"}
                warnings:
                  type: array
                  items:
                    type: object
                    description: "An element not read, or known to be incomplete (by GlobalId), or a broken record of the file (GlobalId empty), by entity number and line."
                    required: [global_id, class, entity, line, reason]
                    properties:
                      global_id: {type: string}
                      class: {type: string}
                      entity: {type: [integer, "null"], minimum: 0, description: "Its instance number, #N."}
                      line: {type: [integer, "null"], minimum: 1, description: "The line its record starts on."}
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
      required: [id, family, name, description, ifc_class, material, room, kind, base_gain, gain_rule, alpha, beta, mean, variance, credible_interval_90, gain]
      properties:
        id: {type: string}
        family: {type: string}
        name: {type: string}
        description: {type: [string, "null"]}
        ifc_class: {type: [string, "null"], description: "The IFC class it was imported as (`IfcSpace` for a room); null for other sources."}
        material: {type: [string, "null"], description: "Its material's name (an IFC element's, else its type's); null when the source gives none."}
        room: {type: [string, "null"], description: "The name of the room (an IFC space's obstacle name) it stands in; null when the source places it in none (a wall between two rooms)."}
        kind: {type: string, enum: [solid, zone]}
        base_gain: {type: number, minimum: 0}
        gain_rule: {type: string, enum: [mean, above_prior], description: "`mean`: gain = mean · base_gain. `above_prior` (a room): gain = base_gain · max(0, mean − m₀) / (1 − m₀), m₀ the prior's mean: nothing until evidence raises the belief above its prior."}
        alpha: {type: number, exclusiveMinimum: 0}
        beta: {type: number, exclusiveMinimum: 0}
        mean: {type: number, minimum: 0, maximum: 1}
        variance: {type: number, minimum: 0}
        credible_interval_90:
          type: array
          items: {type: number, minimum: 0, maximum: 1}
          minItems: 2
          maxItems: 2
        gain: {type: number, minimum: 0, description: "λ = mean · base_gain; under `above_prior`, base_gain · max(0, mean − m₀) / (1 − m₀)."}

    DirectScores:
      type: object
      required: [scores]
      additionalProperties: false
      properties:
        scores:
          type: object
          description: Danger score in [0, 1] per obstacle id.
          minProperties: 1
          propertyNames: {maxLength: 256}
          additionalProperties: {type: number, minimum: 0, maximum: 1}
        trust: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        half_life_s: {type: [number, "null"], exclusiveMinimum: 0, maximum: 3200000000, description: "This reading's half-life, seconds (else the session's)."}
        source: {type: string, maxLength: 256}

    PromptRequest:
      type: object
      required: [text]
      additionalProperties: false
      properties:
        text: {type: string, minLength: 1, maxLength: 4096, description: "At most `TWINPATH_MAX_PROMPT_BYTES` bytes (default 4,096) once trimmed: longer is 413 `prompt_too_long`."}
        trust: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        sensor: {type: string, enum: [lexicon, llm]}
        samples: {type: integer, minimum: 1, maximum: 16}
        half_life_s: {type: [number, "null"], exclusiveMinimum: 0, maximum: 3200000000, description: "This reading's half-life, seconds (else the session's)."}
        source: {type: string, maxLength: 256}
        language:
          type: string
          enum: [en, es, de]
          description: "The prompt's language (ISO 639-1): the lexicon reads every clause in it instead of detecting the language of each. A prompt that does not read as that language scores nothing (every obstacle `missing`). The `llm` sensor reads any language and ignores it."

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
          description: "Obstacles given no score; left as they were. Every obstacle when the lexicon reads the prompt in none of its languages (English, Spanish, German)."
        note: {type: string}
        reasons:
          type: object
          description: "Why the sensor gave each score, per obstacle id. The lexicon's end with the language it read the prompt in (`; read in Spanish`), or say why it read nothing."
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
              description: The raw text of each answer, one per sample that answered (its first 16 KiB; a cut one ends in …).
              items: {type: string}
        clamped:
          type: array
          description: "Scores the model gave outside [0, 1], with the raw number; each was fused clamped to 0 or 1. Present when there are any."
          items:
            type: object
            required: [obstacle, raw]
            properties:
              obstacle: {type: string}
              raw: {type: number}
              sample: {type: integer, minimum: 1, description: "The sample that gave it, when the prompt was sampled."}
        disagreements:
          type: object
          description: "With the `llm` sensor the lexicon reads the prompt too: the obstacles where the two scores differ by more than `margin`, and what the session's `disagreements` setting fused for them (`action`). Present when there are any."
          required: [margin, action, obstacles]
          properties:
            margin: {type: number, minimum: 0, maximum: 1}
            action: {$ref: "#/components/schemas/DisagreementAction"}
            obstacles:
              type: object
              additionalProperties:
                type: object
                required: [llm, lexicon, lexicon_reason]
                properties:
                  llm: {type: number, minimum: 0, maximum: 1, description: "The model's score (the mean, when sampled)."}
                  lexicon: {type: number, minimum: 0, maximum: 1}
                  lexicon_reason: {type: string}
        failed_samples:
          type: array
          description: "Samples that failed while a majority of them answered (the rest were fused). Present when there are any."
          items:
            type: object
            required: [sample, reason]
            properties:
              sample: {type: integer, minimum: 1}
              reason: {type: string}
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
                oneOf:
                  - title: GeoJsonPolygon
                    type: object
                    required: [type, coordinates]
                    properties:
                      type: {const: Polygon}
                      coordinates:
                        type: array
                        description: The exterior ring, then any holes.
                        minItems: 1
                        items: {$ref: "#/components/schemas/Ring"}
                  - title: GeoJsonMultiPolygon
                    type: object
                    required: [type, coordinates]
                    properties:
                      type: {const: MultiPolygon}
                      coordinates:
                        type: array
                        minItems: 1
                        items:
                          type: array
                          minItems: 1
                          items: {$ref: "#/components/schemas/Ring"}
              properties:
                type: object
                properties:
                  id: {type: [string, number], maxLength: 256}
                  family: {type: string, maxLength: 1024}
                  name: {type: string, maxLength: 1024}
                  description: {type: string, maxLength: 4096}
                  ifc_class: {type: string, maxLength: 1024}
                  material: {type: string, maxLength: 1024}
                  room: {type: string, maxLength: 1024}
                  kind: {type: string, enum: [solid, zone]}
                  gain: {type: number, minimum: 0}
                  gain_rule: {type: string, enum: [mean, above_prior]}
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
                required: [role, algorithm, metrics, exposure, risk]
                properties:
                  role: {type: string, enum: [plan, baseline]}
                  algorithm: {$ref: "#/components/schemas/Algorithm"}
                  metrics: {$ref: "#/components/schemas/Metrics"}
                  exposure:
                    type: array
                    items: {$ref: "#/components/schemas/Exposure"}
                  risk: {type: number, minimum: 0}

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
          description: "Also plan the A* baseline (γ = 0, w1 = w2 = 1), within the same keep-out zones. Default: false."
        max_risk: {$ref: "#/components/schemas/MaxRisk"}
        max_detour: {$ref: "#/components/schemas/MaxDetour"}
        keepout: {$ref: "#/components/schemas/Keepout"}

    Metrics:
      type: object
      required: [length, min_clearance, mean_clearance, cost, expansions, millis, suboptimality_bound]
      properties:
        length: {type: number, minimum: 0, description: metres}
        min_clearance: {type: [number, "null"], description: "metres to the nearest footprint or base-map cell centre; null without either"}
        mean_clearance: {type: [number, "null"]}
        cost: {type: number, minimum: 0}
        expansions: {type: integer, minimum: 0}
        millis: {type: number, minimum: 0}
        suboptimality_bound: {type: number, minimum: 1}

    Path:
      type: object
      required: [path, metrics, exposure, risk]
      properties:
        path:
          type: array
          minItems: 1
          items: {$ref: "#/components/schemas/Position"}
          description: Cell centres from start to goal, metres.
        metrics: {$ref: "#/components/schemas/Metrics"}
        exposure:
          type: array
          items: {$ref: "#/components/schemas/Exposure"}
          description: One entry per obstacle whose influence the path enters, most exposed first.
        risk: {type: number, minimum: 0, description: "The sum of the exposures."}

    PlanAnswer:
      allOf:
        - $ref: "#/components/schemas/Path"
        - type: object
          required: [algorithm, detour, keepout]
          properties:
            algorithm: {$ref: "#/components/schemas/Algorithm"}
            detour: {type: boolean, description: "Whether the path is the detour the risk budget asked for (then `algorithm` is `astar`, the search that found it)."}
            keepout:
              type: array
              items: {type: string}
              description: Ids of the obstacles whose keep-out is active.
            baseline: {$ref: "#/components/schemas/Path"}
