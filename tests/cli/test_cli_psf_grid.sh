#!/usr/bin/env bash
# anacal-cli measure --psf-grid: a bad PSF grid (layout JSON or its cube) is refused before any
# measurement with a message naming the problem and exit 3; a good one adds the psf_cell column
# (last, int32) and the PSFG* provenance cards; a grid whose every plane is the average PSF gives
# the catalogue of --psf alone (every fpfs_* value); remote, a bad layout is refused before any upload.
# (Agreement with AnaCal on varying_psf is in test_reference_fpfs.sh.)
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs
d=$ref/varying_psf
base=(--local --psf "$d/psf.fits" --noise-image "$ref/isolated_exp/noise.fits" --noise-variance 0.3549 --pixel-scale 0.2)
image=$ref/isolated_exp/image.fits

# Bad grids, made from the reference layout with one thing wrong each.
"$py" - "$d" "$work" "$d/psf.fits" <<'PY'
import json, sys, copy
import numpy as np
from astropy.io import fits
d, work, psf = sys.argv[1:4]
layout = json.load(open(f"{d}/psf_grid.json"))
cube = fits.getdata(f"{d}/psf_grid.fits")
def write(name, change):
    j = copy.deepcopy(layout)
    j["psf_file"] = f"{d}/psf_grid.fits"
    change(j)
    json.dump(j, open(f"{work}/{name}.json", "w"))
write("edges", lambda j: j.update(x_edges=[-0.5, 682.5, 340.5, 1023.5]))
write("count", lambda j: j.update(n_cells_x=2, x_edges=[-0.5, 500, 1023.5]))
write("type", lambda j: j.update(y_edges="many"))
write("missing", lambda j: j.update(psf_file="nowhere.fits"))
bad = cube.copy(); bad[4, 10, 10] = np.nan
fits.PrimaryHDU(bad).writeto(f"{work}/nan.fits")
write("nan", lambda j: j.update(psf_file="nan.fits"))
bad = cube.copy(); bad[2] = -bad[2]
fits.PrimaryHDU(bad).writeto(f"{work}/negative.fits")
write("negative", lambda j: j.update(psf_file="negative.fits"))
fits.PrimaryHDU(cube[:, 16:48, 16:48]).writeto(f"{work}/small.fits")
write("small", lambda j: j.update(psf_file="small.fits"))
# Every plane = the average PSF, the cube named relative to the layout.
avg = fits.getdata(psf).astype(np.float64)
fits.PrimaryHDU(np.stack([avg] * 9)).writeto(f"{work}/same.fits")
write("same", lambda j: j.update(psf_file="same.fits"))
open(f"{work}/broken.json", "w").write('{"psf_file": "x.fits", "n_cells_x": 3,')
PY
for case in "edges:strictly increasing" "count:has 9 planes" "type:\"y_edges\" has the wrong type" \
            "missing:nowhere.fits" "nan:PSF plane 4 has 1 non-finite pixels" "negative:PSF plane 2 must have a positive sum" \
            "small:npix x npix = 64x64" "broken:not valid JSON"; do
  name=${case%%:*}; words=${case#*:}
  check "bad-grid-$name" 3 "$cli" measure "$image" "${base[@]}" --psf-grid "$work/$name.json" -o "$work/x.fits"
  expect_grep "bad-grid-$name-msg" "$words" "$work/err"
done
[[ -e $work/x.fits ]] && fail "a refused grid left a catalogue" || pass
# The catalogue may not replace the grid's cube (named by the layout, relative to it).
cp "$work/same.fits" "$work/cube_copy.fits"
check grid-out-is-cube 3 "$cli" measure "$image" "${base[@]}" --psf-grid "$work/same.json" -o "$work/same.fits" --overwrite
cmp -s "$work/same.fits" "$work/cube_copy.fits" && pass || fail "the cube was overwritten"
# Remote, the CLI reads the layout itself: a bad one is refused before any connection (no server
# here), with --local's message (the remote path proper is test_remote_psf_grid.sh).
check grid-remote-bad-layout 3 "$cli" --server 127.0.0.1:1 measure "$image" --psf-grid "$work/edges.json" -o "$work/x.fits"
expect_grep grid-remote-bad-layout-msg 'strictly increasing' "$work/err"

check grid-same 0 "$cli" measure "$image" "${base[@]}" --psf-grid "$work/same.json" -o "$work/same_cat.fits"
expect_grep grid-note 'PSF grid 3x3 \(same.json\) for each source' "$work/err"
check grid-plain 0 "$cli" measure "$image" "${base[@]}" -o "$work/plain_cat.fits"
pycheck grid-same-equals-plain "
from astropy.io import fits
import numpy as np
a = fits.getdata('$work/same_cat.fits', 1); b = fits.getdata('$work/plain_cat.fits', 1)
h = fits.getheader('$work/same_cat.fits', 1); hp = fits.getheader('$work/plain_cat.fits', 1)
assert list(a.names) == list(b.names) + ['psf_cell'], a.names[-3:]
assert a['psf_cell'].dtype.kind == 'i' and a['psf_cell'].dtype.itemsize == 4
for c in b.names: assert np.array_equal(a[c], b[c], equal_nan=a[c].dtype.kind == 'f'), c  # ra, dec: NaN without a WCS
assert 'psf_cell' not in b.names and 'PSFGRID' not in hp
assert h['PSFGRID'] == 'same.json' and h['PSFGCUBE'] == 'same.fits' and h['PSFGNX'] == 3 and h['PSFGNY'] == 3
import hashlib
assert h['PSFGCSHA'] == hashlib.sha256(open('$work/same.fits', 'rb').read()).hexdigest()
assert h['PSFGJSHA'] == hashlib.sha256(open('$work/same.json', 'rb').read()).hexdigest()
"
check grid-dry-run 0 "$cli" measure "$image" "${base[@]}" --psf-grid "$d/psf_grid.json" --dry-run
expect_grep grid-dry-run-memory 'PSF grid [0-9.]+\)' "$work/out"
finish
