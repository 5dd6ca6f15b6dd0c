#!/usr/bin/env python3
"""openapi.yaml as Postman-family tools read it: Portman + Newman against a real armplan-server.

Portman (npm @apideck/portman, pinned in tests/contract/portman/package-lock.json) turns openapi.yaml
into a Postman collection with contract tests -- status, Content-Type, JSON body, the response's schema,
the documented headers -- and Newman runs it. On top of Portman's one request per operation, the
configuration written here adds a variation of POST /v1/plan for every example openapi.yaml inlines
(each must be planned: a 200 whose status is a plan's) and refusals that must be 400s naming their field.

Checks, from Newman's JSON report: no failed assertion, every operation of openapi.yaml requested, every
example and refusal sent. Exits 77 (skipped) when the npm packages are not installed (scripts/setup
installs them), except under CI=true, where that is a failure.
"""
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import ServerProcess, test_arguments, SLOWDOWN  # noqa: E402

try:
    import yaml  # noqa: E402
except ImportError:  # Debian's python3-yaml (scripts/setup installs it)
    yaml = None

FAILURES = []


def check(ok, what):
    if not ok:
        FAILURES.append(what)
        print(f"FAIL: {what}", file=sys.stderr)
    return ok


# Bodies the service must refuse, each with the member its 400 names. Applied to the first example.
REFUSALS = [
    ("dt not positive", [{"key": "dt", "value": -1}], "/dt"),
    ("unknown member", [{"key": "colour", "value": "red"}], "/colour"),
    ("start of the wrong length", [{"key": "start", "value": [0.0, 0.0]}], "/start"),
]
PLAN_STATUSES = ["optimal", "acceptable", "reached", "step_limit"]


def portman_config(doc):
    examples = doc["paths"]["/v1/plan"]["post"]["requestBody"]["content"]["application/json"]["examples"]
    variations = []
    for name, example in examples.items():
        variations.append({
            "name": f"example {name}",
            "openApiResponse": "200",
            "overwrites": [{"overwriteRequestBody": [{"key": ".", "value": example["value"], "overwrite": True}]}],
            "tests": {
                "contractTests": [{"statusCode": {"enabled": True, "code": 200}},
                                  {"contentType": {"enabled": True}},
                                  {"schemaValidation": {"enabled": True}}],
                "contentTests": [{"responseBodyTests": [{"key": "status", "oneOf": PLAN_STATUSES},
                                                        {"key": "method", "value": example["value"]["method"]}]}],
            },
        })
    for name, overwrites, field in REFUSALS:
        variations.append({
            "name": f"refused: {name}",
            "openApiResponse": "400",
            "overwrites": [{"overwriteRequestBody": [dict(o, overwrite=True) for o in overwrites]}],
            "tests": {
                "contractTests": [{"statusCode": {"enabled": True, "code": 400}},
                                  {"contentType": {"enabled": True}},
                                  {"schemaValidation": {"enabled": True}}],
                "contentTests": [{"responseBodyTests": [{"key": "error.code", "value": "invalid_request"},
                                                        {"key": "error.field", "value": field}]}],
            },
        })
    on_every_operation = {"openApiOperation": "*::/*"}
    return {
        "version": 1.0,
        "tests": {
            "contractTests": [dict(on_every_operation, **{k: {"enabled": True}})
                              for k in ["statusSuccess", "contentType", "jsonBody", "schemaValidation",
                                        "headersPresent"]],
            "variationTests": [{"openApiOperation": "POST::/v1/plan", "variations": variations}],
        },
    }, list(examples)


def main():
    a = test_arguments()
    source = a.source_dir
    portman_dir = os.path.join(source, "tests", "contract", "portman")
    portman = os.path.join(portman_dir, "node_modules", ".bin", "portman")
    if yaml is None:
        print("python3-yaml is not installed (scripts/setup installs it)", file=sys.stderr)
        return 1 if os.environ.get("CI") == "true" else 77
    if not os.path.exists(portman):
        print(f"{portman} is not installed (scripts/setup runs npm ci there)", file=sys.stderr)
        return 1 if os.environ.get("CI") == "true" else 77
    spec = os.path.join(source, "openapi.yaml")
    with open(spec) as f:
        doc = yaml.safe_load(f)
    config, example_names = portman_config(doc)
    operations = sorted(f"{m.upper()} {p}" for p, item in doc["paths"].items() for m in item
                        if m in ("get", "post", "put", "patch", "delete", "head"))

    with tempfile.TemporaryDirectory() as tmp, ServerProcess(a.server, ["--workers", "2"]) as server:
        config_path = os.path.join(tmp, "portman-config.json")
        with open(config_path, "w") as f:
            json.dump(config, f, indent=2)
        report_path = os.path.join(tmp, "newman.json")
        # abortOnFailure false: Portman's default stops at the first failed assertion, before Newman
        # writes its report; every request is to run and every failure to be listed.
        newman_options = {"reporters": ["cli", "json"], "reporter": {"json": {"export": report_path}},
                          "abortOnFailure": False, "timeoutRequest": int(min(60000 * SLOWDOWN, 300000))}
        cmd = [portman, "--local", spec, "--baseUrl", f"http://127.0.0.1:{server.port}",
               "--portmanConfigFile", config_path, "--output", os.path.join(tmp, "collection.json"),
               "--runNewman", "--newmanRunOptions", json.dumps(newman_options)]
        # Portman writes its cache and .env lookups to the working directory: the temporary one.
        # Below ctest's 600 s, so that what ran is printed when it hangs.
        try:
            run = subprocess.run(cmd, cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                 timeout=540)
        except subprocess.TimeoutExpired as e:
            out = e.stdout.decode("utf-8", "replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
            print(out[-20000:])
            check(False, "portman + newman did not finish within 540 s")
            return 1
        print(run.stdout[-20000:])
        if not check(os.path.exists(report_path), f"Newman's report: none, portman exited {run.returncode} "
                     "(see its output above)"):
            return 1
        with open(report_path) as f:
            report = json.load(f)["run"]

    stats = report["stats"]
    check(stats["assertions"]["failed"] == 0, f"{stats['assertions']['failed']} of {stats['assertions']['total']} "
          "assertions failed")
    check(stats["requests"]["failed"] == 0, f"{stats['requests']['failed']} requests failed")
    check(not report["failures"], f"Newman's failures: {[x['error']['message'] for x in report['failures']][:5]}")
    check(run.returncode == 0, f"portman exited {run.returncode}")
    sent = [(e["request"]["method"], "/" + "/".join(e["request"]["url"].get("path") or [""]), e["item"]["name"])
            for e in report["executions"]]
    # Every operation of the document was requested (path parameters filled in by Portman).
    requested = set()
    for method, path, _ in sent:
        for op in operations:
            op_method, template = op.split(" ", 1)
            parts = template.strip("/").split("/") if template != "/" else [""]
            got = path.strip("/").split("/") if path != "/" else [""]
            if op_method == method and len(parts) == len(got) and all(
                    p == g or ("{" in p and g.startswith(p.split("{")[0]) and g.endswith(p.split("}")[-1]))
                    for p, g in zip(parts, got)):
                requested.add(op)
    check(sorted(requested) == operations, f"every operation requested: missing {sorted(set(operations) - requested)}")
    # Portman names a variation's request "<operation summary>[<variation name>]".
    variations = [n[n.index("[") + 1:-1] for _, _, n in sent if n.endswith("]") and "[" in n]
    for name in example_names:
        check(f"example {name}" in variations, f"the example {name} was sent")
    for name, _, _ in REFUSALS:
        check(f"refused: {name}" in variations, f"the refusal '{name}' was sent")
    print(f"portman+newman: {stats['requests']['total']} requests, {stats['assertions']['total']} assertions, "
          f"{stats['assertions']['failed']} failed; {len(requested)} of {len(operations)} operations")
    if FAILURES:
        print(f"{len(FAILURES)} failures", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
