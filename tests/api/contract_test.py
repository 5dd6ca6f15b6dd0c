#!/usr/bin/python3
"""Contract test: openapi.yaml against what armplan really accepts and answers.

  contract_test.py --source-dir DIR --cli PATH/armplan

1. openapi.yaml is a well-formed OpenAPI 3.1 document (structure, every $ref resolves, every schema a
   valid JSON Schema 2020-12) documenting the responses of the error table.
2. Every example request validates against the request schema; unknown members are refused.
3. The schema's bounds equal api/include/armplan/api/limits.hpp; its error codes and HTTP statuses equal
   the table in api/include/armplan/api/error.hpp; its presets equal the service's.
4. Real CLI responses (seed-direct, seed-mpc, full-request) validate against the 200 schema, and the
   error bodies the CLI prints for the bad-request corpus validate against the error schema and carry
   the corpus's code and field; the schema refuses (or accepts) each corpus body as the corpus says.
Exit 0 when all holds, 1 otherwise, 77 (skipped) without python3-yaml / python3-jsonschema.
"""
import argparse, copy, json, os, re, subprocess, sys, tempfile

try:
    import yaml
    import jsonschema
    from jsonschema import Draft202012Validator
except ImportError as e:  # pragma: no cover
    print(f"SKIP: {e} (apt-get install python3-yaml python3-jsonschema)")
    sys.exit(77)

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)
    return cond


def load_openapi(path):
    # The YAML must be plain JSON-compatible data (no YAML-only types such as dates).
    with open(path) as f:
        doc = yaml.safe_load(f)
    json.dumps(doc)
    return doc


def walk(node, path=""):
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from walk(v, f"{path}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from walk(v, f"{path}/{i}")


def resolve(doc, ref):
    node = doc
    for token in ref[2:].split("/"):
        token = token.replace("~1", "/").replace("~0", "~")
        node = node[token]
    return node


def check_structure(doc):
    check(isinstance(doc.get("openapi"), str) and re.fullmatch(r"3\.1\.\d+", doc["openapi"]), "openapi is 3.1.x")
    info = doc.get("info", {})
    check(isinstance(info.get("title"), str) and isinstance(info.get("version"), str), "info.title and info.version")
    paths = doc.get("paths", {})
    check(isinstance(paths, dict) and paths, "paths is a non-empty object")
    for p, item in paths.items():
        check(p.startswith("/"), f"path {p} starts with /")
        for method, op in item.items():
            check(method in {"get", "put", "post", "delete", "options", "head", "patch", "trace"}, f"{p}: {method}")
            responses = op.get("responses", {})
            check(responses, f"{p} {method} has responses")
            for code, resp in responses.items():
                check(re.fullmatch(r"[1-5]\d\d|default", str(code)), f"{p} {method}: response key {code}")
                check(isinstance(resp.get("description"), str), f"{p} {method} {code} has a description")
    for where, node in walk(doc):
        if isinstance(node, dict) and "$ref" in node:
            ref = node["$ref"]
            ok = ref.startswith("#/")
            if ok:
                try:
                    resolve(doc, ref)
                except (KeyError, IndexError, TypeError):
                    ok = False
            check(ok, f"{where}: $ref {ref} resolves")
    for name, schema in doc.get("components", {}).get("schemas", {}).items():
        try:
            Draft202012Validator.check_schema(schema)
        except jsonschema.SchemaError as e:
            check(False, f"components.schemas.{name} is a valid 2020-12 schema: {e.message}")


def validator(doc, name):
    # The document is the root resource, so "#/components/..." references resolve inside it.
    resolver = jsonschema.RefResolver(base_uri="", referrer=doc)
    return Draft202012Validator({"$ref": f"#/components/schemas/{name}"}, resolver=resolver)


def errors(v, instance):
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in v.iter_errors(instance)]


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
    for _, name, status in table:
        check(status in responses, f"HTTP {status} ({name}) is documented")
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
    response_v = validator(doc, "PlanResponse")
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
        rc, out, err = run_cli(a.cli, open(os.path.join(source, "examples", name)).read())
        if check(rc == 0, f"CLI plans {name} (exit {rc}: {err.strip()[-300:]})"):
            e = errors(response_v, json.loads(out))
            check(not e, f"response to {name} validates: {e[:5]}")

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
