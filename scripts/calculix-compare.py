#!/usr/bin/env python3
"""Independent check of the perforated wheel's 3D modal analysis with CalculiX.

Reads the whole-wheel mesh a `quietwheel-master perforated-modal --out DIR` run wrote
(DIR/wheel.vtk: 15-node quadratic wedges, VTK type 26, whose node order is CalculiX's
C3D15 order), writes it as a CalculiX input deck with the bore clamped (the nodes at the
smallest radius) and the same steel, runs `ccx` on one thread (`*FREQUENCY`, its Lanczos
eigen-solver on the whole wheel, no cyclic symmetry), and prints the two spectra side by
side with the wall-clock times.

Usage: scripts/calculix-compare.py DIR [--modes N] [--threads T]
Needs `ccx` (Debian package calculix-ccx) on the PATH.
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import time

# quietwheel's Material::steel().
YOUNGS_MODULUS = 2.1e11
POISSON_RATIO = 0.3
DENSITY = 7850.0
VTK_QUADRATIC_WEDGE = 26


def read_vtk(path):
    """Points and 15-node wedge cells of a legacy ASCII VTK unstructured grid."""
    with open(path) as f:
        tokens = f.read().split("\n")
    i = 0
    points, cells, types = [], [], []
    while i < len(tokens):
        line = tokens[i].split()
        if line and line[0] == "POINTS":
            count = int(line[1])
            for k in range(count):
                points.append([float(v) for v in tokens[i + 1 + k].split()])
            i += count
        elif line and line[0] == "CELLS":
            count = int(line[1])
            for k in range(count):
                values = [int(v) for v in tokens[i + 1 + k].split()]
                cells.append(values[1:])
            i += count
        elif line and line[0] == "CELL_TYPES":
            count = int(line[1])
            types = [int(tokens[i + 1 + k]) for k in range(count)]
            i += count
            break
        i += 1
    if any(t != VTK_QUADRATIC_WEDGE for t in types) or any(len(c) != 15 for c in cells):
        sys.exit(f"{path}: expected only 15-node quadratic wedges")
    return points, cells


def write_deck(path, points, cells, modes):
    radius = [math.hypot(p[0], p[1]) for p in points]
    bore = min(radius)
    clamped = [n + 1 for n, r in enumerate(radius) if r < bore + 1e-7]
    with open(path, "w") as f:
        f.write("*NODE, NSET=NALL\n")
        for n, p in enumerate(points):
            f.write(f"{n + 1}, {p[0]:.12e}, {p[1]:.12e}, {p[2]:.12e}\n")
        f.write("*ELEMENT, TYPE=C3D15, ELSET=EALL\n")
        for e, c in enumerate(cells):
            nodes = [str(n + 1) for n in c]
            # At most 16 entries per line: the element number and 10 nodes, then 5.
            f.write(f"{e + 1}, " + ", ".join(nodes[:10]) + ",\n" + ", ".join(nodes[10:]) + "\n")
        f.write("*NSET, NSET=BORE\n")
        for k in range(0, len(clamped), 16):
            f.write(", ".join(str(n) for n in clamped[k:k + 16]) + "\n")
        f.write("*BOUNDARY\nBORE, 1, 3\n")
        f.write("*MATERIAL, NAME=STEEL\n*ELASTIC\n")
        f.write(f"{YOUNGS_MODULUS:.6e}, {POISSON_RATIO}\n*DENSITY\n{DENSITY}\n")
        f.write("*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n")
        f.write(f"*STEP\n*FREQUENCY\n{modes}\n*END STEP\n")
    return len(clamped)


def read_eigenvalues(path):
    """Frequencies [Hz] from the .dat file's eigenvalue table."""
    frequencies = []
    with open(path) as f:
        text = f.read()
    table = text.split("E I G E N V A L U E   O U T P U T", 1)
    if len(table) < 2:
        sys.exit(f"{path}: no eigenvalue output")
    for line in table[1].splitlines():
        fields = line.split()
        if len(fields) == 5 and re.fullmatch(r"\d+", fields[0]):
            frequencies.append(float(fields[3]))
        elif frequencies and not fields:
            break
    return frequencies


def ours(directory):
    frequencies = []
    with open(os.path.join(directory, "modes.csv")) as f:
        for row in csv.DictReader(f):
            frequencies += [float(row["frequency_hz"])] * int(row["multiplicity"])
    with open(os.path.join(directory, "modes.json")) as f:
        summary = json.load(f)
    return sorted(frequencies), summary


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("directory")
    parser.add_argument("--modes", type=int, help="eigenvalues asked of ccx (default: ours + 4)")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    frequencies, summary = ours(args.directory)
    points, cells = read_vtk(os.path.join(args.directory, "wheel.vtk"))
    modes = args.modes or len(frequencies) + 4
    work = os.path.join(args.directory, "calculix")
    os.makedirs(work, exist_ok=True)
    clamped = write_deck(os.path.join(work, "wheel.inp"), points, cells, modes)
    environment = dict(os.environ, OMP_NUM_THREADS=str(args.threads),
                       CCX_NPROC_EQUATION_SOLVER=str(args.threads))
    started = time.perf_counter()
    subprocess.run(["ccx", "-i", "wheel"], cwd=work, env=environment, check=True,
                   stdout=open(os.path.join(work, "ccx.log"), "w"), stderr=subprocess.STDOUT)
    elapsed = time.perf_counter() - started
    theirs = read_eigenvalues(os.path.join(work, "wheel.dat"))
    timings = summary["timings_ms"]
    solve = sum(timings[k] for k in ("element_matrices", "assembly", "factorization", "lanczos"))
    unknowns = 3 * (len(points) - clamped)
    print(f"mesh: {len(cells)} wedges, {len(points)} nodes, {unknowns} unknowns (whole wheel), "
          f"{clamped} clamped nodes")
    print(f"quietwheel: {len(frequencies)} modes, solve {solve / 1e3:.2f} s "
          f"({summary['mesh']['sectors']} sectors)")
    print(f"CalculiX:   {len(theirs)} modes, {elapsed:.2f} s wall clock "
          f"({args.threads} thread(s), whole wheel)")
    print(f"time ratio CalculiX / quietwheel: {elapsed / (solve / 1e3):.1f}")
    print("mode,quietwheel_hz,calculix_hz,difference_percent")
    worst = 0.0
    for i, (a, b) in enumerate(zip(frequencies, theirs)):
        difference = 100.0 * (a / b - 1.0)
        worst = max(worst, abs(difference))
        print(f"{i + 1},{a:.4f},{b:.4f},{difference:.5f}")
    print(f"largest difference {worst:.5f} % over {min(len(frequencies), len(theirs))} modes")


if __name__ == "__main__":
    main()
