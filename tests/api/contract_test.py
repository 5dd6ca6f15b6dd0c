#!/usr/bin/python3
"""Contract test: openapi.yaml against what armplan really accepts and answers.

  contract_test.py --source-dir DIR --cli PATH/armplan

1. openapi.yaml is a well-formed OpenAPI 3.1 document (structure, every $ref resolves, every schema a
   valid JSON Schema 2020-12: tests/contract/openapi_check.py, shared with the HTTP contract test)
   documenting the responses of the error table.
2. Every example request validates against the request schema; unknown members are refused.
3. The schema's bounds equal api/include/armplan/api/limits.hpp; its error codes and HTTP statuses equal
   the table in api/include/armplan/api/error.hpp; its presets equal the service's.
4. Real CLI responses (seed-direct, seed-mpc, full-request) validate against the plan schema (`Plan`,
   the 200 body without the service's request_id and timing.queue_ms), and the error bodies the CLI prints for the bad-request corpus validate against the error schema and carry
   the corpus's code and field; the schema refuses (or accepts) each corpus body as the corpus says.
Exit 0 when all holds, 1 otherwise, 77 (skipped) without python3-yaml / python3-jsonschema.
"""
import argparse, copy, json, os, re, subprocess, sys, tempfile


sys.dont_write_bytecode = True  # no __pycache__ in the source tree
# The OpenAPI 3.1 structure check and the schema validators are shared with tests/contract.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "contract"))
try:
    from openapi_check import load_openapi, structure_problems, validator, errors
except ImportError as e:  # pragma: no cover
    print(f"SKIP: {e} (apt-get install python3-yaml python3-jsonschema)")
    sys.exit(77)

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)
    return cond


def check_structure(doc):
    for problem in structure_problems(doc):
        check(False, problem)


def cpp_constants(path):
    """name -> number for `inline constexpr T kName = <numeric literal>;` lines."""
    out = {}
    for m in re.finditer(r"constexpr\s+[\w:]+\s+(k\w+)\s*=\s*([-+0-9.eE]+)\s*;", open(path).read()):
        out[m.group(1)] = float(m.group(2))
    return out


def check_bounds(doc, source):
    c = cpp_constants(os.path.join(source, "api/include/armplan/api/limits.hpp"))
    s = doc["components"]["schemas"]
    req = s["PlanRequest"]["properties"]
    expect = [
        ("kMaxObstacles", req["obstacles"]["maxItems"]),
        ("kMaxDtS", req["dt"]["maximum"]),
        ("kMaxRadiusM", s["SphereObstacle"]["properties"]["radius"]["maximum"]),
        ("kMaxRadiusM", s["CollisionSphere"]["properties"]["radius"]["maximum"]),
        ("kMaxLengthM", s["BoxObstacle"]["properties"]["size"]["items"]["maximum"]),
        ("kMaxChainTransforms", s["CollisionSphere"]["properties"]["frame"]["maximum"]),
        ("kMaxCollisionSpheres", s["Arm"]["properties"]["collision_spheres"]["maxItems"]),
        ("kMaxSubsteps", s["CollisionSettings"]["properties"]["substeps"]["maximum"]),
        ("kMaxSubsteps", s["PlannedCollision"]["properties"]["substeps"]["maximum"]),
        ("kMaxLengthM", s["Vector3"]["items"]["maximum"]),
        ("kMaxLengthM", s["Arm"]["properties"]["link_lengths"]["items"]["maximum"]),
        ("kMaxLengthM", s["Translation"]["properties"]["value"]["maximum"]),
        ("kMaxAngleRad", s["JointAngles"]["items"]["maximum"]),
        ("kMaxAngleRad", s["Rotation"]["properties"]["offset"]["maximum"]),
        ("kMaxVelocityRadS", s["Arm"]["properties"]["velocity_max"]["items"]["maximum"]),
        ("kMaxChainTransforms", s["Arm"]["properties"]["chain"]["maxItems"]),
        ("kPuma560LinkCount", s["Arm"]["properties"]["link_lengths"]["maxItems"]),
        ("kMaxWeight", s["Weight"]["maximum"]),
        ("kMaxTerminalTimeS", s["DirectSettings"]["properties"]["terminal_time"]["maximum"]),
        ("kMaxHorizon", s["MpcSettings"]["properties"]["horizon"]["maximum"]),
        ("kMaxMpcSteps", s["MpcSettings"]["properties"]["max_steps"]["maximum"]),
        ("kMaxStopDistanceM", s["MpcSettings"]["properties"]["stop_distance"]["maximum"]),
        ("kMaxTerminalWeight", s["MpcSettings"]["properties"]["terminal_weight"]["maximum"]),
        ("kMinTolerance", s["SolverSettings"]["properties"]["tolerance"]["minimum"]),
        ("kMaxTolerance", s["SolverSettings"]["properties"]["tolerance"]["maximum"]),
        ("kMaxIterations", s["SolverSettings"]["properties"]["max_iterations"]["maximum"]),
        ("kMinTimeLimitMs", s["SolverSettings"]["properties"]["time_limit_ms"]["minimum"]),
        ("kMaxTimeLimitMs", s["SolverSettings"]["properties"]["time_limit_ms"]["maximum"]),
        ("kMaxStarts", s["SolverSettings"]["properties"]["max_starts"]["maximum"]),
        ("kMaxObstacleMarginM", s["SolverSettings"]["properties"]["obstacle_margin"]["maximum"]),
        ("kMaxUrdfBytes", s["Arm"]["properties"]["urdf"]["maxLength"]),
        ("kMaxAccelerationRadS2", s["Arm"]["properties"]["acceleration_max"]["items"]["maximum"]),
        ("kMaxStopAngleRad", s["MpcSettings"]["properties"]["stop_angle"]["maximum"]),
        ("kMaxRadiusM", s["LinkSphere"]["properties"]["radius"]["maximum"]),
    ]
    for name, value in expect:
        check(name in c and c[name] == float(value), f"limits.hpp {name} = {c.get(name)} equals openapi.yaml's {value}")
    for q in (s["BoxObstacle"]["properties"]["orientation"]["items"], req["target_orientation"]["items"]):
        check("kUnitTolerance" in c and q["maximum"] == 1 + c["kUnitTolerance"] and q["minimum"] == -q["maximum"],
              f"openapi.yaml's orientation components are within 1 + kUnitTolerance: {q}")
    # Bounds the schema cannot express are stated in the document's description.
    description = doc["info"]["description"]
    for name, text in [("kUnitTolerance", "1e-6"), ("kMinNormalLength", "1e-9"), ("kMaxClearanceRows", "400000")]:
        check(name in c and float(text) == c[name] and text in description,
              f"limits.hpp {name} = {c.get(name)} is the {text} of openapi.yaml's description")
    check(s["JointAngles"]["maxItems"] == 7 and s["Rotation"]["properties"]["joint"]["maximum"] == 6,
          "openapi.yaml allows 1..7 joints")


def check_error_table(doc, source):
    text = open(os.path.join(source, "api/include/armplan/api/error.hpp")).read()
    table = re.findall(r'\{ErrorCode::(\w+),\s*"(\w+)",\s*(\d+),', text)
    check(len(table) == 20 and all(a == b for a, b, _ in table), "error.hpp's table parsed")
    codes = [name for _, name, _ in table]
    check(doc["components"]["schemas"]["ErrorCode"]["enum"] == codes,
          f"ErrorCode enum equals error.hpp's table: {codes}")
    responses = doc["paths"]["/v1/plan"]["post"]["responses"]
    # Routing errors answer any path, so they are documented once, as components.responses.
    routing = {"not_found": "NotFound", "method_not_allowed": "MethodNotAllowed"}
    for _, name, status in table:
        if name in routing:
            resp = doc.get("components", {}).get("responses", {}).get(routing[name], {})
            check(name in resp.get("description", "") and status not in responses,
                  f"HTTP {status} ({name}) is documented as components.responses.{routing[name]}, not on POST /v1/plan")
        else:
            check(status in responses and name in responses[status]["description"],
                  f"HTTP {status} ({name}) is documented on POST /v1/plan")
        check(name in doc["info"]["description"], f"{name} appears in the description's table")
    for status in ["200", "400", "413", "415", "422", "429", "503", "504"]:
        check(status in responses, f"response {status} documented")


def run_cli(cli, request_text):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        f.write(request_text)
        path = f.name
    try:
        p = subprocess.run([cli, "plan", path], capture_output=True, text=True, timeout=300)
    finally:
        os.unlink(path)
    return p.returncode, p.stdout, p.stderr


def error_of(stderr):
    lines = [l for l in stderr.splitlines() if l.strip()]
    return json.loads(lines[-1]) if lines else None


def set_pointer(doc, pointer, value):
    tokens = [t.replace("~1", "/").replace("~0", "~") for t in pointer.split("/")[1:]]
    node = doc
    for t in tokens[:-1]:
        if isinstance(node, list):
            node = node[int(t)]
        else:
            node = node.setdefault(t, {})
    if isinstance(node, list):
        node[int(tokens[-1])] = value
    else:
        node[tokens[-1]] = value


def remove_pointer(doc, pointer):
    tokens = [t.replace("~1", "/").replace("~0", "~") for t in pointer.split("/")[1:]]
    node = doc
    for t in tokens[:-1]:
        node = node[int(t)] if isinstance(node, list) else node[t]
    del node[int(tokens[-1]) if isinstance(node, list) else tokens[-1]]


def corpus_bodies(source):
    corpus = json.load(open(os.path.join(source, "tests/api/bad_requests.json")))
    for case in corpus["cases"]:
        if "raw" in case:
            yield case, case["raw"], None
            continue
        req = copy.deepcopy(corpus["base"])
        if case.get("chain"):
            req["arm"] = copy.deepcopy(corpus["chain"])
        for p in case.get("remove", []):
            remove_pointer(req, p)
        for p, v in case.get("set", {}).items():
            set_pointer(req, p, v)
        if "repeat" in case:
            r = case["repeat"]
            set_pointer(req, r["pointer"], [copy.deepcopy(r["item"]) for _ in range(r["count"])])
        yield case, json.dumps(req), req


def collision_scenarios(source):
    """Requests that use what issue 12 added: every obstacle kind, the seed's formulation, a chain with spheres."""
    seed = json.load(open(os.path.join(source, "examples", "seed-direct.json")))
    kinds = copy.deepcopy(seed)
    kinds["obstacles"] += [
        {"type": "box", "center": [-0.6, 0.0, 0.3], "size": [0.2, 0.3, 0.6],
         "orientation": [0.9238795325112867, 0, 0, 0.3826834323650898]},
        {"type": "plane", "point": [0, 0, -0.05], "normal": [0, 0, 2]}]
    seed_formulation = json.load(open(os.path.join(source, "examples", "seed-mpc.json")))
    seed_formulation["collision"] = {"model": "end_effector", "continuous": False}
    chain = {
        "method": "direct",
        "arm": {"chain": [{"type": "rotation", "axis": "y", "joint": 0},
                          {"type": "translation", "axis": "z", "value": 0.5},
                          {"type": "rotation", "axis": "y", "joint": 1},
                          {"type": "translation", "axis": "z", "value": 0.4}],
                "joint_min": [-2.5, -2.5], "joint_max": [2.5, 2.5], "velocity_min": [-1.5, -1.5],
                "velocity_max": [1.5, 1.5],
                "collision_spheres": [{"frame": 1, "center": [0, 0, 0.5 * i / 6], "radius": 0.04} for i in range(7)]
                + [{"frame": 3, "center": [0, 0, 0.4 * i / 7], "radius": 0.03} for i in range(8)]},
        "start": [0.2, 0.4], "target": [-0.5, 0.0, 0.55],
        "obstacles": [{"center": [-0.05, 0.0, 0.95], "radius": 0.1}],
        "collision": {"substeps": 8},
        "direct": {"terminal_time": 6.0},
    }
    return [("obstacle kinds", kinds), ("the seed's formulation (mpc)", seed_formulation),
            ("a chain with collision spheres", chain)]


def check_echo(name, req, plan):
    """The plan echoes the arm and the collision setting it was planned with."""
    setting = req.get("collision", {})
    c = plan.get("collision", {})
    continuous = setting.get("continuous", True)
    check(c.get("model") == setting.get("model", "arm") and c.get("continuous") == continuous,
          f"response to {name} echoes the collision setting: {c}")
    check((c.get("substeps", 0) >= 1) == continuous and c.get("substeps") == setting.get("substeps", c.get("substeps")),
          f"response to {name}: substeps {c.get('substeps')} (the request's, automatic, or 0 when not continuous)")
    arm, given = plan.get("arm", {}), req.get("arm", {})
    if "collision_spheres" in given:
        check(arm.get("collision_spheres") == given["collision_spheres"], f"response to {name} echoes the request's spheres")
    for key in ("joint_min", "joint_max", "velocity_min", "velocity_max"):
        if key in given:
            check(arm.get(key) == given[key], f"response to {name} echoes arm.{key}")
    if "chain" in given:
        # A rotation's defaults (offset 0, sign 1) are spelled out.
        spelled = [dict({"offset": 0, "sign": 1}, **e) if e["type"] == "rotation" else e for e in given["chain"]]
        check(arm.get("chain") == spelled and arm.get("preset") == "custom", f"response to {name} echoes arm.chain")
    at = plan.get("min_clearance_at")
    check((at is None) == (plan.get("min_clearance") is None) and (not req.get("obstacles") or at is not None),
          f"response to {name}: min_clearance_at {at} where min_clearance {plan.get('min_clearance')}")
    if at is not None:
        check(abs(at["time"] - (at["step"] + at["s"]) * plan["dt"]) < 1e-12, f"response to {name}: min_clearance_at.time")
        check(at["body"] == ("collision_sphere" if c.get("model") == "arm" else "end_effector"),
              f"response to {name}: min_clearance_at.body {at['body']} under model {c.get('model')}")


def plan_verifier(source):
    """shared/tools/verify_plan.py (beside the repository) as a function, or None without it or numpy."""
    tool = os.path.join(source, "..", "shared", "tools", "verify_plan.py")
    if not os.path.exists(tool) or subprocess.run(["/usr/bin/python3", "-c", "import numpy"],
                                                  capture_output=True).returncode != 0:
        print(f"note: {tool} or python3-numpy absent: plans are not verified independently")
        return None

    def verify(req, plan):
        with tempfile.TemporaryDirectory() as d:
            paths = [os.path.join(d, "request.json"), os.path.join(d, "response.json")]
            for path, doc in zip(paths, (req, plan)):
                with open(path, "w") as f:
                    json.dump(doc, f)
            p = subprocess.run(["/usr/bin/python3", "-B", tool, *paths], capture_output=True, text=True, timeout=600)
        return [] if p.returncode == 0 else (p.stdout + p.stderr).strip().splitlines()
    return verify


def self_clearance_checker(source):
    """An independent check of a plan's self-collision (issue 14), or None without numpy or the shared
    tools: the pair rule (spheres on links two or more apart, counting links that carry spheres, minus
    the echoed ignore list) written here, the forward kinematics shared/tools/collision_check.py's, 200
    samples a step. Returns the problems of a plan: a pair that overlaps, or a min_self_clearance that
    does not recompute."""
    tools = os.path.join(source, "..", "shared", "tools")
    try:
        import numpy as np
        sys.path.insert(0, tools)
        import collision_check
    except ImportError:
        return None

    def check_plan(plan):
        arm, setting = plan["arm"], plan["collision"]
        chain, spheres = arm["chain"], arm["collision_spheres"]
        link = [sum(1 for e in chain[:s["frame"]] if e.get("joint") is not None) for s in spheres]
        rank = {l: i for i, l in enumerate(sorted(set(link)))}
        ignored = {tuple(sorted(p)) for p in arm["self_collision_ignore"]}
        pairs = [(a, b) for a in range(len(spheres)) for b in range(a + 1, len(spheres))
                 if abs(rank[link[a]] - rank[link[b]]) >= 2 and tuple(sorted((link[a], link[b]))) not in ignored]
        if not (setting["self_collision"] and setting["model"] == "arm" and pairs):
            return [] if plan["min_self_clearance"] is None else ["min_self_clearance without pairs to check"]
        Q, _ = collision_check.motion_samples(plan["joints"], setting["continuous"], 200)
        F = collision_check.frames(chain, Q)
        centre = [F[s["frame"]][:, :3, :3] @ np.asarray(s["center"], float) + F[s["frame"]][:, :3, 3] for s in spheres]
        least = min(float(np.min(np.linalg.norm(centre[a] - centre[b], axis=1))) - spheres[a]["radius"] - spheres[b]["radius"]
                    for a, b in pairs)
        problems = []
        if least < -1e-7:
            problems.append(f"two of the arm's spheres overlap by {-least:.6f} m")
        reported = plan["min_self_clearance"]
        if reported is None or reported > least + 2e-5 or reported < least - 1e-4:
            problems.append(f"min_self_clearance {reported} does not recompute ({least:.6f})")
        return problems
    return check_plan


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--cli", required=True)
    a = ap.parse_args()
    source = a.source_dir
    doc = load_openapi(os.path.join(source, "openapi.yaml"))

    check_structure(doc)
    request_v = validator(doc, "PlanRequest")
    # The CLI prints the planner's bodies: Plan and ErrorBody, without the service's request id.
    response_v = validator(doc, "Plan")
    error_v = validator(doc, "ErrorBody")
    check_bounds(doc, source)
    check_error_table(doc, source)

    # Example requests: the repository's, the shared ones, and the examples the document names.
    examples = {}
    for d in [os.path.join(source, "examples"), os.path.join(source, "..", "shared", "examples")]:
        if os.path.isdir(d):
            for n in sorted(os.listdir(d)):
                if n.endswith(".json"):
                    examples[os.path.join(d, n)] = json.load(open(os.path.join(d, n)))
    # The document's examples are inlined as `value` (Postman-family tools, Portman among them, do not
    # resolve externalValue): each is its examples/ file, and every examples/ file is one of them.
    named = doc["paths"]["/v1/plan"]["post"]["requestBody"]["content"]["application/json"]["examples"]
    on_disk = sorted(n[:-5] for n in os.listdir(os.path.join(source, "examples")) if n.endswith(".json"))
    check(sorted(named) == on_disk, f"openapi.yaml's examples are examples/: {sorted(named)} vs {on_disk}")
    for name, ex in named.items():
        check("externalValue" not in ex and "value" in ex, f"example {name} is inlined as value")
        path = os.path.join(source, "examples", f"{name}.json")
        if "value" in ex and os.path.exists(path):
            with open(path) as f:
                check(ex["value"] == json.load(f), f"openapi.yaml's example {name} equals examples/{name}.json")
    check(len(examples) >= 3, "example requests found")
    for path, req in examples.items():
        e = errors(request_v, req)
        check(not e, f"example {path} validates: {e}")

    # Unknown members are refused at every level.
    seed = json.load(open(os.path.join(source, "examples", "seed-direct.json")))
    for pointer in ["/colour", "/arm/colour", "/obstacles/0/colour", "/weights/colour", "/direct/colour",
                    "/mpc/colour", "/solver/colour", "/collision/colour"]:
        r = copy.deepcopy(seed)
        set_pointer(r, pointer, 1)
        check(errors(request_v, r), f"schema refuses unknown member {pointer}")

    # Presets: the service names them when refusing one.
    bad_preset = dict(seed, arm={"preset": "__no_such_preset__"})
    rc, out, err = run_cli(a.cli, json.dumps(bad_preset))
    body = error_of(err)
    allowed = body["error"]["details"].get("allowed") if body else None
    check(allowed == doc["components"]["schemas"]["Arm"]["properties"]["preset"]["enum"],
          f"preset enum equals the service's presets {allowed}")

    # Real responses: the examples, and the members of issue 12 (obstacle kinds, the seed's formulation,
    # a chain with its own collision spheres).
    planned = [(name, json.load(open(os.path.join(source, "examples", name))))
               for name in ["seed-direct.json", "seed-mpc.json", "full-request.json", "panda-direct.json",
                            "puma560-6-direct.json", "urdf-panda-direct.json", "ur5e-mpc.json"]]
    # The 6- and 7-joint arms in the other method too (issue 14).
    panda_mpc = dict(json.load(open(os.path.join(source, "examples", "panda-direct.json"))), method="mpc")
    planned.append(("panda-direct.json as mpc", panda_mpc))
    if os.environ.get("ARMPLAN_TEST_SANITIZED"):
        # The UR5e's 31 spheres make its plan ~1 s in a release build: too slow under the sanitizers.
        planned = [(n, r) for n, r in planned if not n.startswith("ur5e")]
    planned += [(name, req) for name, req in collision_scenarios(source)]
    verifier = plan_verifier(source)
    self_checker = self_clearance_checker(source)
    # Under CI the independent checks must run (a check that silently stops is no check).
    if os.environ.get("CI") == "true":
        check(verifier is not None and self_checker is not None,
              "CI=true: shared/tools and python3-numpy are there, so the plans are checked independently")
    for name, req in planned:
        if os.environ.get("ARMPLAN_TEST_SANITIZED"):
            # The solver is ~30x slower under the sanitizers: give it the contract's largest limit.
            req.setdefault("solver", {})["time_limit_ms"] = 60000
        rc, out, err = run_cli(a.cli, json.dumps(req))
        if check(rc == 0, f"CLI plans {name} (exit {rc}: {err.strip()[-300:]})"):
            plan = json.loads(out)
            e = errors(response_v, plan)
            check(not e, f"response to {name} validates: {e[:5]}")
            check("request_id" not in plan and "queue_ms" not in plan.get("timing", {}),
                  f"response to {name} has no request_id or timing.queue_ms (service only)")
            check_echo(name, req, plan)
            if verifier:
                problems = verifier(req, plan)
                check(not problems, f"shared/tools/verify_plan.py: the plan of {name} holds: {problems}")
            if self_checker:
                problems = self_checker(plan)
                check(not problems, f"the plan of {name} keeps the arm off itself: {problems}")

    # Real failures of the solver: not_converged, time_limit_exceeded (direct and mpc, with trajectory).
    failing = [
        ("not_converged", 3, dict(seed, solver={"max_iterations": 1})),
        ("time_limit_exceeded", 4, dict(seed, direct={"terminal_time": 199.8}, solver={"time_limit_ms": 1})),
        ("time_limit_exceeded", 4, dict(json.load(open(os.path.join(source, "examples", "seed-mpc.json"))),
                                        solver={"time_limit_ms": 1})),
    ]
    for code, exit_code, req in failing:
        rc, out, err = run_cli(a.cli, json.dumps(req))
        body = error_of(err)
        check(rc == exit_code and out == "", f"{code}: exit {rc} (want {exit_code}), stdout empty")
        if check(body is not None, f"{code}: error body on stderr"):
            check(body["error"]["code"] == code, f"{code}: got {body['error']['code']}")
            e = errors(error_v, body)
            check(not e, f"{code} error body validates: {e[:5]}")

    # The corpus: the CLI's error bodies, and the schema's own verdict.
    for case, text, req in corpus_bodies(source):
        rc, out, err = run_cli(a.cli, text)
        body = error_of(err)
        name = case["name"]
        if not check(body is not None and out == "", f"corpus '{name}': an error body on stderr, nothing on stdout"):
            continue
        e = errors(error_v, body)
        check(not e, f"corpus '{name}': error body validates: {e[:3]}")
        check("request_id" not in body, f"corpus '{name}': no request_id in the CLI's error")
        check(body["error"]["code"] == case["code"], f"corpus '{name}': code {body['error']['code']} != {case['code']}")
        check(body["error"].get("field", "") == case["field"],
              f"corpus '{name}': field {body['error'].get('field')} != {case['field']!r}")
        if case["schema"] is not None:
            refused = bool(errors(request_v, req if req is not None else json.loads(text)))
            check(refused == (case["schema"] == "refuse"),
                  f"corpus '{name}': schema {'refuses' if refused else 'accepts'} it, corpus says {case['schema']}")

    print(f"{len(FAILURES)} failure(s)" if FAILURES else "contract holds")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
