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
        ("kMaxRadiusM", s["Obstacle"]["properties"]["radius"]["maximum"]),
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
    ]
    for name, value in expect:
        check(name in c and c[name] == float(value), f"limits.hpp {name} = {c.get(name)} equals openapi.yaml's {value}")
    check(s["JointAngles"]["maxItems"] == 7 and s["Rotation"]["properties"]["joint"]["maximum"] == 6,
          "openapi.yaml allows 1..7 joints")


def check_error_table(doc, source):
    text = open(os.path.join(source, "api/include/armplan/api/error.hpp")).read()
    table = re.findall(r'\{ErrorCode::(\w+),\s*"(\w+)",\s*(\d+),', text)
    check(len(table) == 16 and all(a == b for a, b, _ in table), "error.hpp's table parsed")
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
    named = doc["paths"]["/v1/plan"]["post"]["requestBody"]["content"]["application/json"]["examples"]
    for name, ex in named.items():
        check(os.path.exists(os.path.join(source, ex["externalValue"])), f"example {name} exists")
    check(len(examples) >= 3, "example requests found")
    for path, req in examples.items():
        e = errors(request_v, req)
        check(not e, f"example {path} validates: {e}")

    # Unknown members are refused at every level.
    seed = json.load(open(os.path.join(source, "examples", "seed-direct.json")))
    for pointer in ["/colour", "/arm/colour", "/obstacles/0/colour", "/weights/colour", "/direct/colour",
                    "/mpc/colour", "/solver/colour"]:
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

    # Real responses.
    for name in ["seed-direct.json", "seed-mpc.json", "full-request.json"]:
        req = json.load(open(os.path.join(source, "examples", name)))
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
