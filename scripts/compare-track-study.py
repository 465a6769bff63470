#!/usr/bin/env python3
"""Largest change of L_A,R, L_A,Sl, L_A,W and L_A,T over the cases of two `track-study`
tables (table_4_15.csv), e.g. a faster option against the full computation:

    python3 scripts/compare-track-study.py REFERENCE/table_4_15.csv OTHER/table_4_15.csv
"""
import csv
import sys

QUANTITIES = ["lar_dba", "lasl_dba", "law_dba", "lat_dba"]


def cases(path):
    with open(path, newline="") as f:
        return {row["case"]: row for row in csv.DictReader(f)}


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    reference, other = cases(sys.argv[1]), cases(sys.argv[2])
    missing = sorted(set(reference) ^ set(other))
    if missing:
        sys.exit(f"the tables do not hold the same cases: {missing}")
    print("quantity  largest |change| [dB(A)]  case")
    for q in QUANTITIES:
        change, case = max(
            (abs(float(other[c][q]) - float(reference[c][q])), c) for c in reference
        )
        print(f"{q:9} {change:24.4f}  {case}")


if __name__ == "__main__":
    main()
