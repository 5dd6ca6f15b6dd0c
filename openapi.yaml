openapi: 3.1.0
info:
  title: armplan
  version: 0.1.0
  summary: Robot-arm motion planning by optimal control (direct multiple shooting and MPC, Ipopt).
  description: |
    `POST /v1/plan`: a problem (arm, start, target, obstacles) and the method's settings in, a
    joint-velocity plan out. Units are SI and radians throughout. Around it, `GET /v1/presets` (the arm
    presets), `GET /openapi.yaml` (this document, as compiled into the server), and the operational
    endpoints `GET /healthz`, `GET /readyz` and `GET /metrics`. The `armplan` command-line program
    prints the same plan (`Plan`) and error (`ErrorBody`) bodies, without the service's `request_id`
    and `timing.queue_ms`.

    Every bound below is enforced by the service (api/include/armplan/api/limits.hpp is the source;
    this document and api/README.md repeat it). Unknown members are refused at every level
    (`additionalProperties: false`). A few rules depend on other members and cannot be written as
    plain JSON Schema; they are stated in the descriptions and enforced by the service:
    the sizes of `start`, `weights.R`, `arm.joint_min/joint_max/velocity_min/velocity_max` equal the
    arm's joint count n (3 for puma560; for a chain, the highest `joint` index + 1); for the direct
    method K = floor(terminal_time / dt + 1e-9) + 1 must lie in [1, 1000]; `joint_min <= joint_max` per joint;
    in a chain every joint 0..n-1 must drive at least one rotation; duplicate members are refused.
    A server may be configured with a smaller body limit (`--max-body-bytes`) and a smaller largest
    `solver.time_limit_ms` (`--max-time-limit-ms`) than the contract's; requests above them are refused
    as if the contract said so (413 body_too_large; 400 invalid_request on `/solver/time_limit_ms`).

    Errors have one body shape (`ErrorBody`). The first problem found is reported, in schema order;
    `error.field` is the JSON Pointer (RFC 6901) of the one member to blame, absent when no single
    member is. Code -> HTTP status: invalid_json, invalid_request 400; start_out_of_limits,
    start_in_collision, target_in_collision, infeasible, not_converged, solver_failed 422;
    time_limit_exceeded 504; body_too_large 413; unsupported_media_type 415; not_found 404;
    method_not_allowed 405; overloaded 429; shutting_down 503; internal_error 500.
    Every answer of `POST /v1/plan` (plan or error) carries the request's id, as the `X-Request-Id`
    header and as the body's top-level `request_id` (`PlanResponse`, `PlanErrorBody`).

    Any path not listed here answers 404 not_found (`components.responses.NotFound`); a listed path
    asked with a method it does not serve answers 405 method_not_allowed with an `Allow` header
    (`components.responses.MethodNotAllowed`). Neither carries a request id. A request whose
    Content-Length exceeds the body limit is answered 413 body_too_large on every path, before routing.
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
                externalValue: examples/seed-direct.json
              seed-mpc:
                summary: The seed scenario, MPC
                externalValue: examples/seed-mpc.json
              full-request:
                summary: Every commonly used field spelled out with its default
                externalValue: examples/full-request.json
      responses:
        '200':
          description: A plan (status optimal or acceptable for direct, reached or step_limit for mpc).
          headers:
            X-Request-Id:
              $ref: '#/components/headers/X-Request-Id'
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
        '413':
          description: |
            body_too_large: more than the server's --max-body-bytes (default 1 MiB; never more than 1 MiB),
            refused by Content-Length before the body is read, or once a chunked body is read.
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
            overloaded: every worker is busy and the queue is full (details.queue, details.workers).
            Refused at once, never queued; retry after Retry-After seconds.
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
            not answer by the deadline (plus a grace period) is killed and replaced: details.queue_ms.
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
        armplan_overloaded_total, armplan_worker_restarts_total{reason} (counters; reason crashed, hung,
        spawn_failed), armplan_plans_by_linear_solver_total{linear_solver} (counter; the linear solver a plan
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
        An error of the server itself: 413 body_too_large (a Content-Length over the body limit, on any
        path), 500 internal_error.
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
        obstacles:
          description: Spheres the end effector must stay out of at X_1..X_K. The start must lie outside them.
          type: array
          maxItems: 100
          default: []
          items:
            $ref: '#/components/schemas/Obstacle'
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
      type: object
      additionalProperties: false
      required: [center, radius]
      properties:
        center:
          $ref: '#/components/schemas/Vector3'
        radius:
          description: m
          type: number
          exclusiveMinimum: 0
          maximum: 100
    Arm:
      description: |
        A preset (default puma560), optionally with overrides, or a general chain of elementary
        transforms (preset absent or "custom"). With `chain`, joint_min and joint_max are required,
        link_lengths is refused and the velocity limits default to -1 and 1 rad/s; otherwise every
        limit defaults to the preset's. Each limit vector has n items.
      type: object
      additionalProperties: false
      default: {preset: puma560}
      properties:
        preset:
          description: A preset name (the service lists them in details.allowed when refusing one), or custom.
          type: string
          enum: [puma560, custom]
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
        chain:
          description: The end-effector transform as a product of elementary transforms, base first.
          type: array
          minItems: 1
          maxItems: 64
          items:
            $ref: '#/components/schemas/ElementaryTransform'
      dependentSchemas:
        chain:
          required: [joint_min, joint_max]
          properties:
            preset:
              const: custom
          not:
            required: [link_lengths]
      if:
        required: [preset]
        properties:
          preset:
            const: custom
      then:
        required: [chain]
    ElementaryTransform:
      oneOf:
        - $ref: '#/components/schemas/Translation'
        - $ref: '#/components/schemas/Rotation'
    Translation:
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
          description: multi_start tries at most this many initial guesses.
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
        are present exactly for mpc. Every figure is recomputed from the trajectory itself.
      type: object
      additionalProperties: false
      required: [method, status, steps, dt, controls, joints, end_effector, distance_to_target, final_distance,
                 min_clearance, cost, solver, timing]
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
        min_clearance:
          description: m; min over k >= 1 and obstacles of ||T(X_k) - c|| - r; null without obstacles.
          type: [number, 'null']
        cost:
          description: direct, Eq. 9 with its terminal term; mpc, the executed stage costs.
          type: number
        reached:
          description: mpc only; final distance < stop_distance.
          type: boolean
        solver:
          type: object
          additionalProperties: false
          required: [iterations, status, starts, chosen_start, linear_solver, linear_solver_fallbacks]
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
              description: Service only; time the request waited for a worker (ms), not part of total_ms.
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
    StartReport:
      type: object
      additionalProperties: false
      required: [name, status, ipopt_status, iterations, cost, solve_ms]
      properties:
        name:
          description: zero_controls, ik_path_0, ...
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
             method_not_allowed, overloaded, shutting_down, internal_error]
    ErrorDetails:
      description: |
        Always an object; which members appear depends on the code.
        invalid_json: byte (1-based offset where the parser stopped). invalid_request: rule (a JSON Schema keyword such as type, required, enum, minimum,
        exclusiveMinimum, maximum, minItems, maxItems; or unknown field, duplicate member, maxDepth, finite,
        horizon_steps, joint_min <= joint_max, not with chain, puma560 only, chain, arm, problem) and, by rule,
        expected/actual, limit/value, allowed. start_out_of_limits: joint, value, joint_min, joint_max.
        start_in_collision / target_in_collision: obstacle. infeasible, not_converged, solver_failed,
        time_limit_exceeded: ipopt_status, linear_solver, linear_solver_fallbacks, violation (when known), max_iterations (not_converged),
        time_limit_ms (time_limit_exceeded); for mpc also failed_step and trajectory, the part executed
        before the failing step. body_too_large: limit_bytes, actual_bytes (absent when the server refused
        a chunked body while reading it). Service only: time_limit_exceeded in the queue (or of a worker
        that stopped answering): queue_ms; overloaded: queue, workers (the server's capacity);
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
        worker_exit:
          description: How the worker process ended, e.g. "killed by signal 9 (Killed)" or "exited with code 1".
          type: string
    ConstraintViolation:
      description: The most violated constraint of the failing iterate.
      type: object
      additionalProperties: false
      required: [kind, step, index, amount]
      properties:
        kind:
          type: string
          enum: [dynamics, obstacle, joint_limit, velocity_limit]
        step:
          description: State index k (1..K) for state constraints, control index for velocities; -1 if none.
          type: integer
          minimum: -1
        index:
          description: Joint index, or obstacle index for kind obstacle; -1 if none.
          type: integer
          minimum: -1
        amount:
          description: rad, rad/s or m (for obstacles the penetration depth).
          type: number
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
        custom arm), and its default limits. link_lengths only for puma560 (the lengths its chain is built from).
      type: object
      additionalProperties: false
      required: [name, joints, chain, joint_min, joint_max, velocity_min, velocity_max]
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
          description: Worker processes running now.
          type: integer
          minimum: 0
        workers:
          description: Worker processes configured (--workers).
          type: integer
          minimum: 1
        draining:
          description: true from SIGTERM/SIGINT until the server stops.
          type: boolean
