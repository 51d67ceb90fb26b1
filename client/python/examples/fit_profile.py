#!/usr/bin/env python3
"""Fit an NFW mass to a binned tangential-shear profile (arcsec bins) on the server.

    fit_profile.py [--server 127.0.0.1:50051]
"""
import argparse
import sys

import numpy as np

from anacal_client import Client


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--server", default="127.0.0.1:50051")
    args = ap.parse_args()

    edges = np.geomspace(60.0, 960.0, 6)                      # arcsec
    g_t = np.array([0.060, 0.042, 0.027, 0.016, 0.009])       # a measured profile
    sigma = 0.1 * g_t + 0.002
    with Client(args.server, timeout=300) as client:
        fit = client.fit_profile(edges[:-1], edges[1:], g_t, sigma=sigma, z_lens=0.25, z_source=1.0,
                                 concentration="relation", relation="ishiyama21", rmin_mpc=0.2,
                                 walkers=32, steps=2000, seed=1)
    m = fit["log10_mass"]  # a FitResult: the CLI's JSON schema (also fit.log10_mass.median)
    print(f"log10 M200c = {m['median']:.3f} +{m['p84'] - m['median']:.3f} -{m['median'] - m['p16']:.3f}; "
          f"chi2/dof = {fit['chi2_per_dof']:.2f}; usable = {fit['usable']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
