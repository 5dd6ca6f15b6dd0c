#!/usr/bin/env python3
"""Writes the fuzz seeds (tests/fuzz/seeds/): every example request and every body of the
bad-request corpus for plan_request; for http_request, raw requests framed every way the
connection layer reads (Content-Length, chunked, pipelined, and some of the refusals).

  make_seeds.py            rewrites tests/fuzz/seeds/ (commit what changes)
  make_seeds.py --check    writes them elsewhere and fails if tests/fuzz/seeds/ differs (ctest
                           fuzz_seeds_current: a corpus case or example added without new seeds)
"""
import filecmp, glob, json, os, re, shutil, sys, tempfile

sys.dont_write_bytecode = True  # --check leaves nothing in the source tree
here = os.path.dirname(os.path.abspath(__file__))
source = os.path.dirname(os.path.dirname(here))
sys.path.insert(0, os.path.join(source, "tests", "api"))
from contract_test import corpus_bodies  # noqa: E402

if sys.argv[1:] not in ([], ["--check"]):
    sys.exit("usage: make_seeds.py [--check]")
committed = os.path.join(here, "seeds")
checking = sys.argv[1:] == ["--check"]
out = tempfile.mkdtemp(prefix="armplan-seeds-") if checking else committed
plan = os.path.join(out, "plan_request")
http = os.path.join(out, "http_request")
# What this script writes is NNN.json / NNN.http; other files in seeds/ are written by hand and kept.
WRITTEN = re.compile(r"[0-9]{3}\.(json|http)$")
for d in (plan, http):
    os.makedirs(d, exist_ok=True)
    for name in os.listdir(d):
        if WRITTEN.match(name):
            os.remove(os.path.join(d, name))  # no seed of an earlier numbering stays behind
bodies = [open(p, "rb").read() for p in sorted(glob.glob(os.path.join(source, "examples", "*.json")))]
bodies += [b.encode("utf-8", "surrogateescape") for _, b, _ in corpus_bodies(source)]
for i, b in enumerate(bodies):
    open(os.path.join(plan, "%03d.json" % i), "wb").write(b)


def chunked(body, size):
    out = b"".join(b"%x\r\n%s\r\n" % (len(body[i:i + size]), body[i:i + size]) for i in range(0, len(body), size))
    return out + b"0\r\n\r\n"


seed = bodies[0][:600]
head = b"POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
raw = [
    head + b"Content-Length: %d\r\n\r\n" % len(seed) + seed,
    head + b"Transfer-Encoding: chunked\r\n\r\n" + chunked(seed, 100),
    head + b"Transfer-Encoding: Chunked\r\n\r\n5;x=y\r\nhello\r\n0\r\nT: v\r\n\r\n",
    b"GET /healthz HTTP/1.1\r\nHost: t\r\n\r\nGET /readyz HTTP/1.1\r\nHost: t\r\n\r\n",
    b"GET /healthz HTTP/1.0\r\nConnection: keep-alive\r\n\r\n",
    b"GET / HTTP/9.9\r\n\r\n",
    head + b"Transfer-Encoding: gzip, chunked\r\n\r\n",
    head + b"Content-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n",
    head + b"Expect: 100-continue\r\nContent-Length: 2\r\n\r\n{}",
]
for i, r in enumerate(raw):
    open(os.path.join(http, "%03d.http" % i), "wb").write(r)
print(f"{len(bodies)} plan_request seeds, {len(raw)} http_request seeds")
if checking:
    stale = []
    for target in ("plan_request", "http_request"):
        c = filecmp.dircmp(os.path.join(out, target), os.path.join(committed, target))
        extra = [n for n in c.right_only if WRITTEN.match(n)]  # hand-written seeds are not this script's
        stale += [f"{target}/{n}: {why}" for names, why in ((c.left_only, "missing"), (extra, "not written any more"),
                                                             (c.diff_files, "differs")) for n in names]
        _, mismatch, errors = filecmp.cmpfiles(os.path.join(out, target), os.path.join(committed, target),
                                               c.common_files, shallow=False)
        stale += [f"{target}/{n}: differs" for n in mismatch + errors if f"{target}/{n}: differs" not in stale]
    shutil.rmtree(out)
    for line in stale[:20]:
        print("stale seed:", line)
    if stale:
        print(f"{len(stale)} seed file(s) out of date: run tests/fuzz/make_seeds.py and commit tests/fuzz/seeds/")
        sys.exit(1)
    print("the seeds are current")
