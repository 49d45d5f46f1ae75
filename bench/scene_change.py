#!/usr/bin/env python3
"""Scene changes over HTTP: the client's wall clock of the first plan on a changed scene.

Posts the paper scene once (its robot layer is built then, and its tables), then sends
`--changes` plans, each on a new inline scene: the paper's box moved by 1-5 cm (even
changes) or a second box of 3-8 cm added (odd); a change that puts an obstacle on the
start or goal (a 422) is drawn again. Each plan's client wall clock includes
everything: the scene hash, the scene layer over the cached robot layer, the graph, the
plan (searched while the tables compute in the background) and the answer. Prints one
JSON object: medians and p99 of the wall clock, how many answered `found`, how many with
`"tables": "pending"`, the wall clock until the last change's tables were ready after the
burst, and, for one more change once the cores are free, its first plan and the time from
its request until its tables were ready.

    python3 bench/scene_change.py --url http://127.0.0.1:8080 --changes 50
    python3 bench/scene_change.py --url http://127.0.0.1:8080 --changes 50 --patch

With `--patch` each change is sent as a diff instead: `PATCH /v1/scenes/{base}` (the box,
named `box`, moved by a `replace` of its centre, or a second box appended by an `add`),
then `POST /v1/plan` by the new id; the wall clock is both requests.

Run the server with `target/release/armplan serve` (defaults); `bench/scene_change.sh`
starts one and runs this.
"""

import argparse
import json
import math
import random
import time
import urllib.request

START = [1.11, 1.23, -0.13, -4.07, 0.0]
GOAL = [1.57, 1.02, -1.82, -1.82, 0.0]
BOX = {"type": "box", "center": [6.5, 15.5, 9.0], "size": [10, 13, 10]}


def send_json(method, url, body, content_type="application/json"):
    """Sends `body` as JSON: (status, parsed answer), error statuses included."""
    req = urllib.request.Request(
        url,
        data=json.dumps(body).encode(),
        headers={"Content-Type": content_type},
        method=method,
    )
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def post(url, body):
    return send_json("POST", url, body)


def patch(url, scene_id, ops):
    return send_json("PATCH", url + "/v1/scenes/" + scene_id, ops, "application/json-patch+json")


def plan_patched(url, base_id, obstacles):
    """PATCHes the base scene into `obstacles` (the box moved, or a second box added),
    then POSTs the paper query by the new id: (status, answer, client wall ms of both)."""
    if len(obstacles) == 1:
        ops = [{"op": "replace", "path": "/obstacles/box/center", "value": obstacles[0]["center"]}]
    else:
        ops = [{"op": "add", "path": "/obstacles/-", "value": obstacles[1]}]
    t = time.perf_counter()
    status, answer = patch(url, base_id, ops)
    if status not in (200, 202):
        return status, answer, 0.0
    status, answer = post(url + "/v1/plan", {"scene_id": answer["scene_id"],
                                             "start": {"joints": START},
                                             "goal": {"joints": GOAL},
                                             "options": {"wait_ms": 60000}})
    return status, answer, (time.perf_counter() - t) * 1e3


def plan(url, scene):
    """POSTs the paper query on `scene` (inline): (status, answer, client wall ms)."""
    t = time.perf_counter()
    status, answer = post(url + "/v1/plan", {"scene": scene, "start": {"joints": START},
                                             "goal": {"joints": GOAL},
                                             "options": {"wait_ms": 60000}})
    return status, answer, (time.perf_counter() - t) * 1e3


def get(url):
    with urllib.request.urlopen(url, timeout=60) as r:
        return json.loads(r.read())


def changed(rng, c, box):
    if c % 2 == 0:
        d = [rng.uniform(-1, 1) for _ in range(3)]
        n = math.sqrt(sum(v * v for v in d)) or 1.0
        step = rng.uniform(1.0, 5.0)
        return [dict(box, center=[box["center"][k] + d[k] / n * step for k in range(3)])]
    r, a, side = rng.uniform(12, 28), rng.uniform(-math.pi, math.pi), rng.uniform(3, 8)
    second = {"type": "box", "center": [r * math.cos(a), r * math.sin(a), rng.uniform(3, 25)],
              "size": [side] * 3}
    return [box, second]


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, round((len(v) - 1) * q))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True)
    ap.add_argument("--changes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--patch", action="store_true",
                    help="send each change as a PATCH of the base scene, then plan by id")
    ap.add_argument("--pause-ms", type=float, default=0.0,
                    help="wait between changes (0: the next change while tables compute)")
    o = ap.parse_args()
    rng = random.Random(o.seed)
    box = dict(BOX, name="box") if o.patch else BOX
    base = {"robot": "pi-5dof", "obstacles": [box], "roadmap": {"samples": 2000, "seed": 1}}
    status, first, first_ms = plan(o.url, base)
    base_id = first["scene_id"]

    def send(obstacles):
        if o.patch:
            return plan_patched(o.url, base_id, obstacles)
        return plan(o.url, dict(base, obstacles=obstacles))

    walls, found, pending, ids, refused = [], 0, 0, [], {}
    c = 0
    while len(walls) < o.changes:
        obstacles = changed(rng, c, box)
        c += 1
        status, answer, wall = send(obstacles)
        if status != 200:
            # The change put an obstacle on the start or the goal: drawn again.
            refused[answer.get("code")] = refused.get(answer.get("code"), 0) + 1
            continue
        walls.append(wall)
        found += answer["status"] == "found"
        pending += answer.get("tables") == "pending"
        ids.append(answer["scene_id"])
        if o.pause_ms:
            time.sleep(o.pause_ms / 1e3)
    # The last change's tables, polled.
    t = time.perf_counter()
    ready_ms = None
    for _ in range(600):
        stats = get(o.url + "/v1/scenes/" + ids[-1]).get("stats") or {}
        if stats.get("table_bytes", 0) > 0:
            ready_ms = (time.perf_counter() - t) * 1e3
            break
        time.sleep(0.01)
    # One more change with the cores free (the burst's tables done or given up): its first
    # plan, then its tables, polled.
    while any(get(o.url + "/v1/scenes/" + i).get("stats", {}).get("table_bytes", 0) == 0
              for i in ids[-1:]):
        time.sleep(0.05)
    time.sleep(2.0)
    while True:
        obstacles = changed(rng, c, box)
        c += 1
        t = time.perf_counter()
        status, answer, free_plan_ms = send(obstacles)
        if status == 200:
            break
    free_tables_ms = None
    for _ in range(2000):
        stats = get(o.url + "/v1/scenes/" + answer["scene_id"]).get("stats") or {}
        if stats.get("table_bytes", 0) > 0:
            free_tables_ms = (time.perf_counter() - t) * 1e3
            break
        time.sleep(0.005)
    print(json.dumps({
        "first_scene_ms": round(first_ms, 1),
        "first_scene_cache": first.get("cache"),
        "patch": o.patch,
        "changes": o.changes,
        "wall_ms": {"median": round(pct(walls, 0.5), 2), "p99": round(pct(walls, 0.99), 2),
                    "max": round(max(walls), 2)},
        "found": found,
        "redrawn": refused,
        "tables_pending": pending,
        "last_tables_ready_after_ms": ready_ms and round(ready_ms, 1),
        "cores_free": {"first_plan_ms": round(free_plan_ms, 1),
                       "tables_ready_ms": free_tables_ms and round(free_tables_ms, 1)},
    }))


if __name__ == "__main__":
    main()
