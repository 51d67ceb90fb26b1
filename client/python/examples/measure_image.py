#!/usr/bin/env python3
"""Measure one FITS image with a running anacald and save the catalogue.

    measure_image.py image.fits [--server 127.0.0.1:50051] [--server-path] [-o cat.fits]
"""
import argparse
import sys

from anacal_client import AnacalError, Client


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("image")
    ap.add_argument("--server", default="127.0.0.1:50051")
    ap.add_argument("--server-path", action="store_true", help="the server reads the file itself (shared disk)")
    ap.add_argument("--psf-fwhm", type=float, default=None, help="Moffat PSF FWHM in arcsec")
    ap.add_argument("-o", "--output", default=None)
    args = ap.parse_args()

    psf = None if args.psf_fwhm is None else {"model": "moffat", "fwhm": args.psf_fwhm, "beta": 2.5}

    def progress(p):
        print(f"\r{p['stage']}: {p['done']}/{p['total']}", end="", file=sys.stderr)

    try:
        with Client(args.server) as client:
            table = client.measure(args.image, psf=psf, server_path=args.server_path, progress=progress)
    except AnacalError as err:
        print(f"\nfailed: {err}", file=sys.stderr)
        return 1
    s = table.meta["summary"]
    print(f"\n{args.image}: {s['detections']} detections, {s['w_positive']} with w > 0, "
          f"g1 = {s['g1']:.5f}, g2 = {s['g2']:.5f}")
    if args.output:
        table.write(args.output, overwrite=False)  # astropy keeps units; header cards are in table.meta
    return 0


if __name__ == "__main__":
    sys.exit(main())
