#!/usr/bin/python3
"""HTTP contract test: the real armplan-server against openapi.yaml.

  http_contract_test.py --source-dir DIR --server PATH/armplan-server

Starts armplan-server on an ephemeral port (1 worker, a queue of 1, an 8 KiB body limit) and checks
every answer it provokes against the document: the status is one openapi.yaml lists for that path and
method (404/405: components.responses), the Content-Type one it lists, the body validates against the
listed schema, and the listed required headers are present and valid. Provoked for real:

- 200 plans (examples seed-direct, seed-mpc, full-request; a preset's chain sent back as a custom arm)
- every error of the bad-request corpus (tests/api/bad_requests.json: invalid_json, invalid_request
  with its field, start_out_of_limits, start_in_collision, target_in_collision) with its code and field
- the server's own refusals: time_limit_ms above --max-time-limit-ms, 413 (by Content-Length, and a
  chunked body), 415, 404, 405 (+ Allow), not_converged, time_limit_exceeded in the solve (direct;
  mpc with details.trajectory) and in the queue (details.queue_ms), 429 overloaded (+ Retry-After) with
  the worker busy and the queue full, 500 internal_error by SIGKILLing the worker mid-solve (and the
  replacement serving the next plan), 503 shutting_down and /readyz 503 during the SIGTERM drain
- X-Request-Id echoed (or made up: 16 hex digits) and equal to the body's request_id
- GET /v1/presets, /healthz, /readyz; /openapi.yaml byte for byte the file; /metrics as Prometheus text
  format 0.0.4 (sample syntax, HELP/TYPE, histogram buckets cumulative to +Inf = _count) with exactly
  the families the document lists, and counters that match what the test did
- openapi.yaml itself as an OpenAPI 3.1 document (openapi_check.py, shared with tests/api), and that
  every documented status was provoked and every error code but infeasible and solver_failed seen
- the server exits 0 after the drain, every log line is a JSON object

Every wait is bounded; the server is stopped even on failure. Exit 0 when all holds, 1 otherwise, 77
(skipped) without python3-yaml / python3-jsonschema. Under ARMPLAN_TEST_SANITIZED=1 plans get
solver.time_limit_ms 60000 and waits scale.
"""
import copy, json, math, os, re, signal, sys, time
from concurrent.futures import ThreadPoolExecutor


sys.dont_write_bytecode = True  # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "api"))
try:
    from openapi_check import load_openapi, structure_problems, validator, schema_validator, errors, deref
except ImportError as e:  # pragma: no cover
    print(f"SKIP: {e} (apt-get install python3-yaml python3-jsonschema)")
    sys.exit(77)
from harness import ServerProcess, request, test_arguments, wait_until, SANITIZED, SLOWDOWN
from contract_test import corpus_bodies, collision_scenarios

FAILURES = []
COVERED = set()  # (path, method, documented response key) provoked
CODES = set()  # error codes seen

MAX_BODY = 8192
MAX_TIME_LIMIT_MS = 60000 if SANITIZED else 30000
HEAD_TIMEOUT_MS = 1500  # the server's --head-timeout-ms and --body-timeout-ms here, to keep the test short
BODY_TIMEOUT_MS = 1500
JSON = {"Content-Type": "application/json"}


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what, flush=True)
    return cond


def note(what):
    print(what, flush=True)


# ------------------------------------------------------------------ the document's view of a response
def path_template(doc, path):
    """The key of openapi.yaml's `paths` that a request path falls under (templates match one
    segment's text each, as OpenAPI's path templating says), or None."""
    if path in doc["paths"]:
        return path
    for template in doc["paths"]:
        parts = re.split(r"(\{[^}]+\})", template)
        if len(parts) > 1 and re.fullmatch("".join("[^/]+" if p.startswith("{") else re.escape(p) for p in parts), path):
            return template
    return None


def documented(doc, path, method, status):
    """(key, Response Object) that openapi.yaml gives for this answer, or (None, None)."""
    responses = doc["components"]["responses"]
    item = doc["paths"].get(path_template(doc, path))
    if item is None:
        return "NotFound", deref(doc, responses["NotFound"])
    op = item.get(method.lower())
    if op is None:
        return "MethodNotAllowed", deref(doc, responses["MethodNotAllowed"])
    for key in (str(status), f"{str(status)[0]}XX", "default"):
        if key in op["responses"]:
            return key, deref(doc, op["responses"][key])
    return None, None


def media_of(content_type):
    parts = [p.strip() for p in (content_type or "").split(";")]
    return parts[0].lower(), {p.split("=", 1)[0].strip().lower(): p.split("=", 1)[1].strip()
                              for p in parts[1:] if "=" in p}


def conforms(doc, what, path, method, r, status=None, code=None, field=None):
    """Checks r against openapi.yaml; returns the parsed JSON body (or the text) for further checks."""
    if status is not None:
        check(r.status == status, f"{what}: HTTP {r.status}, want {status}: {r.body[:300]!r}")
    key, resp = documented(doc, path, method, r.status)
    if not check(resp is not None, f"{what}: HTTP {r.status} is documented for {method} {path}"):
        return None
    COVERED.add((path_template(doc, path) or path, method.lower(), key))
    media, params = media_of(r.header("Content-Type"))
    content = resp.get("content", {})
    match = None
    for k, obj in content.items():
        kmedia, kparams = media_of(k)
        if kmedia == media and all(params.get(p) == v for p, v in kparams.items()):
            match = obj
    if not check(match is not None,
                 f"{what}: Content-Type {r.header('Content-Type')!r} is documented ({list(content)})"):
        return None
    for name, h in resp.get("headers", {}).items():
        h = deref(doc, h)
        value = r.header(name)
        if h.get("required") and check(value is not None, f"{what}: header {name} present"):
            schema = deref(doc, h["schema"])
            instance = int(value) if schema.get("type") == "integer" and re.fullmatch(r"\d+", value) else value
            e = errors(schema_validator(doc, h["schema"]), instance)
            check(not e, f"{what}: header {name}: {value!r} validates: {e[:3]}")
    if media != "application/json":
        return r.body.decode("utf-8")
    try:
        body = r.json()
    except ValueError:
        check(False, f"{what}: body is JSON: {r.body[:200]!r}")
        return None
    e = errors(schema_validator(doc, match["schema"]), body)
    check(not e, f"{what}: body validates against {match['schema']}: {e[:5]}")
    if isinstance(body, dict) and "error" in body and isinstance(body["error"], dict):
        CODES.add(body["error"].get("code"))
        if code is not None:
            check(body["error"].get("code") == code, f"{what}: code {body['error'].get('code')}, want {code}")
        if field is not None:
            check(body["error"].get("field", "") == field, f"{what}: field {body['error'].get('field')!r}, want {field!r}")
    if isinstance(body, dict) and "request_id" in body:
        check(r.header("X-Request-Id") == body["request_id"],
              f"{what}: X-Request-Id {r.header('X-Request-Id')!r} equals the body's request_id {body['request_id']!r}")
    return body


# ------------------------------------------------------------------ requests
def example(source, name):
    with open(os.path.join(source, "examples", name)) as f:
        req = json.load(f)
    if SANITIZED:
        req.setdefault("solver", {})["time_limit_ms"] = 60000
    return req


def long_direct(source, time_limit_ms):
    """A direct problem far too long (K = 1000) to finish within a short limit."""
    req = example(source, "seed-direct.json")
    req["direct"]["terminal_time"] = 199.8
    req["solver"] = {"time_limit_ms": time_limit_ms, "starting_strategy": "zero_controls"}
    # The seed's formulation: the whole arm's 1000 steps take longer to set up (under TSan) than
    # the worker's grace beyond its deadline, and a 504 from inside the solve is under test.
    req["collision"] = {"model": "end_effector", "continuous": False}
    return req


def endless_mpc(source, time_limit_ms):
    """An MPC rollout that only its time limit ends (504 with the executed trajectory)."""
    req = example(source, "seed-mpc.json")
    # Every step must stay expensive once the arm is at rest (a warm step there is one Ipopt
    # iteration): 60 stages and 60 more spheres, ~2 ms a step in a release build, so 10000
    # steps take ~20 s, far beyond the 4 s of the blocker (without the spheres they took 5.8 s).
    req["mpc"].update(stop_distance=1e-12, max_steps=10000, horizon=60)
    # The seed's formulation, as when these timings were taken (the default, every collision sphere at
    # sub-steps, would need 60 x 14 x 14 x 62 clearance rows, beyond the bound: 400 clearance_rows).
    req["collision"] = {"model": "end_effector", "continuous": False}
    # The spheres lie behind the arm, out of its way but within its reach (the planner drops the
    # constraints of obstacles that no motion can come near).
    req["obstacles"] = req["obstacles"] + [
        {"center": [-0.6 - 0.03 * (i % 10), -0.15 + 0.06 * (i // 10), 0.2], "radius": 0.01} for i in range(60)]
    req.setdefault("solver", {})["starting_strategy"] = "zero_controls"
    req["solver"]["time_limit_ms"] = time_limit_ms
    return req


def post_plan(server, body, headers=None, timeout_s=None):
    text = body if isinstance(body, (str, bytes)) else json.dumps(body)
    h = dict(JSON)
    h.update(headers or {})
    return request(server.port, "POST", "/v1/plan", text, h, timeout_s=timeout_s or 120 * SLOWDOWN)


# ------------------------------------------------------------------ /metrics
SAMPLE = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(?:\{(.*)\})? ([^ ]+)(?: (-?\d+))?$')
LABEL = re.compile(r'\s*([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\\n]|\\[\\"n])*)"\s*(,|$)')


def parse_labels(text):
    labels, pos = {}, 0
    while pos < len(text):
        m = LABEL.match(text, pos)
        if not m:
            return None
        if m.group(1) in labels:
            return None
        labels[m.group(1)] = m.group(2)
        pos = m.end()
    return labels


def parse_value(text):
    if text in ("+Inf", "-Inf", "NaN"):
        return float(text.replace("Inf", "inf").replace("NaN", "nan"))
    if not re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", text):
        return None
    return float(text)


def parse_metrics(text):
    """{family: {"type", "help", "samples": [(name, labels, value)]}}, checking the text format 0.0.4."""
    families, order, current = {}, [], None
    check(text.endswith("\n"), "metrics: the text ends with a newline")
    for n, line in enumerate(text.split("\n")[:-1], 1):
        where = f"metrics line {n} {line[:120]!r}"
        if line.startswith("#"):
            m = re.fullmatch(r"# (HELP|TYPE) ([a-zA-Z_:][a-zA-Z0-9_:]*) (.*)", line)
            if not m:
                check(re.fullmatch(r"#( .*)?", line) and not re.match(r"# (HELP|TYPE)\b", line),
                      f"{where}: a comment, or HELP/TYPE with a name and text")
                continue
            kind, name, rest = m.groups()
            fam = families.setdefault(name, {"type": None, "help": None, "samples": []})
            if kind == "TYPE":
                check(fam["type"] is None and not fam["samples"], f"{where}: one TYPE per family, before its samples")
                check(rest in ("counter", "gauge", "histogram", "summary", "untyped"), f"{where}: a known type")
                fam["type"] = rest
            else:
                check(fam["help"] is None, f"{where}: one HELP per family")
                fam["help"] = rest
            if name not in order:
                order.append(name)
            current = name
            continue
        if not check(line.strip() != "", f"{where}: no blank lines"):
            continue
        m = SAMPLE.match(line)
        if not check(m is not None, f"{where}: a sample `name{{labels}} value`"):
            continue
        name, label_text, value_text, _ = m.groups()
        labels = parse_labels(label_text) if label_text is not None else {}
        value = parse_value(value_text)
        if not check(labels is not None and value is not None, f"{where}: labels and value parse"):
            continue
        family = name
        if current and families[current]["type"] in ("histogram", "summary"):
            for suffix in ("_bucket", "_sum", "_count"):
                if name == current + suffix:
                    family = current
        if not check(family in families and family == current,
                     f"{where}: the sample follows its family's TYPE line, samples of a family together"):
            continue
        families[family]["samples"].append((name, labels, value))
    for name, fam in families.items():
        check(fam["type"] is not None and fam["help"], f"metrics: {name} has HELP and TYPE")
        if fam["type"] == "counter":
            for s in fam["samples"]:
                check(s[2] >= 0 and math.isfinite(s[2]), f"metrics: counter {s[0]}{s[1]} is finite and >= 0")
        if fam["type"] == "histogram":
            check_histogram(name, fam["samples"])
    return families


def check_histogram(name, samples):
    series = {}
    for sname, labels, value in samples:
        key = tuple(sorted((k, v) for k, v in labels.items() if k != "le"))
        s = series.setdefault(key, {"buckets": [], "sum": None, "count": None})
        if sname == name + "_bucket":
            if check("le" in labels, f"metrics: {sname}{labels} has le"):
                s["buckets"].append((parse_value(labels["le"]), value))
        elif sname == name + "_sum":
            s["sum"] = value
        elif sname == name + "_count":
            s["count"] = value
        else:
            check(False, f"metrics: {sname} is a histogram sample of {name}")
    for key, s in series.items():
        b = s["buckets"]
        what = f"metrics: histogram {name}{dict(key)}"
        check(b and all(le is not None for le, _ in b), f"{what}: has buckets with numeric le")
        if not b or any(le is None for le, _ in b):
            continue
        check(all(b[i][0] < b[i + 1][0] for i in range(len(b) - 1)), f"{what}: le increasing")
        check(all(b[i][1] <= b[i + 1][1] for i in range(len(b) - 1)), f"{what}: buckets cumulative")
        check(b[-1][0] == math.inf, f"{what}: the last bucket is +Inf")
        check(s["count"] is not None and s["sum"] is not None, f"{what}: has _sum and _count")
        check(s["count"] == b[-1][1], f"{what}: _count {s['count']} equals the +Inf bucket {b[-1][1]}")


def metric(families, name, family=None, **labels):
    """The value of sample `name` with these labels (family: the histogram's name for _count etc.)."""
    for sname, slabels, value in families.get(family or name, {}).get("samples", []):
        if sname == name and all(slabels.get(k) == v for k, v in labels.items()):
            return value
    return None


def get_metrics(doc, server, what):
    r = request(server.port, "GET", "/metrics")
    text = conforms(doc, what, "/metrics", "GET", r, status=200)
    check(media_of(r.header("Content-Type"))[1].get("version") == "0.0.4", f"{what}: Content-Type has version=0.0.4")
    return parse_metrics(text) if isinstance(text, str) else {}


def gauge(server, name):
    """A gauge's value (None when /metrics cannot be read), for polling."""
    try:
        r = request(server.port, "GET", "/metrics", timeout_s=5)
    except OSError:
        return None
    m = re.search(rf"^{name} ([0-9.e+-]+)$", r.body.decode(), re.M)
    return float(m.group(1)) if m else None


# ------------------------------------------------------------------ the checks
def check_viewer(doc, source, server):
    """The browser viewer's page and files are served as documented (tests/web drives the page)."""
    r = request(server.port, "GET", "/")
    page = conforms(doc, "GET /", "/", "GET", r, status=200)
    check(isinstance(page, str) and "/viewer/viewer.js" in page, "GET / is the page that loads /viewer/viewer.js")
    check("default-src 'self'" in (r.header("Content-Security-Policy") or ""), "the page may load nothing from elsewhere (CSP)")
    files = [p[len("/viewer/"):] for p in doc["paths"] if p.startswith("/viewer/") and "{" not in p]
    check(sorted(files) == ["examples.json", "viewer.css", "viewer.js"], f"the viewer's files are documented: {files}")
    for name in files:
        conforms(doc, f"GET /viewer/{name}", f"/viewer/{name}", "GET", request(server.port, "GET", f"/viewer/{name}"), status=200)
    names = conforms(doc, "GET /viewer/examples.json", "/viewer/examples.json", "GET",
                     request(server.port, "GET", "/viewer/examples.json"), status=200)
    on_disk = sorted(f[:-5] for f in os.listdir(os.path.join(source, "examples")) if f.endswith(".json"))
    check(names == on_disk, f"the viewer offers the repository's examples: {names} vs {on_disk}")
    for name in names or []:
        body = conforms(doc, f"GET /viewer/examples/{name}.json", f"/viewer/examples/{name}.json", "GET",
                        request(server.port, "GET", f"/viewer/examples/{name}.json"), status=200)
        with open(os.path.join(source, "examples", f"{name}.json")) as f:
            check(body == json.load(f), f"/viewer/examples/{name}.json is examples/{name}.json")
    conforms(doc, "GET /viewer/nothing.js", "/viewer/nothing.js", "GET", request(server.port, "GET", "/viewer/nothing.js"),
             status=404, code="not_found")
    conforms(doc, "GET /viewer/examples/nothing.json", "/viewer/examples/nothing.json", "GET",
             request(server.port, "GET", "/viewer/examples/nothing.json"), status=404, code="not_found")
    conforms(doc, "POST /", "/", "POST", request(server.port, "POST", "/", b"{}"), status=405, code="method_not_allowed")


def check_static(doc, source, server):
    r = request(server.port, "GET", "/openapi.yaml")
    conforms(doc, "GET /openapi.yaml", "/openapi.yaml", "GET", r, status=200)
    with open(os.path.join(source, "openapi.yaml"), "rb") as f:
        check(r.body == f.read(), "GET /openapi.yaml is byte for byte openapi.yaml (rebuild after editing it)")
    body = conforms(doc, "GET /healthz", "/healthz", "GET", request(server.port, "GET", "/healthz"), status=200)
    check(body == {"status": "ok"}, f"healthz body {body}")
    body = conforms(doc, "GET /readyz", "/readyz", "GET", request(server.port, "GET", "/readyz"), status=200)
    check(body == {"status": "ready", "workers_alive": 1, "workers": 1, "draining": False}, f"readyz body {body}")
    presets = conforms(doc, "GET /v1/presets", "/v1/presets", "GET", request(server.port, "GET", "/v1/presets"), status=200)
    names = [p["name"] for p in (presets or {}).get("presets", [])]
    enum = doc["components"]["schemas"]["Arm"]["properties"]["preset"]["enum"]
    check(names and names == [n for n in enum if n not in ("custom", "urdf")], f"presets {names} are Arm.preset's enum but custom and urdf")
    # A GET with a body over the limit is refused before routing: the operations' `default`.
    r = request(server.port, "GET", "/v1/presets", b" " * (MAX_BODY + 1))
    conforms(doc, "GET /v1/presets with a large body", "/v1/presets", "GET", r, status=413, code="body_too_large")
    return presets


def check_refusals(doc, source, server):
    """Everything refused before a worker is involved."""
    n = 0
    for case, text, _ in corpus_bodies(source):
        status = 400 if case["code"] in ("invalid_json", "invalid_request") else 422
        r = post_plan(server, text, timeout_s=30)
        conforms(doc, f"corpus '{case['name']}'", "/v1/plan", "POST", r, status=status, code=case["code"],
                 field=case["field"])
        n += 1
    note(f"  {n} bad requests of the corpus refused as documented")

    seed = example(source, "seed-direct.json")
    body = conforms(doc, "invalid_json", "/v1/plan", "POST", post_plan(server, '{"method": "direct",'), status=400,
                    code="invalid_json")
    check(body and isinstance(body["error"]["details"].get("byte"), int), "invalid_json: details.byte")
    bad = copy.deepcopy(seed)
    bad["obstacles"][1]["radius"] = -1
    body = conforms(doc, "invalid_request", "/v1/plan", "POST", post_plan(server, bad), status=400,
                    code="invalid_request", field="/obstacles/1/radius")
    check(body and body["error"]["details"].get("rule") == "exclusiveMinimum", "invalid_request: details.rule")
    # The server's own, smaller time limit.
    bad = copy.deepcopy(seed)
    bad.setdefault("solver", {})["time_limit_ms"] = MAX_TIME_LIMIT_MS + 1
    body = conforms(doc, "time limit above --max-time-limit-ms", "/v1/plan", "POST", post_plan(server, bad), status=400,
                    code="invalid_request", field="/solver/time_limit_ms")
    if body:
        d = body["error"]["details"]
        check(d.get("rule") == "maximum" and d.get("limit") == MAX_TIME_LIMIT_MS and d.get("value") == MAX_TIME_LIMIT_MS + 1,
              f"time limit refusal: details rule maximum, limit, value: {d}")
    # 413: by Content-Length before the body is read, and a chunked body while it is read.
    big = json.dumps(seed) + " " * MAX_BODY
    body = conforms(doc, "413 by Content-Length", "/v1/plan", "POST", post_plan(server, big), status=413,
                    code="body_too_large")
    if body:
        d = body["error"]["details"]
        check(d.get("limit_bytes") == MAX_BODY and d.get("actual_bytes") == len(big), f"413 details {d}")
    chunks = [big[i:i + 1000].encode() for i in range(0, len(big), 1000)]
    r = request(server.port, "POST", "/v1/plan", iter(chunks), JSON)
    conforms(doc, "413 of a chunked body", "/v1/plan", "POST", r, status=413, code="body_too_large")
    # 415.
    for ct in ("text/plain", None, "application/jsonx"):
        h = {"Content-Type": ct} if ct else {}
        r = request(server.port, "POST", "/v1/plan", json.dumps(seed), h)
        conforms(doc, f"415 with Content-Type {ct}", "/v1/plan", "POST", r, status=415, code="unsupported_media_type")
    r = request(server.port, "POST", "/v1/plan", '{"wobble": 1}', {"Content-Type": "Application/JSON; charset=utf-8"})
    conforms(doc, "application/json with a charset parameter", "/v1/plan", "POST", r, status=400,
             code="invalid_request")
    # 404 and 405 (no request id).
    for method, path in [("GET", "/v2/plan"), ("POST", "/nope"), ("GET", "/index.html"), ("DELETE", "/v1/plans")]:
        r = request(server.port, method, path)
        body = conforms(doc, f"404 {method} {path}", path, method, r, status=404, code="not_found")
        check(body is not None and "request_id" not in body and r.header("X-Request-Id") is None,
              f"404 {method} {path}: no request id")
    for method, path, allow in [("GET", "/v1/plan", "POST"), ("PUT", "/v1/plan", "POST"), ("DELETE", "/healthz", "GET"),
                                ("POST", "/metrics", "GET"), ("PATCH", "/readyz", "GET"), ("POST", "/v1/presets", "GET"),
                                ("POST", "/openapi.yaml", "GET")]:
        r = request(server.port, method, path, b"{}" if method != "GET" else None, JSON)
        body = conforms(doc, f"405 {method} {path}", path, method, r, status=405, code="method_not_allowed")
        check(r.header("Allow") == allow, f"405 {method} {path}: Allow {r.header('Allow')!r}, want {allow}")
        check(body is not None and "request_id" not in body, f"405 {method} {path}: no request id")
    # X-Request-Id: echoed when usable, else made up.
    bad = copy.deepcopy(seed)
    bad["wobble"] = 1
    r = post_plan(server, bad, {"X-Request-Id": "contract-test.1"})
    body = conforms(doc, "X-Request-Id echo", "/v1/plan", "POST", r, status=400, code="invalid_request", field="/wobble")
    check(r.header("X-Request-Id") == "contract-test.1" and body and body.get("request_id") == "contract-test.1",
          f"X-Request-Id echoed: {r.header('X-Request-Id')!r}")
    seen = set()
    for given in [None, "has space", "x" * 129, 'quote"d']:
        r = post_plan(server, bad, {"X-Request-Id": given} if given else {})
        conforms(doc, f"X-Request-Id {given!r}", "/v1/plan", "POST", r, status=400, code="invalid_request")
        rid = r.header("X-Request-Id") or ""
        check(re.fullmatch(r"[0-9a-f]{16}", rid), f"X-Request-Id {given!r}: made up as 16 hex digits, got {rid!r}")
        seen.add(rid)
    check(len(seen) == 4, f"made-up request ids differ: {seen}")


class RawResponse(object):
    def __init__(self, status, headers, body):
        self.status, self._headers, self.body = status, headers, body

    def header(self, name):
        return self._headers.get(name.lower())

    def json(self):
        return json.loads(self.body)


def raw_exchange(port, data, responses=1, timeout_s=10.0, pause_s=None):
    """Writes `data` (bytes, or a list of pieces sent `pause_s` apart) on one connection and reads up to
    `responses` answers; returns (answers, closed): closed when the server closed the connection."""
    import socket
    sock = socket.create_connection(("127.0.0.1", port), timeout=timeout_s)
    try:
        for i, piece in enumerate(data if isinstance(data, list) else [data]):
            if i and pause_s:
                time.sleep(pause_s)
            try:
                sock.sendall(piece)
            except OSError:
                break
        buf, answers, closed = b"", [], False
        deadline = time.monotonic() + timeout_s
        while len(answers) < responses and time.monotonic() < deadline:
            while b"\r\n\r\n" not in buf:
                try:
                    chunk = sock.recv(65536)
                except (socket.timeout, ConnectionResetError):
                    chunk = b""
                if not chunk:
                    return answers, True
                buf += chunk
            head, buf = buf.split(b"\r\n\r\n", 1)
            lines = head.decode("latin-1").split("\r\n")
            headers = {k.strip().lower(): v.strip() for k, v in (l.split(":", 1) for l in lines[1:])}
            n = int(headers.get("content-length", "0"))
            while len(buf) < n:
                chunk = sock.recv(65536)
                if not chunk:
                    break
                buf += chunk
            answers.append(RawResponse(int(lines[0].split()[1]), headers, buf[:n]))
            buf = buf[n:]
        sock.settimeout(1.0)
        try:
            closed = sock.recv(1) == b""
        except socket.timeout:
            closed = False
        except ConnectionResetError:
            closed = True
        return answers, closed
    finally:
        sock.close()


def check_http_layer(doc, source, server):
    """The connection layer's refusals and framing (openapi.yaml's top): each once, on raw sockets."""
    seed = json.dumps(example(source, "seed-direct.json")).encode()
    post = lambda body, extra=b"": (b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n" + extra
                                    + b"Content-Length: " + str(len(body)).encode() + b"\r\n\r\n" + body)
    # Pipelining: three requests in one write, answered in order on the same connection.
    three = b"GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n" + post(b'{"method": 1}') + b"GET /readyz HTTP/1.1\r\nHost: t\r\n\r\n"
    answers, _ = raw_exchange(server.port, three, responses=3)
    check([a.status for a in answers] == [200, 400, 200], f"pipelined: 200, 400, 200 in order: {[a.status for a in answers]}")
    # 505 for an HTTP version it does not speak.
    answers, closed = raw_exchange(server.port, b"POST /v1/plan HTTP/9.9\r\nHost: t\r\nContent-Length: 0\r\n\r\n")
    if check(answers, "HTTP/9.9 is answered"):
        conforms(doc, "HTTP/9.9", "/v1/plan", "POST", answers[0], status=505, code="http_version_not_supported")
    # 501 for a transfer coding other than chunked; "Chunked" in any case is chunked.
    body = b"5\r\nhello\r\n0\r\n\r\n"
    answers, closed = raw_exchange(server.port, b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
                                   b"Transfer-Encoding: gzip, chunked\r\n\r\n" + body)
    if check(answers and closed, "gzip, chunked: answered, then closed"):
        conforms(doc, "Transfer-Encoding: gzip, chunked", "/v1/plan", "POST", answers[0], status=501, code="not_implemented")
    chunked = b"".join(b"%x\r\n%s\r\n" % (len(seed[i:i + 500]), seed[i:i + 500]) for i in range(0, len(seed), 500)) + b"0\r\n\r\n"
    answers, _ = raw_exchange(server.port, b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
                              b"Transfer-Encoding: Chunked\r\n\r\n" + chunked, timeout_s=60 * SLOWDOWN)
    if check(answers, "Transfer-Encoding: Chunked is answered"):
        conforms(doc, "Transfer-Encoding: Chunked (a plan)", "/v1/plan", "POST", answers[0], status=200)
    # Bad chunk framing is a framing error, not invalid_json.
    answers, closed = raw_exchange(server.port, b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
                                   b"Transfer-Encoding: chunked\r\n\r\nzz\r\n{}\r\n0\r\n\r\n")
    if check(answers and closed, "bad chunk framing: answered, then closed"):
        body = conforms(doc, "bad chunk framing", "/v1/plan", "POST", answers[0], status=400, code="invalid_request")
        check(body and body["error"]["details"].get("rule") == "http_framing", f"bad framing: rule http_framing {body}")
    # 431: too many header fields; the connection closes.
    many = b"".join(b"X-H%d: v\r\n" % i for i in range(200))
    answers, closed = raw_exchange(server.port, b"POST /v1/plan HTTP/1.1\r\nHost: t\r\n" + many + b"Content-Length: 0\r\n\r\n")
    if check(answers and closed, "200 header fields: answered, then closed"):
        conforms(doc, "200 header fields", "/v1/plan", "POST", answers[0], status=431, code="headers_too_large")
    # 408: a body that stops short is never planned (Content-Length 5000, 118 bytes, then silence).
    t0 = time.monotonic()
    answers, closed = raw_exchange(server.port, b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
                                   b"Content-Length: 5000\r\n\r\n" + seed[:118], timeout_s=BODY_TIMEOUT_MS / 1000 + 10)
    if check(answers and closed, "a truncated body: answered, then closed"):
        conforms(doc, "a truncated body", "/v1/plan", "POST", answers[0], status=408, code="request_timeout")
        waited = time.monotonic() - t0
        check(BODY_TIMEOUT_MS / 1000 - 0.2 <= waited <= BODY_TIMEOUT_MS / 1000 + 2 * SLOWDOWN,
              f"408 after the body timeout ({BODY_TIMEOUT_MS} ms): {waited:.2f} s")
    # A slow head (one byte at a time) is cut off at the head timeout, with 408.
    t0 = time.monotonic()
    head = b"GET /healthz HTTP/1.1\r\nHost: t\r\n"
    answers, closed = raw_exchange(server.port, [head[i:i + 1] for i in range(len(head))], pause_s=0.2,
                                   timeout_s=HEAD_TIMEOUT_MS / 1000 + 10)
    check(answers and answers[0].status == 408 and closed, f"a slow head: 408, then closed: {answers}")
    # A refused chunked body is not read on as requests (a GET hidden in it is never answered).
    hidden = b"GET /v1/presets HTTP/1.1\r\nHost: t\r\n\r\n"
    big = b"%x\r\n%s\r\n" % (MAX_BODY + 10, b"x" * (MAX_BODY + 10))
    answers, closed = raw_exchange(server.port, [b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
                                                 b"Transfer-Encoding: chunked\r\n\r\n", big[:100], hidden * 50], responses=2)
    check([a.status for a in answers] == [413] and closed, f"a refused chunked body: one 413, closed: {[a.status for a in answers]}")
    # A body on a route that takes none is not read: the answer comes at once, then the connection closes.
    answers, closed = raw_exchange(server.port, b"POST /healthz HTTP/1.1\r\nHost: t\r\nTransfer-Encoding: chunked\r\n\r\n"
                                   + b"%x\r\n" % (200 << 20))
    check(answers and answers[0].status == 405 and closed, f"200 MB chunked to POST /healthz: 405 at once, closed: {answers}")
    # A bodyless POST is answered at once (the body is empty), not after a read timeout.
    t0 = time.monotonic()
    answers, _ = raw_exchange(server.port, b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n\r\n")
    check(answers and answers[0].status == 400 and time.monotonic() - t0 < 2 * SLOWDOWN,
          f"a bodyless POST: 400 at once ({time.monotonic() - t0:.2f} s)")


def check_plans(doc, source, server, presets):
    direct = None
    for name in ["seed-direct.json", "seed-mpc.json", "full-request.json"]:
        req = example(source, name)
        r = post_plan(server, req, {"X-Request-Id": f"plan-{name}"})
        body = conforms(doc, f"plan {name}", "/v1/plan", "POST", r, status=200)
        if body:
            check(body["request_id"] == f"plan-{name}", f"plan {name}: request_id echoed")
            check(body["method"] == req["method"] and body["timing"]["queue_ms"] >= 0, f"plan {name}: method, queue_ms")
        if name == "seed-direct.json":
            direct = body
    # A preset's chain and limits, sent back as a custom arm, plan the same as the preset.
    p = presets["presets"][0] if presets and presets.get("presets") else None
    if p and direct:
        req = example(source, "seed-direct.json")
        req["arm"] = {k: p[k] for k in ("chain", "joint_min", "joint_max", "velocity_min", "velocity_max",
                                        "collision_spheres")}
        req["arm"]["preset"] = "custom"
        body = conforms(doc, f"plan with preset {p['name']}'s chain as a custom arm", "/v1/plan", "POST",
                        post_plan(server, req), status=200)
        if body:
            check(abs(body["final_distance"] - direct["final_distance"]) < 1e-6 and body["steps"] == direct["steps"],
                  f"custom arm from /v1/presets plans like the preset: {body['final_distance']} vs {direct['final_distance']}")
            check(body["arm"]["chain"] == direct["arm"]["chain"] and
                  body["arm"]["collision_spheres"] == direct["arm"]["collision_spheres"] == p["collision_spheres"],
                  "the plans echo the preset's chain and collision spheres, as /v1/presets lists them")
    # What issue 12 added: obstacle kinds, the seed's formulation, a chain with its own spheres.
    for name, req in collision_scenarios(source):
        if SANITIZED:
            req.setdefault("solver", {})["time_limit_ms"] = 60000
        body = conforms(doc, f"plan with {name}", "/v1/plan", "POST", post_plan(server, req), status=200)
        if body:
            setting = req.get("collision", {})
            check(body["collision"]["model"] == setting.get("model", "arm") and body["min_clearance_at"] is not None,
                  f"plan with {name}: the collision setting and min_clearance_at: {body['collision']}")

    req = example(source, "seed-direct.json")
    req.setdefault("solver", {})["max_iterations"] = 1
    body = conforms(doc, "not_converged", "/v1/plan", "POST", post_plan(server, req), status=422, code="not_converged")
    check(body and body["error"]["details"].get("max_iterations") == 1, "not_converged: details.max_iterations")

    body = conforms(doc, "time_limit_exceeded in a direct solve", "/v1/plan", "POST",
                    post_plan(server, long_direct(source, 50)), status=504, code="time_limit_exceeded")
    if body:
        d = body["error"]["details"]
        check("queue_ms" not in d and "ipopt_status" in d, f"504 in the solve: the planner's details {list(d)}")
    body = conforms(doc, "time_limit_exceeded in an mpc rollout", "/v1/plan", "POST",
                    post_plan(server, endless_mpc(source, 300)), status=504, code="time_limit_exceeded")
    if body:
        d = body["error"]["details"]
        check("trajectory" in d and "failed_step" in d, f"504 of mpc: details.trajectory and failed_step {list(d)}")


def check_queue_and_overload(doc, source, server):
    """Worker busy, queue full: the waiting plan times out in the queue; the rest are refused at once."""
    blocker_ms = 4000 if not SANITIZED else 8000
    with ThreadPoolExecutor(max_workers=6) as pool:
        blocker = pool.submit(post_plan, server, endless_mpc(source, blocker_ms))
        check(wait_until(lambda: gauge(server, "armplan_workers_busy") == 1, 10 * SLOWDOWN), "the blocker is running")
        waiting_req = example(source, "seed-direct.json")
        waiting_req.setdefault("solver", {})["time_limit_ms"] = 1500
        waiting = pool.submit(post_plan, server, waiting_req)
        check(wait_until(lambda: gauge(server, "armplan_queue_depth") == 1, 5 * SLOWDOWN), "a plan waits in the queue")
        light = example(source, "seed-direct.json")
        light.setdefault("solver", {})["time_limit_ms"] = 1000
        refused = [pool.submit(post_plan, server, light) for _ in range(3)]
        for i, f in enumerate(refused):
            r = f.result(timeout=60 * SLOWDOWN)
            body = conforms(doc, f"overloaded #{i}", "/v1/plan", "POST", r, status=429, code="overloaded")
            check(r.header("Retry-After") == "1", f"overloaded #{i}: Retry-After 1, got {r.header('Retry-After')!r}")
            if body:
                check(body["error"]["details"] == {"queue": 1, "workers": 1, "lane": "light"},
                      f"429 details {body['error']['details']}")
        # Heavy plans have their own lane: one may wait (and times out there), the next is refused.
        heavy_waiting = pool.submit(post_plan, server, endless_mpc(source, 1000))
        check(wait_until(lambda: gauge(server, "armplan_queue_depth") == 2, 5 * SLOWDOWN), "a heavy plan waits too")
        r = post_plan(server, endless_mpc(source, 1000))
        body = conforms(doc, "overloaded, heavy", "/v1/plan", "POST", r, status=429, code="overloaded")
        if body:
            d = body["error"]["details"]
            check(d.get("lane") == "heavy" and d.get("queue") == 1 and d.get("work", 0) > d.get("heavy_work", 1e300),
                  f"429 details of a heavy plan {d}")
        conforms(doc, "time_limit_exceeded in the heavy lane", "/v1/plan", "POST",
                 heavy_waiting.result(timeout=60 * SLOWDOWN), status=504, code="time_limit_exceeded")
        r = waiting.result(timeout=60 * SLOWDOWN)
        body = conforms(doc, "time_limit_exceeded in the queue", "/v1/plan", "POST", r, status=504,
                        code="time_limit_exceeded")
        if body:
            d = body["error"]["details"]
            check(list(d) == ["queue_ms"] and d["queue_ms"] >= 1400, f"504 in the queue: details.queue_ms only, >= 1400: {d}")
        body = conforms(doc, "the blocker", "/v1/plan", "POST", blocker.result(timeout=60 * SLOWDOWN), status=504,
                        code="time_limit_exceeded")
        check(body and "trajectory" in body["error"]["details"], "the blocker ends at its time limit, with its trajectory")


def check_killed_worker(doc, source, server):
    before = server.worker_pids()
    check(len(before) == 1, f"one worker process, a child of the server: {before}")
    with ThreadPoolExecutor(max_workers=1) as pool:
        victim = pool.submit(post_plan, server, endless_mpc(source, min(60000, 20000 * SLOWDOWN)))
        check(wait_until(lambda: gauge(server, "armplan_workers_busy") == 1, 10 * SLOWDOWN), "the victim is running")
        time.sleep(0.2)
        for pid in before:
            os.kill(pid, signal.SIGKILL)
        r = victim.result(timeout=60 * SLOWDOWN)
    body = conforms(doc, "internal_error (worker killed)", "/v1/plan", "POST", r, status=500, code="internal_error")
    if body:
        check("signal 9" in body["error"]["details"].get("worker_exit", ""), f"details.worker_exit: {body['error']['details']}")
    after = wait_until(lambda: [p for p in server.worker_pids() if p not in before], 10 * SLOWDOWN)
    check(after and len(server.worker_pids()) == 1, f"the worker was replaced: {before} -> {server.worker_pids()}")
    # The replacement counts once it has said it is ready (its planner built), a moment after it starts.
    wait_until(lambda: request(server.port, "GET", "/readyz").status == 200, 10 * SLOWDOWN)
    body = conforms(doc, "readyz after the replacement", "/readyz", "GET", request(server.port, "GET", "/readyz"), status=200)
    check(body and body["workers_alive"] == 1, f"readyz: {body}")
    conforms(doc, "a plan on the replacement worker", "/v1/plan", "POST",
             post_plan(server, example(source, "seed-direct.json")), status=200)


def check_final_metrics(doc, server):
    families = get_metrics(doc, server, "GET /metrics")
    listed = set(re.findall(r"armplan_\w+?(?=[{ ,(]|$)", doc["paths"]["/metrics"]["get"]["description"], re.M))
    check(set(families) == listed, f"metric families served {sorted(families)} are those openapi.yaml lists {sorted(listed)}")
    expect = {
        ("armplan_overloaded_total", ()): 4,
        ("armplan_queue_timeouts_total", ()): 2,
        ("armplan_worker_restarts_total", (("reason", "crashed"),)): 1,
        ("armplan_worker_restarts_total", (("reason", "hung"),)): 0,
        ("armplan_http_requests_total", (("route", "/v1/plan"), ("status", "429"))): 4,
        ("armplan_http_requests_total", (("route", "/v1/plan"), ("status", "500"))): 1,
        ("armplan_plans_total", (("method", "direct"), ("outcome", "not_converged"))): 1,
        ("armplan_workers", ()): 1,
        ("armplan_workers_alive", ()): 1,
        ("armplan_workers_busy", ()): 0,
        ("armplan_queue_depth", ()): 0,
        ("armplan_draining", ()): 0,
        ("armplan_plans_by_linear_solver_total", (("linear_solver", "mumps"),)): 0,
        ("armplan_linear_solver_fallbacks_total", ()): 0,
    }
    for (name, labels), want in expect.items():
        got = metric(families, name, **dict(labels))
        check(got == want, f"metrics: {name}{dict(labels)} = {got}, want {want}")
    ldl = metric(families, "armplan_plans_by_linear_solver_total", linear_solver="armplan_ldl")
    check(ldl is not None and ldl >= 1, f"metrics: plans factorised with armplan_ldl ({ldl})")
    for name in ("armplan_plan_queue_seconds", "armplan_plan_solve_seconds", "armplan_ipopt_iterations"):
        for method in ("direct", "mpc"):
            c = metric(families, name + "_count", family=name, method=method)
            check(c is not None and c >= 1, f"metrics: {name}{{method={method}}} observed plans ({c})")
    codes_404 = metric(families, "armplan_http_requests_total", route="other", status="404")
    check(codes_404 is not None and codes_404 >= 4, f"metrics: 404s counted under route other ({codes_404})")


def check_drain(doc, source, server):
    with ThreadPoolExecutor(max_workers=1) as pool:
        inflight = pool.submit(post_plan, server, endless_mpc(source, 2500 if not SANITIZED else 5000))
        check(wait_until(lambda: gauge(server, "armplan_workers_busy") == 1, 10 * SLOWDOWN), "a plan is running")
        server.proc.send_signal(signal.SIGTERM)
        r = wait_until(lambda: (lambda r: r if r.status == 503 else None)(request(server.port, "GET", "/readyz")), 5 * SLOWDOWN)
        if check(r is not None, "readyz answers 503 while draining"):
            body = conforms(doc, "readyz while draining", "/readyz", "GET", r, status=503)
            check(body and body["status"] == "not_ready" and body["draining"] is True, f"readyz while draining: {body}")
        r = post_plan(server, example(source, "seed-direct.json"), {"X-Request-Id": "late"}, timeout_s=10)
        body = conforms(doc, "shutting_down", "/v1/plan", "POST", r, status=503, code="shutting_down")
        check(r.header("Retry-After") == "1" and body and body.get("request_id") == "late",
              f"shutting_down: Retry-After 1 and the request id: {r.header('Retry-After')!r}")
        check(gauge(server, "armplan_draining") == 1, "metrics: armplan_draining 1 while draining")
        r = inflight.result(timeout=60 * SLOWDOWN)
        body = conforms(doc, "the plan in flight during the drain", "/v1/plan", "POST", r, status=504,
                        code="time_limit_exceeded")
    rc = server.wait(30 * SLOWDOWN)
    check(rc == 0, f"the server exits 0 after draining (exit {rc})")
    server._reader.join(timeout=5)
    objs, bad = server.log_objects()
    check(not bad, f"every log line is a JSON object: {bad[:3]}")
    events = [o.get("event") for o in objs]
    check(events[:1] == ["listening"] and "draining" in events and events[-1:] == ["stopped"],
          f"log events start listening, end draining .. stopped: {events[:2]} .. {events[-2:]}")
    stopped = [o for o in objs if o.get("event") == "stopped"]
    check(stopped and stopped[-1].get("drained") is True, f"the drain finished what was in flight: {stopped}")
    plans = [o for o in objs if o.get("event") == "plan"]
    check(any(o.get("request_id") == "late" and o.get("http_status") == 503 for o in plans),
          "the log has a line for the refused late request")


def main():
    a = test_arguments()
    source = a.source_dir
    t0 = time.monotonic()
    doc = load_openapi(os.path.join(source, "openapi.yaml"))
    for problem in structure_problems(doc):
        check(False, f"openapi.yaml: {problem}")
    note(f"openapi.yaml is an OpenAPI {doc.get('openapi')} document")

    args = ["--workers", "1", "--queue", "1", "--max-body-bytes", str(MAX_BODY),
            "--max-time-limit-ms", str(MAX_TIME_LIMIT_MS), "--default-time-limit-ms", str(MAX_TIME_LIMIT_MS // 3),
            "--drain-timeout-ms", str(int(30000 * SLOWDOWN)), "--log-level", "info",
            "--head-timeout-ms", str(HEAD_TIMEOUT_MS), "--body-timeout-ms", str(BODY_TIMEOUT_MS)]
    server = ServerProcess(a.server, args)
    try:
        note(f"armplan-server pid {server.pid} on port {server.port}")
        presets = check_static(doc, source, server)
        get_metrics(doc, server, "GET /metrics (fresh)")
        note(f"- static endpoints ({time.monotonic() - t0:.1f} s)")
        for name, fn in [("viewer", lambda: check_viewer(doc, source, server)),
                         ("refusals", lambda: check_refusals(doc, source, server)),
                         ("HTTP layer", lambda: check_http_layer(doc, source, server)),
                         ("plans and solver errors", lambda: check_plans(doc, source, server, presets)),
                         ("queue timeout and overload", lambda: check_queue_and_overload(doc, source, server)),
                         ("killed worker", lambda: check_killed_worker(doc, source, server)),
                         ("metrics", lambda: check_final_metrics(doc, server)),
                         ("drain", lambda: check_drain(doc, source, server))]:
            if not server.running():
                check(False, f"the server is running before '{name}' (exit {server.proc.returncode}): "
                      + "".join(server.lines[-10:]))
                break
            try:
                fn()
            except Exception as e:  # a step that cannot go on fails, the others still run
                check(False, f"{name}: {type(e).__name__}: {e}")
            note(f"- {name} ({time.monotonic() - t0:.1f} s)")
    finally:
        server.stop()

    # Every response the document lists was provoked, and every error code but two.
    for path, item in doc["paths"].items():
        for method, op in item.items():
            for key in op["responses"]:
                if key != "default":
                    check((path, method, key) in COVERED, f"documented response {method.upper()} {path} {key} was provoked")
    for key in ("NotFound", "MethodNotAllowed"):
        check(any(k == key for _, _, k in COVERED), f"components.responses.{key} was provoked")
    unprovoked = set(doc["components"]["schemas"]["ErrorCode"]["enum"]) - CODES
    check(unprovoked == {"infeasible", "solver_failed"}, f"every error code seen but infeasible and solver_failed: {unprovoked}")

    note(f"{len(COVERED)} documented responses provoked, {len(CODES)} error codes, {time.monotonic() - t0:.1f} s")
    print(f"{len(FAILURES)} failure(s)" if FAILURES else "HTTP contract holds")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
