#!/usr/bin/env bash
# End to end: `simulate cluster` (a 90° pair) -> `measure` -> `profile`. The measured tangential
# shear of a 3e15 Msun halo is positive and of the NFW size in every bin, the cross shear small.
set -u
source "$(dirname "$0")/cli_test_lib.sh"

halo=(--mass 3e15 --concentration 4 --z-lens 0.25 --z-source 1.0)
for rot in 0 1; do
  check "simulate-$rot" 0 "$cli" simulate cluster --local "${halo[@]}" --size 1500 --seed 11 --rotation $rot --noise-sigma 0.05 \
    --psf-out "$work/psf.fits" -o "$work/img$rot.fits" --overwrite --threads 2 --local
  check "measure-$rot" 0 "$cli" measure "$work/img$rot.fits" --psf "$work/psf.fits" --no-renoise --local --threads 2 \
    -o "$work/cat$rot.fits"
done
# The halo sits on the patch centre, pixel (1500 − 1)/2.
check profile 0 "$cli" profile "$work/cat0.fits" "$work/cat1.fits" --center 749.5,749.5 --bins linear:30:150:4 \
  --twins scene --sectors 8 -o "$work/profile.csv"
check model 0 "$cli" model nfw "${halo[@]}" --theta 40,70,100,130 --format csv
cp "$work/out" "$work/nfw.csv"
expect_ok signs "$py" -c "
import numpy as np
rows = lambda f: [l for l in open(f) if not l.startswith('#')]
p = np.genfromtxt(rows('$work/profile.csv'), delimiter=',', names=True)
nfw = np.genfromtxt('$work/nfw.csv', delimiter=',', names=True)
print(p['g_t'], p['g_t_err'], p['g_x'], nfw['g_t'])
assert np.all(p['n_sources'] > 50), p['n_sources']
assert np.all(p['g_t'] > 0.4 * nfw['g_t']) and np.all(p['g_t'] < 1.6 * nfw['g_t']), (p['g_t'], nfw['g_t'])
assert np.all(np.abs(p['g_x']) < 0.25 * nfw['g_t']), p['g_x']
assert np.all(p['g_t_err'] > 0)
"
finish
