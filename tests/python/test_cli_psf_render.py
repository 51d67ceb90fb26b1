"""anacal-cli psf render against the GalSim 2.8.4 PSF stamps (<= 1e-6 of the peak), end to end
through the FITS file the CLI writes. Run with Debian's /usr/bin/python3 (numpy, astropy)."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
from astropy.io import fits

cli = os.environ["ANACAL_CLI"]
ref = os.path.join(os.environ["ANACAL_REFERENCE_DIR"], "galsim")
manifest = json.load(open(os.path.join(ref, "manifest.json")))
passed = failed = 0

with tempfile.TemporaryDirectory() as work:
    for entry in manifest["psf"]:
        out = os.path.join(work, "psf.fits")
        offset = f"{entry['x0'] - 31.5:.12g},{entry['y0'] - 31.5:.12g}"
        args = [cli, "-q", "psf", "render", "--fwhm", str(entry["fwhm"]), "--beta", str(entry["beta"]),
                "--size", str(entry["nx"]), "--pixel-scale", str(manifest["conventions"]["pixel_scale_arcsec"]), "--centre", "geometric",
                f"--offset={offset}", "-o", out, "--overwrite"]
        if entry["method"] == "no_pixel":
            args.append("--no-pixel")
        subprocess.run(args, check=True)
        with fits.open(out, checksum=True) as hdul:
            mine = hdul[0].data.astype(np.float64)
            header = hdul[0].header
        with fits.open(os.path.join(ref, entry["file"])) as hdul:
            theirs = hdul[0].data.astype(np.float64)
        rel = np.max(np.abs(mine - theirs)) / theirs.max()
        ok = mine.shape == theirs.shape and rel <= 1e-6 and header["SHEARCON"] and header["XAXIS"] == "column"
        print(f"{entry['file']}: max |diff| / peak = {rel:.3e} {'ok' if ok else 'FAIL'}")
        passed += ok
        failed += not ok

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
