#!/usr/bin/env bash
# The main job on the embedded defaults: set up a Debian 12 machine, build, print what anacal-cli
# is built with, then simulate a 1e15 Msun cluster field (Planck18, z 0.25 -> 1.0, CatSim-like
# galaxies, LSST i-band noise, Moffat FWHM 0.8" PSF) with its renoising noise image and PSF image,
# and measure it with the AnaCal/FPFS estimator. Outputs go to out/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup-debian.sh"
"$root/scripts/build.sh" --target anacal-cli
build=${ANACAL_BUILD_DIR:-$root/build}
cli=$build/client/cli/anacal-cli
out=${ANACAL_OUT_DIR:-$root/out}
size=${ANACAL_FIELD_SIZE:-2000}
mkdir -p "$out"
"$cli" info
"$cli" simulate cluster --mass 1e15 --z-lens 0.25 --z-source 1.0 --size "$size" --seed 1 \
  -o "$out/field.fits" --truth-out "$out/truth.fits" --noise-image-out "$out/noise.fits" \
  --psf-out "$out/psf.fits" --overwrite
"$cli" measure "$out/field.fits" --local --psf "$out/psf.fits" --noise-image "$out/noise.fits" \
  -o "$out/field_anacal.fits" --overwrite
"$cli" shear "$out/field_anacal.fits"
echo "main job done: $out/field.fits (truth: $out/truth.fits), catalogue $out/field_anacal.fits"
