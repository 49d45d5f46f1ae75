openapi: 3.1.0
jsonSchemaDialect: https://spec.openapis.org/oas/3.1/dialect/base
info:
  title: armplan
  version: 0.1.0
  summary: Collision-free paths for robot arms from Monte-Carlo Delaunay roadmaps.
  license:
    name: MIT OR Apache-2.0
    identifier: MIT OR Apache-2.0
  description: |
    armplan plans collision-free paths for serial robot arms. A *scene* (robot, obstacles,
    roadmap parameters) is prepared once: Monte-Carlo joint samples, a 3D Delaunay roadmap
    over their end-effector points with IK continuation on sheets, and all-pairs shortest-path
    tables. Queries are then answered from the tables and post-processed (path point
    optimisation, refining, shortcutting, whole-path re-verification). The method, after
    Pi et al., "Research on robot manipulator path planning based on Delaunay map", with
    its corrections: `docs/design.md` in the repository.

    **Verification.** Every motion of a returned path (the straight joint-space line
    between two consecutive waypoints) is certified collision-free. With `optimize: true`
    (the default) the whole post-processed path is re-verified before it is returned
    (`timing_us.verify`). With `optimize: false` there is no whole-path pass (`verify` is
    0): each motion was certified when it was made, the roadmap edges when the scene was
    prepared and the endpoint connections, direct motion or local planner during the
    query.

    **Units.** Lengths and positions are in the robot's unit: centimetres for the built-in
    `pi-5dof` arm, otherwise whatever unit its DH table is written in (e.g. metres); every
    length of a scene (DH lengths, link radii, obstacles, margin) shares that unit. Angles and
    joint values are radians. Durations carry their unit in the field name (`_ms`, `_us`,
    `_s`). Rotations are unit quaternions `[w, x, y, z]`.

    **scene_id.** A scene's id is its canonical hash, computed after defaults are filled in:
    stable under key order, whitespace, defaults written out or left out, and `-0.0`;
    different for anything that changes the roadmap. Posting the same scene twice names the
    same roadmap; plan requests may carry the scene inline or name it by `scene_id`.
    `GET /v1/scenes/{scene_id}` answers the scene's definition with its status, so an id
    alone is enough to show or re-post a scene.

    **Defaults.** Optional request fields have the defaults stated in their schemas.
    Request bodies reject unknown fields. Responses may gain fields; clients should ignore
    fields they do not know.

    **Errors** are `application/problem+json` (RFC 9457) with a stable `code` and, where one
    field is at fault, `field` (a path into the request body such as
    `scene.obstacles[2].size[1]`). Outcomes are not errors: "no path" is a `200` answer with
    `status: no_path`. Any route answers `404` `not_found` for an unknown path and `405`
    `method_not_allowed` for a method it does not accept.

    **Bodies** are JSON: `Content-Type: application/json` or any `application/*+json` type
    (RFC 6839 suffix, e.g. `application/vnd.api+json`); anything else is `415`. A body is
    an object (an array is `422 invalid_request`, whatever its contents), and an integer
    field takes any integral number, also written `200.0` or `2e2` (JSON Schema's
    `integer`). A `Content-Length` over the size limit is `413` before any byte of the
    body is read; a body not received within the body-read timeout is `408`.

    **Connections** (HTTP/1.1): one is closed after an idle time between requests
    (`--keep-alive-ms`, default 60 s) and when a request's headers take too long from its
    first byte (`--header-timeout-ms`, 10 s); past the cap on open connections
    (`--max-connections`) a new one is answered `503 overloaded` (with `Retry-After`) and
    closed.
servers:
  - url: http://127.0.0.1:8080
    description: The default `armplan serve --listen` address.
tags:
  - name: scenes
    description: Prepare, inspect, export and evict roadmaps.
  - name: planning
    description: Single and batch path queries.
  - name: kinematics
    description: Forward and inverse kinematics of any supported arm.
  - name: operations
    description: Health, readiness and metrics.
  - name: viewer
    description: The web viewer, a single page with its assets, embedded in the binary.

paths:
  /v1/scenes:
    get:
      tags: [scenes]
      operationId: listScenes
      summary: List the scenes this service knows, a page at a time.
      description: |
        Every scene in memory (ready, building or failed) or in the store (ready), ordered
        by `scene_id`, with the bytes it takes in memory and in the store and when it was
        last used. Pages follow one another: pass the `next_after` of one page as `after`
        to get the next; the last page has no `next_after`.
      parameters:
        - name: limit
          in: query
          required: false
          description: The most scenes to return.
          schema: {type: integer, minimum: 1, maximum: 1000, default: 100}
        - name: after
          in: query
          required: false
          description: Return only scenes whose `scene_id` sorts after this one.
          schema: {type: string, maxLength: 64}
      responses:
        '200':
          description: A page of scenes.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SceneList'}
              example:
                scenes:
                - {scene_id: 5c0d1e2f9f1c2e7a4b3d5e6f8a0b1c2d, status: ready, memory_bytes: 90046120, store_bytes: 96371502, last_used_ms: 1797600000000}
                - {scene_id: 7a4b3d5e6f8a0b1c5c0d1e2f9f1c2e7a, status: building, memory_bytes: 0, store_bytes: 0}
                next_after: 7a4b3d5e6f8a0b1c5c0d1e2f9f1c2e7a
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}
    post:
      tags: [scenes]
      operationId: createScene
      summary: Start preparing a scene's roadmap, or report it prepared.
      description: |
        Validates the scene and starts its build (shared with every concurrent request for
        the same scene). Answers `202` with `status: building` while it runs, or `200` with
        `status: ready` and `stats` when the roadmap is prepared already (in memory or in
        the store). A scene whose last build failed is built again (a failure does not
        poison its id); `GET /v1/scenes/{scene_id}` reports the failure until then. A scene
        whose all-pairs tables alone (6 bytes per node pair, up to `samples * sheets` nodes
        plus the sampled layer, `ceil(samples / 4)`) would exceed the service's cache budget is refused with `422
        limit_exceeded` before any work.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Scene'}
            examples:
              paper:
                summary: The paper's arm and obstacle (cm)
                x-file: api/examples/paper-scene.json
                value:
                  {
                    "robot": "pi-5dof",
                    "obstacles": [
                      {
                        "type": "box",
                        "center": [
                          6.5,
                          15.5,
                          9.0
                        ],
                        "size": [
                          10,
                          13,
                          10
                        ]
                      }
                    ],
                    "roadmap": {
                      "samples": 2000,
                      "seed": 1
                    }
                  }
              ur5:
                summary: A UR5-like standard-DH arm (m) over a floor, beside a box
                x-file: api/examples/scene-ur5.json
                value:
                  {
                    "robot": {
                      "convention": "standard",
                      "joints": [
                        {
                          "alpha": 1.5707963267948966,
                          "a": 0.0,
                          "d": 0.089159,
                          "min": -6.283185307179586,
                          "max": 6.283185307179586
                        },
                        {
                          "alpha": 0.0,
                          "a": -0.425,
                          "d": 0.0,
                          "min": -6.283185307179586,
                          "max": 6.283185307179586
                        },
                        {
                          "alpha": 0.0,
                          "a": -0.39225,
                          "d": 0.0,
                          "min": -3.141592653589793,
                          "max": 3.141592653589793
                        },
                        {
                          "alpha": 1.5707963267948966,
                          "a": 0.0,
                          "d": 0.10915,
                          "min": -6.283185307179586,
                          "max": 6.283185307179586
                        },
                        {
                          "alpha": -1.5707963267948966,
                          "a": 0.0,
                          "d": 0.09465,
                          "min": -6.283185307179586,
                          "max": 6.283185307179586
                        },
                        {
                          "alpha": 0.0,
                          "a": 0.0,
                          "d": 0.0823,
                          "theta_offset": 0.0,
                          "min": -6.283185307179586,
                          "max": 6.283185307179586
                        }
                      ],
                      "link_radius": [
                        0.06,
                        0.05,
                        0.04,
                        0.04,
                        0.04,
                        0.03
                      ]
                    },
                    "obstacles": [
                      {
                        "type": "halfspace",
                        "normal": [
                          0,
                          0,
                          1
                        ],
                        "offset": -0.08
                      },
                      {
                        "type": "box",
                        "center": [
                          0.35,
                          0.35,
                          0.2
                        ],
                        "size": [
                          0.2,
                          0.2,
                          0.4
                        ],
                        "rotation": [
                          0.9238795325112867,
                          0.0,
                          0.0,
                          0.3826834323650898
                        ]
                      }
                    ],
                    "roadmap": {
                      "samples": 3000,
                      "seed": 7,
                      "margin": 0.005,
                      "max_edge_step": 0.8,
                      "engine": "dijkstra"
                    }
                  }
      responses:
        '200':
          description: The roadmap is prepared (`ready`), in memory or in the store.
          links:
            getScene:
              operationId: getScene
              parameters: {scene_id: '$response.body#/scene_id'}
            getRoadmap:
              operationId: getRoadmap
              parameters: {scene_id: '$response.body#/scene_id'}
            deleteScene:
              operationId: deleteScene
              parameters: {scene_id: '$response.body#/scene_id'}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SceneStatus'}
              examples:
                ready:
                  x-file: api/examples/response-scene-ready.json
                  value:
                    {
                      "status": "ready",
                      "scene_id": "4b0437b63c6be0970171c5da003ff7ad",
                      "stats": {
                        "blocked_edges": 2380,
                        "blocked_nodes": 254,
                        "candidate_edges": 35768,
                        "components": 1,
                        "engine": "dijkstra",
                        "joint_layer_edges": 3342,
                        "kept_edges": 28228,
                        "largest_component": 4243,
                        "nodes": 4243,
                        "points": 2000,
                        "sampled_nodes": 470,
                        "self_motion_edges": 1276,
                        "table_bytes": 108018294,
                        "timing_ms": {
                          "continuation": 73.4176,
                          "delaunay": 9.3418,
                          "edges": 483.0895,
                          "sampling": 2.0618,
                          "scene": 26.165104,
                          "tables": 1308.7949,
                          "total": 1902.8708
                        }
                      },
                      "robot": {
                        "always_colliding": [
                          [
                            "link0",
                            "link2"
                          ]
                        ],
                        "collision_shapes": 5,
                        "joint_names": [
                          "joint1",
                          "joint2",
                          "joint3",
                          "joint4",
                          "joint5"
                        ],
                        "self_collision_pairs": 5
                      }
                    }
        '202':
          description: The build has started (or was running already).
          links:
            getScene:
              operationId: getScene
              parameters: {scene_id: '$response.body#/scene_id'}
            getRoadmap:
              operationId: getRoadmap
              parameters: {scene_id: '$response.body#/scene_id'}
            deleteScene:
              operationId: deleteScene
              parameters: {scene_id: '$response.body#/scene_id'}
          headers:
            Location:
              description: The scene's status resource, `/v1/scenes/{scene_id}`.
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SceneStatus'}
              examples:
                building:
                  x-file: api/examples/response-scene-building.json
                  value:
                    {
                      "status": "building",
                      "scene_id": "cc87ee0a16c4d27644689391660150a4",
                      "robot": {
                        "always_colliding": [
                          [
                            "link0",
                            "link2"
                          ]
                        ],
                        "collision_shapes": 5,
                        "joint_names": [
                          "joint1",
                          "joint2",
                          "joint3",
                          "joint4",
                          "joint5"
                        ],
                        "self_collision_pairs": 5
                      }
                    }
        '400': {$ref: '#/components/responses/MalformedJson'}
        '408': {$ref: '#/components/responses/RequestTimeout'}
        '413': {$ref: '#/components/responses/BodyTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}

  /v1/scenes/{scene_id}:
    parameters:
      - $ref: '#/components/parameters/SceneId'
    get:
      tags: [scenes]
      operationId: getScene
      summary: A scene's build status, its definition and, once ready, its statistics.
      description: |
        Answers from memory or, for a scene prepared before a restart, from the store. The
        answer carries the scene's definition, `scene` (canonical: roadmap defaults written
        out), so a client that knows only the id can show or re-post the scene.
      responses:
        '200':
          description: The scene's status and definition.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SceneStatus'}
              examples:
                ready:
                  x-file: api/examples/response-scene-get-ready.json
                  value:
                    {
                      "status": "ready",
                      "scene_id": "4b0437b63c6be0970171c5da003ff7ad",
                      "stats": {
                        "blocked_edges": 2380,
                        "blocked_nodes": 254,
                        "candidate_edges": 35768,
                        "components": 1,
                        "engine": "dijkstra",
                        "joint_layer_edges": 3342,
                        "kept_edges": 28228,
                        "largest_component": 4243,
                        "nodes": 4243,
                        "points": 2000,
                        "sampled_nodes": 470,
                        "self_motion_edges": 1276,
                        "table_bytes": 108018294,
                        "timing_ms": {
                          "continuation": 73.4176,
                          "delaunay": 9.3418,
                          "edges": 483.0895,
                          "sampling": 2.0618,
                          "scene": 26.165104,
                          "tables": 1308.7949,
                          "total": 1902.8708
                        }
                      },
                      "robot": {
                        "always_colliding": [
                          [
                            "link0",
                            "link2"
                          ]
                        ],
                        "collision_shapes": 5,
                        "joint_names": [
                          "joint1",
                          "joint2",
                          "joint3",
                          "joint4",
                          "joint5"
                        ],
                        "self_collision_pairs": 5
                      },
                      "scene": {
                        "robot": "pi-5dof",
                        "obstacles": [
                          {
                            "type": "box",
                            "center": [
                              6.5,
                              15.5,
                              9.0
                            ],
                            "size": [
                              10.0,
                              13.0,
                              10.0
                            ]
                          }
                        ],
                        "roadmap": {
                          "engine": "auto",
                          "margin": 0.0,
                          "max_edge_step": 1.0,
                          "phi_grid": 32,
                          "samples": 2000,
                          "seed": 1,
                          "sheets": 2
                        }
                      }
                    }
                building:
                  x-file: api/examples/response-scene-get-building.json
                  value:
                    {
                      "status": "building",
                      "scene_id": "c028a41664e416fd770679d760d14fe5",
                      "robot": {
                        "collision_shapes": 6,
                        "joint_names": [
                          "joint1",
                          "joint2",
                          "joint3",
                          "joint4",
                          "joint5",
                          "joint6"
                        ],
                        "self_collision_pairs": 10
                      },
                      "scene": {
                        "robot": {
                          "joints": [
                            {
                              "a": 0.0,
                              "alpha": 1.5707963267948966,
                              "d": 0.089159,
                              "max": 6.283185307179586,
                              "min": -6.283185307179586
                            },
                            {
                              "a": -0.425,
                              "alpha": 0.0,
                              "d": 0.0,
                              "max": 6.283185307179586,
                              "min": -6.283185307179586
                            },
                            {
                              "a": -0.39225,
                              "alpha": 0.0,
                              "d": 0.0,
                              "max": 3.141592653589793,
                              "min": -3.141592653589793
                            },
                            {
                              "a": 0.0,
                              "alpha": 1.5707963267948966,
                              "d": 0.10915,
                              "max": 6.283185307179586,
                              "min": -6.283185307179586
                            },
                            {
                              "a": 0.0,
                              "alpha": -1.5707963267948966,
                              "d": 0.09465,
                              "max": 6.283185307179586,
                              "min": -6.283185307179586
                            },
                            {
                              "a": 0.0,
                              "alpha": 0.0,
                              "d": 0.0823,
                              "max": 6.283185307179586,
                              "min": -6.283185307179586,
                              "theta_offset": 0.0
                            }
                          ],
                          "convention": "standard",
                          "link_radius": [
                            0.06,
                            0.05,
                            0.04,
                            0.04,
                            0.04,
                            0.03
                          ]
                        },
                        "obstacles": [
                          {
                            "type": "halfspace",
                            "normal": [
                              0.0,
                              0.0,
                              1.0
                            ],
                            "offset": -0.08
                          },
                          {
                            "type": "box",
                            "center": [
                              0.35,
                              0.35,
                              0.2
                            ],
                            "rotation": [
                              0.9238795325112867,
                              0.0,
                              0.0,
                              0.3826834323650898
                            ],
                            "size": [
                              0.2,
                              0.2,
                              0.4
                            ]
                          }
                        ],
                        "roadmap": {
                          "engine": "dijkstra",
                          "margin": 0.005,
                          "max_edge_step": 0.8,
                          "phi_grid": 32,
                          "samples": 3000,
                          "seed": 7,
                          "sheets": 2
                        }
                      }
                    }
                failed:
                  x-file: api/examples/response-scene-get-failed.json
                  value:
                    {
                      "status": "failed",
                      "scene_id": "ce7b82706fa023b445d06d8dc6df7942",
                      "error": {
                        "type": "urn:armplan:problem:scene_failed",
                        "title": "Scene build failed",
                        "status": 422,
                        "detail": "the obstacles block every one of the roadmap's 4497 nodes (margin included)",
                        "code": "scene_failed"
                      },
                      "robot": {
                        "always_colliding": [
                          [
                            "link0",
                            "link2"
                          ]
                        ],
                        "collision_shapes": 5,
                        "joint_names": [
                          "joint1",
                          "joint2",
                          "joint3",
                          "joint4",
                          "joint5"
                        ],
                        "self_collision_pairs": 5
                      },
                      "scene": {
                        "robot": "pi-5dof",
                        "obstacles": [
                          {
                            "type": "halfspace",
                            "normal": [
                              0.0,
                              0.0,
                              1.0
                            ],
                            "offset": 5.0
                          }
                        ],
                        "roadmap": {
                          "engine": "auto",
                          "margin": 0.0,
                          "max_edge_step": 1.0,
                          "phi_grid": 32,
                          "samples": 2000,
                          "seed": 1,
                          "sheets": 2
                        }
                      }
                    }
        '404': {$ref: '#/components/responses/UnknownScene'}
        '500': {$ref: '#/components/responses/Internal'}
    patch:
      tags: [scenes]
      operationId: patchScene
      summary: Derive a new scene from this one by a JSON Patch, and start preparing it.
      description: |
        Applies the patch to the scene's definition (add, move or remove obstacles; any
        other member may be patched too) and prepares the result exactly as `POST
        /v1/scenes` of it would, with the same answers: its `scene_id` is the content hash
        of the patched definition (posting that definition in full names the same id) and
        `Location` names it. This scene is left as it is. The new scene shares this scene's
        robot layer and repairs from its scene layer (only what the changed obstacles touch
        is checked), so with the same robot and roadmap parameters it is ready in
        milliseconds (`tables` `pending` while its all-pairs tables compute). A patch that
        does not apply is `422 invalid_patch` (the operation's `path` or `from` in
        `field`, e.g. `[1].path`) or, for a `test` that failed, `409 patch_conflict`; a
        patched scene that is invalid gets the errors of `POST /v1/scenes`, its `field` in
        the patched scene (e.g. `obstacles[2].radius`).
      requestBody:
        required: true
        content:
          application/json-patch+json:
            schema: {$ref: '#/components/schemas/ScenePatch'}
            examples:
              move-and-add:
                summary: Move the paper box up 2 cm and add a named ball
                x-file: api/examples/scene-patch.json
                value:
                  [
                    {
                      "op": "test",
                      "path": "/obstacles/0/type",
                      "value": "box"
                    },
                    {
                      "op": "replace",
                      "path": "/obstacles/0/center",
                      "value": [
                        6.5,
                        15.5,
                        11.0
                      ]
                    },
                    {
                      "op": "add",
                      "path": "/obstacles/-",
                      "value": {
                        "type": "sphere",
                        "name": "part",
                        "center": [
                          -12,
                          -12,
                          20
                        ],
                        "radius": 2
                      }
                    }
                  ]
          application/json:
            schema: {$ref: '#/components/schemas/ScenePatch'}
      responses:
        '200':
          description: The patched scene is prepared (`ready`), in memory or in the store.
          headers:
            Location:
              description: The patched scene, `/v1/scenes/{scene_id}`.
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SceneStatus'}
        '202':
          description: The patched scene's preparation started (or was running).
          headers:
            Location:
              description: The patched scene, `/v1/scenes/{scene_id}`.
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SceneStatus'}
        '400': {$ref: '#/components/responses/MalformedJson'}
        '404': {$ref: '#/components/responses/UnknownScene'}
        '408': {$ref: '#/components/responses/RequestTimeout'}
        '409':
          description: A `test` operation found another value (`patch_conflict`).
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '413': {$ref: '#/components/responses/BodyTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}
    delete:
      tags: [scenes]
      operationId: deleteScene
      summary: Evict a scene's roadmap from memory and from the store.
      description: A build in progress is cancelled. A later request for the scene rebuilds it.
      responses:
        '204':
          description: Evicted.
        '404': {$ref: '#/components/responses/UnknownScene'}
        '500': {$ref: '#/components/responses/Internal'}

  /v1/scenes/{scene_id}/roadmap:
    parameters:
      - $ref: '#/components/parameters/SceneId'
    get:
      tags: [scenes]
      operationId: getRoadmap
      summary: Export a prepared roadmap for a viewer.
      description: |
        The first `limit` points (in point order), the graph nodes on them with their sheet
        and configuration, and the kept edges between returned nodes as pairs of node
        indices. `truncated` tells whether `limit` cut the roadmap short; `totals` gives the
        whole roadmap's sizes.
      parameters:
        - name: limit
          in: query
          required: false
          description: The most points to return (and their nodes and the edges among them).
          schema: {type: integer, minimum: 1, maximum: 30000, default: 5000}
        - name: wait_ms
          in: query
          required: false
          description: |
            How long to wait for a build in progress (milliseconds); past it the answer is
            `503` `build_timeout` with `Retry-After`.
          schema: {type: integer, minimum: 0, default: 0}
      responses:
        '200':
          description: The roadmap, or its first `limit` points.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RoadmapExport'}
              examples:
                small:
                  summary: Three points on two sheets (limit=3)
                  x-file: api/examples/response-roadmap.json
                  value:
                    {
                      "scene_id": "4b0437b63c6be0970171c5da003ff7ad",
                      "edges": [
                        [
                          0,
                          1
                        ],
                        [
                          1,
                          2
                        ],
                        [
                          3,
                          4
                        ]
                      ],
                      "nodes": [
                        {
                          "joints": [
                            -0.6127,
                            0.7164,
                            -0.2288,
                            -3.0402,
                            0.0
                          ],
                          "point": 0,
                          "sheet": 0
                        },
                        {
                          "joints": [
                            -0.6127,
                            0.2525,
                            0.6067,
                            -3.3343,
                            0.0
                          ],
                          "point": 0,
                          "sheet": 1
                        },
                        {
                          "joints": [
                            -0.6127,
                            0.2525,
                            0.6067,
                            -3.3343,
                            -1.3591
                          ],
                          "point": 0,
                          "sheet": 2
                        },
                        {
                          "joints": [
                            1.3233,
                            1.8935,
                            -0.7485,
                            -3.5012,
                            0.0
                          ],
                          "point": 1,
                          "sheet": 0
                        },
                        {
                          "joints": [
                            1.3233,
                            0.693,
                            1.6758,
                            -4.136,
                            0.0
                          ],
                          "point": 1,
                          "sheet": 1
                        },
                        {
                          "joints": [
                            -1.9784,
                            1.7964,
                            -1.4423,
                            -4.0847,
                            0.0
                          ],
                          "point": 2,
                          "sheet": 0
                        }
                      ],
                      "points": [
                        [
                          20.7603,
                          -14.5934,
                          13.4529
                        ],
                        [
                          2.4768,
                          9.8024,
                          23.5026
                        ],
                        [
                          -1.2761,
                          -2.9556,
                          15.1808
                        ]
                      ],
                      "totals": {
                        "edges": 28228,
                        "nodes": 4243,
                        "points": 2000
                      },
                      "truncated": true
                    }
        '404': {$ref: '#/components/responses/UnknownScene'}
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}

  /v1/scenes/{scene_id}/robot:
    parameters:
      - $ref: '#/components/parameters/SceneId'
    get:
      tags: [scenes]
      operationId: getRobotModel
      summary: Describe a scene's robot for a viewer.
      description: |
        The robot's kinematic tree and collision shapes, so that a client can pose every
        shape for any joint vector with its own forward kinematics. Links come parents
        first, the base (index 0) in the world frame; a link's frame is
        `parent frame * (origin, rotation) * motion(q[joint])` (URDF's parent * joint
        origin * joint motion: a rotation by `q[joint]` about `axis` for `revolute` and
        `continuous`, a translation along it for `prismatic`, none for `fixed`), and a
        shape's frame is its link's times the shape's `(origin, rotation)`; this is what
        `POST /v1/fk` computes.

        A URDF robot: its links in the order of `POST /v1/fk`'s `links` (the chain's and
        the links fixed to them) and its collision shapes (spheres, boxes, cylinders, the
        convex hulls of meshes). A DH robot: links `frame0` (the base) and, with the
        modified convention, `frame1`..`frame{dof}` (the DH frames, joint `k - 1` turning
        frame `k` about its `z`); with the standard convention, for each joint a moving
        link `link{k-1}` (frame `k - 1` turned about its `z`) with a fixed `frame{k}` below
        it. Either way link `frame{k}` is `POST /v1/fk`'s frame `k`, and each DH segment is
        a capsule (a sphere when it has no length) from its link's origin to the next
        frame's. Answered in any build state (building, ready, failed).
      responses:
        '200':
          description: The robot model.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RobotModel'}
              examples:
                twoLinks:
                  summary: A modified-DH arm of two joints (the second segment a ball)
                  value:
                    scene_id: 5f0c2b1e9d8a7c6b5f0c2b1e9d8a7c6b
                    joint_names: [joint1, joint2]
                    limits: [[-3.141592653589793, 3.141592653589793], [0.0, 3.141592653589793]]
                    links:
                      - {name: frame0, parent: null, origin: [0.0, 0.0, 0.0], rotation: [1.0, 0.0, 0.0, 0.0], joint: null, joint_type: fixed}
                      - {name: frame1, parent: 0, origin: [0.0, 0.0, 10.3], rotation: [1.0, 0.0, 0.0, 0.0], joint: 0, joint_type: revolute, axis: [0.0, 0.0, 1.0]}
                      - {name: frame2, parent: 1, origin: [0.0, 0.0, 0.0], rotation: [0.7071067811865476, 0.7071067811865475, 0.0, 0.0], joint: 1, joint_type: revolute, axis: [0.0, 0.0, 1.0]}
                    tip: 2
                    shapes:
                      - {link: 0, origin: [0.0, 0.0, 0.0], rotation: [1.0, 0.0, 0.0, 0.0], type: capsule, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 10.3], radius: 1.0}
                      - {link: 1, origin: [0.0, 0.0, 0.0], rotation: [1.0, 0.0, 0.0, 0.0], type: sphere, radius: 1.0}
        '404': {$ref: '#/components/responses/UnknownScene'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}

  /v1/plan:
    post:
      tags: [planning]
      operationId: plan
      summary: Plan a collision-free path from start to goal.
      description: |
        Names the scene by `scene_id` or carries it inline as `scene` (exactly one). An
        unseen inline scene is built first, the build shared with every concurrent request
        for the same scene; waiting is bounded by `options.wait_ms`, past which the answer
        is `503` `build_timeout` with `Retry-After` (the build goes on). "No path" is a
        `200` answer with `status: no_path`.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/PlanRequest'}
            examples:
              paper:
                summary: The paper's query, joint vector to joint vector
                x-file: api/examples/plan-paper.json
                value:
                  {
                    "scene": {
                      "robot": "pi-5dof",
                      "obstacles": [
                        {
                          "type": "box",
                          "center": [
                            6.5,
                            15.5,
                            9.0
                          ],
                          "size": [
                            10,
                            13,
                            10
                          ]
                        }
                      ],
                      "roadmap": {
                        "samples": 2000,
                        "seed": 1
                      }
                    },
                    "start": {
                      "joints": [
                        1.11,
                        1.23,
                        -0.13,
                        -4.07,
                        0.0
                      ]
                    },
                    "goal": {
                      "joints": [
                        1.57,
                        1.02,
                        -1.82,
                        -1.82,
                        0.0
                      ]
                    },
                    "options": {
                      "wait_ms": 30000,
                      "optimize": true,
                      "timeout_ms": 1000,
                      "step": 0.8,
                      "seed": 1
                    }
                  }
              jointsToPosition:
                summary: From the paper's start to the point (0, 20, 0)
                x-file: api/examples/plan-joints-to-position.json
                value:
                  {
                    "scene": {
                      "robot": "pi-5dof",
                      "obstacles": [
                        {
                          "type": "box",
                          "center": [
                            6.5,
                            15.5,
                            9.0
                          ],
                          "size": [
                            10,
                            13,
                            10
                          ]
                        }
                      ],
                      "roadmap": {
                        "samples": 2000,
                        "seed": 1
                      }
                    },
                    "start": {
                      "joints": [
                        1.11,
                        1.23,
                        -0.13,
                        -4.07,
                        0.0
                      ]
                    },
                    "goal": {
                      "position": [
                        0,
                        20,
                        0
                      ]
                    }
                  }
              noPath:
                summary: No path, a fence through the arm's base between start and goal
                x-file: api/examples/plan-no-path.json
                value:
                  {
                    "scene": {
                      "robot": "pi-5dof",
                      "obstacles": [
                        {
                          "type": "box",
                          "center": [
                            31.0,
                            0.0,
                            0.0
                          ],
                          "size": [
                            59,
                            1,
                            160
                          ]
                        },
                        {
                          "type": "box",
                          "center": [
                            -31.0,
                            0.0,
                            0.0
                          ],
                          "size": [
                            59,
                            1,
                            160
                          ]
                        },
                        {
                          "type": "box",
                          "center": [
                            0.0,
                            0.0,
                            50.5
                          ],
                          "size": [
                            3,
                            1,
                            59
                          ]
                        }
                      ],
                      "roadmap": {
                        "samples": 300,
                        "seed": 1
                      }
                    },
                    "start": {
                      "joints": [
                        -1.11,
                        1.23,
                        -0.13,
                        -4.07,
                        0.0
                      ]
                    },
                    "goal": {
                      "joints": [
                        1.11,
                        1.23,
                        -0.13,
                        -4.07,
                        0.0
                      ]
                    },
                    "options": {
                      "timeout_ms": 10000
                    }
                  }
      responses:
        '200':
          description: A path was found (`found`), or none was (`no_path`).
          content:
            application/json:
              schema: {$ref: '#/components/schemas/PlanResponse'}
              examples:
                found:
                  x-file: api/examples/response-plan.json
                  value:
                    {
                      "status": "found",
                      "scene_id": "4b0437b63c6be0970171c5da003ff7ad",
                      "cache": "hit",
                      "method": "roadmap",
                      "path": {
                        "waypoints": [
                          {
                            "joints": [
                              1.11,
                              1.23,
                              -0.13,
                              -4.07,
                              0.0
                            ],
                            "position": [
                              4.9655,
                              10.0022,
                              19.9949
                            ]
                          },
                          {
                            "joints": [
                              1.2069,
                              1.4127,
                              -0.5268,
                              -3.9018,
                              0.0
                            ],
                            "position": [
                              3.9496,
                              10.3704,
                              18.8976
                            ]
                          },
                          {
                            "joints": [
                              1.3041,
                              1.476,
                              -0.7202,
                              -3.8178,
                              0.0
                            ],
                            "position": [
                              2.9337,
                              10.7386,
                              17.8004
                            ]
                          },
                          {
                            "joints": [
                              1.4924,
                              1.4967,
                              -0.9564,
                              -3.6943,
                              0.0
                            ],
                            "position": [
                              0.9019,
                              11.475,
                              15.6059
                            ]
                          },
                          {
                            "joints": [
                              1.8103,
                              1.2656,
                              -1.0777,
                              -3.5258,
                              0.0
                            ],
                            "position": [
                              -3.1617,
                              12.9477,
                              11.217
                            ]
                          },
                          {
                            "joints": [
                              1.7382,
                              1.2995,
                              -1.3392,
                              -3.1187,
                              0.0
                            ],
                            "position": [
                              -2.5419,
                              15.0434,
                              8.2196
                            ]
                          },
                          {
                            "joints": [
                              1.6661,
                              1.3333,
                              -1.6008,
                              -2.7115,
                              0.0
                            ],
                            "position": [
                              -1.5729,
                              16.4583,
                              5.6063
                            ]
                          },
                          {
                            "joints": [
                              1.618,
                              1.1767,
                              -1.7104,
                              -2.2658,
                              0.0
                            ],
                            "position": [
                              -0.8853,
                              18.7259,
                              2.5156
                            ]
                          },
                          {
                            "joints": [
                              1.57,
                              1.02,
                              -1.82,
                              -1.82,
                              0.0
                            ],
                            "position": [
                              0.0159,
                              19.9688,
                              -0.0045
                            ]
                          }
                        ],
                        "cartesian_length": 26.1088,
                        "joint_length": 3.4459,
                        "max_joint_step": 0.4458
                      },
                      "tables": "ready",
                      "timing_us": {
                        "connect": 100,
                        "local": 0,
                        "optimize": 149,
                        "other": 149,
                        "refine": 1,
                        "shortcut": 213,
                        "table": 70,
                        "total": 726,
                        "trajectory": 0,
                        "verify": 44
                      }
                    }
                noPath:
                  x-file: api/examples/response-plan-no-path.json
                  value:
                    {
                      "status": "no_path",
                      "scene_id": "1d5f1cd12189c4858c79f3e7460af17d",
                      "cache": "built",
                      "method": "local",
                      "detail": "start and goal are not connected by the roadmap, the direct motion or the local planner",
                      "tables": "pending",
                      "timing_us": {
                        "connect": 33,
                        "local": 10810,
                        "optimize": 0,
                        "other": 130,
                        "refine": 0,
                        "shortcut": 0,
                        "table": 362,
                        "total": 11335,
                        "trajectory": 0,
                        "verify": 0
                      }
                    }
        '400': {$ref: '#/components/responses/MalformedJson'}
        '404': {$ref: '#/components/responses/UnknownScene'}
        '408': {$ref: '#/components/responses/RequestTimeout'}
        '413': {$ref: '#/components/responses/BodyTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}

  /v1/plan/batch:
    post:
      tags: [planning]
      operationId: planBatch
      summary: Plan many queries on one scene.
      description: |
        Like `/v1/plan` for each query, in order. A query whose start or goal is rejected
        (in collision, out of limits, unreachable, wrong length) gives an item with
        `status: invalid` and its problem, so one bad query does not fail the batch; a bad
        scene or options still fail the whole request.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/BatchRequest'}
            examples:
              paper:
                summary: Three queries on the paper's scene; the third one's start collides with the box
                x-file: api/examples/batch.json
                value:
                  {
                    "scene": {
                      "robot": "pi-5dof",
                      "obstacles": [
                        {
                          "type": "box",
                          "center": [
                            6.5,
                            15.5,
                            9.0
                          ],
                          "size": [
                            10,
                            13,
                            10
                          ]
                        }
                      ],
                      "roadmap": {
                        "samples": 2000,
                        "seed": 1
                      }
                    },
                    "queries": [
                      {
                        "start": {
                          "joints": [
                            1.11,
                            1.23,
                            -0.13,
                            -4.07,
                            0.0
                          ]
                        },
                        "goal": {
                          "joints": [
                            1.57,
                            1.02,
                            -1.82,
                            -1.82,
                            0.0
                          ]
                        }
                      },
                      {
                        "start": {
                          "joints": [
                            1.11,
                            1.23,
                            -0.13,
                            -4.07,
                            0.0
                          ]
                        },
                        "goal": {
                          "position": [
                            0,
                            20,
                            0
                          ]
                        }
                      },
                      {
                        "start": {
                          "joints": [
                            1.17,
                            1.16,
                            -1.1,
                            -3.2,
                            0.0
                          ]
                        },
                        "goal": {
                          "joints": [
                            1.57,
                            1.02,
                            -1.82,
                            -1.82,
                            0.0
                          ]
                        }
                      }
                    ],
                    "options": {
                      "optimize": true
                    }
                  }
      responses:
        '200':
          description: One result per query, in order.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/BatchResponse'}
              examples:
                mixed:
                  x-file: api/examples/response-batch.json
                  value:
                    {
                      "scene_id": "4b0437b63c6be0970171c5da003ff7ad",
                      "cache": "hit",
                      "results": [
                        {
                          "status": "found",
                          "method": "roadmap",
                          "path": {
                            "waypoints": [
                              {
                                "joints": [
                                  1.11,
                                  1.23,
                                  -0.13,
                                  -4.07,
                                  0.0
                                ],
                                "position": [
                                  4.9655,
                                  10.0022,
                                  19.9949
                                ]
                              },
                              {
                                "joints": [
                                  1.2069,
                                  1.4127,
                                  -0.5268,
                                  -3.9018,
                                  0.0
                                ],
                                "position": [
                                  3.9496,
                                  10.3704,
                                  18.8976
                                ]
                              },
                              {
                                "joints": [
                                  1.3041,
                                  1.476,
                                  -0.7202,
                                  -3.8178,
                                  0.0
                                ],
                                "position": [
                                  2.9337,
                                  10.7386,
                                  17.8004
                                ]
                              },
                              {
                                "joints": [
                                  1.4924,
                                  1.4967,
                                  -0.9564,
                                  -3.6943,
                                  0.0
                                ],
                                "position": [
                                  0.9019,
                                  11.475,
                                  15.6059
                                ]
                              },
                              {
                                "joints": [
                                  1.8103,
                                  1.2656,
                                  -1.0777,
                                  -3.5258,
                                  0.0
                                ],
                                "position": [
                                  -3.1617,
                                  12.9477,
                                  11.217
                                ]
                              },
                              {
                                "joints": [
                                  1.7382,
                                  1.2995,
                                  -1.3392,
                                  -3.1187,
                                  0.0
                                ],
                                "position": [
                                  -2.5419,
                                  15.0434,
                                  8.2196
                                ]
                              },
                              {
                                "joints": [
                                  1.6661,
                                  1.3333,
                                  -1.6008,
                                  -2.7115,
                                  0.0
                                ],
                                "position": [
                                  -1.5729,
                                  16.4583,
                                  5.6063
                                ]
                              },
                              {
                                "joints": [
                                  1.618,
                                  1.1767,
                                  -1.7104,
                                  -2.2658,
                                  0.0
                                ],
                                "position": [
                                  -0.8853,
                                  18.7259,
                                  2.5156
                                ]
                              },
                              {
                                "joints": [
                                  1.57,
                                  1.02,
                                  -1.82,
                                  -1.82,
                                  0.0
                                ],
                                "position": [
                                  0.0159,
                                  19.9688,
                                  -0.0045
                                ]
                              }
                            ],
                            "cartesian_length": 26.1088,
                            "joint_length": 3.4459,
                            "max_joint_step": 0.4458
                          },
                          "timing_us": {
                            "connect": 44,
                            "local": 0,
                            "optimize": 133,
                            "other": 10,
                            "refine": 1,
                            "shortcut": 203,
                            "table": 84,
                            "total": 519,
                            "trajectory": 0,
                            "verify": 44
                          }
                        },
                        {
                          "status": "found",
                          "method": "roadmap",
                          "path": {
                            "waypoints": [
                              {
                                "joints": [
                                  1.11,
                                  1.23,
                                  -0.13,
                                  -4.07,
                                  0.0
                                ],
                                "position": [
                                  4.9655,
                                  10.0022,
                                  19.9949
                                ]
                              },
                              {
                                "joints": [
                                  1.2069,
                                  1.4127,
                                  -0.5268,
                                  -3.9018,
                                  0.0
                                ],
                                "position": [
                                  3.9496,
                                  10.3704,
                                  18.8976
                                ]
                              },
                              {
                                "joints": [
                                  1.3041,
                                  1.476,
                                  -0.7202,
                                  -3.8178,
                                  0.0
                                ],
                                "position": [
                                  2.9337,
                                  10.7386,
                                  17.8004
                                ]
                              },
                              {
                                "joints": [
                                  1.4924,
                                  1.4967,
                                  -0.9564,
                                  -3.6943,
                                  0.0
                                ],
                                "position": [
                                  0.9019,
                                  11.475,
                                  15.6059
                                ]
                              },
                              {
                                "joints": [
                                  1.8103,
                                  1.2656,
                                  -1.0777,
                                  -3.5258,
                                  0.0
                                ],
                                "position": [
                                  -3.1617,
                                  12.9477,
                                  11.217
                                ]
                              },
                              {
                                "joints": [
                                  1.6665,
                                  1.1588,
                                  -1.3673,
                                  -2.933,
                                  0.0
                                ],
                                "position": [
                                  -1.5808,
                                  16.4739,
                                  5.6085
                                ]
                              },
                              {
                                "joints": [
                                  1.5708,
                                  0.8327,
                                  -1.3829,
                                  -2.395,
                                  0.0
                                ],
                                "position": [
                                  0.0,
                                  20.0,
                                  0.0
                                ]
                              }
                            ],
                            "cartesian_length": 26.0823,
                            "joint_length": 2.8104,
                            "max_joint_step": 0.5928
                          },
                          "timing_us": {
                            "connect": 131,
                            "local": 0,
                            "optimize": 102,
                            "other": 7,
                            "refine": 0,
                            "shortcut": 176,
                            "table": 30,
                            "total": 481,
                            "trajectory": 0,
                            "verify": 35
                          }
                        },
                        {
                          "status": "invalid",
                          "error": {
                            "type": "urn:armplan:problem:start_invalid",
                            "title": "Start configuration invalid",
                            "status": 422,
                            "detail": "the start is in collision (link radii and margin included)",
                            "code": "start_invalid",
                            "field": "queries[2].start"
                          }
                        }
                      ],
                      "tables": "ready"
                    }
        '400': {$ref: '#/components/responses/MalformedJson'}
        '404': {$ref: '#/components/responses/UnknownScene'}
        '408': {$ref: '#/components/responses/RequestTimeout'}
        '413': {$ref: '#/components/responses/BodyTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}

  /v1/trajectory:
    post:
      tags: [planning]
      operationId: timeTrajectory
      summary: Time a given path on a scene, without planning.
      description: |
        Times `waypoints` (joint vectors in the robot's order) like `options.trajectory`
        times a plan's path: time-optimal with the corners blended, from rest to rest,
        within the velocity and acceleration limits at every instant. The scene (by id, or
        inline: prepared like a plan's) is what the path is certified against: every
        waypoint must be within the limits and collision-free (`422 path_invalid` naming
        `waypoints[i]` or `waypoints[i][j]`), every straight motion between consecutive
        waypoints certified, and every blend certified (made smaller, down to stopping at
        its corner, where it cannot be). At most 10,000 waypoints.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/TrajectoryRequest'}
      responses:
        '200':
          description: The timed trajectory.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/TrajectoryResponse'}
        '400': {$ref: '#/components/responses/MalformedJson'}
        '404': {$ref: '#/components/responses/UnknownScene'}
        '408': {$ref: '#/components/responses/RequestTimeout'}
        '413': {$ref: '#/components/responses/BodyTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}
  /v1/fk:
    post:
      tags: [kinematics]
      operationId: forwardKinematics
      summary: Frames and end-effector point of a joint vector.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/FkRequest'}
            examples:
              paperStart:
                summary: The paper's start configuration, about (5, 10, 20) cm
                x-file: api/examples/fk.json
                value:
                  {
                    "robot": "pi-5dof",
                    "joints": [
                      1.11,
                      1.23,
                      -0.13,
                      -4.07,
                      0.0
                    ]
                  }
      responses:
        '200':
          description: The end-effector point and every frame.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/FkResponse'}
              examples:
                paperStart:
                  x-file: api/examples/response-fk.json
                  value:
                    {
                      "position": [
                        4.9655,
                        10.0022,
                        19.9949
                      ],
                      "frames": [
                        {
                          "origin": [
                            0.0,
                            0.0,
                            0.0
                          ],
                          "rotation": [
                            1.0,
                            0.0,
                            0.0,
                            0.0
                          ]
                        },
                        {
                          "origin": [
                            0.0,
                            0.0,
                            10.3
                          ],
                          "rotation": [
                            0.8499,
                            0.0,
                            0.0,
                            0.526943
                          ]
                        },
                        {
                          "origin": [
                            0.0,
                            0.0,
                            10.3
                          ],
                          "rotation": [
                            0.275879,
                            0.705834,
                            -0.042401,
                            0.651069
                          ]
                        },
                        {
                          "origin": [
                            1.5308,
                            3.0836,
                            20.0076
                          ],
                          "rotation": [
                            0.317586,
                            0.707098,
                            0.003536,
                            0.631775
                          ]
                        },
                        {
                          "origin": [
                            4.0924,
                            8.2434,
                            31.326
                          ],
                          "rotation": [
                            0.422732,
                            -0.319737,
                            0.630689,
                            -0.566831
                          ]
                        },
                        {
                          "origin": [
                            4.9655,
                            10.0022,
                            19.9949
                          ],
                          "rotation": [
                            0.072829,
                            -0.525005,
                            0.846774,
                            0.045154
                          ]
                        }
                      ]
                    }
        '400': {$ref: '#/components/responses/MalformedJson'}
        '408': {$ref: '#/components/responses/RequestTimeout'}
        '413': {$ref: '#/components/responses/BodyTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}

  /v1/ik:
    post:
      tags: [kinematics]
      operationId: inverseKinematics
      summary: Joint vectors that reach a point or a pose.
      description: |
        A point: analytic for the `pi-5dof` arm family (per approach angle `phi` and
        branch), damped least squares from `seed` otherwise. A pose (`orientation` given):
        damped least squares on the 6-D pose error for every arm, with restarts. An
        unreachable point or pose answers `200` with no solutions. No collision check (no
        scene).
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/IkRequest'}
            examples:
              paperGoal:
                summary: Elbow-up, front solutions for (0, 20, 0) cm over a 16-step phi grid
                x-file: api/examples/ik.json
                value:
                  {
                    "robot": "pi-5dof",
                    "position": [
                      0,
                      20,
                      0
                    ],
                    "elbow": "up",
                    "shoulder": "front",
                    "phi_grid": 16
                  }
      responses:
        '200':
          description: The solutions within the joint limits.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/IkResponse'}
              examples:
                paperGoal:
                  x-file: api/examples/response-ik.json
                  value:
                    {
                      "solutions": [
                        {
                          "joints": [
                            1.570796,
                            0.635503,
                            -1.032793,
                            -2.744303,
                            0.0
                          ],
                          "phi": -3.141593,
                          "elbow": "up",
                          "shoulder": "front"
                        },
                        {
                          "joints": [
                            1.570796,
                            0.965907,
                            -1.662437,
                            -2.052364,
                            0.0
                          ],
                          "phi": -2.748894,
                          "elbow": "up",
                          "shoulder": "front"
                        },
                        {
                          "joints": [
                            1.570796,
                            1.018005,
                            -2.055163,
                            -1.319037,
                            0.0
                          ],
                          "phi": -2.356194,
                          "elbow": "up",
                          "shoulder": "front"
                        },
                        {
                          "joints": [
                            1.570796,
                            0.708874,
                            -2.156786,
                            -0.515583,
                            0.0
                          ],
                          "phi": -1.963495,
                          "elbow": "up",
                          "shoulder": "front"
                        },
                        {
                          "joints": [
                            1.570796,
                            0.225845,
                            -1.918076,
                            0.121435,
                            0.0
                          ],
                          "phi": -1.570796,
                          "elbow": "up",
                          "shoulder": "front"
                        }
                      ]
                    }
        '400': {$ref: '#/components/responses/MalformedJson'}
        '408': {$ref: '#/components/responses/RequestTimeout'}
        '413': {$ref: '#/components/responses/BodyTooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/ValidationFailed'}
        '503': {$ref: '#/components/responses/Unavailable'}
        '500': {$ref: '#/components/responses/Internal'}

  /healthz:
    get:
      tags: [operations]
      operationId: healthz
      summary: Liveness.
      responses:
        '200':
          description: The process serves requests.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Health'}
              examples:
                ok:
                  x-file: api/examples/response-healthz.json
                  value:
                    {
                      "status": "ok"
                    }

  /readyz:
    get:
      tags: [operations]
      operationId: readyz
      summary: Readiness.
      responses:
        '200':
          description: Ready to take traffic.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Readiness'}
              examples:
                ready:
                  x-file: api/examples/response-readyz.json
                  value:
                    {
                      "status": "ready",
                      "builds_running": 0,
                      "scenes_ready": 2
                    }
        '503':
          description: 'Starting up or shutting down (`status: not_ready`).'
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Readiness'}
              example: {status: not_ready, scenes_ready: 0, builds_running: 0}

  /metrics:
    get:
      tags: [operations]
      operationId: metrics
      summary: Prometheus metrics.
      description: |
        Request counts and latencies labelled by route pattern (never raw URIs), and domain
        counters: builds and their stage times, cache hits, misses and evictions, plans by
        status and method, collision checks.
      responses:
        '200':
          description: Prometheus text exposition format.
          content:
            text/plain:
              schema: {type: string}
              example: |
                # TYPE armplan_http_requests_total counter
                armplan_http_requests_total{route="/v1/plan",method="POST",status="200"} 1027
                # TYPE armplan_scene_cache_total counter
                armplan_scene_cache_total{outcome="hit"} 1019

  /:
    get:
      tags: [viewer]
      operationId: viewer
      summary: The web viewer's page.
      description: |
        A single page that loads scenes, shows their build and roadmap, plans and animates
        the motion in 3D. It needs nothing but this service (no CDN). `Cache-Control:
        no-cache` (revalidate with the strong `ETag`); a `Content-Security-Policy` allows
        this origin only.
      parameters:
        - name: If-None-Match
          in: header
          required: false
          schema: {type: string}
      responses:
        '200':
          description: The page.
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control:
              schema: {const: no-cache}
          content:
            text/html:
              schema: {type: string}
        '304':
          description: Unchanged (`If-None-Match` named its ETag).
          headers:
            ETag: {$ref: '#/components/headers/ETag'}

  /assets/{file}:
    get:
      tags: [viewer]
      operationId: viewerAsset
      summary: A script, style sheet or other file of the viewer.
      description: |
        File names carry a content hash, so every answer is `Cache-Control: public,
        max-age=31536000, immutable`; the content type follows the extension.
      parameters:
        - name: file
          in: path
          required: true
          description: A file name as `GET /` references it, e.g. `index-<hash>.js`.
          schema: {type: string}
        - name: If-None-Match
          in: header
          required: false
          schema: {type: string}
      responses:
        '200':
          description: The file.
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
            Cache-Control:
              schema: {const: 'public, max-age=31536000, immutable'}
          content:
            text/javascript:
              schema: {type: string}
            text/css:
              schema: {type: string}
        '304':
          description: Unchanged (`If-None-Match` named its ETag).
          headers:
            ETag: {$ref: '#/components/headers/ETag'}
        '404': {$ref: '#/components/responses/NotFound'}

components:
  parameters:
    SceneId:
      name: scene_id
      in: path
      required: true
      description: The scene's canonical hash, as returned by `POST /v1/scenes` or a plan answer.
      schema: {$ref: '#/components/schemas/SceneId'}

  headers:
    ETag:
      description: A strong validator of the file's bytes.
      schema: {type: string}
    Retry-After:
      description: Seconds to wait before retrying (also in the body as `retry_after_s`).
      required: true
      schema: {type: integer, minimum: 0}

  responses:
    MalformedJson:
      description: The body is not well-formed JSON (`malformed_json`).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          example:
            type: urn:armplan:problem:malformed_json
            title: Malformed JSON
            status: 400
            detail: 'expected `,` or `}` at line 3 column 5'
            code: malformed_json
    UnknownScene:
      description: No scene with this `scene_id` is known (`unknown_scene`).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          example:
            type: urn:armplan:problem:unknown_scene
            title: Unknown scene
            status: 404
            detail: no scene 9f1c2e7a4b3d5e6f is known; post it to /v1/scenes or send it inline
            code: unknown_scene
            field: scene_id
    BodyTooLarge:
      description: |
        The body exceeds the size limit (`body_too_large`): by its `Content-Length`
        (refused before the body is read) or as it arrives. The connection is closed.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          example:
            type: urn:armplan:problem:body_too_large
            title: Body too large
            status: 413
            detail: the body exceeds the service's size limit of 4194304 bytes
            code: body_too_large
    RequestTimeout:
      description: |
        The body did not arrive within the body-read timeout (`request_timeout`;
        `--body-timeout-ms`, default 30 s). The connection is closed.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          example:
            type: urn:armplan:problem:request_timeout
            title: Request timeout
            status: 408
            detail: the body did not arrive within 30000 ms
            code: request_timeout
    UnsupportedMediaType:
      description: |
        The `Content-Type` is not JSON (`unsupported_media_type`): neither
        `application/json` nor an `application/*+json` type (RFC 6839).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          example:
            type: urn:armplan:problem:unsupported_media_type
            title: Unsupported media type
            status: 415
            detail: 'expected Content-Type: application/json (or an application/*+json type)'
            code: unsupported_media_type
    ValidationFailed:
      description: |
        The body is JSON but cannot be answered: wrong shape (`invalid_request`: unknown,
        missing or mistyped field, both or neither of `scene_id` and `scene`), invalid scene
        (`invalid_scene`, `invalid_robot`, `invalid_obstacle`, `invalid_params`), invalid
        joint vector or position (`invalid_joints`; `invalid_position`: a coordinate not
        finite or beyond 1e6, on every route alike), start or goal in
        collision, out of limits or unreachable (`start_invalid`, `goal_invalid`,
        `unreachable`), a scene whose build failed (`scene_failed`), or a bound of this
        service exceeded (`limit_exceeded`).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          examples:
            invalidObstacle:
              x-file: api/examples/response-problem.json
              value:
                {
                  "type": "urn:armplan:problem:invalid_obstacle",
                  "title": "Invalid obstacle",
                  "status": 422,
                  "detail": "size[1] must be positive, got -13",
                  "code": "invalid_obstacle",
                  "field": "scene.obstacles[0].size[1]"
                }
            startInvalid:
              value:
                type: urn:armplan:problem:start_invalid
                title: Start configuration invalid
                status: 422
                detail: the start configuration collides with obstacle 0 (box)
                code: start_invalid
                field: start
            unknownField:
              value:
                type: urn:armplan:problem:invalid_request
                title: Invalid request
                status: 422
                detail: 'unknown field `smaples`, expected one of `samples`, `seed`, `margin`, `sheets`, `phi_grid`, `max_edge_step`, `engine`'
                code: invalid_request
                field: scene.roadmap
    Unavailable:
      description: |
        Overloaded (`overloaded`), or the scene's build did not finish within `wait_ms`
        (`build_timeout`; the build goes on). Retry after `Retry-After` seconds.
      headers:
        Retry-After: {$ref: '#/components/headers/Retry-After'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          examples:
            buildTimeout:
              x-file: api/examples/response-problem-build-timeout.json
              value:
                {
                  "type": "urn:armplan:problem:build_timeout",
                  "title": "Build timeout",
                  "status": 503,
                  "detail": "scene 1c769003103dfe13dca88fb5475dc309 is still being prepared after 100 ms; the build goes on",
                  "code": "build_timeout",
                  "retry_after_s": 2
                }
            overloaded:
              value:
                type: urn:armplan:problem:overloaded
                title: Overloaded
                status: 503
                detail: too many roadmap builds in progress
                code: overloaded
                retry_after_s: 1
    Internal:
      description: A fault of the service (`internal`); the cause is logged, not sent.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
          example:
            type: urn:armplan:problem:internal
            title: Internal error
            status: 500
            detail: an internal error occurred
            code: internal
    NotFound:
      description: No such route (`not_found`).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    MethodNotAllowed:
      description: The route does not accept this method (`method_not_allowed`).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}

  schemas:
    # ---- shared ----
    Point:
      description: A point or vector `[x, y, z]` in the robot's unit.
      type: array
      items: {type: number}
      minItems: 3
      maxItems: 3
    Quaternion:
      description: A unit quaternion `[w, x, y, z]` (normalised by the service; a norm far from 1 is rejected).
      type: array
      items: {type: number}
      minItems: 4
      maxItems: 4
    JointVector:
      description: One value per joint, base to tip (radians).
      type: array
      items: {type: number}
    SceneId:
      description: A scene's canonical hash (opaque to clients).
      type: string
      minLength: 1

    # ---- scene ----
    Scene:
      description: A robot, its obstacles and the roadmap parameters.
      type: object
      additionalProperties: false
      required: [robot]
      properties:
        robot: {$ref: '#/components/schemas/Robot'}
        obstacles:
          description: Obstacles in the world frame. Default none.
          type: array
          items: {$ref: '#/components/schemas/Obstacle'}
          default: []
        roadmap: {$ref: '#/components/schemas/RoadmapParams'}
    Robot:
      description: A preset name, a Denavit-Hartenberg table, or a URDF robot (an object with `urdf`).
      oneOf:
        - $ref: '#/components/schemas/RobotPreset'
        - $ref: '#/components/schemas/DhRobot'
        - $ref: '#/components/schemas/UrdfRobot'
    RobotPreset:
      description: |
        A built-in robot. `pi-5dof`: the paper's arm (modified DH, cm, link radius 1.0 cm,
        limits t1 [-pi,pi], t2 [0,pi], t3 [-pi,pi], t4 [-3pi/2,pi/2], t5 [-pi,pi]).
        `panda`: Franka Emika Panda from its URDF sphere model (59 spheres, hand and
        fingers included) and SRDF, metres, joints `panda_joint1..7`, tip `panda_link7`.
        `ur5`: UR5 on a table mount with a force-torque sensor and a Robotiq 85 gripper
        (40 spheres), metres, six arm joints, tip `wrist_3_link`. An unknown name is
        rejected with `invalid_robot`.
      type: string
      minLength: 1
      examples: [pi-5dof, panda, ur5]
    UrdfRobot:
      description: |
        A robot from its URDF document. The movable chain is the path of non-fixed joints
        from `base_link` to `tip_link`; links fixed to its links (flange, hand, fingers)
        move with them and keep their collision geometry. Joint vectors follow the chain's
        movable joints, base to tip (`robot.joint_names` of scene answers). Joints:
        revolute, continuous (bounds [-pi, pi]), prismatic, fixed; mimic (on a movable
        joint), floating and planar joints are refused. Collision geometry: `<collision>`
        spheres, boxes, cylinders, and meshes as the convex hull of their vertices (with
        `scale`). Self-collision: every link pair with at least two movable joints between
        them is checked, except the SRDF's `disable_collisions` pairs, or without an SRDF
        the pairs colliding in every one of 1,000 seeded configurations. Lengths are metres.
        A bad document is `invalid_robot` with `field` naming the element, e.g.
        `robot.urdf.joint[2].limit.lower`. DTDs (and so entity expansion) are refused;
        at most 4 MiB, 256 links, 256 joints, 4,096 collision elements.
      type: object
      additionalProperties: false
      required: [urdf]
      properties:
        urdf: {type: string, minLength: 1, description: 'The URDF document (XML text).'}
        srdf: {type: string, description: 'An SRDF document; its `disable_collisions` pairs are not checked.'}
        base_link: {type: string, description: 'Start of the chain. Default: the root link.'}
        tip_link: {type: string, description: 'End of the chain, the end-effector link. Default: the end of the only chain of movable joints (a tree with several needs it).'}
        meshes:
          description: 'Mesh files by the `filename` written in the URDF: base64 of an STL (binary or ASCII) or OBJ file, at most 16 MiB and 200,000 triangles each.'
          type: object
          additionalProperties: {type: string}
    DhRobot:
      description: A serial chain of revolute joints given by its DH table.
      type: object
      additionalProperties: false
      required: [convention, joints, link_radius]
      properties:
        convention: {$ref: '#/components/schemas/Convention'}
        joints:
          description: One row per joint, base to tip.
          type: array
          items: {$ref: '#/components/schemas/DhJoint'}
          minItems: 1
          maxItems: 12
        link_radius: {$ref: '#/components/schemas/LinkRadius'}
        self_collision:
          description: |
            Check the link capsules against each other: every pair with at least one link
            between them, except pairs the links in between are too short to keep apart
            (they touch in every configuration; reported in `robot.always_colliding`).
            `false`: no self-collision checks (the model before this check existed).
          type: boolean
          default: true
    Convention:
      description: |
        `modified` (Craig): `T_i = Rx(alpha) Dx(a) Rz(theta) Dz(d)`, rows
        `(alpha_{i-1}, a_{i-1}, d_i, theta_i)`; `standard`: `T_i = Rz(theta) Dz(d) Dx(a) Rx(alpha)`.
      type: string
      enum: [modified, standard]
    DhJoint:
      description: One revolute joint; the DH angle is `theta = q + theta_offset` for joint value `q` in `[min, max]`.
      type: object
      additionalProperties: false
      required: [alpha, a, d, min, max]
      properties:
        alpha: {type: number, description: 'Link twist (radians).'}
        a: {type: number, description: 'Link length (robot units).'}
        d: {type: number, description: 'Link offset (robot units).'}
        theta_offset: {type: number, default: 0, description: 'Added to the joint value to give the DH angle (radians).'}
        min: {type: number, description: 'Lower joint limit (radians), at most `max`.'}
        max: {type: number, description: 'Upper joint limit (radians).'}
    LinkRadius:
      description: |
        Collision radius of the links (robot units): one number for all, or one per link
        (link `i` runs from frame `i` to frame `i + 1`, frame 0 being the world origin, so
        one radius per joint).
      oneOf:
        - {type: number, minimum: 0}
        - type: array
          items: {type: number, minimum: 0}
          minItems: 1
    Obstacle:
      description: An obstacle, tagged by `type`. Coordinates in the robot's unit, world frame.
      oneOf:
        - $ref: '#/components/schemas/BoxObstacle'
        - $ref: '#/components/schemas/SphereObstacle'
        - $ref: '#/components/schemas/CylinderObstacle'
        - $ref: '#/components/schemas/CapsuleObstacle'
        - $ref: '#/components/schemas/ConvexObstacle'
        - $ref: '#/components/schemas/MeshObstacle'
        - $ref: '#/components/schemas/HalfSpaceObstacle'
      discriminator:
        propertyName: type
        mapping:
          box: '#/components/schemas/BoxObstacle'
          sphere: '#/components/schemas/SphereObstacle'
          cylinder: '#/components/schemas/CylinderObstacle'
          capsule: '#/components/schemas/CapsuleObstacle'
          convex: '#/components/schemas/ConvexObstacle'
          mesh: '#/components/schemas/MeshObstacle'
          halfspace: '#/components/schemas/HalfSpaceObstacle'
    ObstacleName:
      description: |
        An obstacle's name, unique in its scene, by which a scene patch can address it
        (`/obstacles/NAME/...`). Part of the scene's definition, so of its id; never of its
        roadmap (scenes that differ only in names share every obstacle's checks).
      allOf:
        - {type: string, pattern: '^[A-Za-z0-9_.-]{1,64}$'}
        - not: {type: string, pattern: '^([0-9]+|-)$'}
    ScenePatch:
      description: |
        A JSON Patch (RFC 6902) of a scene's definition (the `scene` of `GET
        /v1/scenes/{scene_id}`), applied in order, all or nothing. Paths are JSON Pointers
        (RFC 6901); where a pointer meets an array, a token that is not an index or `-`
        names the element whose `name` is that token (`/obstacles/fixture/center`).
      type: array
      maxItems: 1000
      items: {$ref: '#/components/schemas/PatchOperation'}
    PatchOperation:
      description: One JSON Patch operation, tagged by `op`.
      oneOf:
        - type: object
          additionalProperties: false
          required: [op, path, value]
          properties:
            op: {enum: [add, replace, test]}
            path: {type: string}
            value: {}
        - type: object
          additionalProperties: false
          required: [op, path]
          properties:
            op: {const: remove}
            path: {type: string}
        - type: object
          additionalProperties: false
          required: [op, from, path]
          properties:
            op: {enum: [move, copy]}
            from: {type: string}
            path: {type: string}
    BoxObstacle:
      description: A box with full side lengths `size` about `center`.
      type: object
      additionalProperties: false
      required: [type, center, size]
      properties:
        type: {const: box}
        name: {$ref: '#/components/schemas/ObstacleName'}
        center: {$ref: '#/components/schemas/Point'}
        size:
          description: Full side lengths along the box's local axes (not half-extents), each > 0.
          $ref: '#/components/schemas/Point'
        rotation:
          description: Orientation about the centre. Default identity `[1, 0, 0, 0]`.
          $ref: '#/components/schemas/Quaternion'
    SphereObstacle:
      description: A ball.
      type: object
      additionalProperties: false
      required: [type, center, radius]
      properties:
        type: {const: sphere}
        name: {$ref: '#/components/schemas/ObstacleName'}
        center: {$ref: '#/components/schemas/Point'}
        radius: {type: number, exclusiveMinimum: 0}
    CylinderObstacle:
      description: A solid cylinder whose axis is its local z axis, `height` long, centred on `center`.
      type: object
      additionalProperties: false
      required: [type, center, radius, height]
      properties:
        type: {const: cylinder}
        name: {$ref: '#/components/schemas/ObstacleName'}
        center: {$ref: '#/components/schemas/Point'}
        radius: {type: number, exclusiveMinimum: 0}
        height: {type: number, exclusiveMinimum: 0, description: 'Full height along the local z axis.'}
        rotation:
          description: Orientation about the centre. Default identity (axis along world z).
          $ref: '#/components/schemas/Quaternion'
    CapsuleObstacle:
      description: The segment `a`-`b` swept by a ball of `radius`.
      type: object
      additionalProperties: false
      required: [type, a, b, radius]
      properties:
        type: {const: capsule}
        name: {$ref: '#/components/schemas/ObstacleName'}
        a: {$ref: '#/components/schemas/Point'}
        b: {$ref: '#/components/schemas/Point'}
        radius: {type: number, exclusiveMinimum: 0}
    ConvexObstacle:
      description: The convex hull of `points` (at least 4, not all coplanar).
      type: object
      additionalProperties: false
      required: [type, points]
      properties:
        type: {const: convex}
        name: {$ref: '#/components/schemas/ObstacleName'}
        points:
          type: array
          items: {$ref: '#/components/schemas/Point'}
          minItems: 4
    MeshObstacle:
      description: A triangle mesh, treated as a surface (use `convex` or boxes for solids).
      type: object
      additionalProperties: false
      required: [type, vertices, triangles]
      properties:
        type: {const: mesh}
        name: {$ref: '#/components/schemas/ObstacleName'}
        vertices:
          type: array
          items: {$ref: '#/components/schemas/Point'}
          minItems: 3
        triangles:
          description: Zero-based indices into `vertices`, three distinct ones per triangle.
          type: array
          minItems: 1
          items:
            type: array
            items: {type: integer, minimum: 0, maximum: 4294967295}
            minItems: 3
            maxItems: 3
    HalfSpaceObstacle:
      description: |
        The solid half-space of points `p` with `normal . p <= offset` (`normal` normalised
        first); e.g. `normal [0, 0, 1]`, `offset -0.1` fills everything below `z = -0.1`.
      type: object
      additionalProperties: false
      required: [type, normal, offset]
      properties:
        type: {const: halfspace}
        name: {$ref: '#/components/schemas/ObstacleName'}
        normal:
          description: Outward normal, non-zero (need not be unit length).
          $ref: '#/components/schemas/Point'
        offset: {type: number, description: 'Offset along the unit normal (robot units).'}
    RoadmapParams:
      description: Roadmap parameters; each optional with the stated default.
      type: object
      additionalProperties: false
      properties:
        samples:
          description: |
            Collision-free Monte-Carlo samples (end-effector points) to draw. The service
            may bound it lower (`--max-samples`, default 10000): beyond its bound the answer
            is `422 limit_exceeded`.
          type: integer
          minimum: 4
          maximum: 30000
          default: 2000
        seed:
          description: Sampler seed; the same scene and seed give the same roadmap, byte for byte.
          type: integer
          minimum: 0
          maximum: 18446744073709551615
          default: 1
        margin:
          description: Safety margin added to every link radius (robot units).
          type: number
          minimum: 0
          default: 0
        sheets:
          description: Configurations per point (IK sheets; two are elbow up and elbow down).
          type: integer
          minimum: 1
          maximum: 4
          default: 2
        phi_grid:
          description: Approach angles tried per point and branch by the analytic IK (grid over [-pi, pi)).
          type: integer
          minimum: 1
          default: 32
        max_edge_step:
          description: Largest per-joint difference of a kept roadmap edge (radians).
          type: number
          exclusiveMinimum: 0
          default: 1.0
        engine: {$ref: '#/components/schemas/Engine'}
    Engine:
      description: |
        All-pairs shortest-path engine: `auto` (by graph size and density), `floyd_warshall`
        (blocked, parallel; the paper's), or `dijkstra` (from every source). Default `auto`.
      type: string
      enum: [auto, floyd_warshall, dijkstra]
      default: auto
    SceneList:
      description: A page of `GET /v1/scenes`, ordered by `scene_id`.
      type: object
      required: [scenes]
      properties:
        scenes:
          type: array
          items: {$ref: '#/components/schemas/SceneListing'}
        next_after:
          description: The `after` of the next page; absent on the last page.
          type: string
      additionalProperties: false
    SceneListing:
      description: One known scene.
      type: object
      required: [scene_id, status, memory_bytes, store_bytes]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        status: {$ref: '#/components/schemas/BuildState'}
        memory_bytes:
          description: Bytes its prepared roadmap takes in memory (0 when not in memory).
          type: integer
          minimum: 0
        store_bytes:
          description: Bytes of its files in the store (0 when not stored).
          type: integer
          minimum: 0
        last_used_ms:
          description: |
            When it was last used (prepared, planned on, read from the store; for a failed
            scene, when it failed), in milliseconds since the Unix epoch; absent while it
            builds.
          type: integer
          minimum: 0
      additionalProperties: false
    SceneStatus:
      description: |
        A scene's build status; `stats` when `ready`, `error` when `failed`; `scene`, its
        definition, in answers of `GET /v1/scenes/{scene_id}`.
      type: object
      required: [scene_id, status]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        status: {$ref: '#/components/schemas/BuildState'}
        stats: {$ref: '#/components/schemas/SceneStats'}
        error:
          description: Why the build failed (code `scene_failed`).
          $ref: '#/components/schemas/Problem'
        robot: {$ref: '#/components/schemas/RobotInfo'}
        scene:
          description: |
            The scene's definition in the service's canonical form: every roadmap parameter
            written out; the robot and the obstacles as the scene was first prepared under
            this id (another spelling of the same scene, e.g. its obstacles in another
            order or a preset written out as its table, has the same `scene_id`). Posting
            it names the same scene. Present in every answer of `GET
            /v1/scenes/{scene_id}` (building, ready or failed, in memory or only in the
            store); left out of `POST /v1/scenes` answers, whose client has just sent it.
          $ref: '#/components/schemas/Scene'
    RobotInfo:
      description: What the service made of the scene's robot (answers of `POST /v1/scenes` and `GET /v1/scenes/{scene_id}`).
      type: object
      additionalProperties: false
      required: [joint_names, collision_shapes, self_collision_pairs]
      properties:
        joint_names:
          description: The movable joints, base to tip (DH robots `joint1`..); the order of every joint vector.
          type: array
          items: {type: string}
        tip_link: {type: string, description: 'The end-effector link (URDF robots).'}
        collision_shapes: {type: integer, minimum: 0, description: 'Collision geometries of the robot (DH: one capsule per link).'}
        self_collision_pairs: {type: integer, minimum: 0, description: 'Link pairs checked for self-collision (DH robots: none).'}
        always_colliding:
          description: Link pairs left unchecked because they collided in every sampled configuration (URDF robots without an SRDF).
          type: array
          items:
            type: array
            items: {type: string}
            minItems: 2
            maxItems: 2
    BuildState:
      type: string
      enum: [building, ready, failed]
    SceneStats:
      description: Statistics of a prepared roadmap.
      type: object
      required: [points, nodes, candidate_edges, kept_edges, self_motion_edges, sampled_nodes, joint_layer_edges, components, largest_component, blocked_nodes, blocked_edges, table_bytes, engine, timing_ms]
      properties:
        points: {type: integer, minimum: 0, description: 'Samples of the robot layer (end-effector points; free of self-collision, the obstacles not yet applied).'}
        nodes: {type: integer, minimum: 0, description: 'Graph nodes: (point, sheet) pairs and the sampled layer that no obstacle blocks.'}
        candidate_edges: {type: integer, minimum: 0, description: 'Candidate edges: Delaunay edges per sheet, self-motion pairs, and the sampled layer''s joint-space neighbours.'}
        kept_edges: {type: integer, minimum: 0, description: 'Candidate edges whose motion is valid (the robot alone allows it and no obstacle blocks it).'}
        self_motion_edges: {type: integer, minimum: 0, description: 'Edges joining two configurations of one point.'}
        sampled_nodes: {type: integer, minimum: 0, description: 'Nodes of the sampled layer (joint-space coverage): points'' own sampled configurations that no sheet took, one point in four; their `sheet` is `sheets`.'}
        joint_layer_edges: {type: integer, minimum: 0, description: 'Kept edges between a sampled-layer node and its 10 nearest nodes in joint space.'}
        components: {type: integer, minimum: 0, description: 'Connected components.'}
        largest_component: {type: integer, minimum: 0, description: 'Nodes in the largest component.'}
        blocked_nodes: {type: integer, minimum: 0, description: 'Robot-layer nodes the obstacles block (left out of the graph).'}
        blocked_edges: {type: integer, minimum: 0, description: 'Robot-layer edges the obstacles block (left out of the graph).'}
        table_bytes: {type: integer, minimum: 0, description: 'Bytes of the all-pairs tables; 0 while they are computed in the background (plans answer `"tables": "pending"`).'}
        engine: {type: string, description: 'The engine of the tables (that ran, or that runs in the background): `floyd_warshall` or `dijkstra`.'}
        timing_ms: {$ref: '#/components/schemas/BuildTiming'}
    BuildTiming:
      description: Build time per stage (milliseconds); `total` is the whole build.
      type: object
      required: [sampling, delaunay, continuation, edges, scene, tables, total]
      properties:
        sampling: {type: number, minimum: 0, description: 'The robot layer''s stages (`sampling`, `delaunay`, `continuation`, `edges`) are built once per robot and roadmap parameters and shared by every scene over them: a scene that found its robot layer built reports the layer''s own build times.'}
        delaunay: {type: number, minimum: 0}
        continuation: {type: number, minimum: 0}
        edges: {type: number, minimum: 0}
        scene: {type: number, minimum: 0, description: 'The scene layer: which robot-layer nodes and edges the obstacles block, checked only near each obstacle.'}
        tables: {type: number, minimum: 0, description: '0 while the tables are computed in the background.'}
        total: {type: number, minimum: 0}
    RoadmapExport:
      description: A prepared roadmap, or its first `limit` points, for a viewer.
      type: object
      required: [scene_id, points, nodes, edges, truncated, totals]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        points:
          description: End-effector points (robot units); a point's index is its id.
          type: array
          items: {$ref: '#/components/schemas/Point'}
        nodes:
          description: Graph nodes; edges index this list.
          type: array
          items: {$ref: '#/components/schemas/RoadmapNode'}
        edges:
          description: Kept edges as pairs of indices into `nodes`, smaller first, sorted.
          type: array
          items:
            type: array
            items: {type: integer, minimum: 0, maximum: 4294967295}
            minItems: 2
            maxItems: 2
        truncated: {type: boolean, description: 'Whether `limit` cut the roadmap short.'}
        totals: {$ref: '#/components/schemas/RoadmapTotals'}
    RoadmapNode:
      type: object
      required: [point, sheet, joints]
      properties:
        point: {type: integer, minimum: 0, maximum: 4294967295, description: 'Index into `points`.'}
        sheet: {type: integer, minimum: 0, maximum: 4294967295, description: 'Sheet index (`0..sheets`), or `sheets` for a node of the sampled layer.'}
        joints: {$ref: '#/components/schemas/JointVector'}
    RoadmapTotals:
      description: Sizes of the whole roadmap.
      type: object
      required: [points, nodes, edges]
      properties:
        points: {type: integer, minimum: 0}
        nodes: {type: integer, minimum: 0}
        edges: {type: integer, minimum: 0}

    # ---- robot model ----
    RobotModel:
      description: A scene's robot as a tree of links with collision shapes (`GET /v1/scenes/{scene_id}/robot`).
      type: object
      required: [scene_id, joint_names, limits, links, tip, shapes]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        joint_names:
          description: The movable joints, base to tip; the order of every joint vector.
          type: array
          items: {type: string}
        limits:
          description: Each joint's `[min, max]` (radians; length units for prismatic joints).
          type: array
          items:
            type: array
            items: {type: number}
            minItems: 2
            maxItems: 2
        links:
          description: The links, parents first; index 0 is the base.
          type: array
          items: {$ref: '#/components/schemas/ModelLink'}
        tip: {type: integer, minimum: 0, description: 'Index in `links` of the end-effector link (its origin is the end-effector point).'}
        shapes:
          description: The collision shapes, grouped by link in link order.
          type: array
          items: {$ref: '#/components/schemas/ModelShape'}
    ModelLink:
      description: A link, its joint frame in its parent's frame (`parent * (origin, rotation) * motion`) and the joint that moves it.
      type: object
      required: [name, parent, origin, rotation, joint, joint_type]
      properties:
        name: {type: string, description: 'The URDF link name; `frame{k}`, `link{i}` for DH robots.'}
        parent:
          description: Index of the parent link (smaller than the link's own); `null` for the base.
          type: [integer, 'null']
          minimum: 0
        origin: {$ref: '#/components/schemas/Point'}
        rotation: {$ref: '#/components/schemas/Quaternion'}
        joint:
          description: Index in `joint_names` of the movable joint that moves the link relative to its parent; `null` for a fixed joint and the base.
          type: [integer, 'null']
          minimum: 0
        joint_type:
          description: The kind of that joint (`fixed` for the base).
          type: string
          enum: [revolute, continuous, prismatic, fixed]
        axis:
          description: Unit axis of the motion in the joint frame (movable joints only).
          allOf: [{$ref: '#/components/schemas/Point'}]
    ModelShape:
      description: |
        A collision shape on link `link`, its frame `(origin, rotation)` in the link frame,
        by `type`: `sphere` (`radius`, about the origin), `capsule` (the points within
        `radius` of the segment `a`-`b`), `box` (full side lengths `size`, centred),
        `cylinder` (`radius`, full `length` along the shape frame's `z`, centred), `hull`
        (the convex hull of `points`).
      type: object
      required: [link, origin, rotation, type]
      properties:
        link: {type: integer, minimum: 0, description: 'Index in `links`.'}
        origin: {$ref: '#/components/schemas/Point'}
        rotation: {$ref: '#/components/schemas/Quaternion'}
        type: {type: string, enum: [sphere, capsule, box, cylinder, hull]}
        radius: {type: number, minimum: 0}
        a: {$ref: '#/components/schemas/Point'}
        b: {$ref: '#/components/schemas/Point'}
        size: {$ref: '#/components/schemas/Point'}
        length: {type: number, minimum: 0}
        points:
          type: array
          items: {$ref: '#/components/schemas/Point'}
      oneOf:
        - properties: {type: {const: sphere}}
          required: [radius]
        - properties: {type: {const: capsule}}
          required: [a, b, radius]
        - properties: {type: {const: box}}
          required: [size]
        - properties: {type: {const: cylinder}}
          required: [radius, length]
        - properties: {type: {const: hull}}
          required: [points]

    # ---- planning ----
    PlanRequest:
      description: A query; exactly one of `scene_id` and `scene`.
      type: object
      additionalProperties: false
      required: [start, goal]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        scene: {$ref: '#/components/schemas/Scene'}
        start: {$ref: '#/components/schemas/Endpoint'}
        goal: {$ref: '#/components/schemas/Endpoint'}
        options: {$ref: '#/components/schemas/PlanOptions'}
      oneOf:
        - required: [scene_id]
        - required: [scene]
    Endpoint:
      description: A start or goal.
      oneOf:
        - $ref: '#/components/schemas/JointsEndpoint'
        - $ref: '#/components/schemas/PositionEndpoint'
        - $ref: '#/components/schemas/PoseEndpoint'
    JointsEndpoint:
      description: A configuration.
      type: object
      additionalProperties: false
      required: [joints]
      properties:
        joints: {$ref: '#/components/schemas/JointVector'}
    PositionEndpoint:
      description: |
        An end-effector point; the service picks the configuration (by IK, honouring the
        hints given) that connects best to the roadmap.
      type: object
      additionalProperties: false
      required: [position]
      properties:
        position: {$ref: '#/components/schemas/Point'}
        phi: {type: number, description: 'Approach angle `t2 + t3 + t4` (radians; analytic IK arms only). Default: any.'}
        elbow: {$ref: '#/components/schemas/Elbow'}
        shoulder: {$ref: '#/components/schemas/Shoulder'}
    PoseEndpoint:
      description: |
        An end-effector pose (the last DH frame, or a URDF robot's tip link). The service
        solves it by numerical IK (damped least squares on the 6-D pose error) from the
        configurations of the nearest roadmap nodes, the middle of the limits and up to 48
        deterministic random restarts, keeps the collision-free solutions within the
        tolerance, and plans to the one that connects best. `422 unreachable` (field
        `goal.pose`) only when no solve reaches the pose; `422 goal_invalid` when every
        solution found collides.
      type: object
      additionalProperties: false
      required: [pose]
      properties:
        pose: {$ref: '#/components/schemas/Pose'}
        tolerance: {$ref: '#/components/schemas/PoseTolerance'}
    Pose:
      description: A pose in world coordinates.
      type: object
      additionalProperties: false
      required: [position, orientation]
      properties:
        position: {$ref: '#/components/schemas/Point'}
        orientation: {$ref: '#/components/schemas/Quaternion'}
    PoseTolerance:
      description: How close a reached pose must be; each field optional.
      type: object
      additionalProperties: false
      properties:
        position:
          description: Largest distance of the reached origin from the target (robot units, > 0).
          type: number
          default: 0.001
        angle:
          description: Largest rotation angle between the reached and the target orientation (radians, in (0, pi]).
          type: number
          default: 0.01
    PlanOptions:
      description: Planning options; each optional with the stated default.
      type: object
      additionalProperties: false
      properties:
        wait_ms:
          description: |
            How long to wait for the scene's build (ms); past it `503` `build_timeout`. The
            service bounds it (`--max-wait-ms`, default 120000): beyond, `422 limit_exceeded`.
          type: integer
          minimum: 0
          default: 30000
        optimize:
          description: |
            `true`: path point optimisation, refining and shortcutting, then whole-path
            re-verification; `false`: the roadmap path as read from the tables, not
            re-verified as a whole (its motions were certified when they were made: roadmap
            edges when the scene was prepared, connections during the query).
          type: boolean
          default: true
        timeout_ms:
          description: |
            Planning deadline once the roadmap is ready (ms); past it `no_path`. The service
            bounds it (`--max-timeout-ms`, default 10000): beyond, `422 limit_exceeded`.
          type: integer
          minimum: 0
          default: 1000
        step:
          description: |
            Refining step, the largest joint difference between adjacent waypoints (radians),
            in [0.01, 2 pi]: it bounds the number of waypoints of the answer.
          type: number
          minimum: 0.01
          maximum: 6.283185307179586
          default: 0.8
        seed:
          description: Seed of the shortcutting RNG.
          type: integer
          minimum: 0
          maximum: 18446744073709551615
          default: 1
        trajectory:
          description: |
            Ask for a timed trajectory of the path (`trajectory` in the answer): `true` for
            the defaults, or the settings; `false` or absent for none. The trajectory is
            time-optimal for the path with its corners blended by circular arcs (Kunz and
            Stilman, RSS 2012) under per-joint velocity and acceleration limits, from rest
            to rest; the swept blends are certified collision-free against the scene (a
            blend that cannot be certified is made smaller, down to stopping at the corner).
          oneOf:
            - type: boolean
            - $ref: '#/components/schemas/TrajectorySettings'
    TrajectorySettings:
      description: Settings of a timed trajectory; each optional with the stated default.
      type: object
      additionalProperties: false
      properties:
        dt:
          description: Sampling step of the returned points (seconds).
          type: number
          minimum: 0.0001
          maximum: 1
          default: 0.01
        max_deviation:
          description: |
            Largest distance (radians, joint space) of a corner blend from its corner; `0`
            stops at every corner. Smaller in the answer (`trajectory.max_deviation`) when a
            blend of this size could not be certified.
          type: number
          minimum: 0
          maximum: 3.141592653589793
          default: 0.01
        limits: {$ref: '#/components/schemas/JointLimits'}
        velocity_scale:
          description: Factor on every velocity limit, in (0, 1].
          type: number
          exclusiveMinimum: 0
          maximum: 1
          default: 1
        acceleration_scale:
          description: Factor on every acceleration limit, in (0, 1].
          type: number
          exclusiveMinimum: 0
          maximum: 1
          default: 1
    JointLimits:
      description: |
        Per-joint limits, one value per movable joint (base to tip), overriding the robot's
        (URDF `<limit velocity>`) and the defaults (velocity 1 rad/s, acceleration 2 rad/s^2;
        URDF has no acceleration limits). A wrong length or a value that is not a number in
        (0, 1e6] is `422 invalid_params` naming it (`options.trajectory.limits.velocity[2]`).
      type: object
      additionalProperties: false
      properties:
        velocity:
          type: array
          items: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        acceleration:
          type: array
          items: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        jerk:
          description: Not supported yet; any value is refused with `422 invalid_params`.
          type: array
          items: {type: number}
    TimedTrajectory:
      description: |
        A timed trajectory in the shape of ROS `trajectory_msgs/JointTrajectory` (times in
        seconds, as numbers): samples every `dt`, the first at rest at the start, the last
        at rest at the goal (exactly at `duration`). At every instant each joint's speed and
        acceleration are within the limits used; positions lie on the blended path, within
        `max_deviation` of the planned waypoints.
      type: object
      required: [joint_names, points, duration, dt, max_deviation, velocity_limits, acceleration_limits]
      properties:
        joint_names: {type: array, items: {type: string}}
        points:
          type: array
          minItems: 1
          items: {$ref: '#/components/schemas/TrajectoryPoint'}
        duration: {type: number, minimum: 0, description: 'Seconds from the first point to the last.'}
        dt: {type: number, exclusiveMinimum: 0, description: 'Sampling step (seconds).'}
        max_deviation: {type: number, minimum: 0, description: 'The blend deviation used (radians).'}
        velocity_limits: {type: array, items: {type: number}, description: 'Per-joint velocity limits used (after scaling).'}
        acceleration_limits: {type: array, items: {type: number}, description: 'Per-joint acceleration limits used (after scaling).'}
    TrajectoryPoint:
      type: object
      required: [positions, velocities, accelerations, time_from_start]
      properties:
        positions: {type: array, items: {type: number}}
        velocities: {type: array, items: {type: number}}
        accelerations: {type: array, items: {type: number}}
        time_from_start: {type: number, minimum: 0}
    TrajectoryRequest:
      description: A path to time on a scene; exactly one of `scene_id` and `scene`.
      type: object
      additionalProperties: false
      required: [waypoints]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        scene: {$ref: '#/components/schemas/Scene'}
        waypoints:
          description: Joint vectors (the robot's joint order), at least one, at most 10,000.
          type: array
          minItems: 1
          items: {$ref: '#/components/schemas/JointVector'}
        trajectory: {$ref: '#/components/schemas/TrajectorySettings'}
        wait_ms:
          description: How long to wait for the scene's build (ms), as a plan's `options.wait_ms`.
          type: integer
          minimum: 0
          default: 30000
      oneOf:
        - required: [scene_id]
        - required: [scene]
    TrajectoryResponse:
      type: object
      required: [scene_id, cache, trajectory, timing_us]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        cache: {$ref: '#/components/schemas/CacheOutcome'}
        trajectory: {$ref: '#/components/schemas/TimedTrajectory'}
        timing_us: {type: integer, minimum: 0, description: 'Timing the path and certifying it (microseconds).'}
    PlanResponse:
      description: The answer to a query; `path` when `status` is `found`.
      type: object
      required: [status, scene_id, cache, tables, method, timing_us]
      properties:
        status: {$ref: '#/components/schemas/PlanStatus'}
        scene_id: {$ref: '#/components/schemas/SceneId'}
        cache: {$ref: '#/components/schemas/CacheOutcome'}
        tables: {$ref: '#/components/schemas/TablesState'}
        method: {$ref: '#/components/schemas/PlanMethod'}
        path: {$ref: '#/components/schemas/PlannedPath'}
        trajectory: {$ref: '#/components/schemas/TimedTrajectory'}
        timing_us: {$ref: '#/components/schemas/PlanTiming'}
        detail: {type: string, description: 'Why no path was found, or other remarks.'}
    PlanStatus:
      type: string
      enum: [found, no_path]
    CacheOutcome:
      description: '`hit`: in memory; `built`: built for this request (or a concurrent one); `loaded`: read from the store.'
      type: string
      enum: [hit, built, loaded]
    TablesState:
      description: |
        Whether the scene's all-pairs tables were ready for this answer. A scene is ready
        for plans as soon as its scene layer is computed over the robot layer (milliseconds);
        its tables follow in the background (about a second for the paper scene). Until
        then (`pending`) the roadmap part of an answer comes from a Dijkstra search of the
        same roadmap graph (the same certified edges, the path the tables would give, ties
        aside); once they are ready (`ready`) it is read from them.
      type: string
      enum: [ready, pending]
    PlanMethod:
      description: |
        The planner that produced the answer (for `no_path`, the last one that ran; the
        `/metrics` plan counters carry the same label):
        `roadmap` (endpoints connected to roadmap nodes, the path read from the tables),
        `direct` (the straight joint motion), `local` (the bounded local planner,
        RRT-Connect in joint space, solving the query directly when the roadmap connects
        nothing).
      type: string
      enum: [roadmap, direct, local]
    PlannedPath:
      description: Waypoints joined by straight joint-space motions, every one verified.
      type: object
      required: [waypoints, cartesian_length, joint_length, max_joint_step]
      properties:
        waypoints:
          type: array
          items: {$ref: '#/components/schemas/Waypoint'}
          minItems: 2
        cartesian_length: {type: number, minimum: 0, description: 'End-effector trace length (robot units).'}
        joint_length: {type: number, minimum: 0, description: 'Sum of joint-space distances of the motions (radians).'}
        max_joint_step: {type: number, minimum: 0, description: 'Largest single-joint difference between adjacent waypoints (radians).'}
    Waypoint:
      type: object
      required: [joints, position]
      properties:
        joints: {$ref: '#/components/schemas/JointVector'}
        position: {$ref: '#/components/schemas/Point'}
    PlanTiming:
      description: >-
        Time per planning stage (microseconds); a stage that did not run is 0. The stages add
        up to `total` exactly: `total = connect + table + local + optimize + refine + shortcut
        + verify + trajectory + other`.
      type: object
      required: [total, connect, table, local, optimize, refine, shortcut, verify, trajectory, other]
      properties:
        total: {type: integer, minimum: 0, description: 'The whole request, waiting for the build excluded.'}
        connect: {type: integer, minimum: 0, description: 'Resolving start and goal and their roadmap candidates, IK included.'}
        table: {type: integer, minimum: 0, description: 'Choosing the node pair, certifying its connections, reading the path from the tables.'}
        local: {type: integer, minimum: 0, description: 'The direct motion and the local planner, the fallbacks after the roadmap.'}
        optimize: {type: integer, minimum: 0}
        refine: {type: integer, minimum: 0}
        shortcut: {type: integer, minimum: 0}
        verify: {type: integer, minimum: 0}
        trajectory: {type: integer, minimum: 0, description: 'Timing the path and certifying its blends (when `options.trajectory` asked for it).'}
        other: {type: integer, minimum: 0, description: 'Everything outside the planner stages: reading the endpoints, waiting for and handing over to a planning thread, measuring the path.'}
    BatchRequest:
      description: Many queries on one scene; exactly one of `scene_id` and `scene`.
      type: object
      additionalProperties: false
      required: [queries]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        scene: {$ref: '#/components/schemas/Scene'}
        queries:
          description: The queries, at least one; the service bounds the count (`--max-batch`, default 256).
          type: array
          items: {$ref: '#/components/schemas/Query'}
          minItems: 1
        options: {$ref: '#/components/schemas/PlanOptions'}
      oneOf:
        - required: [scene_id]
        - required: [scene]
    Query:
      type: object
      additionalProperties: false
      required: [start, goal]
      properties:
        start: {$ref: '#/components/schemas/Endpoint'}
        goal: {$ref: '#/components/schemas/Endpoint'}
    BatchResponse:
      type: object
      required: [scene_id, cache, tables, results]
      properties:
        scene_id: {$ref: '#/components/schemas/SceneId'}
        cache: {$ref: '#/components/schemas/CacheOutcome'}
        tables: {$ref: '#/components/schemas/TablesState'}
        results:
          description: One item per query, in order.
          type: array
          items: {$ref: '#/components/schemas/BatchItem'}
    BatchItem:
      description: A query's result, or why it was rejected; told apart by `status`.
      oneOf:
        - $ref: '#/components/schemas/QueryResult'
        - $ref: '#/components/schemas/InvalidQuery'
    QueryResult:
      description: A plan answer without the scene fields.
      type: object
      required: [status, method, timing_us]
      properties:
        status: {$ref: '#/components/schemas/PlanStatus'}
        method: {$ref: '#/components/schemas/PlanMethod'}
        path: {$ref: '#/components/schemas/PlannedPath'}
        trajectory: {$ref: '#/components/schemas/TimedTrajectory'}
        timing_us: {$ref: '#/components/schemas/PlanTiming'}
        detail: {type: string}
    InvalidQuery:
      description: A query whose start or goal was rejected; `error.field` is a path into the batch request.
      type: object
      required: [status, error]
      properties:
        status: {const: invalid}
        error: {$ref: '#/components/schemas/Problem'}

    # ---- kinematics ----
    Elbow:
      description: 'Elbow branch (analytic IK): `up` (t3 <= 0) or `down`. Default: any.'
      type: string
      enum: [up, down]
    Shoulder:
      description: 'Shoulder branch (analytic IK): `front` (t1 = atan2(y, x)) or `back` (t1 + pi). Default: any.'
      type: string
      enum: [front, back]
    FkRequest:
      type: object
      additionalProperties: false
      required: [robot, joints]
      properties:
        robot: {$ref: '#/components/schemas/Robot'}
        joints: {$ref: '#/components/schemas/JointVector'}
    FkResponse:
      type: object
      required: [position, frames]
      properties:
        position:
          description: The end-effector point, the origin of the last frame (robot units).
          $ref: '#/components/schemas/Point'
        frames:
          description: '`dof + 1` frames in world coordinates: frame 0 is the base; DH: frame k the pose after k link transforms; URDF: frame k the link that movable joint k drives.'
          type: array
          items: {$ref: '#/components/schemas/Frame'}
        links:
          description: URDF robots only, every link's pose by name (base link frame).
          type: array
          items:
            type: object
            required: [name, origin, rotation]
            properties:
              name: {type: string}
              origin: {$ref: '#/components/schemas/Point'}
              rotation: {$ref: '#/components/schemas/Quaternion'}
    Frame:
      type: object
      required: [origin, rotation]
      properties:
        origin: {$ref: '#/components/schemas/Point'}
        rotation: {$ref: '#/components/schemas/Quaternion'}
    IkRequest:
      type: object
      additionalProperties: false
      required: [robot, position]
      properties:
        robot: {$ref: '#/components/schemas/Robot'}
        position: {$ref: '#/components/schemas/Point'}
        phi: {type: number, description: 'Approach angle `t2 + t3 + t4` (radians; analytic solver only). Default: every value of the grid.'}
        elbow: {$ref: '#/components/schemas/Elbow'}
        shoulder: {$ref: '#/components/schemas/Shoulder'}
        seed:
          description: 'Initial joint vector for the numerical solver (arms without the analytic one). Default: chosen by the service.'
          $ref: '#/components/schemas/JointVector'
        phi_grid:
          description: Number of `phi` values tried when `phi` is not given (analytic solver).
          type: integer
          minimum: 1
          default: 32
        orientation:
          description: |
            Target orientation: asks for pose IK (numerical for every arm, from `seed` or the
            service's seeds, then deterministic random restarts, until 8 distinct solutions
            within `tolerance`). Not with `phi`, `elbow`, `shoulder` or `phi_grid`.
          $ref: '#/components/schemas/Quaternion'
        tolerance:
          description: Tolerance of the pose (with `orientation` only).
          $ref: '#/components/schemas/PoseTolerance'
    IkResponse:
      description: Solutions within the joint limits (by `phi`, then branch); empty when the point is unreachable.
      type: object
      required: [solutions]
      properties:
        solutions:
          type: array
          items: {$ref: '#/components/schemas/IkSolution'}
    IkSolution:
      type: object
      required: [joints]
      properties:
        joints: {$ref: '#/components/schemas/JointVector'}
        phi: {type: number, description: 'The approach angle used (analytic solutions only).'}
        elbow: {$ref: '#/components/schemas/Elbow'}
        shoulder: {$ref: '#/components/schemas/Shoulder'}

    # ---- errors ----
    Problem:
      description: RFC 9457 problem details with a stable `code`.
      type: object
      required: [type, title, status, detail, code]
      properties:
        type: {type: string, format: uri, description: '`urn:armplan:problem:{code}`.'}
        title: {type: string, description: 'Short summary of the problem type.'}
        status: {type: integer, minimum: 100, maximum: 599, description: 'The HTTP status.'}
        detail: {type: string, description: 'What went wrong in this request.'}
        code: {$ref: '#/components/schemas/ProblemCode'}
        field:
          type: string
          description: The field at fault, a path into the request body (e.g. `scene.obstacles[2].size[1]`).
        retry_after_s:
          type: integer
          minimum: 0
          description: Seconds to wait before retrying (`503`); equals the `Retry-After` header.
    ProblemCode:
      description: |
        Stable codes and their statuses: 400 `malformed_json`; 404 `unknown_scene`,
        `not_found`; 405 `method_not_allowed`; 408 `request_timeout`; 409 `patch_conflict`; 413
        `body_too_large`; 415 `unsupported_media_type`; 422 `invalid_request`, `invalid_scene`,
        `invalid_robot`, `invalid_obstacle`, `invalid_params`, `invalid_joints`,
        `invalid_position`, `start_invalid`, `goal_invalid`, `unreachable`, `path_invalid`,
        `scene_failed`, `limit_exceeded`, `invalid_patch`;
        500 `internal`; 503 `overloaded`, `build_timeout`.
      type: string
      enum:
        - malformed_json
        - invalid_request
        - unsupported_media_type
        - body_too_large
        - request_timeout
        - invalid_scene
        - invalid_robot
        - invalid_obstacle
        - invalid_params
        - invalid_joints
        - invalid_position
        - start_invalid
        - goal_invalid
        - unreachable
        - path_invalid
        - unknown_scene
        - scene_failed
        - limit_exceeded
        - overloaded
        - build_timeout
        - invalid_patch
        - patch_conflict
        - not_found
        - method_not_allowed
        - internal

    # ---- operations ----
    Health:
      type: object
      required: [status]
      properties:
        status: {const: ok}
    Readiness:
      type: object
      required: [status, scenes_ready, builds_running]
      properties:
        status: {type: string, enum: [ready, not_ready]}
        scenes_ready: {type: integer, minimum: 0, description: 'Scenes prepared in memory.'}
        builds_running: {type: integer, minimum: 0, description: 'Roadmap builds in progress.'}
