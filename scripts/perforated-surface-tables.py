#!/usr/bin/env python3
"""Tables of a perforation response surface whose designs were evaluated over several
phase realisations of the contact force (`force.realisations` > 1, e.g.
configs/perforated-straight-8-phases.toml): the mean-power L_A,W (the objective), the
first realisation's L_A,W (the one-signal surface of the thesis's method), the range over
the realisations, and the difference from the unperforated base wheel.

Usage:
    scripts/perforated-surface-tables.py RUN_DIR BASE_NOISE_DIR [--pair X1:R1]

RUN_DIR is the response-surface run directory (its evaluations.csv), one layer swept;
BASE_NOISE_DIR a `quietwheel-master perforated-noise --scheme none` report of the same
base wheel with the same [force] options (its noise.json gives the base's mean and
per-realisation L_A,W). Prints Markdown tables, rows R_1 descending, columns X_1 in m.
Only the Python standard library is used.
"""

import csv
import json
import math
import re
import statistics
import sys
from pathlib import Path


# The one-layer X band of Table 3.1: the X1 gene is the position 0..1 within it.
X_BAND = (0.2, 0.4)


def read_designs(run_dir: Path, a: str, b: str):
    designs = {}
    with open(run_dir / "evaluations.csv", newline="") as f:
        for row in csv.DictReader(f):
            key = (float(row[a]), float(row[b]))
            if row["status"] != "feasible":
                designs[key] = None
                continue
            diagnostics = dict(json.loads(row["diagnostics"]))
            seeds = sorted(
                (int(m.group(1)), v)
                for k, v in diagnostics.items()
                if (m := re.fullmatch(r"law_dba_seed(\d+)", k))
            )
            designs[key] = {
                "mean": float(row["law_dba"]),
                "seeds": [v for _, v in seeds],
                "margin": float(row["fatigue_margin"]),
            }
    return designs


def table(title, xs, rs, value, digits=2):
    lines = [f"**{title}**", ""]
    lines.append("| R_1 \\ X_1 [m] | " + " | ".join(f"{x:.3f}" for x in xs) + " |")
    lines.append("|---" * (len(xs) + 1) + "|")
    for r in sorted(rs, reverse=True):
        cells = []
        for x in xs:
            v = value(x, r)
            cells.append("-" if v is None else f"{v:.{digits}f}")
        lines.append(f"| {r:.4f} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main():
    args = sys.argv[1:]
    pair = "X1:R1"
    if "--pair" in args:
        i = args.index("--pair")
        pair = args[i + 1]
        del args[i : i + 2]
    if len(args) != 2:
        sys.exit(__doc__)
    run_dir, base_dir = Path(args[0]), Path(args[1])
    a, b = pair.split(":")
    designs = read_designs(run_dir, a, b)
    base = json.loads((base_dir / "noise.json").read_text())
    base_mean = base["law_dba"]
    base_seeds = base.get("law_dba_by_realisation", [base_mean])
    lo, hi = X_BAND
    positions = sorted({k[0] for k in designs})
    radii = sorted({k[1] for k in designs})
    xs = [lo + p * (hi - lo) for p in positions]
    by_x = dict(zip(xs, positions))

    def get(x, r):
        return designs.get((by_x[x], r))

    def field(name):
        def value(x, r):
            d = get(x, r)
            if d is None:
                return None
            if name == "mean":
                return d["mean"]
            if name == "seed1":
                return d["seeds"][0]
            if name == "range":
                return max(d["seeds"]) - min(d["seeds"])
            if name == "delta_mean":
                return d["mean"] - base_mean
            if name == "delta_seed1":
                return d["seeds"][0] - base_seeds[0]
            if name == "margin":
                return d["margin"]
            raise KeyError(name)

        return value

    feasible = [(k, d) for k, d in designs.items() if d is not None]
    print(
        f"{len(designs)} designs, {len(feasible)} feasible; base wheel L_A,W "
        f"{base_mean:.2f} dB(A) (mean power of {len(base_seeds)} realisations), "
        f"first realisation {base_seeds[0]:.2f}\n"
    )
    for name, title in [
        ("mean", "L_A,W of the mean band powers [dB(A)]"),
        ("delta_mean", "Mean-power L_A,W minus the base wheel's [dB(A)]"),
        ("seed1", "First realisation's L_A,W (the one-signal surface) [dB(A)]"),
        ("range", "Range of L_A,W over the realisations [dB(A)]"),
        ("margin", "EN 13979-1 margin"),
    ]:
        print(table(title, xs, radii, field(name)))
    for name, label in [("mean", "mean power"), ("seed1", "first realisation")]:
        v = field(name)
        cells = [(v(x, r), x, r) for x in xs for r in radii if v(x, r) is not None]
        best = min(cells)
        base_value = base_mean if name == "mean" else base_seeds[0]
        quieter = sum(1 for c in cells if c[0] < base_value)
        print(
            f"{label}: minimum {best[0]:.2f} dB(A) at (X_1, R_1) = ({best[1]:.3f}, "
            f"{best[2]:.4f}) m, {best[0] - base_value:+.2f} against the base; "
            f"{quieter} of {len(cells)} feasible cells below the base"
        )
    ranges = [max(d["seeds"]) - min(d["seeds"]) for _, d in feasible]
    spreads = [statistics.stdev(d["seeds"]) for _, d in feasible if len(d["seeds"]) > 1]
    if spreads:
        n = len(feasible[0][1]["seeds"])
        print(
            f"over the realisations: range median {statistics.median(ranges):.2f}, "
            f"largest {max(ranges):.2f} dB(A); standard deviation of one realisation "
            f"median {statistics.median(spreads):.2f} dB(A), so about "
            f"{statistics.median(spreads) / math.sqrt(n):.2f} dB(A) for the mean of {n}"
        )


if __name__ == "__main__":
    main()
