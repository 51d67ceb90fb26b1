#!/usr/bin/env bash
# anacal-cli measure, end to end (CLI options -> FITS catalogue), agrees with AnaCal 0.7.1 on the
# five reference datasets of tests/data/reference/fpfs: the same detections, every fpfs_* column
# within rel 1e-6 / abs 1e-9 and the shear within 1e-6 (rule in reference_catalogue_check.py).
# The core-level comparison is tests/core/fpfs/reference_test.cpp; this one covers the CLI path.
set -u
cli=${ANACAL_CLI:?}; ref=${ANACAL_REFERENCE_DIR:?}/fpfs
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
py=/usr/bin/python3; passed=0; failed=0
# mask/ and stars/ (MASKS_AND_PSF.md): the isolated_exp image and noise with a pixel mask or bright-star
# discs zeroed in both (anacal.mask semantics, --mask / --star-catalog).
for ds in isolated_exp isolated_exp_noiseless no_renoise mask stars; do
  d=$ref/$ds
  image=$d/image.fits; [[ -f $image ]] || image=$ref/isolated_exp/image.fits
  noise=(--noise-image "$ref/isolated_exp/noise.fits"); [[ $ds == no_renoise ]] && noise=(--no-renoise)
  masking=()
  [[ -f $d/mask.fits ]] && masking+=(--mask "$d/mask.fits")
  [[ -f $d/stars.fits ]] && masking+=(--star-catalog "$d/stars.fits")
  variance=$($py -c "import json,sys; print(json.load(open(sys.argv[1]))['anacal']['noise_variance'])" "$d/meta.json")
  if ! "$cli" measure "$image" --local --psf "$d/psf.fits" "${noise[@]}" --noise-variance "$variance" \
      --pixel-scale 0.2 "${masking[@]}" -o "$work/$ds.fits" >"$work/$ds.log" 2>&1; then
    echo "FAIL $ds: measure failed: $(tail -n 1 "$work/$ds.log")"; failed=$((failed + 1)); continue
  fi
  if out=$($py "$here/reference_catalogue_check.py" "$work/$ds.fits" "$d/anacal_catalog.csv" "$d/anacal_summary.json"); then
    echo "ok $ds: $(tail -n 1 <<<"$out")"; passed=$((passed + 1))
  else
    echo "FAIL $ds:"; sed 's/^/  /' <<<"$out"; failed=$((failed + 1))
  fi
done
# varying_psf (MASKS_AND_PSF.md §4-5): the base image and noise, the average PSF for detection and
# the 3x3 grid for each source's measurement; also every psf_cell equals AnaCal's drawn cell.
d=$ref/varying_psf
if ! "$cli" measure "$ref/isolated_exp/image.fits" --local --psf "$d/psf.fits" --psf-grid "$d/psf_grid.json" \
    --noise-image "$ref/isolated_exp/noise.fits" --noise-variance 0.3549 --pixel-scale 0.2 \
    -o "$work/varying_psf.fits" >"$work/varying_psf.log" 2>&1; then
  echo "FAIL varying_psf: measure failed: $(tail -n 1 "$work/varying_psf.log")"; failed=$((failed + 1))
elif ! out=$($py "$here/reference_catalogue_check.py" "$work/varying_psf.fits" "$d/anacal_catalog.csv" "$d/anacal_summary.json"); then
  echo "FAIL varying_psf:"; sed 's/^/  /' <<<"$out"; failed=$((failed + 1))
elif ! cells=$($py - "$work/varying_psf.fits" "$d/anacal_psf_cell.csv" <<'PY'
import sys
import numpy as np
from astropy.io import fits
from astropy.table import Table
ours = Table.read(sys.argv[1])
ref = Table.read(sys.argv[2], format="ascii.csv")
hdr = fits.getheader(sys.argv[1], 1)
assert ours.colnames[-1] == "psf_cell" and ours["psf_cell"].dtype.kind == "i" and ours["psf_cell"].dtype.itemsize == 4, ours.colnames[-3:]
assert hdr["PSFGNX"] == 3 and hdr["PSFGNY"] == 3 and len(hdr["PSFGCSHA"]) == 64, "PSFG* cards"
want = {(int(r["y"]), int(r["x"])): int(r["cell"]) for r in ref}
bad = [(int(y), int(x)) for y, x, c in zip(ours["y"], ours["x"], ours["psf_cell"]) if want.get((int(round(y)), int(round(x)))) != c]
assert not bad and len(want) == len(ours), f"{len(bad)} cells differ from AnaCal's, e.g. {bad[:3]}"
print(f"{len(ours)} psf_cell values equal AnaCal's")
PY
); then
  echo "FAIL varying_psf: $cells"; failed=$((failed + 1))
else
  echo "ok varying_psf: $(tail -n 1 <<<"$out"); $cells"; passed=$((passed + 1))
fi
echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
