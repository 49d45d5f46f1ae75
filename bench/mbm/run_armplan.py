#!/usr/bin/env python3
"""armplan over HTTP on the generated problems.

    python run_armplan.py --problems DIR --out results.json [--exe target/release/armplan]
    python run_armplan.py --plumbing            # the same client on api/examples/plan-paper.json

Starts `armplan serve --listen 127.0.0.1:PORT --data-dir TMP` (a fresh store in a
temporary directory, so every scene is built), then per problem:

1. new scene: POST /v1/scenes (the problem's scene), polling GET /v1/scenes/{id} until
   `ready` (or `failed`), then POST /v1/plan by `scene_id`. Recorded: the client wall time
   until the scene is ready, the build's own `stats.timing_ms.total`, the first plan's
   wall time and `timing_us.total`; "new scene time" = ready + first plan (wall).
2. prepared scene: the same plan `--repeats` (5) more times; the medians of the server's
   `timing_us.total` and of the client wall time.
3. the first answer's path re-checked densely with robot.py (0.005 rad per joint, the
   same sphere model as OMPL's runs), its joint-space length measured.

Before any problem, a tiny scene with the problem's robot preset is posted: an answer
`422 invalid_robot` means this binary has no such preset; the run then writes
{"skipped": reason} and exits with status 3 (run.sh reports it and goes on).
"""

import argparse
import glob
import http.client
import json
import os
import platform
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
SKIPPED = 3  # exit status when the binary lacks the robot preset


def log(*args):
    print(*args, file=sys.stderr, flush=True)


class Client:
    """A keep-alive HTTP/1.1 connection to the service, JSON in and out."""

    def __init__(self, port):
        self.port = port
        self.conn = http.client.HTTPConnection("127.0.0.1", port, timeout=300)

    def request(self, method, path, body=None):
        """Returns (status, parsed JSON body, wall seconds)."""
        data = json.dumps(body).encode() if body is not None else None
        headers = {"Content-Type": "application/json"} if data is not None else {}
        for attempt in range(2):
            try:
                t = time.perf_counter()
                self.conn.request(method, path, body=data, headers=headers)
                resp = self.conn.getresponse()
                raw = resp.read()
                wall = time.perf_counter() - t
                break
            except (http.client.HTTPException, ConnectionError):
                # The service closed an idle keep-alive connection: reconnect once.
                self.conn.close()
                self.conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=300)
                if attempt:
                    raise
        try:
            parsed = json.loads(raw) if raw else None
        except ValueError:
            parsed = {"raw": raw.decode(errors="replace")}
        return resp.status, parsed, wall


class Service:
    """`armplan serve` on a free port with a temporary data directory."""

    def __init__(self, exe):
        self.data = tempfile.mkdtemp(prefix="armplan-mbm-")
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.log = open(os.path.join(self.data, "server.log"), "w")
        self.proc = subprocess.Popen(
            [exe, "serve", "--listen", f"127.0.0.1:{self.port}", "--data-dir",
             os.path.join(self.data, "store")],
            stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.time() + 30
        while True:
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=0.5):
                    break
            except OSError:
                if self.proc.poll() is not None or time.time() > deadline:
                    raise RuntimeError(f"armplan did not start; see {self.log.name}")
                time.sleep(0.05)
        self.client = Client(self.port)

    def close(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.log.close()
        shutil.rmtree(self.data, ignore_errors=True)


def prepare_scene(client, scene, poll_s=0.01, limit_s=600):
    """POST the scene and poll until it is ready; returns (scene_id, status, wall s,
    the status body)."""
    t0 = time.perf_counter()
    status, body, _ = client.request("POST", "/v1/scenes", scene)
    if status not in (200, 202):
        return None, body, time.perf_counter() - t0
    scene_id = body["scene_id"]
    while body.get("status") == "building":
        if time.perf_counter() - t0 > limit_s:
            break
        time.sleep(poll_s)
        status, body, _ = client.request("GET", f"/v1/scenes/{scene_id}")
        if status != 200:
            break
    return scene_id, body, time.perf_counter() - t0


def plan(client, scene_id, start, goal, options):
    req = {"scene_id": scene_id, "start": {"joints": list(start)},
           "goal": {"joints": list(goal)}, "options": options}
    return client.request("POST", "/v1/plan", req)


def run_problem(client, scene, start, goal, options, repeats):
    """Steps 1 and 2 of the module doc; the answer of the first plan is kept."""
    row = {}
    scene_id, sbody, ready_s = prepare_scene(client, scene)
    row["scene_ready_s"] = ready_s
    if scene_id is None or sbody.get("status") != "ready":
        row["error"] = (sbody or {}).get("code") or (sbody or {}).get("error", {}).get("code") \
            or f"scene {sbody.get('status') if sbody else 'failed'}"
        row["detail"] = (sbody or {}).get("detail") or (sbody or {}).get("error", {}).get("detail")
        return row, None
    stats = sbody.get("stats", {})
    row["build_ms"] = stats.get("timing_ms", {}).get("total")
    row["roadmap_nodes"] = stats.get("nodes")
    status, answer, wall = plan(client, scene_id, start, goal, options)
    if status != 200:
        row["error"] = (answer or {}).get("code", f"http {status}")
        row["detail"] = (answer or {}).get("detail")
        return row, None
    row["first_plan_wall_s"] = wall
    row["first_plan_total_us"] = answer["timing_us"]["total"]
    row["new_scene_s"] = ready_s + wall
    row["status"] = answer["status"]
    row["method"] = answer["method"]
    totals, walls = [], []
    for _ in range(repeats):
        status, again, wall = plan(client, scene_id, start, goal, options)
        if status == 200:
            totals.append(again["timing_us"]["total"])
            walls.append(wall)
    if totals:
        row["prepared_total_us"] = statistics.median(totals)
        row["prepared_wall_s"] = statistics.median(walls)
    # Forget the scene, so memory stays flat over a long run.
    client.request("DELETE", f"/v1/scenes/{scene_id}")
    return row, answer


def probe_robot(client, robot):
    """None if the service accepts the robot preset, else the reason it does not."""
    status, body, _ = client.request("POST", "/v1/scenes", {
        "robot": robot, "obstacles": [], "roadmap": {"samples": 4}})
    if status in (200, 202):
        client.request("DELETE", f"/v1/scenes/{body['scene_id']}")
        return None
    code = (body or {}).get("code")
    return f"POST /v1/scenes with robot {robot!r}: {status} {code}: {(body or {}).get('detail')}"


def plumbing(args):
    """The client's code path on the paper's example (pi-5dof, no robot.py re-check)."""
    ex = json.load(open(os.path.join(ROOT, "api", "examples", "plan-paper.json")))
    svc = Service(args.exe)
    try:
        reason = probe_robot(svc.client, "panda")
        log("panda preset:", "accepted" if reason is None else reason)
        row, answer = run_problem(svc.client, ex["scene"], ex["start"]["joints"],
                                  ex["goal"]["joints"], {"timeout_ms": 1000}, args.repeats)
        log(json.dumps(row, indent=1))
        ok = answer is not None and answer["status"] == "found" and "prepared_total_us" in row
        log("plumbing:", "ok" if ok else "FAILED")
        return 0 if ok else 1
    finally:
        svc.close()


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--problems", help="directory of generate.py's JSON files")
    p.add_argument("--out", help="results JSON to write")
    p.add_argument("--exe", default=os.environ.get("ARMPLAN_BIN",
                                                    os.path.join(ROOT, "target", "release", "armplan")))
    p.add_argument("--repeats", type=int, default=5, help="plans on the prepared scene")
    p.add_argument("--timeout-ms", type=int, default=1000, help="options.timeout_ms of each plan")
    p.add_argument("--samples", type=int, help="roadmap.samples for every scene (default: the service's)")
    p.add_argument("--plumbing", action="store_true", help="check the client on the paper example")
    args = p.parse_args()
    if not os.access(args.exe, os.X_OK):
        log(f"no armplan binary at {args.exe} (build it: cargo build --release --bin armplan)")
        return 2
    if args.plumbing:
        return plumbing(args)
    if not args.problems or not args.out:
        p.error("--problems and --out are required")
    from robot import Robot  # numpy only needed here

    files = sorted(glob.glob(os.path.join(args.problems, "*.json")))
    problems = [(os.path.basename(f), json.load(open(f))) for f in files]
    svc = Service(args.exe)
    rows = []
    try:
        for robot in sorted({prob["robot"] for _, prob in problems}):
            reason = probe_robot(svc.client, robot)
            if reason is not None:
                log(f"armplan run skipped: {reason}")
                with open(args.out, "w") as f:
                    json.dump({"skipped": reason}, f, indent=1)
                return SKIPPED
        robots = {}
        options = {"timeout_ms": args.timeout_ms}
        for name, prob in problems:
            robot = robots.setdefault(prob["robot"], Robot(prob["robot"]))
            robot.set_obstacles(prob["scene"]["obstacles"],
                                prob["scene"].get("roadmap", {}).get("margin", 0.0))
            scene = json.loads(json.dumps(prob["scene"]))
            if args.samples:
                scene.setdefault("roadmap", {})["samples"] = args.samples
            row, answer = run_problem(svc.client, scene, prob["start"], prob["goal"],
                                      options, args.repeats)
            row.update({"problem": name, "robot": prob["robot"], "family": prob["family"]})
            row["found"] = bool(answer and answer["status"] == "found")
            if row["found"]:
                w = [wp["joints"] for wp in answer["path"]["waypoints"]]
                ends_ok = (max(abs(a - b) for a, b in zip(w[0], prob["start"])) < 1e-6
                           and max(abs(a - b) for a, b in zip(w[-1], prob["goal"])) < 1e-6)
                row["verified"] = bool(ends_ok and robot.path_valid(w))
                row["joint_length"] = Robot.joint_length(w)
                row["service_joint_length"] = answer["path"]["joint_length"]
                row["waypoints"] = len(w)
            rows.append(row)
            log(f"{name}: found={row['found']} verified={row.get('verified')} "
                f"new={row.get('new_scene_s', float('nan')):.3f} s "
                f"prepared={row.get('prepared_total_us', float('nan'))} us "
                f"{row.get('error', '')}")
    finally:
        svc.close()
    meta = {"exe": args.exe, "repeats": args.repeats, "timeout_ms": args.timeout_ms,
            "samples": args.samples, "python": platform.python_version(), "cpus": os.cpu_count()}
    with open(args.out, "w") as f:
        json.dump({"meta": meta, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
