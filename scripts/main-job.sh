#!/usr/bin/env bash
# The main job on the embedded defaults: set up a Debian 12 machine, build, print what anacal-cli
# is built with and the effective configuration, and render the default PSF (Moffat FWHM 0.8",
# beta 2.5, 0.2"/px, with the pixel response, centred on pixel N/2, sum 1) to out/psf.fits.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup-debian.sh"
"$root/scripts/build.sh" --target anacal-cli
build=${ANACAL_BUILD_DIR:-$root/build}
cli=$build/client/cli/anacal-cli
out=${ANACAL_OUT_DIR:-$root/out}
mkdir -p "$out"
"$cli" info
"$cli" psf render --size 64 --normalize -o "$out/psf.fits" --overwrite
echo "main job done: $out/psf.fits"
