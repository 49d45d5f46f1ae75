#!/usr/bin/env python3
"""Sequential latency of armplan routes over one keep-alive connection (stdlib only).

Prepares the paper scene (api/examples/paper-scene.json) on a running server, then sends
N sequential requests to each measured route and prints percentiles of the client-side
round trip and, for /v1/plan, of the server's own `timing_us.total`.

    python3 scripts/plan_latency.py --url http://127.0.0.1:8080 --requests 1000
"""

import argparse
import http.client
import json
import statistics
import time
import urllib.parse
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def pct(values, p):
    values = sorted(values)
    return values[min(len(values) - 1, int(round(p / 100 * (len(values) - 1))))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    ap.add_argument("--requests", type=int, default=1000)
    args = ap.parse_args()
    u = urllib.parse.urlparse(args.url)
    conn = http.client.HTTPConnection(u.hostname, u.port or 80)

    def call(method, path, body=None):
        headers = {"Content-Type": "application/json"} if body is not None else {}
        t = time.perf_counter()
        conn.request(method, path, body=body, headers=headers)
        r = conn.getresponse()
        data = r.read()
        return r.status, data, (time.perf_counter() - t) * 1e6

    scene = (ROOT / "api/examples/paper-scene.json").read_text()
    status, data, _ = call("POST", "/v1/scenes", scene)
    scene_id = json.loads(data)["scene_id"]
    while json.loads(call("GET", f"/v1/scenes/{scene_id}")[1])["status"] != "ready":
        time.sleep(0.1)
    start = [1.11, 1.23, -0.13, -4.07, 0.0]
    goal = [1.57, 1.02, -1.82, -1.82, 0.0]
    cases = {
        "GET /healthz": ("GET", "/healthz", None),
        "POST /v1/plan optimize=false": ("POST", "/v1/plan", json.dumps(
            {"scene_id": scene_id, "start": {"joints": start}, "goal": {"joints": goal},
             "options": {"optimize": False}})),
        "POST /v1/plan (default, optimised)": ("POST", "/v1/plan", json.dumps(
            {"scene_id": scene_id, "start": {"joints": start}, "goal": {"joints": goal}})),
    }
    print(f"scene {scene_id}; {args.requests} sequential requests per route, one connection")
    print(f"{'route':40} {'p50 us':>8} {'p90 us':>8} {'p99 us':>8} {'mean us':>8} {'server p50':>10}")
    for name, (method, path, body) in cases.items():
        for _ in range(50):  # warm-up
            call(method, path, body)
        rtt, server = [], []
        for _ in range(args.requests):
            status, data, us = call(method, path, body)
            assert status == 200, (status, data[:200])
            rtt.append(us)
            if path == "/v1/plan":
                server.append(json.loads(data)["timing_us"]["total"])
        srv = f"{statistics.median(server):.0f}" if server else "-"
        print(f"{name:40} {pct(rtt, 50):8.0f} {pct(rtt, 90):8.0f} {pct(rtt, 99):8.0f} "
              f"{statistics.mean(rtt):8.0f} {srv:>10}")


if __name__ == "__main__":
    main()
