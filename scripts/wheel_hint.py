#!/usr/bin/env python3
"""Does a hint reverse the frontal crank wheel for good? (docs/dep-pendulum.md, the crank wheel)

For each seed, runs examples/wheel/hint-plus.toml and hint-minus.toml (the catalog's
dep-wheel-frontal for 150 s with a +1 or -1 N·m axle torque for 15 s at 60 s), or with
--hint hand examples/wheel/hand-plus.toml and hand-minus.toml (a hand turning the wheel at
+5.7 or -5.7 rad/s for 15 s at 60 s; --gain and --hold change its gain and duration), and
reads the wheel's mean speed from each record: before the hint (40-60 s), in the hint's second
half, after it (80-100 s) and at the end (100-150 s), where it counts as turning when faster
than 1 rad/s: reversed (against its direction before the hint), kept, or without a rotation. The hint against the rotation is the
one with the opposite sign; the other runs the same hint along it, as a control.
Usage (from the repository root, after cargo build --release):
    scripts/wheel_hint.py [--hint torque|hand] [--kappa 0.45] [--seeds 1-8]
                          [--torque 1.0] [--gain 1.0] [--hold 15] [--bin target/release/somalab]
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile


def speeds(record):
    with open(record, newline="") as f:
        rows = csv.reader(f)
        head = next(rows)
        t, w = head.index("t"), head.index("wheel_speed")
        return [(float(r[t]), float(r[w])) for r in rows]


def mean(s, a, b):
    v = [w for t, w in s if a <= t < b]
    return sum(v) / len(v)


def scenario_file(tmp, name, values):
    """The example file with its hint's size and end replaced, written into tmp."""
    with open(os.path.join("examples", "wheel", f"{name}.toml")) as f:
        lines = f.read().splitlines()
    lines = [values.get(line.strip(), line) for line in lines]
    path = os.path.join(tmp, f"{name}.toml")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kappa", type=float, default=0.45)
    ap.add_argument("--seeds", default="1-8", help="first-last")
    ap.add_argument("--hint", choices=("torque", "hand"), default="torque")
    ap.add_argument("--torque", type=float, default=1.0, help="torque hint, N·m")
    ap.add_argument("--gain", type=float, default=1.0, help="hand's gain, N·m·s/rad")
    ap.add_argument("--hold", type=float, default=15.0, help="how long the hint lasts, s")
    ap.add_argument("--bin", default="target/release/somalab")
    a = ap.parse_args()
    first, last = (int(x) for x in a.seeds.split("-"))
    if a.hint == "torque":
        what = f"{a.torque:g} N·m for {a.hold:g} s at 60 s"
        values = {"value = 1.0": f"value = {a.torque!r}", "value = -1.0": f"value = {-a.torque!r}"}
        unit = "N·m"
    else:
        what = f"a hand at 5.7 rad/s, gain {a.gain:g} N·m·s/rad, for {a.hold:g} s at 60 s"
        values = {"value = 1.0": f"value = {a.gain!r}"}
        unit = "× 5.7 rad/s"
    values["at = 75.0"] = f"at = {60.0 + a.hold!r}"
    values["hint_duration = 15.0"] = f"hint_duration = {a.hold!r}"
    print(f"frontal wheel, kappa = {a.kappa}, {what} (mean speeds in rad/s)")
    print("| seed | before | hint | during | after (80-100 s) | end (100-150 s) | at the end |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    prefix = "hint" if a.hint == "torque" else "hand"
    tally = {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(first, last + 1):
            for name, sign in (("plus", 1.0), ("minus", -1.0)):
                out = os.path.join(tmp, f"{name}-{seed}")
                scenario = scenario_file(tmp, f"{prefix}-{name}", values)
                subprocess.run(
                    [a.bin, "run", scenario, "--quiet", "--out", out,
                     "--set", f"run.seed={seed}", "--set", f"brain.kappa={a.kappa}"],
                    check=True, stdout=subprocess.DEVNULL)
                s = speeds(os.path.join(out, "record.csv"))
                before = mean(s, 40, 60)
                if abs(before) < 0.3:
                    hint = "(still)"
                else:
                    hint = "against" if sign * before < 0 else "along"
                end = mean(s, 100, 150)
                if abs(end) <= 1.0:
                    state = "no rotation"
                elif abs(before) < 0.3:
                    state = "turning"
                else:
                    state = "reversed" if end * before < 0 else "kept"
                tally.setdefault(hint, []).append(state)
                during = mean(s, 60.0 + a.hold / 2, 60.0 + a.hold)
                print(f"| {seed} | {before:+.2f} | {sign:+.0f} {unit}, {hint} | {during:+.2f} "
                      f"| {mean(s, 80, 100):+.2f} "
                      f"| {end:+.2f} | {state} |")
    for hint, states in sorted(tally.items()):
        counts = ", ".join(f"{states.count(k)} {k}" for k in sorted(set(states)))
        print(f"hint {hint}: {counts} (of {len(states)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
