#!/usr/bin/env python3
"""The bottle's shaking axis against the slosh model's losses (docs/dep-pendulum.md, the bottle).

Runs dep-bottle-horizontal and dep-bottle-vertical over seeds for each pair of damping ratios,
the slosh modes' (body.slosh_zeta) and the wall and cap contacts' (body.slosh_contact_zeta),
and tabulates the angle between the tip's principal axis and the bottle's axis (the paper:
shaking along the axis, i.e. small angles), with the median over the seeds.
Usage (from the repository root, after cargo build --release):
    scripts/bottle_map.py [--seeds 1-5] [--mode 0.05,0.2,0.5] [--contact 0.456,0.7,1]
                          [--mounts horizontal,vertical] [--set KEY=VALUE ...] [--jobs 2]
                          [--bin target/release/somalab]
"""
import argparse
import concurrent.futures
import json
import os
import statistics
import subprocess
import sys
import tempfile


def angle(bin_, scenario, seed, mode, contact, sets, tmp):
    out = os.path.join(tmp, f"{scenario}-{seed}-{mode}-{contact}")
    args = [bin_, "run", scenario, "--quiet", "--out", out, "--set", f"run.seed={seed}",
            "--set", f"body.slosh_zeta={mode}", "--set", f"body.slosh_contact_zeta={contact}"]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "metrics.json")) as f:
        m = json.load(f)
    return m["tip"]["principal_axis_angle_to_bottle_deg"]["value"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1-5", help="first-last")
    ap.add_argument("--mode", default="0.05,0.2,0.5", help="slosh_zeta values")
    ap.add_argument("--contact", default="0.456,0.7,1", help="slosh_contact_zeta values")
    ap.add_argument("--set", action="append", default=[], help="more overrides, both mounts")
    ap.add_argument("--mounts", default="horizontal,vertical")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--bin", default="target/release/somalab")
    a = ap.parse_args()
    first, last = (int(x) for x in a.seeds.split("-"))
    seeds = range(first, last + 1)
    modes = a.mode.split(",")
    contacts = a.contact.split(",")
    scenarios = [f"dep-bottle-{m}" for m in a.mounts.split(",")]
    with tempfile.TemporaryDirectory() as tmp, \
            concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        jobs = {(sc, s, mo, co): pool.submit(angle, a.bin, sc, s, mo, co, a.set, tmp)
                for sc in scenarios for mo in modes for co in contacts for s in seeds}
        extra = f" ({' '.join(a.set)})" if a.set else ""
        print(f"angle of the tip's principal axis to the bottle's axis, deg, seeds "
              f"{first}-{last}{extra}")
        print("| mount | slosh_zeta | slosh_contact_zeta | per seed | median |")
        print("| --- | --- | --- | --- | --- |")
        for sc in scenarios:
            for mo in modes:
                for co in contacts:
                    v = [jobs[(sc, s, mo, co)].result() for s in seeds]
                    per = ", ".join(f"{x:.0f}" for x in v)
                    print(f"| {sc.split('-')[-1]} | {mo} | {co} | {per} | "
                          f"{statistics.median(v):.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
