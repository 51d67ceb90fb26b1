#!/usr/bin/env bash
# The main job on the embedded defaults, from pixels to mass: set up a Debian 12 machine, build,
# start anacald on a kernel-picked loopback port, simulate a 1e15 Msun NFW cluster field
# (c from the paper's Table, Planck18, z 0.25 -> 1.0, CatSim-like galaxies, LSST i-band noise,
# Moffat FWHM 0.8" PSF, 5000 x 5000 at 0.2"/px) and its 90-degree twin through the server, measure
# both with the AnaCal/FPFS estimator on the server, build the tangential profile with per-bin
# response, fit the NFW mass (MCMC, scale cut 0.2 Mpc, sector-jackknife covariance) on the server,
# and print the recovered mass with its error next to the truth. Outputs go to out/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup-debian.sh"
"$root/scripts/build.sh" --target anacal-cli anacald
build=${ANACAL_BUILD_DIR:-$root/build}
cli=$build/client/cli/anacal-cli
anacald=$build/server/anacald
out=${ANACAL_OUT_DIR:-$root/out}
size=${ANACAL_FIELD_SIZE:-5000}
mass=1e15
mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -f "$out/anacald.port"

start=$(date +%s)
# The daemon: server-side paths only under out/, stopped (SIGTERM: drain, exit 0) when we leave.
"$anacald" --listen 127.0.0.1:0 --port-file "$out/anacald.port" --allowed-root "$out" \
  --spool-dir "$out/spool" --results-dir "$out/results" --log-level warn 2>"$out/anacald.log" &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null; wait $daemon 2>/dev/null || true' EXIT
for _ in $(seq 300); do [[ -s $out/anacald.port ]] && break; kill -0 $daemon 2>/dev/null || break; sleep 0.1; done
if [[ ! -s $out/anacald.port ]]; then echo "main job: anacald did not start; see $out/anacald.log" >&2; exit 1; fi
export ANACAL_SERVER=127.0.0.1:$(cat "$out/anacald.port")
"$cli" health
"$cli" info >"$out/server-info.txt"
sed -n 1,12p "$out/server-info.txt"

centre=$("${PYTHON:-/usr/bin/python3}" -c "print(f'{($size - 1) / 2},{($size - 1) / 2}')")
for rot in 0 1; do
  "$cli" simulate cluster --mass $mass --z-lens 0.25 --z-source 1.0 --size "$size" --seed 1 --rotation $rot \
    -o "$out/field$rot.fits" --truth-out "$out/truth$rot.fits" --noise-image-out "$out/noise$rot.fits" \
    --psf-out "$out/psf.fits" --overwrite
  "$cli" measure "$out/field$rot.fits" --server-path --psf "$out/psf.fits" --noise-image "$out/noise$rot.fits" \
    -o "$out/field${rot}_anacal.fits" --overwrite
done
# The jackknife units: a galaxy and its twin repeat one shape noise, so they share a unit (--twins
# scene turns field1's sectors with its scene). 64 pair-units for the 13 bins fitted: with 16 the
# 13 x 13 jackknife covariance is nearly singular and its inverse understates the error.
"$cli" fit catalog "$out/field0_anacal.fits" "$out/field1_anacal.fits" --center "$centre" \
  --z-lens 0.25 --z-source 1.0 --rmin-mpc 0.2 --concentration relation --sectors 64 --twins scene \
  -o "$out/profile.csv" --overwrite --format json >"$out/fit.json"

"${PYTHON:-/usr/bin/python3}" - "$out/fit.json" "$mass" "$(($(date +%s) - start))" <<'PY'
import json, sys
fit, truth, seconds = json.load(open(sys.argv[1])), float(sys.argv[2]), int(sys.argv[3])
m = fit["log10_mass"]
med, lo, hi = 10 ** m["median"], 10 ** m["p16"], 10 ** m["p84"]
print(f"recovered M200c = {med:.3e} Msun  (+{hi - med:.2e} / -{med - lo:.2e}, 16-84%)   truth {truth:.3e} Msun   "
      f"ratio {med / truth:.3f}")
print(f"  concentration {fit['concentration']['median']:.3f} (c(M) Table), chi2 {fit['chi2']:.2f} for "
      f"{fit.get('dof', '?')} dof, converged {fit['converged']}, usable {fit.get('usable')}; {seconds} s after the build")
PY
# The picture: the profile with its errors, the cross shear and the fitted NFW model with its band.
if PYTHONPATH="$build/python${PYTHONPATH:+:$PYTHONPATH}" ANACAL_CLI="$cli" "${PYTHON:-/usr/bin/python3}" \
    -m anacal_client.plots profile "$out/profile.csv" "$out/fit.json" "$out/profile.png" >/dev/null; then
  echo "profile plot: $out/profile.png"
else
  echo "main job: the profile plot failed (needs python3-matplotlib); the numbers above stand" >&2
fi
echo "main job done: fields, catalogues, profile.csv, fit.json and profile.png in $out"
