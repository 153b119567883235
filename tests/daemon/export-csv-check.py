#!/usr/bin/env python3
"""`demtrack export-csv` read back by an independent parser (python's csv
module, as pandas users would): a `demtrack sim` recording exported whole
and with --joints; every row has every column, numbers parse, the angle is
the rotation vector's length, flags are known names, and the estimate
follows the truth (the simulated trainee's forearm is tracked).

usage: export-csv-check.py DEMTRACK WORKDIR"""
import csv
import math
import os
import statistics
import subprocess
import sys

KNOWN_FLAGS = {"valid", "tracked", "angular_velocity", "linear_velocity", "limit", "exact",
               "interpolated", "predicted", "held", "decaying", "invalid", "fixed"}


def run(*args):
    r = subprocess.run(args, capture_output=True, text=True, check=False)
    if r.returncode != 0:
        sys.exit(f"{' '.join(args)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r.stdout


def main():
    demtrack, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    rec = os.path.join(work, "s.mcap")
    out_csv = os.path.join(work, "s.csv")
    run(demtrack, "sim", "-o", rec, "--duration", "2", "--plan", "two-pose")
    said = run(demtrack, "export-csv", rec, out_csv)
    with open(out_csv, newline="", encoding="ascii") as f:
        rows = list(csv.DictReader(f))
    assert rows, "no rows"
    assert f"{len(rows)} rows" in said, (said, len(rows))
    names = [c[:-len(".flags")] for c in rows[0] if c.endswith(".flags")]
    assert "right_forearm" in names and "left_index_proximal" in names, names
    errors = []
    t_prev = -1.0
    for row in rows:
        assert None not in row, "a row with more cells than the header"
        t = float(row["t_s"])
        assert t > t_prev, (t, t_prev)
        t_prev = t
        for n in names:
            r = [float(row[f"{n}.r{a}_deg"]) for a in "xyz"]
            assert abs(math.hypot(*r) - float(row[f"{n}.angle_deg"])) < 1e-5, (n, row)
            for a in "xyz":
                float(row[f"{n}.w{a}_dps"])
            flags = row[f"{n}.flags"].split("|")
            assert set(flags) <= KNOWN_FLAGS, flags
        if "valid" in row["right_forearm.flags"].split("|") and t > 1.0:
            est = [float(row[f"right_forearm.r{a}_deg"]) for a in "xyz"]
            true = [float(row[f"right_forearm.true_r{a}_deg"]) for a in "xyz"]
            errors.append(math.dist(est, true))
    assert errors, "no valid right_forearm rows with truth"
    # Rotation vectors of a tracked elbow: within degrees of the truth.
    assert statistics.median(errors) < 15.0, statistics.median(errors)

    two = os.path.join(work, "two.csv")
    run(demtrack, "export-csv", rec, two, "--joints", "right_wrist,right_forearm")
    with open(two, newline="", encoding="ascii") as f:
        reader = csv.reader(f)
        header = next(reader)
        body = list(reader)
    assert header[:3] == ["t_s", "t_ns", "right_wrist.rx_deg"], header
    assert header[17] == "right_forearm.rx_deg", header
    assert len(body) == len(rows) and all(len(b) == len(header) for b in body)
    print(f"export-csv-check: {len(rows)} rows, {len(names)} joints, median forearm error "
          f"{statistics.median(errors):.2f} deg")


if __name__ == "__main__":
    main()
