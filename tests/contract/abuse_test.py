#!/usr/bin/env python3
"""Load and abuse (issue #13): a real armplan-server on loopback, for a bounded time, under valid plans
of both methods, every bad input of the corpus, slow, pipelined and truncating clients, oversized heads
and bodies, and worker kills, all at once. Checks that nothing is lost (every request gets an answer),
no 5xx comes but the 500s of plans whose worker was killed, every answer is the one the contract gives
(status and error code; a 200 is a plan whose dynamics hold), every kind of client was answered and
every corpus case sent, and /metrics counts exactly what the clients saw, route by route, both ways
(no series moved that the clients did not see). A client whose request raised (a reset, a timeout)
counts as a lost answer.

  abuse_test.py --source-dir . --server build/release/server/armplan-server [--seconds 20]
"""
import collections, json, os, random, signal, sys, threading, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "api"))
from harness import ServerProcess, request, test_arguments, wait_until, SANITIZED, SLOWDOWN  # noqa: E402
from contract_test import corpus_bodies  # noqa: E402
from http_contract_test import raw_exchange, parse_metrics, metric  # noqa: E402

MAX_BODY = 16384
TIMEOUT_MS = 800  # the server's head and body timeouts here

lock = threading.Lock()
seen = collections.Counter()      # (route label as the server counts it, status) -> answers
problems = []                     # what broke the contract
outcomes = collections.Counter()  # client kind -> answers
MISBEHAVING = ["slow head", "truncated body", "pipelined", "pipelined plans", "oversized head", "oversized body",
               "oversized chunked", "unknown path"]


def record(kind, route, status, ok, what):
    with lock:
        seen[(route, str(status))] += 1
        outcomes[kind] += 1
        if not ok:
            problems.append(f"{kind}: {what}")


def lost(kind, error):
    with lock:
        problems.append(f"{kind}: lost: {type(error).__name__}: {error}")


def client(kind_of, body):
    """Runs body() until it returns False; an exception is a lost answer, and the client goes on."""
    def run():
        while True:
            try:
                if body() is False:
                    return
            except Exception as error:  # noqa: BLE001 -- any failure to get an answer is a loss
                lost(kind_of(), error)
                time.sleep(0.05)  # a server that has gone must not be spun against
    return run


def plan_holds(text):
    """Why a 200's body is not a plan whose dynamics hold (X_{k+1} = X_k + dt a_k), or None."""
    try:
        p = json.loads(text)
        joints, controls, dt = p["joints"], p["controls"], p["dt"]
    except (ValueError, KeyError, TypeError) as error:
        return f"not a plan: {error}"
    if len(joints) != len(controls) + 1:
        return f"{len(joints)} states for {len(controls)} controls"
    for k, a in enumerate(controls):
        for j, v in enumerate(a):
            if abs(joints[k + 1][j] - joints[k][j] - dt * v) > 1e-6:
                return f"the dynamics break at step {k}, joint {j}"
    return None


def example(source, name, **solver):
    r = json.load(open(os.path.join(source, "examples", name)))
    r.setdefault("solver", {}).update(solver)
    return r


def main():
    a = test_arguments(("--seconds", dict(type=float, default=20.0)))
    source = a.source_dir
    seconds = a.seconds if not SANITIZED else min(a.seconds, 10.0)
    rng = random.Random(13)
    bad = [(case, body) for case, body, _ in corpus_bodies(source) if len(body.encode("utf-8", "surrogateescape")) <= MAX_BODY]
    plans = [json.dumps(example(source, n, time_limit_ms=60000 if SANITIZED else 20000)).encode()
             for n in ("seed-formulation-direct.json", "seed-formulation-mpc.json")]
    args = ["--workers", "2", "--queue", "16", "--max-body-bytes", str(MAX_BODY), "--head-timeout-ms", str(TIMEOUT_MS),
            "--body-timeout-ms", str(TIMEOUT_MS), "--log-level", "warn"]
    server = ServerProcess(a.server, args)
    # /metrics is compared by difference from here (the server counts a request once it is answered,
    # so this one shows in the last scrape, not in this one).
    before = parse_metrics(request(server.port, "GET", "/metrics").body.decode())
    stop = time.monotonic() + seconds
    kills = [0]
    # Every case of the corpus is sent at least once (in a shuffled order, then again), however
    # short the run: the bad-input clients go on past `stop` until the first round is done.
    order = list(range(len(bad)))
    rng.shuffle(order)
    next_bad, sent_cases = [0], set()
    next_kind = [0]

    def plan_answer_ok(status, body):
        """A plan, a full queue (429), or a 500 when its worker was the one killed; why not, or None."""
        code = None
        try:
            code = json.loads(body).get("error", {}).get("code")
        except (ValueError, AttributeError):
            pass
        if status == 200:
            return plan_holds(body)
        if (status == 429 and code == "overloaded") or (status == 500 and code == "internal_error" and kills[0] > 0):
            return None
        return f"HTTP {status} {body[:200]!r}"

    def valid_plan():
        if time.monotonic() >= stop:
            return False
        body = rng.choice(plans)
        r = request(server.port, "POST", "/v1/plan", body, {"Content-Type": "application/json"}, timeout_s=120 * SLOWDOWN)
        why = plan_answer_ok(r.status, r.body)
        record("plan", "/v1/plan", r.status, why is None, why)

    def bad_input():
        with lock:
            i = next_bad[0]
            next_bad[0] += 1
        if time.monotonic() >= stop and i >= len(order):
            return False
        case, body = bad[order[i % len(order)]]
        r = request(server.port, "POST", "/v1/plan", body.encode("utf-8", "surrogateescape"),
                    {"Content-Type": "application/json"}, timeout_s=60 * SLOWDOWN)
        want = 400 if case["code"] in ("invalid_json", "invalid_request") else 422
        try:
            got = r.json()["error"]["code"]
        except (ValueError, KeyError, TypeError):
            got = None
        with lock:
            sent_cases.add(order[i % len(order)])
        record("bad input", "/v1/plan", r.status, r.status == want and got == case["code"],
               f"{case['name']}: HTTP {r.status} {got}, want {want} {case['code']}")

    head = b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
    current = threading.local()

    def misbehave():
        if time.monotonic() >= stop:
            return False
        with lock:  # every kind in turn: each is tried however short the run
            kind = MISBEHAVING[next_kind[0] % len(MISBEHAVING)]
            next_kind[0] += 1
        current.kind = kind
        check = None  # for plans: a predicate per answer instead of an exact status
        if kind == "slow head":
            pieces = [b"GET /healthz HTTP/1.1\r\n"[i:i + 1] for i in range(23)]
            answers, closed = raw_exchange(server.port, pieces, pause_s=TIMEOUT_MS / 1000 / 10, timeout_s=10)
            want = [(408, "other")]
        elif kind == "truncated body":
            answers, closed = raw_exchange(server.port, head + b"Content-Length: 900\r\n\r\n" + plans[0][:100], timeout_s=10)
            want = [(408, "/v1/plan")]
        elif kind == "pipelined":
            answers, closed = raw_exchange(server.port, b"GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n" * 2
                                           + b"GET /v1/presets HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n",
                                           responses=3, timeout_s=10)
            want = [(200, "/healthz"), (200, "/healthz"), (200, "/v1/presets")]
        elif kind == "pipelined plans":
            # Two plans in one write: each answered, in order (a plan, or 429/500 as above).
            one = plans[0]
            answers, closed = raw_exchange(server.port, head + b"Content-Length: %d\r\n\r\n" % len(one) + one
                                           + head + b"Content-Length: %d\r\nConnection: close\r\n\r\n" % len(one) + one,
                                           responses=2, timeout_s=120 * SLOWDOWN)
            want = [(None, "/v1/plan"), (None, "/v1/plan")]
            check = plan_answer_ok
        elif kind == "oversized head":
            answers, closed = raw_exchange(server.port, b"GET /healthz HTTP/1.1\r\n" + b"X-Pad: " + b"p" * 64 + b"\r\n" * 1
                                           + b"".join(b"X-%d: v\r\n" % i for i in range(300)) + b"\r\n", timeout_s=10)
            want = [(431, "other")]
        elif kind == "oversized body":
            answers, closed = raw_exchange(server.port, head + b"Content-Length: %d\r\n\r\n" % (MAX_BODY + 1) + b"{", timeout_s=10)
            want = [(413, "/v1/plan")]
        elif kind == "oversized chunked":
            answers, closed = raw_exchange(server.port, head + b"Transfer-Encoding: chunked\r\n\r\n"
                                           + b"%x\r\n" % (MAX_BODY * 4) + b"x" * 1000, timeout_s=10)
            want = [(413, "/v1/plan")]
        else:
            answers, closed = raw_exchange(server.port, b"GET /nope HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n", timeout_s=10)
            want = [(404, "other")]
        got = [a.status for a in answers]
        if check:
            whys = [check(ans.status, ans.body) for ans in answers]
            ok = all(w is None for w in whys)
            detail = f"{whys}"
        else:
            ok = got == [s for s, _ in want]
            detail = f"HTTP {got}, want {[s for s, _ in want]}"
        for (status, route), ans in zip(want, answers):
            record(kind, route, ans.status, ok, detail)
        if len(answers) < len(want):
            with lock:
                problems.append(f"{kind}: lost: {len(answers)} of {len(want)} answers")

    def killer():
        while time.monotonic() < stop - 2:
            time.sleep(3.0)
            pids = server.worker_pids()
            if pids:
                kills[0] += 1
                os.kill(rng.choice(pids), signal.SIGKILL)

    clients = [client(lambda: "plan", valid_plan)] * 3 + [client(lambda: "bad input", bad_input)] * 2 + \
        [client(lambda: getattr(current, "kind", "misbehaving"), misbehave)] * 3
    threads = [threading.Thread(target=f) for f in clients + [killer]]
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        # Every worker is back (the two and the reserved one's spare), and /metrics counts exactly
        # what the clients saw.
        wait_until(lambda: len(server.worker_pids()) == 3, 10 * SLOWDOWN)
        families = parse_metrics(request(server.port, "GET", "/metrics").body.decode())
        seen[("/metrics", "200")] += 1  # the request that took `before`
        series = set(seen) | {(labels.get("route"), labels.get("status"))
                              for name, labels, _ in families.get("armplan_http_requests_total", {}).get("samples", [])
                              if name == "armplan_http_requests_total"}
        for route, status in sorted(series, key=str):
            got = (metric(families, "armplan_http_requests_total", route=route, status=status) or 0) - \
                (metric(before, "armplan_http_requests_total", route=route, status=status) or 0)
            if got != seen.get((route, status), 0):
                problems.append(f"metrics: armplan_http_requests_total{{route={route}, status={status}}} grew by {got}, "
                                f"the clients saw {seen.get((route, status), 0)}")
        for kind in ["plan", "bad input"] + MISBEHAVING:
            if outcomes[kind] == 0:
                problems.append(f"{kind}: no answer at all")
        if len(sent_cases) != len(bad):
            problems.append(f"bad input: {len(bad) - len(sent_cases)} of the corpus's {len(bad)} cases were never sent")
        restarts = metric(families, "armplan_worker_restarts_total", reason="crashed") or 0
        if restarts < kills[0]:
            problems.append(f"metrics: {restarts} worker restarts for {kills[0]} kills")
        fives = sum(n for (route, status), n in seen.items() if status.startswith("5"))
        if fives > kills[0]:
            problems.append(f"{fives} 5xx answers for {kills[0]} worker kills")
    finally:
        server.stop()
    print(f"{sum(outcomes.values())} answers in {seconds:.0f} s: {dict(outcomes)}; statuses "
          f"{dict(collections.Counter(s for (_, s), n in seen.items() for _ in range(n)))}; {kills[0]} worker kills")
    for p in problems[:30]:
        print("FAIL:", p)
    print(f"{len(problems)} problem(s)" if problems else "abuse test holds")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
