#!/usr/bin/python3
"""README.md's curl examples, run against a real armplan-server.

  readme_curl_test.py --source-dir DIR --server PATH/armplan-server

README.md's "Serving over HTTP" has ```sh blocks between `<!-- curl-examples -->` and
`<!-- /curl-examples -->`; in them every example is a `# expect <status> [<error code>][: comment]` line
followed by one curl command (backslash continuations allowed) that prints the body and nothing else
(no -i, -o, -w) and addresses "$ARMPLAN_URL". This test:

- starts armplan-server on an ephemeral port and runs each command with bash from the repository's
  root, ARMPLAN_URL set, with -w appended to learn the HTTP status and Content-Type;
- checks the status, that the examples cover every operation of openapi.yaml, and that each body is
  what openapi.yaml documents for that answer (JSON validated against the schema; the error code);
- checks the ```json block after `<!-- curl-output -->` equals the refused example's body;
- checks the README's flag table names every flag of `armplan-server --help` with its variable.

Exit 0 when all holds, 1 otherwise, 77 (skipped) without curl, python3-yaml or python3-jsonschema.
"""
import json, os, re, shutil, subprocess, sys


sys.dont_write_bytecode = True  # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
try:
    from openapi_check import load_openapi, schema_validator, errors
except ImportError as e:  # pragma: no cover
    print(f"SKIP: {e} (apt-get install python3-yaml python3-jsonschema)")
    sys.exit(77)
from harness import ServerProcess, test_arguments, SANITIZED, SLOWDOWN
from http_contract_test import documented, media_of, path_template

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what, flush=True)
    return cond


EXPECT = re.compile(r"#\s*expect\s+(\d{3})(?:\s+([a-z_]+))?\s*(?::.*)?$")


def examples(readme):
    """[(status, code or None, command)] from the curl-examples section."""
    m = re.search(r"<!-- curl-examples -->(.*?)<!-- /curl-examples -->", readme, re.S)
    if not check(m is not None, "README.md has a <!-- curl-examples --> ... <!-- /curl-examples --> section"):
        return []
    out = []
    for block in re.findall(r"```sh\n(.*?)```", m.group(1), re.S):
        lines = block.split("\n")
        i = 0
        while i < len(lines):
            e = EXPECT.fullmatch(lines[i].strip())
            i += 1
            if not e:
                continue
            command = ""
            while i < len(lines) and lines[i].strip() and not lines[i].lstrip().startswith("#"):
                command += lines[i].rstrip()
                i += 1
                if command.endswith("\\"):
                    command = command[:-1].rstrip() + " "
                else:
                    break
            check(command.strip(), f"an example command follows '# expect {e.group(1)}'")
            out.append((int(e.group(1)), e.group(2), command.strip()))
    return out


def method_and_path(command):
    m = re.search(r'"\$ARMPLAN_URL(/[^"?]*)', command)
    path = m.group(1) if m else None
    x = re.search(r"(?:-X|--request)\s+([A-Z]+)", command)
    method = x.group(1) if x else ("POST" if re.search(r"\s(--data\S*|-d)\s", command) else "GET")
    return method, path


def same_default(readme_cell, help_default):
    if readme_cell == help_default:
        return True
    try:
        return float(readme_cell) == float(help_default)
    except ValueError:
        return False


def check_flag_table(readme, server):
    """README's table has every flag of --help (CLI11's: `--flag TYPE=DEFAULT (Env:VARIABLE)`), with
    its variable and the default --help shows (ServerConfig's), and nothing else."""
    p = subprocess.run([server, "--help"], capture_output=True, text=True, timeout=30)
    check(p.returncode == 0, f"armplan-server --help exits 0 ({p.returncode})")
    listed = re.findall(r"^\s+(--[a-z-]+) (?:.*?)(?:=([^=]*))? \(Env:(ARMPLAN_[A-Z_]+)\)$", p.stdout, re.M)
    check(len(listed) >= 10, f"--help lists the flags ({len(listed)})")
    rows = {(flag, env): default.strip() for flag, env, default in
            re.findall(r"^\|\s*`(--[a-z-]+)`\s*\|\s*`(ARMPLAN_[A-Z_]+)`\s*\|([^|]*)\|", readme, re.M)}
    for flag, default, env in listed:
        if check((flag, env) in rows, f"README's flag table has {flag} with {env}"):
            check(same_default(rows[(flag, env)], default),
                  f"README's default of {flag} is --help's: {rows[(flag, env)]!r} vs {default!r}")
    for flag, env in set(rows) - {(f, e) for f, _, e in listed}:
        check(False, f"README's flag table row {flag} / {env} is a flag of --help")


def main():
    a = test_arguments()
    source = a.source_dir
    if not shutil.which("curl"):
        print("SKIP: curl is not installed (apt-get install curl)")
        return 77
    doc = load_openapi(os.path.join(source, "openapi.yaml"))
    with open(os.path.join(source, "README.md")) as f:
        readme = f.read()
    check_flag_table(readme, a.server)
    cases = examples(readme)
    check(len(cases) >= 8, f"README has the curl examples ({len(cases)})")

    ops = {(m.upper(), p) for p, item in doc["paths"].items() for m in item}
    shown = {(m, path_template(doc, p) or p) for m, p in (method_and_path(c) for _, _, c in cases)}
    check(ops <= shown, f"the examples cover every operation of openapi.yaml; missing {sorted(ops - shown)}")

    # The README's plans set no time limit: under the sanitizers the default must allow the slow solves.
    args = ["--workers", "1", "--log-level", "info"]  # the port is in the info-level "listening" line
    if SANITIZED:
        args += ["--default-time-limit-ms", "60000"]
    refused_body = None
    with ServerProcess(a.server, args) as server:
        env = dict(os.environ, ARMPLAN_URL=f"http://127.0.0.1:{server.port}")
        for status, code, command in cases:
            what = f"README `{command[:90]}`"
            if not check(command.startswith("curl ") and "$ARMPLAN_URL" in command,
                         f"{what}: a curl command on $ARMPLAN_URL"):
                continue
            check(not re.search(r"\s(-i|--include|-o|--output|-w|--write-out|-v)\b", command),
                  f"{what}: prints only the body (no -i, -o, -w, -v)")
            full = command + f" --max-time {int(120 * SLOWDOWN)} -w '\\n%{{http_code}} %{{content_type}}'"
            p = subprocess.run(["bash", "-c", full], cwd=source, env=env, capture_output=True, timeout=150 * SLOWDOWN)
            if not check(p.returncode == 0, f"{what}: curl exits 0 ({p.returncode}: {p.stderr[-300:]!r})"):
                continue
            body, _, tail = p.stdout.rpartition(b"\n")
            got_status, _, content_type = tail.decode().partition(" ")
            check(got_status == str(status), f"{what}: HTTP {got_status}, README says {status}: {body[:200]!r}")
            method, path = method_and_path(command)
            key, resp = documented(doc, path, method, int(got_status))
            if not check(resp is not None, f"{what}: HTTP {got_status} is documented for {method} {path}"):
                continue
            media, _ = media_of(content_type)
            match = [obj for k, obj in resp.get("content", {}).items() if media_of(k)[0] == media]
            if not check(match, f"{what}: Content-Type {content_type!r} is documented"):
                continue
            if media != "application/json":
                check(len(body) > 0, f"{what}: a body")
                print(f"ok  {got_status} {method} {path} ({media})", flush=True)
                continue
            try:
                parsed = json.loads(body)
            except ValueError:
                check(False, f"{what}: the body is JSON: {body[:200]!r}")
                continue
            e = errors(schema_validator(doc, match[0]["schema"]), parsed)
            check(not e, f"{what}: the body validates against openapi.yaml: {e[:3]}")
            if code is not None:
                check(parsed.get("error", {}).get("code") == code, f"{what}: error code {parsed.get('error')}, want {code}")
                refused_body = parsed
            print(f"ok  {got_status} {method} {path}" + (f" {code}" if code else ""), flush=True)

    m = re.search(r"<!-- curl-output -->\s*```json\n(.*?)```", readme, re.S)
    if check(m is not None, "README shows the refused example's body after <!-- curl-output -->"):
        shown_body = json.loads(m.group(1))
        check(refused_body is not None and shown_body == refused_body,
              f"the body README shows is the one the server gives: {refused_body}")

    print(f"{len(FAILURES)} failure(s)" if FAILURES else f"README's {len(cases)} curl examples hold")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
