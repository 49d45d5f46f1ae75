#!/usr/bin/env python3
"""Side-by-side comparison of armplan with its peers on identical inputs.

Reads what `export_peer_inputs export` wrote (see run.sh) and, in one run, interleaving
our timings (asked of `export_peer_inputs serve`, a Rust process kept alive beside this
one) with the peer's so both see the same load on a shared machine:

1. Delaunay: scipy.spatial.Delaunay (Qhull) against our tetrahedralisation of the same
   Monte-Carlo points; tetrahedron counts, identical tetrahedra, empty-sphere check on a
   sample of each output.
2. All-pairs shortest paths: scipy.sparse.csgraph.floyd_warshall and
   shortest_path(method='D') against our Floyd-Warshall and Dijkstra engines on the same
   roadmap graphs; the distances must agree with ours.
3. Planning: OMPL's RRT-Connect and PRM (fresh per query, and PRM keeping its roadmap
   across queries), each with the default path simplifier, against our planner on the
   same start/goal queries, with the same collision model (model.py, checked against
   ours first). Every returned path is re-checked densely with that model.

Writes summary.json, tables.md and peers.png into the results directory; with
--publish, also the plot and the tables of bench/peers/RESULTS.md.
"""

import argparse
import datetime
import json
import os
import platform
import re
import subprocess
import sys
import time

import numpy as np
import scipy
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import floyd_warshall, shortest_path
from scipy.spatial import Delaunay, cKDTree

from model import Arm

HERE = os.path.dirname(os.path.abspath(__file__))
MOTION_RESOLUTION = 0.01  # rad, L2 in joint space, for OMPL's sampled motion check
RECHECK_RESOLUTION = 0.002  # rad, largest joint step, for the dense re-check of all paths


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--results", required=True, help="directory the exporter wrote")
    p.add_argument("--exe", required=True, help="the export_peer_inputs binary")
    p.add_argument("--rounds", type=int, default=5, help="timing rounds per input")
    p.add_argument("--time-limit", type=float, default=1.0, help="seconds per OMPL query")
    p.add_argument("--prm-grow", type=float, default=10.0,
                   help="seconds the shared PRM roadmap is grown before its queries")
    p.add_argument("--chunk", type=int, default=10, help="queries per interleaving step")
    p.add_argument("--publish", action="store_true",
                   help="also write bench/peers/peers.png and RESULTS.md's tables")
    p.add_argument("--command", default="", help="the command line to record")
    p.add_argument("--render-only", action="store_true",
                   help="only re-render tables and plot from the results' summary.json")
    return p.parse_args()


def median(xs):
    return float(np.median(xs)) if len(xs) else float("nan")


def ratio(a, b):
    return a / b if b else float("nan")


class Ours:
    """The Rust side: `export_peer_inputs serve`, one command per line."""

    def __init__(self, exe, results):
        self.proc = subprocess.Popen([exe, "serve", "--dir", results], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)
        ready = json.loads(self.proc.stdout.readline())
        assert ready.get("ready"), ready

    def ask(self, line):
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        answer = json.loads(self.proc.stdout.readline())
        if "error" in answer:
            raise RuntimeError(answer["error"])
        return answer

    def close(self):
        self.proc.stdin.write("quit\n")
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def log(*args):
    print(*args, file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------ checks

def model_checks(arm, res, meta):
    """The Python model against ours: FK of the roadmap nodes, clearance and validity of
    random and near-contact configurations, path lengths of our paths."""
    q = np.load(os.path.join(res, "roadmap_configs.npy"))
    p = np.load(os.path.join(res, "roadmap_positions.npy"))
    mc = meta["model_check"]
    cq = np.load(os.path.join(res, mc["configs_file"]))
    ours_c = np.load(os.path.join(res, mc["clearance_file"]))
    ours_v = np.load(os.path.join(res, mc["valid_file"])).astype(bool)
    py_c = arm.clearance(cq)
    py_v = arm.valid(cq)
    scalar_v = np.array([arm.is_valid_one(list(x)) for x in cq])
    # Ours stops at the first colliding segment, so negative clearances differ by design.
    positive = (ours_c > 0) | (py_c > 0)
    plans = json.load(open(os.path.join(res, meta["queries"]["plans_file"])))
    length_err = 0.0
    for plan in plans:
        if plan["found"]:
            cart, joint, _ = arm.path_metrics(plan["waypoints"])
            length_err = max(length_err, abs(cart - plan["cartesian_length"]),
                             abs(joint - plan["joint_length"]))
    out = {
        "fk_nodes": int(len(q)),
        "fk_max_abs_cm": float(np.abs(arm.end_effector(q) - p).max()),
        "model_configs": int(len(cq)),
        "model_valid_fraction": float(ours_v.mean()),
        "clearance_max_abs_cm": float(np.abs(py_c - ours_c)[positive].max()),
        "validity_mismatch": int((py_v != ours_v).sum()),
        "scalar_validity_mismatch": int((scalar_v != ours_v).sum()),
        "path_length_max_abs": float(length_err),
    }
    log("checks:", out)
    return out


# ------------------------------------------------------------------------------ Delaunay

def empty_sphere_violations(points, tets, sample, rng):
    """Points strictly inside the circumsphere (shrunk by a relative 1e-9) of `sample`
    random tetrahedra."""
    pick = tets[rng.choice(len(tets), size=min(sample, len(tets)), replace=False)]
    p0 = points[pick[:, 0]]
    a = points[pick[:, 1:]] - p0[:, None, :]
    b = 0.5 * (a * a).sum(axis=2)
    centers = p0 + np.linalg.solve(a, b[..., None])[..., 0]
    radii = np.linalg.norm(centers - p0, axis=1)
    tree = cKDTree(points)
    bad = 0
    for c, r in zip(centers, radii):
        bad += len(tree.query_ball_point(c, r * (1 - 1e-9)))
    return bad


def canonical(tets):
    t = np.sort(np.asarray(tets, dtype=np.int64), axis=1)
    return t[np.lexsort(t.T[::-1])]


def compare_delaunay(ours, res, meta, rounds):
    rows = []
    rng = np.random.default_rng(1)
    for entry in meta["delaunay"]:
        n = entry["points"]
        pts = np.load(os.path.join(res, entry["file"]))
        ours.ask(f"delaunay {n} 2")  # warm-up (file load, allocator)
        tri = Delaunay(pts)
        ours_ms, ours1_ms, scipy_ms = [], [], []
        for _ in range(rounds):
            ours_ms.append(ours.ask(f"delaunay {n} 2")["ms"])
            t = time.perf_counter()
            tri = Delaunay(pts)
            scipy_ms.append((time.perf_counter() - t) * 1e3)
            ours1_ms.append(ours.ask(f"delaunay {n} 1")["ms"])
        our_tets = np.load(os.path.join(res, entry["tets_file"])).astype(np.int64)
        simplices = tri.simplices
        identical = (len(our_tets) == len(simplices)
                     and bool((canonical(our_tets) == canonical(simplices)).all()))
        row = {
            "points": n,
            "tets_ours": int(len(our_tets)),
            "tets_scipy": int(len(simplices)),
            "identical": identical,
            "empty_sphere_violations_ours": empty_sphere_violations(pts, our_tets, 2000, rng),
            "empty_sphere_violations_scipy": empty_sphere_violations(pts, simplices, 2000, rng),
            "ours_ms": median(ours_ms),
            "ours_1thread_ms": median(ours1_ms),
            "scipy_ms": median(scipy_ms),
            "ours_ms_runs": ours_ms,
            "scipy_ms_runs": scipy_ms,
            "export_ours_ms": entry["ms_median"],
        }
        log("delaunay:", {k: v for k, v in row.items() if not k.endswith("runs")})
        rows.append(row)
    return rows


# ------------------------------------------------------------------------------ APSP

def load_graph(res, entry):
    n = entry["n"]
    ends = np.load(os.path.join(res, entry["edges_file"])).astype(np.int64)
    w = np.load(os.path.join(res, entry["weights_file"])).astype(np.float64)
    a, b = np.minimum(ends[:, 0], ends[:, 1]), np.maximum(ends[:, 0], ends[:, 1])
    # Parallel edges keep the smallest weight, as ours does (csr_matrix would add them).
    order = np.lexsort((w, b, a))
    a, b, w = a[order], b[order], w[order]
    first = np.ones(len(a), dtype=bool)
    first[1:] = (a[1:] != a[:-1]) | (b[1:] != b[:-1])
    a, b, w = a[first], b[first], w[first]
    return csr_matrix((np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
                      shape=(n, n))


def distance_agreement(ours_dist, theirs):
    ours64 = ours_dist.astype(np.float64)
    fin_o, fin_t = np.isfinite(ours64), np.isfinite(theirs)
    both = fin_o & fin_t & (theirs > 0)
    rel = np.abs(ours64[both] - theirs[both]) / theirs[both]
    return int((fin_o != fin_t).sum()), float(rel.max()) if rel.size else 0.0


def compare_apsp(ours, res, meta, rounds):
    rows = []
    for entry in meta["apsp"]:
        n = entry["n"]
        graph = load_graph(res, entry)
        ours_dist = np.load(os.path.join(res, entry["dist_file"]))
        # scipy's Floyd-Warshall takes minutes at n = 4,000 here: two rounds there.
        k = rounds if n <= 2000 else min(rounds, 2)
        times = {key: [] for key in ("fw", "fw1", "sfw", "dj", "dj1", "sdj")}
        checks = {}
        ours.ask(f"apsp dijkstra {n} 2")  # warm-up (file load)
        for r in range(k):
            times["fw"].append(ours.ask(f"apsp floyd_warshall {n} 2")["ms"])
            t = time.perf_counter()
            dist, _ = floyd_warshall(graph, directed=False, return_predecessors=True)
            times["sfw"].append((time.perf_counter() - t) * 1e3)
            if r == 0:
                checks["fw"] = distance_agreement(ours_dist, dist)
            del dist
            times["fw1"].append(ours.ask(f"apsp floyd_warshall {n} 1")["ms"])
            times["dj"].append(ours.ask(f"apsp dijkstra {n} 2")["ms"])
            t = time.perf_counter()
            dist, _ = shortest_path(graph, method="D", directed=False, return_predecessors=True)
            times["sdj"].append((time.perf_counter() - t) * 1e3)
            if r == 0:
                checks["dj"] = distance_agreement(ours_dist, dist)
            del dist
            times["dj1"].append(ours.ask(f"apsp dijkstra {n} 1")["ms"])
        row = {
            "n": n,
            "edges": entry["edges"],
            "auto_engine": entry["auto_engine"],
            "reachable_pairs": entry["reachable_pairs"],
            "fw_ms": median(times["fw"]),
            "fw_1thread_ms": median(times["fw1"]),
            "scipy_fw_ms": median(times["sfw"]),
            "dijkstra_ms": median(times["dj"]),
            "dijkstra_1thread_ms": median(times["dj1"]),
            "scipy_dijkstra_ms": median(times["sdj"]),
            "fw_reach_mismatch": checks["fw"][0],
            "fw_max_rel_err": checks["fw"][1],
            "dijkstra_reach_mismatch": checks["dj"][0],
            "dijkstra_max_rel_err": checks["dj"][1],
            "ours_fw_vs_dijkstra_max_abs": entry["fw_vs_dijkstra_max_abs"],
            "rounds": k,
            "runs": times,
        }
        log("apsp:", {k_: v for k_, v in row.items() if k_ != "runs"})
        rows.append(row)
    return rows


# ------------------------------------------------------------------------------ planners

PLANNERS = ["ours", "RRTConnect", "PRM", "PRM shared"]


def compare_planners(ours, arm, res, meta, args):
    import ompl_planners  # imported late: only this part needs OMPL

    queries = np.load(os.path.join(res, meta["queries"]["file"]))
    per_kind = meta["queries"]["per_kind"]
    kinds = ["uniform"] * per_kind + ["hard"] * per_kind
    plans = json.load(open(os.path.join(res, meta["queries"]["plans_file"])))
    shared = ompl_planners.SharedPRM(arm, MOTION_RESOLUTION, args.prm_grow,
                                     (queries[0, 0], queries[0, 1]))
    log(f"planners: shared PRM grown {shared.build_s:.1f} s, {shared.milestones} milestones")
    native_ns = ours.ask("validity 5")["ns_per_state"]
    log(f"planners: our state check costs {native_ns:.0f} ns")
    records = {name: [] for name in PLANNERS}
    for first in range(0, len(queries), args.chunk):
        count = min(args.chunk, len(queries) - first)
        answer = ours.ask(f"plan {first} {count}")
        for j in range(count):
            i = first + j
            plan = plans[i]
            assert answer["found"][j] == plan["found"], f"query {i}: found differs from export"
            rec = {"i": i, "kind": kinds[i], "found": plan["found"],
                   "time_s": answer["wall_us"][j] * 1e-6, "method": plan["method"]}
            if plan["found"]:
                rec["waypoints"] = plan["waypoints"]
            records["ours"].append(rec)
            start, goal = queries[i, 0], queries[i, 1]
            for name in ("RRTConnect", "PRM"):
                rec = ompl_planners.run_fresh(arm, name, start, goal, args.time_limit,
                                              MOTION_RESOLUTION)
                rec.update(i=i, kind=kinds[i])
                records[name].append(rec)
            rec = shared.solve(start, goal, args.time_limit)
            rec.update(i=i, kind=kinds[i])
            records["PRM shared"].append(rec)
        done = first + count
        log(f"planners: {done}/{len(queries)} queries, solved so far: "
            + ", ".join(f"{n} {sum(r['found'] for r in records[n])}" for n in PLANNERS))
    for name in PLANNERS:
        for rec in records[name]:
            if rec["found"]:
                cart, joint, step = arm.path_metrics(rec["waypoints"])
                rec.update(cartesian_length=cart, joint_length=joint, max_joint_step=step,
                           waypoint_count=len(rec["waypoints"]),
                           recheck_ok=arm.path_valid(rec["waypoints"], RECHECK_RESOLUTION))
    return {"records": records, "native_check_ns": native_ns,
            "shared_prm_build_s": shared.build_s,
            "shared_prm_milestones_start": shared.milestones,
            "shared_prm_milestones_end": records["PRM shared"][-1].get("milestones"),
            "ours_prepare_ms": meta["roadmap"]["prepare_ms"]}


def planner_summary(planners):
    """Per planner and query kind: success, times, lengths on the queries every planner
    solved, dense re-check failures, and ratios ours/peer."""
    records = planners["records"]
    out = []
    for kind in ("uniform", "hard", "all"):
        sel = {n: [r for r in records[n] if kind == "all" or r["kind"] == kind] for n in PLANNERS}
        count = len(sel["ours"])
        common = [k for k in range(count) if all(sel[n][k]["found"] for n in PLANNERS)]
        stats = {}
        for n in PLANNERS:
            recs = sel[n]
            times = [r["time_s"] * 1e3 for r in recs]
            solved = [r for r in recs if r["found"]]
            check = [r.get("check_s", 0.0) for r in recs]
            solve = [r.get("solve_s", r["time_s"]) * 1e3 for r in recs]
            own = [(r["time_s"] - r.get("check_s", 0.0)) * 1e3 for r in recs]
            native = [o + r.get("checked_states", 0) * planners["native_check_ns"] * 1e-6
                      for o, r in zip(own, recs)]
            stats[n] = {
                "queries": count,
                "success": len(solved) / count if count else float("nan"),
                "median_ms": median(times),
                "mean_ms": float(np.mean(times)) if times else float("nan"),
                "p90_ms": float(np.percentile(times, 90)) if times else float("nan"),
                "solve_median_ms": median(solve),
                "own_median_ms": median(own),
                "native_median_ms": median(native),
                "checked_states_median": median([r.get("checked_states", 0) for r in recs]),
                "collision_share": (sum(check) / (sum(times) * 1e-3)) if n != "ours" else None,
                "common": len(common),
                "cartesian_cm": float(np.mean([recs[k]["cartesian_length"] for k in common]))
                if common else float("nan"),
                "joint_rad": float(np.mean([recs[k]["joint_length"] for k in common]))
                if common else float("nan"),
                "solved": len(solved),
                "recheck_failures": sum(1 for r in solved if not r["recheck_ok"]),
                "max_penetration_cm": max([r["penetration_cm"] for r in solved
                                           if "penetration_cm" in r], default=0.0),
            }
        for n in PLANNERS:
            s = stats[n]
            o = stats["ours"]
            s["time_ratio"] = ratio(o["median_ms"], s["median_ms"])
            s["own_time_ratio"] = ratio(o["median_ms"], s["own_median_ms"])
            s["native_time_ratio"] = ratio(o["median_ms"], s["native_median_ms"])
            s["cartesian_ratio"] = ratio(o["cartesian_cm"], s["cartesian_cm"])
            s["joint_ratio"] = ratio(o["joint_rad"], s["joint_rad"])
            s["success_ratio"] = ratio(o["success"], s["success"])
        out.append({"kind": kind, "stats": stats})
    return out


# ------------------------------------------------------------------------------ report

def machine_info():
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    from importlib.metadata import version
    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_avg": os.getloadavg(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "ompl": version("ompl"),
    }


def fmt(x, digits=1):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    if isinstance(x, float) and abs(x) >= 1000:
        return f"{x:,.0f}"
    return f"{x:.{digits}f}"


def fmt_ratio(x):
    if x is None or not np.isfinite(x):
        return "-"
    return f"{x:.3f}" if x < 0.1 else f"{x:.2f}"


def render_tables(report):
    m = report["machine"]
    c = report["checks"]
    lines = [
        f"Run {m['date']} on {m['cores']} cores ({m['cpu']}), load average at start "
        f"{m['load_avg'][0]:.1f}; Python {m['python']}, numpy {m['numpy']}, "
        f"scipy {m['scipy']}, OMPL {m['ompl']}.",
        "",
        f"Command: `{report['command']}`",
        "",
        "Ratios are ours / peer: below 1 means ours is faster (or shorter).",
        "",
        "### Collision model and inputs",
        "",
        "| check | result |",
        "|---|---|",
        f"| Python FK vs our node positions ({c['fk_nodes']} nodes) | max {c['fk_max_abs_cm']:.1e} cm |",
        f"| Python clearance vs ours ({c['model_configs']} configurations, "
        f"{100 * c['model_valid_fraction']:.0f}% valid) | max {c['clearance_max_abs_cm']:.1e} cm "
        f"where positive; validity mismatches {c['validity_mismatch']} "
        f"(scalar callback {c['scalar_validity_mismatch']}) |",
        f"| Python path lengths vs ours (our paths) | max {c['path_length_max_abs']:.1e} |",
        "",
        "### Delaunay (same Monte-Carlo points)",
        "",
        "| points | tets ours | tets scipy | identical | empty-sphere violations (2,000 sampled tets, ours / scipy) "
        "| ours ms | ours 1 thread ms | scipy ms | ratio | ratio 1 thread |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in report["delaunay"]:
        lines.append(
            f"| {r['points']:,} | {r['tets_ours']:,} | {r['tets_scipy']:,} | "
            f"{'yes' if r['identical'] else 'no'} | {r['empty_sphere_violations_ours']} / "
            f"{r['empty_sphere_violations_scipy']} | {fmt(r['ours_ms'])} | "
            f"{fmt(r['ours_1thread_ms'])} | {fmt(r['scipy_ms'])} | "
            f"{fmt_ratio(ratio(r['ours_ms'], r['scipy_ms']))} | "
            f"{fmt_ratio(ratio(r['ours_1thread_ms'], r['scipy_ms']))} |")
    lines += [
        "",
        "### All-pairs shortest paths (same roadmap graphs; distances and predecessors)",
        "",
        "| n | edges | engine | ours ms | ours 1 thread ms | scipy ms | ratio | ratio 1 thread "
        "| max rel. error vs ours | reachability mismatches |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in report["apsp"]:
        for eng, key, skey in (("Floyd-Warshall", "fw", "scipy_fw"),
                               ("Dijkstra", "dijkstra", "scipy_dijkstra")):
            lines.append(
                f"| {r['n']:,} | {r['edges']:,} | {eng} | {fmt(r[key + '_ms'])} | "
                f"{fmt(r[key + '_1thread_ms'])} | {fmt(r[skey + '_ms'])} | "
                f"{fmt_ratio(ratio(r[key + '_ms'], r[skey + '_ms']))} | "
                f"{fmt_ratio(ratio(r[key + '_1thread_ms'], r[skey + '_ms']))} | "
                f"{r[key + '_max_rel_err']:.1e} | {r[key + '_reach_mismatch']} |")
    p = report["planners"]
    lines += [
        "",
        "### Planning (same queries, same collision model)",
        "",
        f"Time limit {report['time_limit']} s per query for every planner; times are wall "
        "time per query including OMPL's path simplification. Lengths are means over the "
        "queries every planner solved. Our roadmap took "
        f"{p['ours_prepare_ms'] / 1e3:.1f} s to prepare; the shared PRM was grown for "
        f"{p['shared_prm_build_s']:.1f} s first ({p['shared_prm_milestones_start']} "
        f"milestones, {p['shared_prm_milestones_end']} at the end). Our state check cost "
        f"{p['native_check_ns']:.0f} ns per configuration in this run (the \"checks at our "
        "cost\" columns). Export took "
        f"{report['meta'].get('export_s', float('nan')):.0f} s, this comparison "
        f"{report.get('compare_s', float('nan')):.0f} s.",
        "",
    ]
    for block in report["planner_summary"]:
        s = block["stats"]
        lines += [
            f"**{block['kind']}** ({s['ours']['queries']} queries, {s['ours']['common']} solved by all)",
            "",
            "| planner | success | median / mean ms | p90 ms | median ms, solve only | states "
            "checked (median) | median ms, checks at our cost | Cartesian cm | joint rad "
            "| dense re-check failures (paths in collision) | time ratio | time ratio, checks at our cost "
            "| Cartesian ratio | joint ratio |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for n in PLANNERS:
            r = s[n]
            peer = n != "ours"
            failures = str(r["recheck_failures"])
            if r["recheck_failures"]:
                failures += f" (deepest {10 * r['max_penetration_cm']:.3f} mm)"
            lines.append(
                f"| {n} | {r['solved']}/{r['queries']} | {fmt(r['median_ms'], 2)} / "
                f"{fmt(r['mean_ms'], 2)} | "
                f"{fmt(r['p90_ms'], 2)} | {fmt(r['solve_median_ms'], 2)} | "
                f"{fmt(r['checked_states_median'], 0) if peer else '-'} | "
                f"{fmt(r['native_median_ms'], 2) if peer else '-'} | "
                f"{fmt(r['cartesian_cm'])} | {fmt(r['joint_rad'], 2)} | {failures} | "
                f"{fmt_ratio(r['time_ratio'])} | "
                f"{fmt_ratio(r['native_time_ratio']) if peer else '-'} | "
                f"{fmt_ratio(r['cartesian_ratio'])} | {fmt_ratio(r['joint_ratio'])} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def plot(report, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    ours_c, peer_c = "#1f77b4", "#ff7f0e"

    ax = axes[0, 0]
    d = report["delaunay"]
    x = np.arange(len(d))
    ax.bar(x - 0.2, [r["ours_ms"] for r in d], 0.4, label="ours", color=ours_c)
    ax.bar(x + 0.2, [r["scipy_ms"] for r in d], 0.4, label="scipy (Qhull)", color=peer_c)
    ax.set_xticks(x, [f"{r['points']:,}" for r in d])
    ax.set_yscale("log")
    ax.set_xlabel("Monte-Carlo points")
    ax.set_ylabel("ms (median)")
    ax.set_title("3-D Delaunay")
    ax.legend()

    ax = axes[0, 1]
    a = report["apsp"]
    x = np.arange(len(a))
    bars = [("fw_ms", "ours FW", ours_c, None), ("scipy_fw_ms", "scipy FW", peer_c, None),
            ("dijkstra_ms", "ours Dijkstra", ours_c, "//"),
            ("scipy_dijkstra_ms", "scipy Dijkstra", peer_c, "//")]
    for k, (key, label, color, hatch) in enumerate(bars):
        ax.bar(x + (k - 1.5) * 0.2, [r[key] for r in a], 0.2, label=label, color=color,
               hatch=hatch, edgecolor="white")
    ax.set_xticks(x, [f"{r['n']:,}" for r in a])
    ax.set_yscale("log")
    ax.set_xlabel("roadmap nodes")
    ax.set_ylabel("ms (median)")
    ax.set_title("All-pairs shortest paths")
    ax.legend(fontsize=8)

    blocks = {b["kind"]: b["stats"] for b in report["planner_summary"]}
    colors = [ours_c, "#2ca02c", "#d62728", "#9467bd"]
    ax = axes[1, 0]
    x = np.arange(2)
    for k, n in enumerate(PLANNERS):
        ax.bar(x + (k - 1.5) * 0.2, [blocks[kind][n]["median_ms"] for kind in ("uniform", "hard")],
               0.2, label=n, color=colors[k])
        if n != "ours":
            ax.scatter(x + (k - 1.5) * 0.2,
                       [blocks[kind][n]["native_median_ms"] for kind in ("uniform", "hard")],
                       marker="_", s=300, color="black", zorder=3,
                       label="OMPL, checks at our per-state cost" if k == 1 else None)
    ax.set_xticks(x, ["uniform queries", "hard queries"])
    ax.set_yscale("log")
    ax.set_ylabel("ms per query (median, incl. simplification)")
    ax.set_title("Query time")
    low, high = ax.get_ylim()
    ax.set_ylim(min(low, 0.1), high * 30)
    ax.legend(fontsize=8, ncol=3, loc="upper center")

    ax = axes[1, 1]
    for k, n in enumerate(PLANNERS):
        ax.bar(x + (k - 1.5) * 0.2,
               [blocks[kind][n]["cartesian_cm"] for kind in ("uniform", "hard")], 0.2,
               label=n, color=colors[k])
    ax.set_xticks(x, [f"uniform ({blocks['uniform']['ours']['common']} solved by all)",
                      f"hard ({blocks['hard']['ours']['common']} solved by all)"])
    ax.set_ylabel("mean end-effector path length (cm)")
    ax.set_title("Path length (Cartesian)")
    ax.legend(fontsize=8)

    m = report["machine"]
    fig.suptitle(f"armplan vs scipy / OMPL, paper scene ({m['cores']}-core shared VM, "
                 f"{m['date'][:10]})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def publish(tables, results_md):
    begin, end = "<!-- tables:begin -->", "<!-- tables:end -->"
    text = open(results_md).read() if os.path.exists(results_md) else f"{begin}\n{end}\n"
    if begin not in text:
        text += f"\n{begin}\n{end}\n"
    text = re.sub(re.escape(begin) + ".*?" + re.escape(end),
                  lambda _: f"{begin}\n{tables}{end}", text, flags=re.S)
    with open(results_md, "w") as f:
        f.write(text)


def main():
    args = parse_args()
    res = args.results
    if args.render_only:
        with open(os.path.join(res, "summary.json")) as f:
            render(json.load(f), res, args.publish)
        return
    meta = json.load(open(os.path.join(res, "meta.json")))
    arm = Arm(meta["scene"])
    t0 = time.perf_counter()
    report = {"machine": machine_info(), "command": args.command, "time_limit": args.time_limit,
              "meta": {k: meta[k] for k in ("scene", "roadmap", "threads", "export_s")}}
    report["checks"] = model_checks(arm, res, meta)
    ours = Ours(args.exe, res)
    try:
        report["delaunay"] = compare_delaunay(ours, res, meta, args.rounds)
        report["apsp"] = compare_apsp(ours, res, meta, args.rounds)
        report["planners"] = compare_planners(ours, arm, res, meta, args)
    finally:
        ours.close()
    report["planner_summary"] = planner_summary(report["planners"])
    report["machine"]["load_avg_end"] = os.getloadavg()
    report["compare_s"] = time.perf_counter() - t0
    with open(os.path.join(res, "summary.json"), "w") as f:
        json.dump(report, f, indent=1, default=float)
    render(report, res, args.publish)
    log(f"compare: done in {report['compare_s']:.0f} s; results in {res}")


def add_penetrations(report):
    """For each path that failed the dense re-check, the deepest penetration found at a
    finer step (0.0005 rad), in cm."""
    arm = Arm(report["meta"]["scene"])
    for recs in report["planners"]["records"].values():
        for rec in recs:
            if rec["found"] and not rec["recheck_ok"] and "penetration_cm" not in rec:
                w = np.asarray(rec["waypoints"])
                worst = np.inf
                for qa, qb in zip(w[:-1], w[1:]):
                    n = max(1, int(np.ceil(np.abs(qb - qa).max() / 0.0005)))
                    worst = min(worst, float(arm.clearance(qa + np.outer(np.arange(n + 1) / n,
                                                                          qb - qa)).min()))
                rec["penetration_cm"] = max(0.0, -worst)


def render(report, res, publish_too):
    add_penetrations(report)
    report["planner_summary"] = planner_summary(report["planners"])
    tables = render_tables(report)
    with open(os.path.join(res, "tables.md"), "w") as f:
        f.write(tables)
    plot(report, os.path.join(res, "peers.png"))
    if publish_too:
        plot(report, os.path.join(HERE, "peers.png"))
        publish(tables, os.path.join(HERE, "RESULTS.md"))
    print(tables)


if __name__ == "__main__":
    main()
    # OMPL's nanobind module reports its objects as leaked at interpreter exit (harmless,
    # but dozens of lines): leave without the interpreter's teardown.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
