#!/usr/bin/env python3
"""Compares two armplan servers' answers to the same bodies (a behaviour-neutral change
must leave them identical): prepares the paper scene on each, posts every body of the
given JSONL files (the load test's, from bench-tools' loadtest_pairs) with each server's
own scene id, and compares the answers with the fields that legitimately differ removed
(timings, request ids, the scene id, the cache outcome). Exits 1 on any difference.

    scripts/compare-answers.py --a URL_A --b URL_B --scene api/examples/paper-scene.json \
        BODIES.jsonl [BODIES.jsonl ...] [--limit N]
"""

import argparse
import json
import sys
import time
import urllib.error
import urllib.request

VOLATILE = {"timing_us", "scene_id", "cache", "request_id"}


def post(url, body):
    req = urllib.request.Request(
        url, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def get(url):
    try:
        with urllib.request.urlopen(url, timeout=120) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def prepare(base, scene):
    status, body = post(base + "/v1/scenes", scene)
    if status not in (200, 202):
        sys.exit(f"{base}: POST /v1/scenes answered {status}: {body}")
    sid = body["scene_id"]
    deadline = time.time() + 300
    while time.time() < deadline:
        status, body = get(f"{base}/v1/scenes/{sid}")
        if body.get("status") == "ready":
            return sid
        if body.get("status") == "failed":
            sys.exit(f"{base}: the scene failed: {body}")
        time.sleep(0.2)
    sys.exit(f"{base}: the scene was not ready in 300 s")


def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in VOLATILE}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--a", required=True)
    ap.add_argument("--b", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--limit", type=int, default=0, help="bodies per file (0: all)")
    ap.add_argument("bodies", nargs="+")
    o = ap.parse_args()
    scene = json.load(open(o.scene))
    ids = {o.a: prepare(o.a, scene), o.b: prepare(o.b, scene)}
    total = differ = 0
    for path in o.bodies:
        route = "/v1/plan/batch" if "batch" in path else "/v1/plan"
        n = same = 0
        for line in open(path):
            if o.limit and n >= o.limit:
                break
            body = json.loads(line)
            answers = []
            for base in (o.a, o.b):
                body["scene_id"] = ids[base]
                answers.append(post(base + route, body))
            n += 1
            (sa, ba), (sb, bb) = answers
            if sa == sb and strip(ba) == strip(bb):
                same += 1
            else:
                differ += 1
                if differ <= 5:
                    print(f"{path} body {n}: {sa} vs {sb}", file=sys.stderr)
                    print(f"  a: {json.dumps(strip(ba))[:600]}", file=sys.stderr)
                    print(f"  b: {json.dumps(strip(bb))[:600]}", file=sys.stderr)
        total += n
        print(f"{path}: {same} of {n} answers identical (timings, ids and cache aside)")
    print(f"all: {total - differ} of {total} identical")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
