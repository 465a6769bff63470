#!/usr/bin/env python3
"""What a track design changes, per case directory of `quietwheel-master track-study`
(or of `noise`): the vertical decay rate's peak between 200 Hz and 4 kHz (the blocked
band below the rail-on-pad resonance), the cut-on above it (the first frequency where
the vertical decay falls below a third of that peak: free waves, the pad no longer
holds the rail), the vertical and lateral decay rates at a few frequencies, and the
lowest vertical decay rate above the cut-on.

    python3 scripts/track-case-summary.py STUDY_DIR/reference STUDY_DIR/design_0 ...
"""
import csv
import sys
from pathlib import Path

AT_HZ = [250, 500, 1000, 2000, 4000]


def columns(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {key: [float(r[key]) for r in rows] for key in rows[0]}


def summary(case):
    decay = columns(Path(case) / "track" / "track_decay.csv")
    f, vertical = decay["frequency_hz"], decay["vertical_db_per_m"]
    band = [i for i, x in enumerate(f) if 200 <= x <= 4000]
    peak = max(band, key=lambda i: vertical[i])
    cut_on = next((i for i in band if i > peak and vertical[i] < vertical[peak] / 3), band[-1])
    above = [i for i in band if i >= cut_on]
    lowest = min(above, key=lambda i: vertical[i])
    at = {int(x): i for i, x in enumerate(f)}
    cells = [f"{vertical[peak]:.1f} at {f[peak]:.0f} Hz", f"{f[cut_on]:.0f} Hz"]
    cells += [
        f"{vertical[at[x]]:.2f} / {decay['lateral_db_per_m'][at[x]]:.2f}" for x in AT_HZ if x in at
    ]
    cells.append(f"{vertical[lowest]:.2f} at {f[lowest]:.0f} Hz")
    return cells


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    header = ["case", "vertical decay peak [dB/m]", "cut-on"]
    header += [f"decay {x} Hz v / l [dB/m]" for x in AT_HZ]
    header.append("lowest vertical decay above the cut-on")
    print("| " + " | ".join(header) + " |")
    print("|---" * len(header) + "|")
    for case in sys.argv[1:]:
        print("| " + " | ".join([Path(case).name] + summary(case)) + " |")


if __name__ == "__main__":
    main()
