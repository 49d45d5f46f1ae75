#!/usr/bin/env python3
"""The results table (markdown) from run_ompl.py's and run_armplan.py's JSON files.

    python report.py --ompl ompl.json [--armplan armplan.json] --problems DIR --out RESULTS.md

One row per robot x family: problems; OMPL solved / verified (dense re-check) / median
time (solve + simplify, and solve alone) / median joint length; armplan solved / verified
/ median new-scene time / median prepared time (server timing_us.total, and client wall)
/ median joint length. Medians are over the solved problems.
"""

import argparse
import datetime
import glob
import json
import os
import platform
import statistics

from generate import FAMILIES


def med(xs, scale=1.0, fmt="{:.1f}"):
    xs = [x for x in xs if x is not None]
    return fmt.format(statistics.median(xs) * scale) if xs else "-"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ompl", required=True)
    p.add_argument("--armplan")
    p.add_argument("--problems", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--command", default="")
    args = p.parse_args()
    ompl = json.load(open(args.ompl))
    arm = json.load(open(args.armplan)) if args.armplan and os.path.exists(args.armplan) else None
    problems = [json.load(open(f)) for f in sorted(glob.glob(os.path.join(args.problems, "*.json")))]
    groups = sorted({(pr["robot"], pr["family"]) for pr in problems},
                    key=lambda g: (g[0], FAMILIES.index(g[1])))

    def rows_of(data, robot, family):
        return [r for r in (data or {}).get("rows", []) if r["robot"] == robot and r["family"] == family]

    lines = [f"# MBM-style benchmark: OMPL RRT-Connect and armplan", "",
             f"Generated {datetime.datetime.now().isoformat(timespec='seconds')} by "
             f"`{args.command or 'report.py'}` on {platform.node()} "
             f"({os.cpu_count()} CPUs, Python {platform.python_version()}).", "",
             f"OMPL: {ompl['meta']['planner']}, time limit {ompl['meta']['time_limit_s']} s, "
             f"motion resolution {ompl['meta']['resolution']} rad (L2), seed {ompl['meta']['seed']}. "
             "Verified: the path passes the dense re-check (0.005 rad per joint, robot.py). "
             "Times are medians over the solved problems; lengths are joint-space (rad).", ""]
    if arm is None:
        lines += ["armplan: not run.", ""]
    elif "skipped" in arm:
        lines += [f"armplan: skipped ({arm['skipped']}).", ""]
    else:
        m = arm["meta"]
        lines += [f"armplan: {m['exe']}, {m['repeats']} prepared repeats, timeout_ms "
                  f"{m['timeout_ms']}, roadmap samples {m['samples'] or 'service default'}. "
                  "New scene = POST /v1/scenes until ready + the first plan (client wall); "
                  "prepared = the same plan again (median of server timing_us.total; client wall).", ""]
    head = ("| robot | family | problems | direct | OMPL solved | OMPL verified | OMPL time ms "
            "(solve) | OMPL length |")
    sep = "|---|---|---:|---:|---:|---:|---:|---:|"
    if arm and "rows" in arm:
        head += (" armplan solved | armplan verified | armplan new scene s | armplan prepared "
                 "us (wall us) | armplan length |")
        sep += "---:|---:|---:|---:|---:|"
    lines += [head, sep]
    totals = {"n": 0, "os": 0, "ov": 0, "as": 0, "av": 0}
    for robot, family in groups:
        probs = [pr for pr in problems if pr["robot"] == robot and pr["family"] == family]
        o = rows_of(ompl, robot, family)
        ok = [r for r in o if r["found"]]
        line = (f"| {robot} | {family} | {len(probs)} | {sum(pr['direct_valid'] for pr in probs)} "
                f"| {len(ok)} | {sum(bool(r.get('verified')) for r in ok)} "
                f"| {med([r['time_s'] for r in ok], 1e3, '{:.0f}')} "
                f"({med([r['solve_s'] for r in ok], 1e3, '{:.0f}')}) "
                f"| {med([r['joint_length'] for r in ok], 1, '{:.2f}')} |")
        totals["n"] += len(probs)
        totals["os"] += len(ok)
        totals["ov"] += sum(bool(r.get("verified")) for r in ok)
        if arm and "rows" in arm:
            a = rows_of(arm, robot, family)
            aok = [r for r in a if r["found"]]
            line += (f" {len(aok)} | {sum(bool(r.get('verified')) for r in aok)} "
                     f"| {med([r.get('new_scene_s') for r in aok], 1, '{:.2f}')} "
                     f"| {med([r.get('prepared_total_us') for r in aok], 1, '{:.0f}')} "
                     f"({med([r.get('prepared_wall_s') for r in aok], 1e6, '{:.0f}')}) "
                     f"| {med([r['joint_length'] for r in aok], 1, '{:.2f}')} |")
            totals["as"] += len(aok)
            totals["av"] += sum(bool(r.get("verified")) for r in aok)
        lines.append(line)
    lines += ["", f"All: {totals['n']} problems; OMPL solved {totals['os']}, verified {totals['ov']}"
              + (f"; armplan solved {totals['as']}, verified {totals['av']}" if arm and "rows" in arm else "")
              + ".", "",
              "`direct`: problems whose straight start-goal motion is already valid (generate.py "
              "avoids them where it can)."]
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
