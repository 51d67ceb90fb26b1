#!/usr/bin/env python3
"""Simulate a constant-shear field on the server, measure it, and print the recovered shear.

    simulate_and_measure.py [--server 127.0.0.1:50051] [--g 0.02] [--size 1024]
"""
import argparse
import sys

import numpy as np

from anacal_client import Client


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--server", default="127.0.0.1:50051")
    ap.add_argument("--g", type=float, default=0.02)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    with Client(args.server) as client:
        sim = client.simulate_constant_shear(args.g, component=1, size=args.size, seed=args.seed)
        image = sim.data("image")                     # numpy array, read from the streamed FITS bytes
        cat = client.measure(image, psf={"model": "moffat", "fwhm": 0.8, "beta": 2.5}, pixel_scale=0.2)
    # The shear estimator: sum(w e1) / sum(R11), with R11 = dw/dg1 e1 + w de1/dg1 (both parts!).
    w, e1 = np.asarray(cat["fpfs_w"]), np.asarray(cat["fpfs_e1"])
    r11 = np.asarray(cat["fpfs_dw_dg1"]) * e1 + w * np.asarray(cat["fpfs_de1_dg1"])
    print(f"{len(cat)} detections; g1 = {np.sum(w * e1) / np.sum(r11):.5f} (input {args.g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
