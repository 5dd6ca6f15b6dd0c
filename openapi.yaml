openapi: 3.1.0
info:
  title: armplan
  version: 0.1.0
  summary: Robot-arm motion planning by optimal control (direct multiple shooting and MPC, Ipopt).
  description: |
    `POST /v1/plan`: a problem (arm, start, target, obstacles) and the method's settings in, a
    joint-velocity plan out. Units are SI and radians throughout. Around it, `GET /v1/presets` (the arm
    presets), `GET /openapi.yaml` (this document, as compiled into the server), the browser viewer
    (`GET /` and its files under `/viewer/`), and the operational endpoints `GET /healthz`,
    `GET /readyz` and `GET /metrics`. The `armplan` command-line program
    prints the same plan (`Plan`) and error (`ErrorBody`) bodies, without the service's `request_id`
    and `timing.queue_ms`.

    Every bound below is enforced by the service (api/include/armplan/api/limits.hpp is the source;
    this document and api/README.md repeat it). Unknown members are refused at every level
    (`additionalProperties: false`). A few rules depend on other members and cannot be written as
    plain JSON Schema; they are stated in the descriptions and enforced by the service:
    the sizes of `start`, `weights.R`, `arm.joint_min/joint_max/velocity_min/velocity_max` equal the
    arm's joint count n (3 for puma560; for a chain, the highest `joint` index + 1); for the direct
    method K = floor(terminal_time / dt + 1e-9) + 1 must lie in [1, 1000]; `joint_min <= joint_max` per joint;
    in a chain every joint 0..n-1 must drive at least one rotation; an `arm.collision_spheres` frame is at
    most the chain's length (9 for puma560); `collision.model` arm (the default) with obstacles needs collision
    spheres, so a chain without `arm.collision_spheres` is refused (field /arm/collision_spheres, rule
    required; the schema says so too); a box's `orientation` has norm 1 within 1e-6 (rule unit) and a plane's
    `normal` length >= 1e-9 (rule non-zero); the clearance constraints, steps (K, or mpc.horizon) x samples
    per step (collision.substeps, or the automatic number; 1 when not continuous) x bodies (collision
    spheres, or 1 for end_effector) x obstacles, are at most 400000 (rule clearance_rows, field
    /collision/substeps when set, else /obstacles); duplicate members are refused.
    A server may be configured with a smaller body limit (`--max-body-bytes`) and a smaller largest
    `solver.time_limit_ms` (`--max-time-limit-ms`) than the contract's; requests above them are refused
    as if the contract said so (413 body_too_large; 400 invalid_request on `/solver/time_limit_ms`).

    Errors have one body shape (`ErrorBody`). The first problem found is reported, in schema order;
    `error.field` is the JSON Pointer (RFC 6901) of the one member to blame, absent when no single
    member is. Code -> HTTP status: invalid_json, invalid_request 400; start_out_of_limits,
    start_in_collision, target_in_collision, infeasible, not_converged, solver_failed 422;
    time_limit_exceeded 504; body_too_large 413; unsupported_media_type 415; not_found 404;
    method_not_allowed 405; overloaded 429; shutting_down 503; request_timeout 408; headers_too_large 431;
    not_implemented 501; http_version_not_supported 505; internal_error 500.
    Every answer of `POST /v1/plan` (plan or error) carries the request's id, as the `X-Request-Id`
    header and as the body's top-level `request_id` (`PlanResponse`, `PlanErrorBody`).

    Any path not listed here answers 404 not_found (`components.responses.NotFound`); a listed path
    asked with a method it does not serve answers 405 method_not_allowed with an `Allow` header
    (`components.responses.MethodNotAllowed`). Neither carries a request id, and neither reads a body
    sent with it (the connection is closed instead).

    HTTP/1.1 (and 1.0) with keep-alive and pipelining: requests on one connection are answered in order,
    at most 1000 a connection; an idle connection is closed after 5 s. Before routing, on every path, the
    server refuses (with a request id, and closing the connection): a head (request line and headers)
    over 32 KiB, a header line over 8 KiB or more than 100 header fields, 431 headers_too_large; a head
    not complete 10 s after its first byte, or a body not complete 30 s after its head, 408
    request_timeout (a truncated body is never planned); a Content-Length over the body limit (before
    the body is read) or a chunked body that grows past it, 413 body_too_large; an HTTP version other
    than 1.1 and 1.0, 505 http_version_not_supported; a transfer coding other than chunked (compared
    without case), 501 not_implemented; a malformed request line, header, Content-Length or chunked
    framing, and Transfer-Encoding together with Content-Length, 400 invalid_request (rule
    http_framing); more than 1024 open connections, or more than 512 from one
    client (its IPv4 address or IPv6 /64), 429 overloaded with Retry-After.
paths:
  /v1/plan:
    post:
      operationId: plan
      summary: Plan a point-to-point motion.
      description: |
        The request is validated before it waits for a worker (a refused request costs no queue
        slot). An accepted plan waits in a bounded queue for one of the server's worker processes;
        `solver.time_limit_ms` (or the server's `--default-time-limit-ms` when the request sets
        none) counts from arrival, the wait included.
      parameters:
        - $ref: '#/components/parameters/RequestId'
      requestBody:
        required: true
        description: At most 1 MiB (or the server's smaller --max-body-bytes), at most 32 levels of nesting.
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PlanRequest'
            examples:
              seed-direct:
                summary: The seed scenario, direct method, preset defaults
                value:  # examples/seed-direct.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "direct",
                    "start": [-0.785398, -0.785398, -1.047198],
                    "target": [0.6270, 0.4149, 0.8512],
                    "obstacles": [
                      {"center": [0.55, -0.29, 0.86], "radius": 0.10},
                      {"center": [0.60, 0.06, 0.86], "radius": 0.10}
                    ],
                    "dt": 0.2,
                    "direct": {"terminal_time": 5.0}
                  }
              seed-mpc:
                summary: The seed scenario, MPC
                value:  # examples/seed-mpc.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "mpc",
                    "start": [-0.785398, -0.785398, -1.047198],
                    "target": [0.6270, 0.4149, 0.8512],
                    "obstacles": [
                      {"center": [0.55, -0.29, 0.86], "radius": 0.10},
                      {"center": [0.60, 0.06, 0.86], "radius": 0.10}
                    ],
                    "dt": 0.2,
                    "mpc": {"horizon": 10, "stop_distance": 0.001, "max_steps": 500}
                  }
              seed-formulation-direct:
                summary: The seed scenario in the seed's own formulation (tool point, at the steps), direct
                value:  # examples/seed-formulation-direct.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "direct",
                    "start": [-0.785398, -0.785398, -1.047198],
                    "target": [0.6270, 0.4149, 0.8512],
                    "obstacles": [
                      {"center": [0.55, -0.29, 0.86], "radius": 0.10},
                      {"center": [0.60, 0.06, 0.86], "radius": 0.10}
                    ],
                    "dt": 0.2,
                    "direct": {"terminal_time": 5.0},
                    "collision": {"model": "end_effector", "continuous": false}
                  }
              seed-formulation-mpc:
                summary: The seed scenario in the seed's own formulation, MPC
                value:  # examples/seed-formulation-mpc.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "mpc",
                    "start": [-0.785398, -0.785398, -1.047198],
                    "target": [0.6270, 0.4149, 0.8512],
                    "obstacles": [
                      {"center": [0.55, -0.29, 0.86], "radius": 0.10},
                      {"center": [0.60, 0.06, 0.86], "radius": 0.10}
                    ],
                    "dt": 0.2,
                    "mpc": {"horizon": 10, "stop_distance": 0.001, "max_steps": 500},
                    "collision": {"model": "end_effector", "continuous": false}
                  }
              full-request:
                summary: Every commonly used field spelled out with its default
                value:  # examples/full-request.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "direct",
                    "arm": {
                      "preset": "puma560",
                      "link_lengths": [0.672, 0.2337, 0.4318, 0.0203, 0.0837, 0.4318],
                      "joint_min": [-2.792527, -2.356194, -2.356194],
                      "joint_max": [2.792527, 2.356194, 2.356194],
                      "velocity_min": [-1.0, -1.0, -1.0],
                      "velocity_max": [1.0, 1.0, 1.0]
                    },
                    "start": [-0.785398, -0.785398, -1.047198],
                    "target": [0.6270, 0.4149, 0.8512],
                    "obstacles": [
                      {"center": [0.55, -0.29, 0.86], "radius": 0.10},
                      {"center": [0.60, 0.06, 0.86], "radius": 0.10}
                    ],
                    "collision": {"model": "arm", "continuous": true},
                    "dt": 0.2,
                    "weights": {"Q": [1, 1, 1], "R": [1, 1, 1], "Q_terminal": [10, 10, 10]},
                    "direct": {"terminal_time": 5.0},
                    "mpc": {"horizon": 10, "stop_distance": 0.001, "max_steps": 500, "terminal_weight": 0},
                    "solver": {"tolerance": 1.0e-8, "max_iterations": 3000, "time_limit_ms": 10000}
                  }
              panda-direct:
                summary: A 7-joint Franka Panda among a table, a sphere and a box (direct)
                value:  # examples/panda-direct.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "direct",
                    "arm": {
                      "preset": "panda",
                      "acceleration_max": [
                        15,
                        7.5,
                        10,
                        12.5,
                        15,
                        20,
                        20
                      ]
                    },
                    "start": [
                      0.0,
                      -0.785,
                      0.0,
                      -2.356,
                      0.0,
                      1.571,
                      0.785
                    ],
                    "target": [
                      0.45,
                      0.35,
                      0.35
                    ],
                    "obstacles": [
                      {
                        "type": "plane",
                        "point": [
                          0,
                          0,
                          0
                        ],
                        "normal": [
                          0,
                          0,
                          1
                        ]
                      },
                      {
                        "center": [
                          0.45,
                          0.05,
                          0.45
                        ],
                        "radius": 0.08
                      },
                      {
                        "type": "box",
                        "center": [
                          0.65,
                          0.3,
                          0.1
                        ],
                        "size": [
                          0.2,
                          0.2,
                          0.2
                        ]
                      }
                    ],
                    "dt": 0.1,
                    "direct": {
                      "terminal_time": 3.0
                    },
                    "weights": {
                      "Q": [
                        10,
                        10,
                        10
                      ],
                      "R": [
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1
                      ],
                      "Q_terminal": [
                        100,
                        100,
                        100
                      ]
                    }
                  }
              ur5e-mpc:
                summary: A 6-joint UR5e over a table, around a sphere (MPC)
                value:  # examples/ur5e-mpc.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "mpc",
                    "arm": {
                      "preset": "ur5e"
                    },
                    "start": [
                      0.0,
                      -1.571,
                      1.571,
                      -1.571,
                      -1.571,
                      0.0
                    ],
                    "target": [
                      0.35,
                      0.35,
                      0.3
                    ],
                    "obstacles": [
                      {
                        "type": "plane",
                        "point": [
                          0,
                          0,
                          0
                        ],
                        "normal": [
                          0,
                          0,
                          1
                        ]
                      },
                      {
                        "center": [
                          0.3,
                          0.0,
                          0.35
                        ],
                        "radius": 0.08
                      }
                    ],
                    "dt": 0.1,
                    "mpc": {
                      "horizon": 10
                    },
                    "weights": {
                      "Q": [
                        10,
                        10,
                        10
                      ],
                      "R": [
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1
                      ]
                    }
                  }
              puma560-6-direct:
                summary: The seed's scene with the full 6-joint PUMA 560
                value:  # examples/puma560-6-direct.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "direct",
                    "arm": {"preset": "puma560_6"},
                    "start": [-0.785398, -0.785398, -1.047198, 0.0, 0.5, 0.0],
                    "target": [0.6, 0.3, 0.8],
                    "obstacles": [
                      {"center": [0.55, -0.29, 0.86], "radius": 0.10},
                      {"center": [0.60, 0.06, 0.86], "radius": 0.10}
                    ],
                    "dt": 0.2,
                    "direct": {"terminal_time": 5.0}
                  }
              panda-pose-mpc:
                summary: A pose target (position and orientation) for the Panda, by MPC
                value:  # examples/panda-pose-mpc.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "mpc",
                    "arm": {
                      "preset": "panda"
                    },
                    "start": [
                      0.0,
                      -0.785,
                      0.0,
                      -2.356,
                      0.0,
                      1.571,
                      0.785
                    ],
                    "target": [
                      0.4813,
                      0.0965,
                      0.5972
                    ],
                    "target_orientation": [
                      0.21497,
                      -0.97517,
                      0.032714,
                      -0.041972
                    ],
                    "obstacles": [
                      {
                        "type": "plane",
                        "point": [
                          0,
                          0,
                          0
                        ],
                        "normal": [
                          0,
                          0,
                          1
                        ]
                      },
                      {
                        "center": [
                          0.3,
                          0.35,
                          0.55
                        ],
                        "radius": 0.06
                      }
                    ],
                    "dt": 0.1,
                    "weights": {
                      "Q": [
                        10,
                        10,
                        10
                      ],
                      "R": [
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1
                      ],
                      "orientation": 1.0
                    },
                    "mpc": {
                      "horizon": 10,
                      "stop_angle": 0.01
                    }
                  }
              urdf-panda-direct:
                summary: The Panda example with the arm given as URDF (solver/urdf/panda.urdf)
                value:  # examples/urdf-panda-direct.json, inlined: tests/api/contract_test.py keeps the two equal
                  {
                    "method": "direct",
                    "arm": {
                      "urdf": "<?xml version=\"1.0\"?>\n<!-- Franka Emika Panda, written for armplan from Franka's published modified-DH parameters and limits (see solver/src/arm_presets.cpp). Link frames are the DH frames after each joint's rotation; collision spheres are armplan's panda preset model. -->\n<robot name=\"panda\">\n  <link name=\"panda_link0\">\n  </link>\n  <joint name=\"panda_joint1\" type=\"revolute\">\n    <parent link=\"panda_link0\"/>\n    <child link=\"panda_link1\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 0 1.0\"/>\n    <limit lower=\"-2.8973\" upper=\"2.8973\" velocity=\"2.175\" effort=\"0\"/>\n  </joint>\n  <link name=\"panda_link1\">\n    <collision><origin xyz=\"0 0 0.11\"/><geometry><sphere radius=\"0.1\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.22150000000000003\"/><geometry><sphere radius=\"0.1\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.333\"/><geometry><sphere radius=\"0.1\"/></geometry></collision>\n  </link>\n  <joint name=\"panda_joint2\" type=\"revolute\">\n    <parent link=\"panda_link1\"/>\n    <child link=\"panda_link2\"/>\n    <origin xyz=\"0 0 0.333\" rpy=\"-1.5707963267948966 0 0\"/>\n    <axis xyz=\"0 0 1.0\"/>\n    <limit lower=\"-1.7628\" upper=\"1.7628\" velocity=\"2.175\" effort=\"0\"/>\n  </joint>\n  <link name=\"panda_link2\">\n  </link>\n  <joint name=\"panda_joint3\" type=\"revolute\">\n    <parent link=\"panda_link2\"/>\n    <child link=\"panda_link3\"/>\n    <origin xyz=\"0 0 0\" rpy=\"1.5707963267948966 0 0\"/>\n    <axis xyz=\"0 0 1.0\"/>\n    <limit lower=\"-2.8973\" upper=\"2.8973\" velocity=\"2.175\" effort=\"0\"/>\n  </joint>\n  <link name=\"panda_link3\">\n    <collision><origin xyz=\"0 0 0\"/><geometry><sphere radius=\"0.08750000000000001\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.079\"/><geometry><sphere radius=\"0.08750000000000001\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.158\"/><geometry><sphere radius=\"0.08750000000000001\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.237\"/><geometry><sphere radius=\"0.08750000000000001\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.316\"/><geometry><sphere radius=\"0.08750000000000001\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.316\"/><geometry><sphere radius=\"0.08750000000000001\"/></geometry></collision>\n    <collision><origin xyz=\"0.0825 0 0.316\"/><geometry><sphere radius=\"0.08750000000000001\"/></geometry></collision>\n  </link>\n  <joint name=\"panda_joint4\" type=\"revolute\">\n    <parent link=\"panda_link3\"/>\n    <child link=\"panda_link4\"/>\n    <origin xyz=\"0.0825 0 0.316\" rpy=\"1.5707963267948966 0 0\"/>\n    <axis xyz=\"0 0 1.0\"/>\n    <limit lower=\"-3.0718\" upper=\"-0.0698\" velocity=\"2.175\" effort=\"0\"/>\n  </joint>\n  <link name=\"panda_link4\">\n    <collision><origin xyz=\"0 0 0\"/><geometry><sphere radius=\"0.08125\"/></geometry></collision>\n    <collision><origin xyz=\"-0.0825 0 0\"/><geometry><sphere radius=\"0.08125\"/></geometry></collision>\n  </link>\n  <joint name=\"panda_joint5\" type=\"revolute\">\n    <parent link=\"panda_link4\"/>\n    <child link=\"panda_link5\"/>\n    <origin xyz=\"-0.0825 0 0\" rpy=\"-1.5707963267948966 0 0\"/>\n    <axis xyz=\"0 0 1.0\"/>\n    <limit lower=\"-2.8973\" upper=\"2.8973\" velocity=\"2.61\" effort=\"0\"/>\n  </joint>\n  <link name=\"panda_link5\">\n    <collision><origin xyz=\"0 0 0\"/><geometry><sphere radius=\"0.08125\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.096\"/><geometry><sphere radius=\"0.08125\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.192\"/><geometry><sphere radius=\"0.08125\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.28800000000000003\"/><geometry><sphere radius=\"0.08125\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.384\"/><geometry><sphere radius=\"0.08125\"/></geometry></collision>\n  </link>\n  <joint name=\"panda_joint6\" type=\"revolute\">\n    <parent link=\"panda_link5\"/>\n    <child link=\"panda_link6\"/>\n    <origin xyz=\"0 0 0.384\" rpy=\"1.5707963267948966 0 0\"/>\n    <axis xyz=\"0 0 1.0\"/>\n    <limit lower=\"-0.0175\" upper=\"3.7525\" velocity=\"2.61\" effort=\"0\"/>\n  </joint>\n  <link name=\"panda_link6\">\n    <collision><origin xyz=\"0 0 0\"/><geometry><sphere radius=\"0.075\"/></geometry></collision>\n    <collision><origin xyz=\"0.088 0 0\"/><geometry><sphere radius=\"0.075\"/></geometry></collision>\n  </link>\n  <joint name=\"panda_joint7\" type=\"revolute\">\n    <parent link=\"panda_link6\"/>\n    <child link=\"panda_link7\"/>\n    <origin xyz=\"0.088 0 0\" rpy=\"1.5707963267948966 0 0\"/>\n    <axis xyz=\"0 0 1.0\"/>\n    <limit lower=\"-2.8973\" upper=\"2.8973\" velocity=\"2.61\" effort=\"0\"/>\n  </joint>\n  <link name=\"panda_link7\">\n    <collision><origin xyz=\"0 0 0\"/><geometry><sphere radius=\"0.0625\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.0535\"/><geometry><sphere radius=\"0.0625\"/></geometry></collision>\n    <collision><origin xyz=\"0 0 0.107\"/><geometry><sphere radius=\"0.0625\"/></geometry></collision>\n  </link>\n  <joint name=\"panda_flange_joint\" type=\"fixed\">\n    <parent link=\"panda_link7\"/>\n    <child link=\"panda_flange\"/>\n    <origin xyz=\"0 0 0.107\" rpy=\"0 0 0\"/>\n  </joint>\n  <link name=\"panda_flange\">\n  </link>\n</robot>\n",
                      "base_link": "panda_link0",
                      "tip_link": "panda_flange",
                      "self_collision_ignore": [["panda_link3", "panda_link5"], ["panda_link5", "panda_link7"]]
                    },
                    "start": [
                      0.0,
                      -0.785,
                      0.0,
                      -2.356,
                      0.0,
                      1.571,
                      0.785
                    ],
                    "target": [
                      0.45,
                      0.35,
                      0.35
                    ],
                    "obstacles": [
                      {
                        "type": "plane",
                        "point": [
                          0,
                          0,
                          0
                        ],
                        "normal": [
                          0,
                          0,
                          1
                        ]
                      },
                      {
                        "center": [
                          0.45,
                          0.05,
                          0.45
                        ],
                        "radius": 0.08
                      },
                      {
                        "type": "box",
                        "center": [
                          0.65,
                          0.3,
                          0.1
                        ],
                        "size": [
                          0.2,
                          0.2,
                          0.2
                        ]
                      }
                    ],
                    "dt": 0.1,
                    "direct": {
                      "terminal_time": 3.0
                    },
                    "weights": {
                      "Q": [
                        10,
                        10,
                        10
                      ],
                      "R": [
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1,
                        0.1
                      ],
                      "Q_terminal": [
                        100,
                        100,
                        100
                      ]
                    }
                  }
      responses:
        '200':
          description: A plan (status optimal or acceptable for direct, reached or step_limit for mpc).
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
            Server-Timing:
              description: |
                Where the round trip went (W3C Server Timing, durations in ms): validate (body to
                admission: parsing, checks, the plan's size), queue (= timing.queue_ms: admission to a
                worker's start), exchange (the
                frames to the worker process and back, with its work), worker (the worker's part: parse,
                plan, serialise), plan (= timing.total_ms), handoff (from the answer's arrival to the
                connection's thread). Also on the plan's error answers once a worker answered.
              schema:
                type: string
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanResponse'
        '400':
          description: |
            invalid_json (details.byte) or invalid_request (error.field, details.rule names the broken
            rule); also a solver.time_limit_ms above the server's --max-time-limit-ms (field
            /solver/time_limit_ms, rule maximum).
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '408':
          description: request_timeout - the head or the body did not arrive in time (see the top); never planned.
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '431':
          description: headers_too_large - the request head is over its limits (see the top).
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '501':
          description: not_implemented - a transfer coding other than chunked.
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '505':
          description: http_version_not_supported - an HTTP version other than 1.1 and 1.0.
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '413':
          description: |
            body_too_large: more than the server's --max-body-bytes (default 1 MiB; never more than 1 MiB),
            refused by Content-Length before the body is read, or as soon as a chunked body grows past it.
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '415':
          description: unsupported_media_type (the body must be application/json; parameters such as charset are allowed).
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '422':
          description: |
            The request is well formed but cannot be planned (start_out_of_limits, start_in_collision,
            target_in_collision) or planning failed (infeasible, not_converged, solver_failed).
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '429':
          description: |
            overloaded: every worker is busy and the queue is full (details.queue, details.workers,
            details.lane "light"), or the plan is heavy (its size, details.work, above the server's
            --heavy-work, details.heavy_work) and the workers that take heavy plans are busy and their
            queue is full (details.lane "heavy"). Heavy plans never run on the workers reserved for light
            ones, so a light plan is not starved by heavy ones. Refused at once when its lane is full;
            retry after Retry-After seconds (or make the plan smaller). One client (the peer's
            address; an IPv6 /64) cannot keep the others out of a full lane: a plan that finds it
            full takes the place of the newest waiting plan of the client with the most plans in
            the service (waiting or running; two more than its own client's at least), and that
            plan, which has waited, is answered 429 with details.reason "client_share" and
            details.queue_ms. Nor behind it: a worker that comes free takes the oldest waiting plan
            of the client with the fewest plans in the service.
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
            Retry-After:
              $ref: '#/components/headers/Retry-After'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '500':
          description: |
            internal_error: the worker process planning this request died (details.worker_exit says how,
            e.g. "killed by signal 9 (Killed)"); the server replaces it and answers only this request so.
            Also when no worker process could be started (no details.worker_exit).
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '503':
          description: |
            shutting_down: the server is draining after SIGTERM/SIGINT (plans already admitted are still
            answered); retry on another replica, or after Retry-After seconds.
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
            Retry-After:
              $ref: '#/components/headers/Retry-After'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
        '504':
          description: |
            time_limit_exceeded: the time limit passed before a plan was found. In the queue (never
            solved): details.queue_ms only. In the solve: the planner's details (ipopt_status,
            time_limit_ms; for mpc failed_step and trajectory, the steps executed). A worker that does
            not answer by the deadline plus the server's grace (--time-limit-grace-ms, 50 ms by
            default) is killed and replaced: details.queue_ms. So an answer comes within the time limit
            plus the grace.
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanErrorBody'
  /v1/presets:
    get:
      operationId: listPresets
      summary: The arm presets, their geometry (as a chain in the request's format) and limits.
      responses:
        '200':
          description: Every preset a request's `arm.preset` may name (besides custom).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PresetList'
        default:
          $ref: '#/components/responses/Error'
  /:
    get:
      operationId: viewer
      summary: The browser viewer, a page to edit a request, plan it and watch the plan in 3D.
      description: |
        Compiled into the server with its files (`/viewer/...`); it fetches nothing from elsewhere and
        uses only `GET /v1/presets`, `POST /v1/plan` and its own files. Open the server's address in a
        browser with WebGL.
      responses:
        '200':
          description: The page (HTML).
          content:
            text/html:
              schema:
                type: string
        default:
          $ref: '#/components/responses/Error'
  /viewer/viewer.js:
    get:
      operationId: viewerScript
      summary: The viewer's script (three.js included, bundled at build time).
      responses:
        '200':
          description: The script (an ES module).
          content:
            text/javascript:
              schema:
                type: string
        default:
          $ref: '#/components/responses/Error'
  /viewer/viewer.css:
    get:
      operationId: viewerStyle
      summary: The viewer's style sheet.
      responses:
        '200':
          description: The style sheet.
          content:
            text/css:
              schema:
                type: string
        default:
          $ref: '#/components/responses/Error'
  /viewer/examples.json:
    get:
      operationId: viewerExampleNames
      summary: The names of the example requests the viewer offers (the repository's examples/ folder).
      responses:
        '200':
          description: The names, each one for `GET /viewer/examples/{name}.json`.
          content:
            application/json:
              schema:
                type: array
                items:
                  type: string
        default:
          $ref: '#/components/responses/Error'
  /viewer/examples/{name}.json:
    get:
      operationId: viewerExample
      summary: One of the example requests the viewer offers (the repository's examples/ folder).
      parameters:
        - name: name
          in: path
          required: true
          description: A name from `GET /viewer/examples.json`.
          schema:
            type: string
          example: seed-direct
      responses:
        '200':
          description: The example, a request for `POST /v1/plan`.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanRequest'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Error'
  /openapi.yaml:
    get:
      operationId: getOpenApi
      summary: This document, exactly as compiled into the server.
      responses:
        '200':
          description: The OpenAPI 3.1 document (YAML).
          content:
            application/yaml:
              schema:
                type: string
        default:
          $ref: '#/components/responses/Error'
  /healthz:
    get:
      operationId: health
      summary: Liveness. 200 whenever the HTTP server answers at all.
      responses:
        '200':
          description: Alive.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        default:
          $ref: '#/components/responses/Error'
  /readyz:
    get:
      operationId: ready
      summary: Readiness. Ready when at least one worker process is alive and the server is not draining.
      responses:
        '200':
          description: Ready (status ready).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
        '503':
          description: Not ready (status not_ready) - no worker alive, or draining after SIGTERM/SIGINT.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
        default:
          $ref: '#/components/responses/Error'
  /metrics:
    get:
      operationId: metrics
      summary: Prometheus metrics, text exposition format 0.0.4.
      description: |
        Families: armplan_http_requests_total{route,status} (counter; route is the path, or other),
        armplan_plans_total{method,outcome} (counter; plans a worker answered, outcome the plan status
        or the error code), armplan_plan_queue_seconds{method}, armplan_plan_solve_seconds{method} and
        armplan_ipopt_iterations{method} (histograms), armplan_queue_timeouts_total,
        armplan_plans_abandoned_total (counter; queued plans dropped unplanned because their client had
        closed its connection, or shut down its sending side, before a worker took them),
        armplan_plans_overdue_total (counter; plans on a reserved worker that ran past --spare-after-ms,
        so that a spare worker took the light plans while they ran), armplan_overloaded_total, armplan_worker_restarts_total{reason} (counters; reason crashed, hung,
        bad_answer, spawn_failed, recycled: a worker still above --worker-memory-mib after a plan), armplan_plans_by_linear_solver_total{linear_solver} (counter; the linear solver a plan
        factorised with, linear_solver="armplan_ldl"|"mumps"), armplan_linear_solver_fallbacks_total (counter;
        Ipopt solves repeated with MUMPS after the step computation broke down), armplan_queue_depth, armplan_workers_busy, armplan_workers_alive, armplan_workers
        and armplan_draining (gauges).
      responses:
        '200':
          description: 'The metrics (Content-Type: text/plain; version=0.0.4; charset=utf-8).'
          content:
            text/plain; version=0.0.4:
              schema:
                type: string
        default:
          $ref: '#/components/responses/Error'
components:
  parameters:
    RequestId:
      name: X-Request-Id
      in: header
      required: false
      description: |
        The caller's id for this request, echoed in the response's X-Request-Id header, its body's
        `request_id` and the server's log line. Used when it is 1..128 printable ASCII characters other
        than space, '"' and '\'; otherwise (or when absent) the server makes one up (16 hex digits).
      schema:
        type: string
  headers:
    X-Request-Id:
      description: The request's id (the caller's X-Request-Id when usable, else 16 hex digits); equals the body's request_id.
      required: true
      schema:
        $ref: '#/components/schemas/RequestId'
    Retry-After:
      description: Seconds to wait before retrying.
      required: true
      schema:
        type: integer
        minimum: 0
    Allow:
      description: The methods the path serves.
      required: true
      schema:
        type: string
        enum: [GET, POST]
  responses:
    Error:
      description: |
        An error of the server itself: the HTTP layer's refusals before routing (400 invalid_request,
        408 request_timeout, 413 body_too_large, 429 overloaded, 431 headers_too_large, 501 not_implemented,
        505 http_version_not_supported; see the top), 500 internal_error.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/ErrorBody'
    NotFound:
      description: not_found - a path the server does not serve (any method). No request id.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/ErrorBody'
    MethodNotAllowed:
      description: method_not_allowed - a listed path asked with another method. No request id.
      headers:
        Allow:
          $ref: '#/components/headers/Allow'
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/ErrorBody'
  schemas:
    # ------------------------------------------------------------------ request
    PlanRequest:
      type: object
      additionalProperties: false
      required: [method, start, target]
      properties:
        method:
          type: string
          enum: [direct, mpc]
        start:
          description: The n joint angles X_0 (rad); n is the arm's joint count. Must lie within the joint limits.
          $ref: '#/components/schemas/JointAngles'
        target:
          description: Target position of the end effector (m). Must lie outside every obstacle.
          $ref: '#/components/schemas/Vector3'
        target_orientation:
          description: |
            A pose target: the end-effector frame's orientation in the base frame, a unit quaternion
            [w, x, y, z] (norm 1 within 1e-6, rule unit). Every stage cost and the terminal cost add the
            orientation cost 3 - tr(R_t' R) = 2 (1 - cos theta) weighted by weights.orientation (times dt)
            and weights.orientation_terminal; MPC stops only once theta < mpc.stop_angle as well. Absent:
            position only.
          type: array
          minItems: 4
          maxItems: 4
          items:
            type: number
            minimum: -1.000001
            maximum: 1.000001
        obstacles:
          description: |
            Solid spheres, boxes and half-spaces that the bodies of `collision.model` keep out of (along the
            whole motion, or at X_1..X_K, by `collision.continuous`). At the start the arm must be outside
            them (else start_in_collision, naming the obstacle and the sphere); the target must lie outside
            them (else target_in_collision).
          type: array
          maxItems: 100
          default: []
          items:
            $ref: '#/components/schemas/Obstacle'
        collision:
          $ref: '#/components/schemas/CollisionSettings'
        dt:
          description: Time step (s).
          type: number
          exclusiveMinimum: 0
          maximum: 10
          default: 0.2
        arm:
          $ref: '#/components/schemas/Arm'
        weights:
          $ref: '#/components/schemas/Weights'
        direct:
          $ref: '#/components/schemas/DirectSettings'
        mpc:
          $ref: '#/components/schemas/MpcSettings'
        solver:
          $ref: '#/components/schemas/SolverSettings'
      # collision.model arm (the default) with obstacles needs collision spheres: a chain has none of its
      # own, and a preset given an empty list has none left.
      if:
        required: [arm, obstacles]
        properties:
          arm:
            anyOf:
              - required: [chain]
              - required: [collision_spheres]
            properties:
              collision_spheres:
                maxItems: 0
          obstacles:
            minItems: 1
          collision:
            not:
              required: [model]
              properties:
                model:
                  const: end_effector
      then:
        properties:
          arm:
            required: [collision_spheres]
            properties:
              collision_spheres:
                minItems: 1
    Vector3:
      type: array
      minItems: 3
      maxItems: 3
      items:
        type: number
        minimum: -100
        maximum: 100
    JointAngles:
      description: One angle per joint (rad), n items.
      type: array
      minItems: 1
      maxItems: 7
      items:
        type: number
        minimum: -100
        maximum: 100
    Obstacle:
      description: |
        A sphere (`type` may be left out), a box or a plane (a half-space). Members of another type are
        refused (rule unknown field).
      oneOf:
        - $ref: '#/components/schemas/SphereObstacle'
        - $ref: '#/components/schemas/BoxObstacle'
        - $ref: '#/components/schemas/PlaneObstacle'
    SphereObstacle:
      type: object
      additionalProperties: false
      required: [center, radius]
      properties:
        type:
          const: sphere
          default: sphere
        center:
          $ref: '#/components/schemas/Vector3'
        radius:
          description: m
          type: number
          exclusiveMinimum: 0
          maximum: 100
    BoxObstacle:
      description: A solid box (a table, a shelf, a machine), possibly turned.
      type: object
      additionalProperties: false
      required: [type, center, size]
      properties:
        type:
          const: box
        center:
          $ref: '#/components/schemas/Vector3'
        size:
          description: Full side lengths along the box's own x, y and z axes (m), each > 0.
          type: array
          minItems: 3
          maxItems: 3
          items:
            type: number
            exclusiveMinimum: 0
            maximum: 100
        orientation:
          description: |
            The box's rotation (box frame -> world) as a unit quaternion [w, x, y, z]: its norm must be 1
            within 1e-6 (rule unit, which the schema cannot say); the service scales it to norm 1.
          type: array
          minItems: 4
          maxItems: 4
          default: [1, 0, 0, 0]
          items:
            type: number
            minimum: -1.000001
            maximum: 1.000001
    PlaneObstacle:
      description: |
        A half-space: the plane through `point` with normal `normal`; everything on the side opposite the
        normal is solid (a table top, a floor, a wall).
      type: object
      additionalProperties: false
      required: [type, point, normal]
      properties:
        type:
          const: plane
        point:
          description: A point on the plane (m).
          $ref: '#/components/schemas/Vector3'
        normal:
          description: |
            Points out of the solid, into free space. Any length of at least 1e-9 (rule non-zero, which
            the schema cannot say); the service scales it to length 1.
          $ref: '#/components/schemas/Vector3'
    CollisionSphere:
      description: |
        A sphere rigidly attached to frame `frame` of the chain, its centre given in that frame. Frame i is
        the product of the chain's first i elementary transforms: 0 the base, the chain's length the
        end-effector frame (at most the chain's length: the service refuses a frame the chain does not
        have, rule maximum).
      type: object
      additionalProperties: false
      required: [frame, center, radius]
      properties:
        frame:
          type: integer
          minimum: 0
          maximum: 64
        center:
          description: m, in the frame.
          $ref: '#/components/schemas/Vector3'
        radius:
          description: m; 0 is a point.
          type: number
          minimum: 0
          maximum: 100
    LinkSphere:
      description: |
        A sphere rigidly attached to a URDF arm's link, its centre given in the link's frame. Given for a
        link, such spheres replace that link's URDF collision geometry (and make a mesh acceptable).
      type: object
      additionalProperties: false
      required: [link, center, radius]
      properties:
        link:
          type: string
        center:
          description: m, in the link's frame.
          $ref: '#/components/schemas/Vector3'
        radius:
          description: m; 0 is a point.
          type: number
          minimum: 0
          maximum: 100
    CollisionSettings:
      description: |
        What stays clear of the obstacles, and when. The seed's formulation is
        {"model": "end_effector", "continuous": false}.
      type: object
      additionalProperties: false
      default: {model: arm, continuous: true}
      properties:
        model:
          description: |
            arm: every collision sphere of the arm (`arm.collision_spheres`, or the preset's own); a chain
            without spheres is refused when there are obstacles. end_effector: the end-effector point (the
            seed's Eq. 7).
          type: string
          enum: [arm, end_effector]
          default: arm
        continuous:
          description: |
            true: the clearance holds for every t of the executed motion (joints linear in t between steps),
            by constraints at sub-steps padded by how far a body can move between them. false: at the
            steps X_1..X_K only (the seed's).
          type: boolean
          default: true
        substeps:
          description: |
            Samples per step of the continuous constraints; absent, the fewest that keep every body's
            padding at or below 2 cm (at most 64), and for a body closer than 4 cm to an obstacle (or to
            another body) at the start, as many of those as keep its padding within half that
            clearance, so that the arm may stay where it is. Ignored when continuous is false.
          type: integer
          minimum: 1
          maximum: 64
        self_collision:
          description: |
            model arm only: the arm's collision spheres on links at least two apart (links without spheres
            between two links make them adjacent) keep apart too, with the same margin and the same
            continuous guarantee, except the pairs of links in arm.self_collision_ignore. A start in
            self-collision is refused (start_in_collision, field /start). Response: min_self_clearance.
          type: boolean
          default: true
    LinkPair:
      description: |
        Two links of the arm: each a link index (0 the base; link l holds the frames after the chain's
        l-th joint-driven transform, up to the next one) or, for a URDF arm, the name of a link on the
        chain from base_link to tip_link.
      type: array
      minItems: 2
      maxItems: 2
      items:
        oneOf:
          - type: integer
            minimum: 0
            maximum: 64
          - type: string
    Arm:
      description: |
        A preset (default puma560: the seed's three joints; puma560_6, ur5e and panda: six- and
        seven-joint arms whose end effector is the flange), optionally with overrides; a general chain
        of elementary transforms (preset absent or "custom"); or a URDF robot (`urdf`, preset absent or
        "urdf") planned from base_link to tip_link. With `chain`, joint_min and joint_max are required,
        link_lengths is refused and the velocity limits default to -1 and 1 rad/s; otherwise every
        limit defaults to the preset's or the URDF's. Each limit vector has n items. collision_spheres
        are the arm's bodies for `collision.model` arm: a preset has its own (GET /v1/presets lists
        them; puma560's follow link_lengths), which collision_spheres replaces; a chain has none unless
        it gives them; a URDF arm's come from its links' collision geometry, and collision_spheres
        (naming links) replace a link's.
      type: object
      additionalProperties: false
      default: {preset: puma560}
      properties:
        preset:
          description: A preset name (the service lists them in details.allowed when refusing one), or custom.
          type: string
          enum: [puma560, puma560_6, ur5e, panda, custom, urdf]
          default: puma560
        link_lengths:
          description: The six lengths L1..L6 of the puma560 chain (m); only with the puma560 preset.
          type: array
          minItems: 6
          maxItems: 6
          default: [0.672, 0.2337, 0.4318, 0.0203, 0.0837, 0.4318]
          items:
            type: number
            minimum: -100
            maximum: 100
        joint_min:
          description: rad; puma560 default [-160, -135, -135] degrees.
          $ref: '#/components/schemas/JointAngles'
        joint_max:
          description: rad; puma560 default [160, 135, 135] degrees.
          $ref: '#/components/schemas/JointAngles'
        velocity_min:
          description: rad/s, each <= 0 so that standing still is possible; default -1.
          type: array
          minItems: 1
          maxItems: 7
          items:
            type: number
            minimum: -100
            maximum: 0
        velocity_max:
          description: rad/s, each >= 0; default 1.
          type: array
          minItems: 1
          maxItems: 7
          items:
            type: number
            minimum: 0
            maximum: 100
        acceleration_max:
          description: |
            rad/s^2, each > 0; optional (no acceleration limit by default). Consecutive controls differ by
            at most acceleration_max * dt per joint, with the arm at rest before the first control (each
            MPC step starts from the control applied last). A broken one is violation kind acceleration_limit.
          type: array
          minItems: 1
          maxItems: 7
          items:
            type: number
            exclusiveMinimum: 0
            maximum: 10000
        chain:
          description: The end-effector transform as a product of elementary transforms, base first.
          type: array
          minItems: 1
          maxItems: 64
          items:
            $ref: '#/components/schemas/ElementaryTransform'
        collision_spheres:
          description: |
            The arm's bodies as spheres on the chain's frames (replacing a preset's own), or with `urdf`
            on its links (replacing those links' URDF geometry). Required, and not empty, when
            collision.model is arm and there are obstacles and the arm has none (a chain has no default).
          type: array
          maxItems: 64
          items:
            oneOf:
              - $ref: '#/components/schemas/CollisionSphere'
              - $ref: '#/components/schemas/LinkSphere'
        urdf:
          description: |
            A URDF robot, as its XML text (at most 512 KiB), parsed with urdfdom. Revolute, continuous and
            prismatic joints between base_link and tip_link are the arm's joints, in chain order (a
            prismatic joint's limits in m and m/s); fixed joints fold in; floating, planar and mimic
            joints are refused. A continuous joint without
            limits gets +-2 pi rad and 1 rad/s. Collision geometry of the links that move becomes
            spheres: spheres as written, cylinders and boxes covered conservatively; a mesh is refused
            unless collision_spheres name its link. A refusal names the URDF element in details.element.
          type: string
          maxLength: 524288
        base_link:
          description: With urdf, the link the chain starts from (its frame is the base frame).
          type: string
        tip_link:
          description: With urdf, the link whose frame (moved by tool_offset) is the end effector.
          type: string
        tool_offset:
          description: With urdf, the end-effector point in tip_link's frame (m); default [0, 0, 0].
          $ref: '#/components/schemas/Vector3'
        self_collision_ignore:
          description: |
            Pairs of links whose spheres are not checked against each other (they overlap by design, as a
            compact wrist's housings do); replaces the preset's list (GET /v1/presets), which ur5e and
            panda have. A URDF arm has none unless given; its links may be named. Adjacent links are never
            checked.
          type: array
          maxItems: 256
          items:
            $ref: '#/components/schemas/LinkPair'
      dependentSchemas:
        chain:
          required: [joint_min, joint_max]
          properties:
            preset:
              const: custom
          not:
            anyOf:
              - required: [link_lengths]
              - required: [urdf]
        urdf:
          required: [base_link, tip_link]
          properties:
            preset:
              const: urdf
          not:
            anyOf:
              - required: [link_lengths]
              - required: [chain]
        base_link:
          required: [urdf]
        tip_link:
          required: [urdf]
        tool_offset:
          required: [urdf]
      allOf:
        - if:
            required: [preset]
            properties:
              preset:
                const: custom
          then:
            required: [chain]
        - if:
            required: [preset]
            properties:
              preset:
                const: urdf
          then:
            required: [urdf]
        - if:
            required: [urdf]
          then:
            properties:
              collision_spheres:
                items:
                  $ref: '#/components/schemas/LinkSphere'
          else:
            properties:
              collision_spheres:
                items:
                  $ref: '#/components/schemas/CollisionSphere'
              self_collision_ignore:
                items:
                  items:
                    type: integer
    ElementaryTransform:
      oneOf:
        - $ref: '#/components/schemas/Translation'
        - $ref: '#/components/schemas/Rotation'
    Translation:
      description: |
        Moves along `axis` by value + sign * q[joint] (a prismatic joint: q, its limits and its velocity
        limits in m and m/s), or by value alone without `joint`. A joint drives translations or
        rotations, not both.
      type: object
      additionalProperties: false
      required: [type, axis, value]
      properties:
        type:
          const: translation
        axis:
          $ref: '#/components/schemas/Axis'
        value:
          description: m
          type: number
          minimum: -100
          maximum: 100
        joint:
          description: Index of the prismatic joint driving this translation; absent for a constant one.
          type: integer
          minimum: 0
          maximum: 6
        sign:
          type: number
          enum: [1, -1]
          default: 1
    Rotation:
      description: Turns about `axis` by offset + sign * q[joint] (by offset alone without `joint`).
      type: object
      additionalProperties: false
      required: [type, axis]
      properties:
        type:
          const: rotation
        axis:
          $ref: '#/components/schemas/Axis'
        offset:
          description: rad
          type: number
          minimum: -100
          maximum: 100
          default: 0
        joint:
          description: Index of the joint driving this rotation; absent for a constant rotation.
          type: integer
          minimum: 0
          maximum: 6
        sign:
          type: number
          enum: [1, -1]
          default: 1
    Axis:
      type: string
      enum: [x, y, z]
    Weights:
      description: Diagonals of the weight matrices (stage error Q, joint velocity R, terminal error Q_terminal).
      type: object
      additionalProperties: false
      properties:
        Q:
          $ref: '#/components/schemas/Weight3'
          default: [1, 1, 1]
        R:
          description: n items; default all 1.
          type: array
          minItems: 1
          maxItems: 7
          items:
            $ref: '#/components/schemas/Weight'
        Q_terminal:
          $ref: '#/components/schemas/Weight3'
          default: [10, 10, 10]
        orientation:
          description: With target_orientation, on every stage's orientation cost (times dt, as Q).
          $ref: '#/components/schemas/Weight'
          default: 1
        orientation_terminal:
          description: With target_orientation, on the terminal state's orientation cost (direct; mpc times terminal_weight).
          $ref: '#/components/schemas/Weight'
          default: 10
    Weight:
      type: number
      minimum: 0
      maximum: 1000000
    Weight3:
      type: array
      minItems: 3
      maxItems: 3
      items:
        $ref: '#/components/schemas/Weight'
    DirectSettings:
      type: object
      additionalProperties: false
      properties:
        terminal_time:
          description: s; with dt it gives K = floor(terminal_time / dt + 1e-9) + 1 controls, at most 1000.
          type: number
          exclusiveMinimum: 0
          maximum: 600
          default: 5
    MpcSettings:
      type: object
      additionalProperties: false
      properties:
        horizon:
          description: Predicted controls per step.
          type: integer
          minimum: 1
          maximum: 200
          default: 10
        stop_distance:
          description: m; stop once the end effector is closer than this to the target.
          type: number
          exclusiveMinimum: 0
          maximum: 10
          default: 0.001
        stop_angle:
          description: rad; with target_orientation, stop only once the orientation error is below this too.
          type: number
          exclusiveMinimum: 0
          maximum: 3.141592653589793
          default: 0.01
        max_steps:
          description: At most this many applied controls.
          type: integer
          minimum: 1
          maximum: 10000
          default: 500
        terminal_weight:
          description: Multiplies Q_terminal on the horizon's last state; 0 is the seed's V = 0.
          type: number
          minimum: 0
          maximum: 1000000
          default: 0
        warm_start_duals:
          description: Shift multipliers as well as primal values between steps.
          type: boolean
          default: true
    SolverSettings:
      type: object
      additionalProperties: false
      properties:
        tolerance:
          description: Ipopt's tol.
          type: number
          minimum: 1.0e-12
          maximum: 0.1
          default: 1.0e-8
        max_iterations:
          description: Per Ipopt solve.
          type: integer
          minimum: 1
          maximum: 100000
          default: 3000
        time_limit_ms:
          description: Wall clock for the whole plan (all starts, all MPC steps).
          type: number
          minimum: 1
          maximum: 60000
          default: 10000
        starting_strategy:
          type: string
          enum: [multi_start, zero_controls]
          default: multi_start
        max_starts:
          description: >-
            multi_start tries at most this many initial guesses. When every start fails short of the
            time limit and the arm could stay at rest (zero controls break no constraint), one more,
            zero_controls_every_row, starts from rest with every clearance row posed (whatever the
            strategy, except in the seed's formulation). If it fails too, the plan is reported as
            solver_failed rather than infeasible (a feasible motion exists), or as
            time_limit_exceeded when that start ran out of time.
          type: integer
          minimum: 1
          maximum: 16
          default: 4
        obstacle_margin:
          description: m; obstacle constraints use radius + margin so that the reported clearance is never negative.
          type: number
          minimum: 0
          maximum: 0.1
          default: 1.0e-6
        linear_solver:
          description: |
            The linear solver of Ipopt's KKT systems. armplan_ldl is armplan's own sparse LDL' (threshold 1x1/2x2
            pivoting; parallel-safe); mumps is Debian's MUMPS. Where armplan_ldl's library cannot be loaded the
            plan uses mumps, and solver.linear_solver in the answer says so; a solve whose step computation
            breaks down with armplan_ldl is repeated with mumps (solver.linear_solver_fallbacks).
          type: string
          enum: [armplan_ldl, mumps]
          default: armplan_ldl
    # ------------------------------------------------------------------ 200 response
    PlanResponse:
      description: The 200 body of POST /v1/plan - a `Plan` with the service's `request_id` and `timing.queue_ms`.
      allOf:
        - $ref: '#/components/schemas/Plan'
      required: [request_id]
      properties:
        timing:
          required: [queue_ms]
    Plan:
      description: |
        A plan, as the planner makes it (the `armplan` CLI prints exactly this, without `request_id` and
        `timing.queue_ms`; the service's answer is `PlanResponse`).
        steps controls, steps + 1 states. `reached`, `solver.step_iterations` and `timing.step_solve_ms`
        are present exactly for mpc; `orientation_error` and `final_orientation_error` exactly with a
        target_orientation. Every figure is recomputed from the trajectory itself.
      type: object
      additionalProperties: false
      required: [method, status, steps, dt, controls, joints, end_effector, distance_to_target, final_distance,
                 min_clearance, min_clearance_at, min_self_clearance, min_self_clearance_at, arm, obstacles,
                 collision, cost, solver, timing]
      properties:
        request_id:
          description: Service only; the request's id (also the X-Request-Id header).
          $ref: '#/components/schemas/RequestId'
        method:
          type: string
          enum: [direct, mpc]
        status:
          type: string
          enum: [optimal, acceptable, reached, step_limit]
        steps:
          description: Number of controls.
          type: integer
          minimum: 0
        dt:
          type: number
        controls:
          description: steps x n joint velocities (rad/s).
          $ref: '#/components/schemas/Matrix'
        joints:
          description: (steps + 1) x n joint angles (rad); joints[0] is the start.
          $ref: '#/components/schemas/Matrix'
        end_effector:
          description: (steps + 1) x 3 positions (m).
          $ref: '#/components/schemas/Points'
        distance_to_target:
          description: steps + 1 distances (m).
          $ref: '#/components/schemas/Numbers'
        final_distance:
          description: m
          type: number
        orientation_error:
          description: With target_orientation only; steps + 1 angles (rad, in [0, pi]) between the end-effector frame and the target orientation.
          $ref: '#/components/schemas/Numbers'
        final_orientation_error:
          description: With target_orientation only; the last orientation error (rad).
          type: number
        min_clearance:
          description: |
            m; the smallest signed distance between a modelled body's surface (the collision spheres, or the
            end-effector point) and an obstacle's, under the request's collision setting: over X_1..X_K, or
            along the whole executed motion when continuous (exact to 0.1 mm). Null without obstacles.
          type: [number, 'null']
        min_clearance_at:
          description: Where min_clearance is; null exactly when min_clearance is.
          oneOf:
            - type: 'null'
            - $ref: '#/components/schemas/ClearanceLocation'
        min_self_clearance:
          description: |
            m; with collision.self_collision (model arm), the smallest distance between the surfaces of two
            collision spheres checked against each other (on links at least two apart, not ignored), under
            the same setting (exact to 0.1 mm along the motion). Null when no pair is checked.
          type: [number, 'null']
        min_self_clearance_at:
          description: Where min_self_clearance is; null exactly when min_self_clearance is.
          oneOf:
            - type: 'null'
            - $ref: '#/components/schemas/SelfClearanceLocation'
        arm:
          $ref: '#/components/schemas/PlannedArm'
        obstacles:
          description: |
            The request's obstacles as planned with, in the request's format with every member written
            (a box's orientation and a plane's normal scaled to norm 1), so that a response alone is
            enough to draw or check the plan.
          type: array
          items:
            $ref: '#/components/schemas/Obstacle'
        collision:
          $ref: '#/components/schemas/PlannedCollision'
        cost:
          description: direct, Eq. 9 with its terminal term; mpc, the executed stage costs.
          type: number
        reached:
          description: mpc only; final distance < stop_distance.
          type: boolean
        solver:
          type: object
          additionalProperties: false
          required: [iterations, status, starts, chosen_start, linear_solver, linear_solver_fallbacks, solves]
          properties:
            iterations:
              description: Total Ipopt iterations (all starts, all steps).
              type: integer
              minimum: 0
            linear_solver:
              description: The linear solver Ipopt factorised with (mumps when armplan_ldl was asked for but unavailable).
              type: string
              enum: [armplan_ldl, mumps]
            linear_solver_fallbacks:
              description: Ipopt solves repeated with mumps because armplan_ldl's step computation broke down (normally 0).
              type: integer
              minimum: 0
            solves:
              description: >-
                Ipopt solves in all: one per start and per mpc step, plus re-solves after screening (a solve that
                posed only the clearance rows near the motion and whose solution broke one left out is solved
                again with it) and mpc steps retried from scratch. Repeats with mumps are linear_solver_fallbacks.
              type: integer
              minimum: 0
            status:
              description: Ipopt's own name for the final solve's outcome (e.g. Solve_Succeeded).
              type: string
            step_iterations:
              description: mpc only; per applied step.
              type: array
              items:
                type: integer
                minimum: 0
            starts:
              description: Every initial guess tried (direct, and mpc's first step).
              type: array
              items:
                $ref: '#/components/schemas/StartReport'
            chosen_start:
              description: Index into starts of the plan returned; null when none applies.
              type: [integer, 'null']
              minimum: 0
        timing:
          type: object
          additionalProperties: false
          required: [solve_ms, total_ms]
          properties:
            solve_ms:
              description: Time inside Ipopt.
              type: number
            total_ms:
              description: The whole plan including setup and checks.
              type: number
            step_solve_ms:
              description: mpc only; per applied step.
              $ref: '#/components/schemas/Numbers'
            queue_ms:
              description: >-
                Service only; time the request waited for a worker (ms), from its admission once
                validated (validation is in Server-Timing's validate); not part of total_ms.
              type: number
              minimum: 0
      if:
        properties:
          method:
            const: mpc
      then:
        required: [reached]
        properties:
          status:
            enum: [reached, step_limit]
          solver:
            required: [step_iterations]
          timing:
            required: [step_solve_ms]
      else:
        not:
          required: [reached]
        properties:
          status:
            enum: [optimal, acceptable]
          solver:
            not:
              required: [step_iterations]
          timing:
            not:
              required: [step_solve_ms]
    ClearanceLocation:
      description: |
        Where the motion comes closest to an obstacle: at fraction s of step `step` (the motion from
        joints[step] to joints[step + 1]), time (step + s) * dt; s is 1 when the setting is not continuous.
      type: object
      additionalProperties: false
      required: [step, s, time, body, obstacle]
      properties:
        step:
          type: integer
          minimum: 0
        s:
          type: number
          minimum: 0
          maximum: 1
        time:
          description: s from the start.
          type: number
          minimum: 0
        body:
          description: collision_sphere (model arm; `sphere` says which) or end_effector (model end_effector).
          type: string
          enum: [end_effector, collision_sphere]
        sphere:
          description: Index into arm.collision_spheres; only for body collision_sphere.
          type: integer
          minimum: 0
        obstacle:
          description: Index into the request's obstacles.
          type: integer
          minimum: 0
      if:
        properties:
          body:
            const: collision_sphere
      then:
        required: [sphere]
      else:
        not:
          required: [sphere]
    SelfClearanceLocation:
      description: |
        Where two of the arm's spheres come closest: at fraction s of step `step`, time (step + s) * dt
        (s is 1 when the setting is not continuous); sphere_a on the lower link.
      type: object
      additionalProperties: false
      required: [step, s, time, sphere_a, sphere_b]
      properties:
        step:
          type: integer
          minimum: 0
        s:
          type: number
          minimum: 0
          maximum: 1
        time:
          type: number
          minimum: 0
        sphere_a:
          description: Index into arm.collision_spheres.
          type: integer
          minimum: 0
        sphere_b:
          description: Index into arm.collision_spheres.
          type: integer
          minimum: 0
    PlannedArm:
      description: |
        The arm planned with, resolved: its preset name (or custom), its chain in the request's `arm.chain`
        format, its limits and its collision spheres, so that a response alone is enough to draw or check
        the plan. (To send it back as a request's arm, set preset to custom.)
      type: object
      additionalProperties: false
      required: [preset, chain, joint_min, joint_max, velocity_min, velocity_max, collision_spheres, self_collision_ignore]
      properties:
        preset:
          type: string
        chain:
          type: array
          minItems: 1
          maxItems: 64
          items:
            $ref: '#/components/schemas/ElementaryTransform'
        joint_min:
          $ref: '#/components/schemas/JointAngles'
        joint_max:
          $ref: '#/components/schemas/JointAngles'
        velocity_min:
          $ref: '#/components/schemas/JointAngles'
        velocity_max:
          $ref: '#/components/schemas/JointAngles'
        acceleration_max:
          description: Present when the request set acceleration limits (rad/s^2).
          type: array
          minItems: 1
          maxItems: 7
          items:
            type: number
            exclusiveMinimum: 0
            maximum: 10000
        collision_spheres:
          description: The request's, or the preset's own (which may be more than a request may give).
          type: array
          items:
            $ref: '#/components/schemas/CollisionSphere'
        self_collision_ignore:
          description: The pairs of links not checked against each other, as link indices.
          type: array
          items:
            $ref: '#/components/schemas/LinkIndexPair'
    LinkIndexPair:
      type: array
      minItems: 2
      maxItems: 2
      items:
        type: integer
        minimum: 0
    PlannedCollision:
      description: The collision setting planned with.
      type: object
      additionalProperties: false
      required: [model, continuous, self_collision, substeps]
      properties:
        model:
          type: string
          enum: [arm, end_effector]
        continuous:
          type: boolean
        self_collision:
          type: boolean
        substeps:
          description: Samples per step used (the request's, or the automatic number); 0 when not continuous.
          type: integer
          minimum: 0
          maximum: 64
    StartReport:
      type: object
      additionalProperties: false
      required: [name, status, ipopt_status, iterations, cost, solve_ms]
      properties:
        name:
          description: zero_controls, ik_path_0, ..., and zero_controls_every_row (see solver.max_starts).
          type: string
        status:
          description: How this start's solve ended (a plan status or a failure status).
          $ref: '#/components/schemas/PlanStatus'
        ipopt_status:
          type: string
        iterations:
          type: integer
          minimum: 0
        cost:
          description: null when the start gave no plan.
          type: [number, 'null']
        solve_ms:
          type: number
    PlanStatus:
      type: string
      enum: [optimal, acceptable, reached, step_limit, invalid_problem, start_out_of_limits, start_in_collision,
             target_in_collision, infeasible, iteration_limit, time_limit, numerical_failure]
    Numbers:
      type: array
      items:
        type: number
    Matrix:
      type: array
      items:
        $ref: '#/components/schemas/Numbers'
    Points:
      type: array
      items:
        type: array
        minItems: 3
        maxItems: 3
        items:
          type: number
    # ------------------------------------------------------------------ errors
    ErrorBody:
      description: |
        Every error. `request_id` is present on every answer of POST /v1/plan (`PlanErrorBody`), absent
        from the CLI's errors and from 404/405.
      type: object
      additionalProperties: false
      required: [error]
      properties:
        request_id:
          $ref: '#/components/schemas/RequestId'
        error:
          type: object
          additionalProperties: false
          required: [code, message, details]
          properties:
            code:
              $ref: '#/components/schemas/ErrorCode'
            message:
              description: Human-readable; for invalid_request it starts with the field.
              type: string
            field:
              description: JSON Pointer (RFC 6901) of the one member to blame; absent when no single member is.
              type: string
              pattern: '^(/([^~/]|~[01])*)+$'
            details:
              $ref: '#/components/schemas/ErrorDetails'
    PlanErrorBody:
      description: An error answer of POST /v1/plan; always with the request's id.
      allOf:
        - $ref: '#/components/schemas/ErrorBody'
      required: [request_id]
    RequestId:
      description: The caller's X-Request-Id when usable (1..128 printable ASCII, no space, '"' or '\'), else 16 hex digits.
      type: string
      pattern: '^[!#-\[\]-~]{1,128}$'
    ErrorCode:
      type: string
      enum: [invalid_json, invalid_request, start_out_of_limits, start_in_collision, target_in_collision, infeasible,
             not_converged, solver_failed, time_limit_exceeded, body_too_large, unsupported_media_type, not_found,
             method_not_allowed, overloaded, shutting_down, request_timeout, headers_too_large, not_implemented,
             http_version_not_supported, internal_error]
    ErrorDetails:
      description: |
        Always an object; which members appear depends on the code.
        invalid_json: byte (1-based offset where the parser stopped). invalid_request: rule (a JSON Schema keyword such as type, required, enum, minimum,
        exclusiveMinimum, maximum, minItems, maxItems; or unknown field, duplicate member, maxDepth, finite,
        horizon_steps, joint_min <= joint_max, not with chain, puma560 only, chain, arm, unit, non-zero,
        clearance_rows, problem; http_framing: the HTTP layer's refusal of a malformed request) and, by rule, expected/actual, limit/value, allowed; unit: norm, tolerance;
        non-zero: norm, limit; clearance_rows: limit, rows, steps, substeps, bodies, obstacles.
        start_out_of_limits: joint, value, joint_min, joint_max. start_in_collision: obstacle, body
        (collision_sphere or end_effector) and, for a collision sphere, sphere (its index in the arm's
        collision spheres); in self-collision (field /start): rule self_collision, sphere_a, sphere_b,
        links (their two links), overlap (m). target_in_collision: obstacle. infeasible, not_converged, solver_failed,
        time_limit_exceeded: ipopt_status, linear_solver, linear_solver_fallbacks, violation (when known), max_iterations (not_converged),
        time_limit_ms (time_limit_exceeded); for mpc also failed_step and trajectory, the part executed
        before the failing step. body_too_large: limit_bytes, actual_bytes (absent when the server refused
        a chunked body while reading it). Service only: time_limit_exceeded in the queue (or of a worker
        that stopped answering): queue_ms; overloaded: queue, workers (the server's capacity for the
        plan's lane), lane, and for a heavy plan work and heavy_work; a plan whose place went to
        another client's (reason client_share) also queue_ms;
        internal_error of a worker that died: worker_exit.
      type: object
      properties:
        rule:
          type: string
        byte:
          type: integer
          minimum: 1
        allowed:
          type: array
        limit: {}
        value: {}
        expected:
          type: string
        actual: {}
        joint:
          type: integer
          minimum: 0
        joint_min:
          type: number
        joint_max:
          type: number
        obstacle:
          type: integer
          minimum: 0
        body:
          type: string
          enum: [end_effector, collision_sphere]
        sphere:
          type: integer
          minimum: 0
        norm:
          type: number
        tolerance:
          type: number
        rows:
          type: number
        steps:
          type: integer
        substeps:
          type: integer
        bodies:
          type: integer
        obstacles:
          type: integer
        ipopt_status:
          type: string
        linear_solver:
          type: string
          enum: [armplan_ldl, mumps]
        linear_solver_fallbacks:
          type: integer
          minimum: 0
        violation:
          $ref: '#/components/schemas/ConstraintViolation'
        max_iterations:
          type: integer
        time_limit_ms:
          type: number
        failed_step:
          type: integer
          minimum: 0
        trajectory:
          $ref: '#/components/schemas/Trajectory'
        limit_bytes:
          type: integer
        actual_bytes:
          type: integer
        queue_ms:
          type: number
          minimum: 0
        queue:
          type: integer
          minimum: 0
        workers:
          type: integer
          minimum: 1
        lane:
          description: The fair queue's lane of the refused plan (light, or heavy when its work exceeds heavy_work).
          type: string
          enum: [light, heavy]
        work:
          description: The plan's size, variables plus clearance rows summed over the NLPs it may solve.
          type: number
          minimum: 0
        heavy_work:
          description: The server's --heavy-work, above which a plan is heavy.
          type: number
          minimum: 0
        worker_exit:
          description: How the worker process ended, e.g. "killed by signal 9 (Killed)" or "exited with code 1".
          type: string
        reason:
          description: |
            overloaded after waiting: client_share, the plan's place in its full lane went to another
            client's plan (its client had the most plans in the service).
          type: string
          enum: [client_share]
    ConstraintViolation:
      description: The most violated constraint of the failing iterate.
      type: object
      additionalProperties: false
      required: [kind, step, index, amount]
      properties:
        kind:
          type: string
          enum: [dynamics, obstacle, self_collision, joint_limit, velocity_limit, acceleration_limit]
        step:
          description: State index k (1..K) for state constraints, control index for velocities; -1 if none.
          type: integer
          minimum: -1
        index:
          description: Joint index; obstacle index for kind obstacle; for kind self_collision the second sphere; -1 if none.
          type: integer
          minimum: -1
        amount:
          description: rad, rad/s (acceleration_limit - the change of velocity beyond acceleration_max * dt) or m (for obstacles the penetration depth).
          type: number
        body:
          description: kind obstacle only; the body that misses its clearance (as in min_clearance_at).
          type: string
          enum: [end_effector, collision_sphere]
        sphere:
          description: kind obstacle with body collision_sphere, and kind self_collision (the first sphere); index into the arm's collision spheres.
          type: integer
          minimum: 0
    Trajectory:
      type: object
      additionalProperties: false
      required: [steps, controls, joints, end_effector, distance_to_target]
      properties:
        steps:
          type: integer
          minimum: 0
        controls:
          $ref: '#/components/schemas/Matrix'
        joints:
          $ref: '#/components/schemas/Matrix'
        end_effector:
          $ref: '#/components/schemas/Points'
        distance_to_target:
          $ref: '#/components/schemas/Numbers'
    # ------------------------------------------------------------------ other endpoints
    PresetList:
      type: object
      additionalProperties: false
      required: [presets]
      properties:
        presets:
          type: array
          minItems: 1
          items:
            $ref: '#/components/schemas/Preset'
    Preset:
      description: |
        An arm preset: its chain in the request's `arm.chain` format (a request may send it back as a
        custom arm, with its collision_spheres), its default limits and its collision spheres (the bodies of
        collision.model arm). link_lengths only for puma560 (the lengths its chain is built from; its
        spheres follow a request's link_lengths).
      type: object
      additionalProperties: false
      required: [name, joints, chain, joint_min, joint_max, velocity_min, velocity_max, collision_spheres, self_collision_ignore]
      properties:
        name:
          type: string
        joints:
          type: integer
          minimum: 1
          maximum: 7
        chain:
          type: array
          minItems: 1
          maxItems: 64
          items:
            $ref: '#/components/schemas/ElementaryTransform'
        joint_min:
          $ref: '#/components/schemas/JointAngles'
        joint_max:
          $ref: '#/components/schemas/JointAngles'
        velocity_min:
          $ref: '#/components/schemas/JointAngles'
        velocity_max:
          $ref: '#/components/schemas/JointAngles'
        link_lengths:
          type: array
          minItems: 6
          maxItems: 6
          items:
            type: number
        collision_spheres:
          type: array
          items:
            $ref: '#/components/schemas/CollisionSphere'
        self_collision_ignore:
          description: The preset's pairs of links whose spheres overlap by design (not checked).
          type: array
          items:
            $ref: '#/components/schemas/LinkIndexPair'
    Health:
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status:
          const: ok
    Readiness:
      description: status ready (HTTP 200) or not_ready (HTTP 503).
      type: object
      additionalProperties: false
      required: [status, workers_alive, workers, draining]
      properties:
        status:
          type: string
          enum: [ready, not_ready]
        workers_alive:
          description: Worker processes running now that have said they are ready (a worker that cannot
            start is never counted; the idle spare workers are not either).
          type: integer
          minimum: 0
        workers:
          description: Worker processes configured (--workers).
          type: integer
          minimum: 1
        draining:
          description: true from SIGTERM/SIGINT until the server stops.
          type: boolean
