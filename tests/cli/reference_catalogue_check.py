"""End-to-end agreement of an anacal-cli catalogue (FITS) with an AnaCal 0.7.1 reference catalogue.

Usage: reference_catalogue_check.py OURS.fits anacal_catalog.csv anacal_summary.json
Rule (tests/data/reference/README.md): the same detections (matched on the nearest pixel of
(y, x)), every fpfs_* column of the reference within rel 1e-6 or abs 1e-9 on every matched row,
and the catalogue's shear estimate sum(w e) / sum(dw/dg e + w de/dg) within 1e-6 of AnaCal's.
Prints one summary line (last line) and exits 1 on any disagreement."""
import json
import sys

import numpy as np
from astropy.table import Table


def pixel_keys(table):
    return [(int(np.rint(y)), int(np.rint(x))) for y, x in zip(np.asarray(table["y"], float), np.asarray(table["x"], float))]


def main(ours_path, reference_csv, summary_path):
    ours = Table.read(ours_path)
    ref = Table.read(reference_csv, format="ascii.csv")
    with open(summary_path) as f:
        summary = json.load(f)
    columns = [c for c in ref.colnames if c.startswith("fpfs_")]
    absent = [c for c in ["x", "y", *columns] if c not in ours.colnames]
    if absent:
        print(f"FAIL: catalogue lacks columns {absent}")
        return 1
    ours_row = {k: i for i, k in enumerate(pixel_keys(ours))}
    ref_keys = pixel_keys(ref)
    if len(ours_row) != len(ours) or len(set(ref_keys)) != len(ref):
        print("FAIL: two detections share a pixel; matching is ambiguous")
        return 1
    matched = [(ours_row[k], j) for j, k in enumerate(ref_keys) if k in ours_row]
    failures = []
    if len(matched) != len(ref) or len(ours) != len(ref):
        failures.append(f"detections differ: ours {len(ours)}, AnaCal {len(ref)}, matched {len(matched)}")
    mine = np.array([i for i, _ in matched], dtype=int)
    theirs = np.array([j for _, j in matched], dtype=int)
    worst = 0.0
    for c in columns:
        a = np.asarray(ours[c], float)[mine]
        b = np.asarray(ref[c], float)[theirs]
        ratio = np.abs(a - b) / np.maximum(1e-6 * np.abs(b), 1e-9)
        w = float(ratio.max()) if ratio.size else 0.0
        worst = max(worst, w)
        if not np.all(ratio <= 1.0):
            failures.append(f"column {c}: worst difference {w:.3g} x tolerance")
    weight = np.asarray(ours["fpfs_w"], float)
    shears = []
    for k in (1, 2):
        e = np.asarray(ours[f"fpfs_e{k}"], float)
        response = np.asarray(ours[f"fpfs_dw_dg{k}"], float) * e + weight * np.asarray(ours[f"fpfs_de{k}_dg{k}"], float)
        g = float(np.sum(weight * e) / np.sum(response))
        g_ref = float(summary[f"g{k}_estimate"])
        shears.append(f"g{k} {g:.9f} (AnaCal {g_ref:.9f})")
        if not abs(g - g_ref) <= 1e-6:
            failures.append(f"g{k}: ours {g:.9f}, AnaCal {g_ref:.9f}")
    for line in failures:
        print("FAIL:", line)
    print(f"{len(matched)} detections matched, worst column {worst:.3g} x tolerance, " + ", ".join(shears))
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
