#!/usr/bin/env bash
# anacal-cli measure --psf-grid through a real anacald: the layout JSON is read by the CLI and sent
# typed (anacal.v1 PsfGrid), its cube uploaded or named with --server-path, and the catalogue is
# the one --local writes (every column, psf_cell included, and the PSFG* cards with the same file
# names and SHA-256). Bad grids: exit 3 and --local's message (the layout's problems before any
# upload, the cube's from the server). The dry run's memory estimate counts the grid; a cube
# outside the server's roots is refused by its path policy.
set -u
source "$(dirname "$0")/cli_test_lib.sh"
ref=${ANACAL_REFERENCE_DIR:?}/fpfs
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}
[[ -x $anacald ]] || { echo "anacald not built ($anacald)"; exit 77; }

mkdir -p "$work/root" "$work/here" "$work/outside"
cp "$ref/isolated_exp/image.fits" "$work/root/field.fits"
cp "$ref/varying_psf/psf.fits" "$work/root/psf.fits"
cp "$ref/varying_psf/psf_grid.fits" "$ref/varying_psf/psf_grid.json" "$work/root/"
cp "$ref/varying_psf/psf_grid.fits" "$ref/varying_psf/psf_grid.json" "$work/outside/"
"$py" - "$work" <<'PY'
import json, sys, copy
import numpy as np
from astropy.io import fits
work = sys.argv[1]
layout = json.load(open(f"{work}/root/psf_grid.json"))
cube = fits.getdata(f"{work}/root/psf_grid.fits")
def write(name, change):
    j = copy.deepcopy(layout)
    change(j)
    json.dump(j, open(f"{work}/root/{name}.json", "w"))
write("edges", lambda j: j.update(x_edges=[-0.5, 682.5, 340.5, 1023.5]))
write("count", lambda j: j.update(n_cells_x=2, x_edges=[-0.5, 500, 1023.5]))
write("type", lambda j: j.update(y_edges="many"))
write("missing", lambda j: j.update(psf_file="nowhere.fits"))
bad = cube.copy(); bad[4, 10, 10] = np.nan
fits.PrimaryHDU(bad).writeto(f"{work}/root/nan.fits")
write("nan", lambda j: j.update(psf_file="nan.fits"))
fits.PrimaryHDU(cube[:, 16:48, 16:48]).writeto(f"{work}/root/small.fits")
write("small", lambda j: j.update(psf_file="small.fits"))
PY
"$anacald" --listen 127.0.0.1:0 --port-file "$work/port" --allowed-root "$work/root" --threads 2 \
  --spool-dir "$work/spool" --log-level warn 2>"$work/daemon.log" &
daemon=$!
trap 'kill $daemon 2>/dev/null; wait $daemon 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 100); do [[ -s $work/port ]] && break; sleep 0.1; done
export ANACAL_SERVER=127.0.0.1:$(cat "$work/port")

image=$work/root/field.fits
grid=$work/root/psf_grid.json
opts=(--psf "$work/root/psf.fits" --noise-seed 5 --noise-variance 0.3549 --pixel-scale 0.2 --threads 2)
check local 0 "$cli" measure "$image" --local "${opts[@]}" --psf-grid "$grid" -o "$work/here/local.fits"
check remote-upload 0 "$cli" measure "$image" "${opts[@]}" --psf-grid "$grid" -o "$work/here/upload.fits"
expect_grep remote-note 'PSF grid 3x3 \(psf_grid.json\) for each source' "$work/err"
check remote-server-path 0 "$cli" measure "$image" --server-path "${opts[@]}" --psf-grid "$grid" -o "$work/here/sp.fits"
check plain 0 "$cli" measure "$image" "${opts[@]}" -o "$work/here/plain.fits"
pycheck remote-identical-to-local "
from astropy.io import fits
import numpy as np
a = fits.open('$work/here/local.fits')['CATALOG']
assert a.columns.names[-1] == 'psf_cell' and len(set(a.data['psf_cell'])) > 1, a.columns.names[-3:]
p = fits.open('$work/here/plain.fits')['CATALOG']
assert 'psf_cell' not in p.columns.names
assert not np.array_equal(a.data['fpfs_e1'], p.data['fpfs_e1'])  # the grid is used
for other in ('upload', 'sp'):
    b = fits.open('$work/here/%s.fits' % other)['CATALOG']
    assert a.columns.names == b.columns.names, other
    assert a.data.tobytes() == b.data.tobytes(), other
    for k in ('PSFGRID', 'PSFGJSHA', 'PSFGCUBE', 'PSFGCSHA', 'PSFGNX', 'PSFGNY', 'PSFGRULE', 'PSFGUSE', 'PSFSHA',
              'IMAGESHA'):
        assert a.header[k] == b.header[k], (other, k, a.header[k], b.header[k])
assert a.header['PSFGCUBE'] == 'psf_grid.fits'
"

# Bad grids: the layout refused by the CLI before any upload, the cube by the server; exit 3 and
# the words of --local.
for case in "edges:strictly increasing" "count:has 9 planes" "type:\"y_edges\" has the wrong type" \
            "missing:nowhere.fits" "nan:PSF plane 4 has 1 non-finite pixels" "small:npix x npix = 64x64"; do
  name=${case%%:*}; words=${case#*:}
  check "remote-bad-grid-$name" 3 "$cli" measure "$image" "${opts[@]}" --psf-grid "$work/root/$name.json" -o "$work/here/x.fits"
  expect_grep "remote-bad-grid-$name-msg" "$words" "$work/err"
  check "local-bad-grid-$name" 3 "$cli" measure "$image" --local "${opts[@]}" --psf-grid "$work/root/$name.json" -o "$work/here/x.fits"
  expect_grep "local-bad-grid-$name-msg" "$words" "$work/err"
done
check remote-bad-grid-sp 3 "$cli" measure "$image" --server-path "${opts[@]}" --psf-grid "$work/root/nan.json" -o "$work/here/x.fits"
expect_grep remote-bad-grid-sp-msg 'PSF plane 4 has 1 non-finite pixels' "$work/err"
[[ ! -e $work/here/x.fits ]] && pass || fail "a refused grid left a catalogue"
# The cube goes through the server's path policy.
check cube-outside-roots 3 "$cli" measure "$image" --server-path "${opts[@]}" --psf-grid "$work/outside/psf_grid.json" \
  -o "$work/here/x.fits"
expect_grep cube-outside-roots-msg 'PERMISSION_DENIED.*outside/psf_grid.fits: outside the allowed roots' "$work/err"
# The output may not be the cube (checked by the CLI before any upload).
check out-is-cube 3 "$cli" measure "$image" "${opts[@]}" --psf-grid "$grid" -o "$work/root/psf_grid.fits" --overwrite
cmp -s "$work/root/psf_grid.fits" "$ref/varying_psf/psf_grid.fits" && pass || fail "the cube was overwritten"

# The dry run reads the grid and counts it in the memory estimate.
check dry-grid 0 "$cli" measure "$image" --server-path "${opts[@]}" --psf-grid "$grid" --dry-run
mem_grid=$(sed -nE 's/.*estimated peak memory ([0-9.]+) MB.*/\1/p' "$work/out")
check dry-plain 0 "$cli" measure "$image" --server-path "${opts[@]}" --dry-run
mem_plain=$(sed -nE 's/.*estimated peak memory ([0-9.]+) MB.*/\1/p' "$work/out")
"$py" -c "assert float('$mem_grid') > float('$mem_plain'), ('$mem_grid', '$mem_plain')" && pass ||
  fail "dry run: the grid's memory is not counted ($mem_grid vs $mem_plain MB)"
check dry-bad-grid 3 "$cli" measure "$image" --server-path "${opts[@]}" --psf-grid "$work/root/nan.json" --dry-run
finish
