#!/usr/bin/env python3
"""Load-test driver (run by bench/loadtest.sh, which builds, installs the tools and starts
the server; see that file for the one command).

With a server on --url: prepares the paper scene (and, in the full run, two more seeds for
build-time medians), writes the request bodies with bench-tools/src/bin/loadtest_pairs.rs
(seeded, >= 1,000 distinct pairs, half hard), then runs the phases, round after round so
every ratio comes from interleaved measurements:

- saturation (wrk, closed loop, --connections, --duration): GET /healthz, POST /v1/plan
  with optimize false (table path), POST /v1/plan optimised, POST /v1/plan/batch;
- fixed rate (oha -q with --latency-correction, full run only): /healthz and the table
  path at 2,000 req/s, optimised plans at 1,000 req/s.

Per phase it keeps the client's throughput and latency percentiles, the status counts,
the server-side time of every answer (timing_us.total, from the wrk script) and the
/metrics histograms' change over the phase (HTTP time per route, core compute per query).
Writes results.json and results.md to --out; with --publish also docs/performance.md's
tables (between its markers) and docs/performance.png. Standard library only, except the
plot (matplotlib, from the venv bench/loadtest.sh makes).
"""

import argparse
import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
LUA = os.path.join(ROOT, "scripts", "wrk-plan.lua")
# Floors of every phase: at least this many 2xx answers, and this share of all answers
# (the documented 503s of an overloaded server included in the rest).
MIN_OK = 100
MIN_OK_SHARE = 0.9


def http(url, body=None, timeout=30):
    data = body.encode() if isinstance(body, str) else body
    req = urllib.request.Request(url, data=data, method="POST" if data else "GET")
    if data:
        req.add_header("Content-Type", "application/json")
    with urllib.request.urlopen(req, timeout=timeout) as r:
        return r.status, r.read().decode()


def proc_cpu_s(pid):
    """User + system CPU seconds of process `pid` (all its threads)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def children_cpu_s():
    t = os.times()
    return t.children_user + t.children_system


def loadavg():
    with open("/proc/loadavg") as f:
        return [float(x) for x in f.read().split()[:3]]


# ---------------------------------------------------------------------------------------
# /metrics


def scrape(url):
    """{(name, frozenset(labels)): value} of the text exposition."""
    _, text = http(url + "/metrics")
    out = {}
    for line in text.splitlines():
        if not line or line.startswith("#"):
            continue
        m = re.match(r"^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{(.*)\})? (\S+)$", line)
        if not m:
            continue
        labels = frozenset(re.findall(r'(\w+)="([^"]*)"', m.group(3) or ""))
        out[(m.group(1), labels)] = float(m.group(4))
    return out


def hist_delta(before, after, name, match):
    """Bucket bounds and counts (not cumulative) of histogram `name` over the samples whose
    labels include `match`, after - before."""
    cum = {}
    for (n, labels), v in after.items():
        if n != name + "_bucket" or not set(match.items()) <= set(labels):
            continue
        le = dict(labels)["le"]
        b = float("inf") if le == "+Inf" else float(le)
        cum[b] = cum.get(b, 0.0) + v - before.get((n, labels), 0.0)
    bounds = sorted(cum)
    return bounds, [cum[b] for b in bounds]


def hist_quantile(bounds, cum, q):
    """Prometheus-style histogram_quantile (linear within the bucket), seconds."""
    if not bounds or cum[-1] <= 0:
        return None
    rank = q * cum[-1]
    prev_b, prev_c = 0.0, 0.0
    for b, c in zip(bounds, cum):
        if c >= rank:
            if b == float("inf"):
                return prev_b
            if c == prev_c:
                return b
            return prev_b + (b - prev_b) * (rank - prev_c) / (c - prev_c)
        prev_b, prev_c = b, c
    return prev_b


def hist_mean(before, after, name, match):
    """Mean (us) of histogram `name` over the samples whose labels include `match`."""
    tot = {"_sum": 0.0, "_count": 0.0}
    for (n, labels), v in after.items():
        for suffix in tot:
            if n == name + suffix and set(match.items()) <= set(labels):
                tot[suffix] += v - before.get((n, labels), 0.0)
    return round(1e6 * tot["_sum"] / tot["_count"], 1) if tot["_count"] > 0 else None


def server_hists(before, after, route):
    http_b, http_c = hist_delta(
        before, after, "armplan_http_request_duration_seconds", {"route": route})
    out = {"http_n": int(http_c[-1]) if http_c else 0}
    out["http_mean_us"] = hist_mean(before, after, "armplan_http_request_duration_seconds",
                                    {"route": route})
    for q, k in ((0.5, "http_p50_us"), (0.99, "http_p99_us")):
        v = hist_quantile(http_b, http_c, q)
        out[k] = None if v is None else round(v * 1e6, 1)
    if route.startswith("/v1/plan"):
        pb, pc = hist_delta(before, after, "armplan_plan_duration_seconds", {})
        out["compute_n"] = int(pc[-1]) if pc else 0
        out["compute_mean_us"] = hist_mean(before, after, "armplan_plan_duration_seconds", {})
        for q, k in ((0.5, "compute_p50_us"), (0.99, "compute_p99_us")):
            v = hist_quantile(pb, pc, q)
            out[k] = None if v is None else round(v * 1e6, 1)
    return out


# ---------------------------------------------------------------------------------------
# Load generators


def run_wrk(url, path, bodies, duration, connections, max_requests):
    env = dict(os.environ, WRK_THREADS="2", MAX_REQUESTS=str(max_requests))
    if bodies:
        env["BODIES"] = bodies
    else:
        env["GET"] = "1"
    cmd = ["wrk", "-t2", f"-c{connections}", f"-d{duration}s", "--timeout", "10s",
           "-s", LUA, url + path]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True,
                       timeout=duration + 60)
    line = next((x for x in p.stdout.splitlines() if x.startswith("WRK_JSON ")), None)
    if p.returncode != 0 or line is None:
        raise RuntimeError(f"wrk failed ({p.returncode}): {p.stdout[-2000:]} {p.stderr[-2000:]}")
    d = json.loads(line[len("WRK_JSON "):])
    d["command"] = " ".join(
        ([f"BODIES={os.path.relpath(bodies, ROOT)}"] if bodies else ["GET=1"])
        + [f"MAX_REQUESTS={max_requests}"] + cmd[:-3]
        + ["-s", "scripts/wrk-plan.lua", "URL" + path])
    return d


def run_oha(oha, url, path, bodies, duration, rate, connections):
    cmd = [oha, "-z", f"{duration}s", "-q", str(rate), "--latency-correction",
           "-c", str(connections), "--no-tui", "--output-format", "json", "-t", "10s"]
    if bodies:
        cmd += ["-m", "POST", "-T", "application/json", "-Z", bodies]
    cmd.append(url + path)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=duration + 60)
    if p.returncode != 0:
        raise RuntimeError(f"oha failed ({p.returncode}): {p.stderr[-2000:]}")
    d = json.loads(p.stdout)
    s, pct = d["summary"], d["latencyPercentiles"]
    codes = {int(k): v for k, v in d.get("statusCodeDistribution", {}).items()}
    # oha's error kinds by message: the requests it aborts in flight at the deadline are
    # expected ("aborted due to deadline"); timeouts (its -t) and every other error
    # (connection refused or reset, ...) count.
    dist = d.get("errorDistribution", {})
    timeouts = sum(v for k, v in dist.items() if "timeout" in k.lower() or "timed out" in k.lower())
    errors = sum(v for k, v in dist.items()
                 if "deadline" not in k.lower() and "timeout" not in k.lower()
                 and "timed out" not in k.lower())
    us = lambda k: None if pct.get(k) is None else round(pct[k] * 1e6)
    shown = [os.path.basename(oha)] + [
        os.path.relpath(x, ROOT) if x == bodies else x for x in cmd[1:-1]] + ["URL" + path]
    return {
        "requests": sum(codes.values()), "duration_s": s["total"],
        "rps": s["requestsPerSec"], "p50_us": us("p50"), "p90_us": us("p90"),
        "p99_us": us("p99"), "p999_us": us("p99.9"),
        "max_us": round(s["slowest"] * 1e6) if s.get("slowest") else None,
        "ok": sum(v for k, v in codes.items() if 200 <= k < 300),
        # oha reports no headers, so no 503 of an oha phase can be checked for its
        # Retry-After: all of them count as bare.
        "s503": 0, "s503_bare": codes.get(503, 0),
        "other": sum(v for k, v in codes.items() if not (200 <= k < 300 or k == 503)),
        "socket_errors": errors, "timeouts": timeouts, "command": " ".join(shown),
    }


# ---------------------------------------------------------------------------------------
# Scene and bodies


def prepare_scene(url, body, wait_s=180):
    _, text = http(url + "/v1/scenes", body)
    sid = json.loads(text)["scene_id"]
    deadline = time.time() + wait_s
    while time.time() < deadline:
        _, text = http(f"{url}/v1/scenes/{sid}")
        s = json.loads(text)
        if s["status"] == "ready":
            return sid, s["stats"]
        if s["status"] == "failed":
            raise RuntimeError(f"scene {sid} failed: {text}")
        time.sleep(0.05)
    raise RuntimeError(f"scene {sid} not ready after {wait_s} s")


def make_bodies(exe, sid, out, pairs, seed, batch):
    subprocess.run([exe, "--scene-id", sid, "--out", out, "--pairs", str(pairs),
                    "--seed", str(seed), "--batch", str(batch)], check=True)
    with open(os.path.join(out, "pairs.json")) as f:
        return json.load(f)


# ---------------------------------------------------------------------------------------
# Phases


def phases(smoke, batch):
    """(name, route, bodies file or None, mode, rate, plans per request)."""
    sat = [
        ("healthz", "/healthz", None, "saturation", None, 0),
        ("plan, optimize false", "/v1/plan", "plan-table.jsonl", "saturation", None, 1),
        ("plan, optimised", "/v1/plan", "plan-opt.jsonl", "saturation", None, 1),
        (f"batch of {batch}, optimised", "/v1/plan/batch", "batch.jsonl", "saturation",
         None, batch),
    ]
    if smoke:
        return sat
    return sat + [
        ("healthz", "/healthz", None, "fixed", 2000, 0),
        ("plan, optimize false", "/v1/plan", "plan-table.jsonl", "fixed", 2000, 1),
        ("plan, optimised", "/v1/plan", "plan-opt.jsonl", "fixed", 1000, 1),
    ]


def key(ph):
    name, _, _, mode, rate, _ = ph
    return f"{name} @ {rate}/s" if mode == "fixed" else f"{name} @ saturation"


def median_of(runs, field):
    vals = [r[field] for r in runs if r.get(field) is not None and r[field] >= 0]
    return statistics.median(vals) if vals else None


def summarise(rounds):
    """Per phase key: medians over rounds of every numeric field."""
    by = {}
    for rnd in rounds:
        for k, r in rnd.items():
            by.setdefault(k, []).append(r)
    out = {}
    for k, runs in by.items():
        fields = sorted({f for r in runs for f, v in r.items()
                         if isinstance(v, (int, float)) and not isinstance(v, bool)})
        out[k] = {f: median_of(runs, f) for f in fields}
        out[k]["rounds"] = len(runs)
        out[k]["route"] = runs[0]["route"]
        out[k]["mode"] = runs[0]["mode"]
        out[k]["rate"] = runs[0]["rate"]
        out[k]["command"] = runs[0]["command"]
    return out


# ---------------------------------------------------------------------------------------
# Report


def fmt(v, digits=0):
    if v is None:
        return "-"
    if isinstance(v, float) and digits == 0:
        return f"{v:,.0f}"
    return f"{v:,.{digits}f}" if isinstance(v, float) else f"{v:,}"


def tables(report):
    s = report["summary"]
    lines = []
    lines.append(f"Run: {report['date']}, {report['machine']}; load average before "
                 f"{report['load_before']}, after {report['load_after']}; "
                 f"{report['rounds']} rounds of {report['duration_s']} s per phase, "
                 f"medians over rounds. Client (wrk/oha) and server on the same 2 cores.")
    lines.append("")
    p = report["pairs"]
    lines.append(f"Bodies: {p['pairs']} distinct start/goal pairs on the paper scene "
                 f"(`{report['scene_id']}`), seed {p['seed']}: {p['hard']} hard (straight "
                 f"joint motion collides), {p['pairs'] - p['hard']} uniform "
                 f"({p['uniform_straight_free']} of those straight-free); batches of "
                 f"{p['batch']}. No plan-result cache exists in the service.")
    lines.append("")
    lines.append("| phase | req/s | plans/s | p50 ms | p90 ms | p99 ms | p99.9 ms | "
                 "server `timing_us.total` p50 / p99 us | `/metrics` HTTP p50 / p99 us | "
                 "core compute p50 / p99 / mean us | CPU per answer: server / client us | "
                 "non-2xx (503) |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    ms = lambda v: "-" if v is None else f"{v / 1000:.2f}"
    for k, r in s.items():
        plans = r.get("plans_per_s")
        srv = "-" if r.get("server_n") in (None, 0) else \
            f"{fmt(r.get('server_p50_us'))} / {fmt(r.get('server_p99_us'))}"
        hp = f"{fmt(r.get('http_p50_us'))} / {fmt(r.get('http_p99_us'))}"
        cp = "-" if r.get("compute_n") in (None, 0) else \
            f"{fmt(r.get('compute_p50_us'))} / {fmt(r.get('compute_p99_us'))} / " \
            f"{fmt(r.get('compute_mean_us'))}"
        bad = f"{fmt(r.get('other'))} ({fmt(r.get('s503'))})"
        cpu = f"{fmt(r.get('server_cpu_us'), 1)} / {fmt(r.get('client_cpu_us'), 1)}"
        lines.append(f"| {k} | {fmt(r.get('rps'))} | {fmt(plans) if plans else '-'} | "
                     f"{ms(r.get('p50_us'))} | {ms(r.get('p90_us'))} | {ms(r.get('p99_us'))} | "
                     f"{ms(r.get('p999_us'))} | {srv} | {hp} | {cp} | {cpu} | {bad} |")
    lines.append("")
    lines.append("| target | measured | met |")
    lines.append("|---|---|---|")
    for t in report["targets"]:
        lines.append(f"| {t['target']} | {t['measured']} | {'yes' if t['met'] else 'no'} |")
    lines.append("")
    b = report.get("builds", [])
    if b:
        lines.append("Build of the paper scene at 2,000 samples per stage (ms, "
                     "`GET /v1/scenes/{id}` `stats.timing_ms`), before the load phases:")
        lines.append("")
        stages = ["sampling", "delaunay", "continuation", "edges", "tables", "total"]
        lines.append("| roadmap seed | " + " | ".join(stages) + " |")
        lines.append("|---" * (len(stages) + 1) + "|")
        for x in b:
            lines.append(f"| {x['seed']} | " + " | ".join(
                f"{x['timing_ms'][st]:,.1f}" for st in stages) + " |")
        lines.append("")
    lines.append("Commands (URL = the server's loopback address):")
    lines.append("")
    lines.append("```text")
    for k, r in s.items():
        lines.append(r["command"])
    lines.append("```")
    return "\n".join(lines)


def targets(report):
    s, rounds = report["summary"], report["rounds_raw"]
    out = []

    def ratio_median(a, b, field="rps"):
        vals = [r[a][field] / r[b][field] for r in rounds
                if a in r and b in r and r[b][field]]
        return statistics.median(vals) if vals else None

    hz, tab = "healthz @ saturation", "plan, optimize false @ saturation"
    r = ratio_median(tab, hz)
    if r is not None:
        cpu = lambda k: (s[k].get("server_cpu_us") or 0) + (s[k].get("client_cpu_us") or 0)
        by_cpu = cpu(hz) / cpu(tab) if cpu(tab) else None
        out.append({"target": "table path at saturation >= 50% of /healthz throughput",
                    "measured": f"{100 * r:.1f}% ({fmt(s[tab]['rps'])} vs "
                                f"{fmt(s[hz]['rps'])} req/s; median of per-round ratios); "
                                f"by CPU per answer (server + client: {cpu(tab):.0f} vs "
                                f"{cpu(hz):.0f} us) {100 * (by_cpu or 0):.1f}%",
                    "met": r >= 0.5})
    k = "plan, optimize false @ 2000/s"
    if k in s:
        out.append({"target": "table path at a fixed 2,000 req/s: p99 < 2 ms",
                    "measured": f"p99 {s[k]['p99_us'] / 1000:.2f} ms (healthz at the same "
                                f"rate: {s['healthz @ 2000/s']['p99_us'] / 1000:.2f} ms)",
                    "met": s[k]["p99_us"] < 2000})
    k = "plan, optimised @ saturation"
    out.append({"target": "optimised plans >= 1,000 plans/s at saturation",
                "measured": f"{fmt(s[k]['rps'])} plans/s",
                "met": s[k]["rps"] >= 1000})
    k2 = "plan, optimised @ 1000/s"
    srv = s[k2] if k2 in s else s[k]
    where = "at 1,000 req/s" if k2 in s else "at saturation"
    med = srv.get("server_p50_us")
    if med is None or (srv.get("server_n") in (None, 0)):
        med = srv.get("http_p50_us")
        src = "`/metrics` HTTP histogram"
    else:
        src = "`timing_us.total`"
    out.append({"target": "optimised plans: median server-side time < 1 ms",
                "measured": f"{fmt(med)} us {where} ({src}); core compute median "
                            f"{fmt(srv.get('compute_p50_us'))} us; at saturation "
                            f"`timing_us.total` median {fmt(s[k].get('server_p50_us'))} us "
                            f"(includes the wait for a pool slot)",
                "met": med is not None and med < 1000})
    return out


def publish(report, md_path, png_path):
    begin, end = "<!-- tables:begin -->", "<!-- tables:end -->"
    with open(md_path) as f:
        text = f.read()
    a, b = text.index(begin) + len(begin), text.index(end)
    text = text[:a] + "\n" + tables(report) + "\n" + text[b:]
    with open(md_path, "w") as f:
        f.write(text)
    plot(report, png_path)


def plot(report, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = report["summary"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(14, 5.5),
                                   gridspec_kw={"width_ratios": [2.2, 1]})
    names = list(s)
    pcts = [("p50_us", "p50"), ("p90_us", "p90"), ("p99_us", "p99"), ("p999_us", "p99.9")]
    width = 0.2
    for i, (f, label) in enumerate(pcts):
        vals = [max(s[n].get(f) or 0, 1) / 1000 for n in names]
        ax1.bar([x + (i - 1.5) * width for x in range(len(names))], vals, width,
                label=label)
    ax1.set_yscale("log")
    ax1.set_ylabel("client latency (ms, log)")
    ax1.set_xticks(range(len(names)))
    ax1.set_xticklabels([n.replace(" @ ", "\n@ ") for n in names], fontsize=7)
    ax1.legend()
    ax1.set_title("Latency percentiles per route and mode (medians of rounds)")
    for x, n in enumerate(names):
        ax1.annotate(f"{s[n]['rps']:,.0f}/s", (x, 0.0), xycoords=("data", "axes fraction"),
                     xytext=(0, 3), textcoords="offset points", ha="center", fontsize=7)
    b = report.get("builds", [])
    stages = ["sampling", "delaunay", "continuation", "edges", "tables"]
    for i, x in enumerate(b):
        left = 0.0
        for j, st in enumerate(stages):
            v = x["timing_ms"][st]
            ax2.barh(i, v, left=left, color=f"C{j}", label=st if i == 0 else None)
            left += v
        ax2.text(left, i, f" {x['timing_ms']['total']:,.0f} ms", va="center", fontsize=8)
    ax2.set_yticks(range(len(b)))
    ax2.set_yticklabels([f"seed {x['seed']}" for x in b])
    ax2.set_xlabel("build time (ms)")
    ax2.set_title("Paper scene build (2,000 samples) per stage")
    ax2.set_xlim(0, 1.2 * max([x["timing_ms"]["total"] for x in b] + [1.0]))
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3)
    fig.suptitle(f"armplan load test, {report['date']} ({report['machine']}; client and "
                 f"server share the 2 cores; load avg {report['load_before'][0]:.1f})",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


# ---------------------------------------------------------------------------------------


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--render-only":
        # Tables and plot again from a run's results.json (e.g. after changing the plot).
        with open(sys.argv[2]) as f:
            report = json.load(f)
        publish(report, os.path.join(ROOT, "docs", "performance.md"),
                os.path.join(ROOT, "docs", "performance.png"))
        return 0
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--pairs-exe", required=True)
    ap.add_argument("--oha")
    ap.add_argument("--server-pid", type=int, required=True)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--duration", type=int, default=10)
    ap.add_argument("--connections", type=int, default=32)
    ap.add_argument("--max-requests", type=int, default=2_000_000)
    ap.add_argument("--pairs", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--publish", action="store_true")
    ap.add_argument("--command", default="bench/loadtest.sh")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    load_before = loadavg()

    with open(os.path.join(ROOT, "api", "examples", "paper-scene.json")) as f:
        scene_body = f.read()
    builds = []
    sid, stats = prepare_scene(a.url, scene_body)
    builds.append({"seed": 1, "timing_ms": stats["timing_ms"], "stats": stats})
    if not a.smoke:
        # Two more seeds, for the spread of build times (not used by the load phases).
        for seed in (2, 3):
            body = json.loads(scene_body)
            body["roadmap"]["seed"] = seed
            _, st = prepare_scene(a.url, json.dumps(body))
            builds.append({"seed": seed, "timing_ms": st["timing_ms"], "stats": st})
    bodies_dir = os.path.join(a.out, "bodies")
    pairs = make_bodies(a.pairs_exe, sid, bodies_dir, a.pairs, 7, a.batch)

    rounds = []
    for rnd in range(a.rounds):
        results = {}
        for ph in phases(a.smoke, a.batch):
            name, route, bodies, mode, rate, plans = ph
            bodies = os.path.join(bodies_dir, bodies) if bodies else None
            before = scrape(a.url)
            t0 = time.time()
            cpu0 = (proc_cpu_s(a.server_pid), children_cpu_s())
            if mode == "saturation":
                r = run_wrk(a.url, route, bodies, a.duration, a.connections, a.max_requests)
            else:
                r = run_oha(a.oha, a.url, route, bodies, a.duration, rate, 16)
            cpu1 = (proc_cpu_s(a.server_pid), children_cpu_s())
            time.sleep(0.2)  # let the last answers be counted
            r.update(server_hists(before, scrape(a.url), route))
            r.update({"route": route, "mode": mode, "rate": rate,
                      "load": loadavg()[0], "wall_s": round(time.time() - t0, 2)})
            if plans:
                r["plans_per_s"] = r["rps"] * plans
            # CPU per answer: steadier than throughput on a shared machine.
            if r["requests"]:
                r["server_cpu_us"] = round(1e6 * (cpu1[0] - cpu0[0]) / r["requests"], 1)
                r["client_cpu_us"] = round(1e6 * (cpu1[1] - cpu0[1]) / r["requests"], 1)
            results[key(ph)] = r
            print(f"[round {rnd + 1}] {key(ph)}: {r['rps']:,.0f} req/s, p50 "
                  f"{r['p50_us']} us, p99 {r['p99_us']} us, non-2xx {r['other']} "
                  f"(503: {r['s503']}), server p50 {r.get('server_p50_us')} us",
                  file=sys.stderr)
        rounds.append(results)

    report = {
        "date": datetime.datetime.now().strftime("%Y-%m-%d %H:%M"),
        "machine": f"{os.cpu_count()} cores, {platform.machine()}, "
                   f"{platform.system()} {platform.release()}",
        "load_before": load_before, "load_after": loadavg(),
        "rounds": a.rounds, "duration_s": a.duration, "connections": a.connections,
        "scene_id": sid, "pairs": pairs, "builds": builds,
        "summary": summarise(rounds), "rounds_raw": rounds, "command": a.command,
    }
    report["targets"] = targets(report)
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(report, f, indent=1)
    with open(os.path.join(a.out, "results.md"), "w") as f:
        f.write(tables(report) + "\n")
    print(tables(report))

    # Checks (the smoke's assertions; the full run reports the same failures).
    problems = []
    for rnd in rounds:
        for k, r in rnd.items():
            if r["other"]:
                problems.append(f"{k}: {r['other']} answers neither 2xx nor 503")
            answered = r["ok"] + r["s503"] + r.get("s503_bare", 0) + r["other"]
            if r["ok"] < MIN_OK or r["ok"] < MIN_OK_SHARE * answered:
                problems.append(f"{k}: {r['ok']} 2xx answers of {answered} (floor: "
                                f"{MIN_OK} and {MIN_OK_SHARE:.0%})")
            if r.get("s503_bare"):
                problems.append(f"{k}: {r['s503_bare']} 503 answers without a numeric "
                                "Retry-After (or from oha, which cannot show it)")
            if r.get("socket_errors"):
                problems.append(f"{k}: {r['socket_errors']} socket errors")
            if r.get("timeouts"):
                problems.append(f"{k}: {r['timeouts']} client timeouts")
            for f in ("p50_us", "p90_us", "p99_us", "p999_us"):
                if not isinstance(r.get(f), (int, float)) or r[f] <= 0:
                    problems.append(f"{k}: percentile {f} did not parse ({r.get(f)})")
            if r["route"].startswith("/v1/plan") and r["mode"] == "saturation" \
                    and not r.get("server_n"):
                problems.append(f"{k}: no timing_us.total in the answers")
    if a.publish and not a.smoke:
        publish(report, os.path.join(ROOT, "docs", "performance.md"),
                os.path.join(ROOT, "docs", "performance.png"))
    if problems:
        print("\n".join(["FAILED:"] + problems), file=sys.stderr)
        return 1
    print(f"load test: {sum(len(r) for r in rounds)} phases passed", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
