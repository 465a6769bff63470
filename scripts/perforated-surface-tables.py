#!/usr/bin/env python3
"""Tables of a perforation response surface whose designs were evaluated over several
phase realisations of the contact force (`force.realisations` > 1, e.g.
configs/perforated-straight-own-force.toml): the mean-power L_A,W (the objective), the
range over the realisations, the difference from the unperforated base wheel, the
fatigue margin, and, for a run with `coupling = "each_design"`, the same under the base
wheel's force (its mean, and its first realisation: the thesis's one-signal surface).

Usage:
    scripts/perforated-surface-tables.py RUN_DIR BASE_NOISE_DIR [BASE_FIXED_NOISE_DIR]

RUN_DIR is the response-surface run directory (its evaluations.csv), one layer swept
over X1 and R1. BASE_NOISE_DIR is a `quietwheel-master perforated-noise --scheme none`
report of the same base wheel with the run's [modal] and [force] options (its noise.json
gives the base's objective and, with each design's own force, its L_A,W under the base
wheel's force); BASE_FIXED_NOISE_DIR the same with `coupling = "base_wheel"` (the base's
first realisation under its own force, for the one-signal surface). Prints Markdown
tables, rows R_1 descending, columns X_1 in m. Only the Python standard library is used.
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


def read_designs(run_dir: Path):
    designs = {}
    with open(run_dir / "evaluations.csv", newline="") as f:
        for row in csv.DictReader(f):
            key = (float(row["X1"]), float(row["R1"]))
            if row["status"] != "feasible":
                designs[key] = None
                continue
            diagnostics = dict(json.loads(row["diagnostics"]))
            seeds = sorted(
                (int(m.group(1)), v)
                for k, v in diagnostics.items()
                if (m := re.fullmatch(r"law_dba_seed(\d+)", k))
            )
            fixed_first = [
                v
                for k, v in diagnostics.items()
                if re.fullmatch(r"law_dba_base_wheel_force_seed\d+", k)
            ]
            designs[key] = {
                "mean": float(row["law_dba"]),
                "seeds": [v for _, v in seeds],
                "margin": float(row["fatigue_margin"]),
                "fixed_mean": diagnostics.get("law_dba_base_wheel_force"),
                "fixed_first": fixed_first[0] if fixed_first else None,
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
    if len(args) not in (2, 3):
        sys.exit(__doc__)
    run_dir, base_dir = Path(args[0]), Path(args[1])
    designs = read_designs(run_dir)
    base = json.loads((base_dir / "noise.json").read_text())
    base_value = {
        "mean": base["law_dba"],
        "fixed_mean": base.get("law_dba_base_wheel_force"),
        "fixed_first": None,
    }
    if len(args) == 3:
        fixed = json.loads((Path(args[2]) / "noise.json").read_text())
        base_value["fixed_first"] = fixed["law_dba_by_realisation"][0]
    lo, hi = X_BAND
    positions = sorted({k[0] for k in designs})
    radii = sorted({k[1] for k in designs})
    xs = [lo + p * (hi - lo) for p in positions]
    by_x = dict(zip(xs, positions))

    def field(name, relative=False):
        def value(x, r):
            d = designs.get((by_x[x], r))
            if d is None:
                return None
            if name == "range":
                return max(d["seeds"]) - min(d["seeds"])
            v = d[name]
            if v is None:
                return None
            return v - base_value[name] if relative else v

        return value

    feasible = [d for d in designs.values() if d is not None]
    print(
        f"{len(designs)} designs, {len(feasible)} feasible; base wheel: "
        + ", ".join(f"{k} {v:.2f}" for k, v in base_value.items() if v is not None)
        + " dB(A)\n"
    )
    quantities = [("mean", "the run's objective: L_A,W of the mean band powers")]
    if feasible and feasible[0]["fixed_mean"] is not None:
        quantities.append(("fixed_mean", "under the base wheel's force, mean power"))
    if feasible and feasible[0]["fixed_first"] is not None:
        quantities.append(("fixed_first", "under the base wheel's force, first realisation"))
    for name, title in quantities:
        print(table(f"{title} [dB(A)]", xs, radii, field(name)))
        if base_value[name] is not None:
            print(table(f"{title}, minus the base wheel's [dB(A)]", xs, radii, field(name, True)))
    print(table("Range of L_A,W over the realisations [dB(A)]", xs, radii, field("range")))
    print(table("EN 13979-1 margin", xs, radii, field("margin")))
    for name, title in quantities:
        v = field(name)
        cells = [(v(x, r), x, r) for x in xs for r in radii if v(x, r) is not None]
        best = min(cells)
        line = (
            f"{title}: minimum {best[0]:.2f} dB(A) at (X_1, R_1) = ({best[1]:.3f}, "
            f"{best[2]:.4f}) m"
        )
        if base_value[name] is not None:
            quieter = sum(1 for c in cells if c[0] < base_value[name])
            line += (
                f", {best[0] - base_value[name]:+.2f} against the base; {quieter} of "
                f"{len(cells)} feasible cells below the base"
            )
        print(line)
    ranges = [max(d["seeds"]) - min(d["seeds"]) for d in feasible]
    spreads = [statistics.stdev(d["seeds"]) for d in feasible if len(d["seeds"]) > 1]
    if spreads:
        n = len(feasible[0]["seeds"])
        print(
            f"over the realisations: range median {statistics.median(ranges):.2f}, "
            f"largest {max(ranges):.2f} dB(A); standard deviation of one realisation "
            f"median {statistics.median(spreads):.2f} dB(A), so about "
            f"{statistics.median(spreads) / math.sqrt(n):.2f} dB(A) for the mean of {n}"
        )


if __name__ == "__main__":
    main()
