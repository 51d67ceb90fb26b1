#!/usr/bin/env bash
# Issue 16's opt-in speed options of simulate and validate: --render-fft galsim|compact and
# --noise-generator polar|boxmuller. The defaults are today's bits (and cards saying so); compact
# rendering stays within 1e-5 of the brightest pixel of a noiseless field; the Box-Muller noise has
# the requested sigma and is another field; bad values are usage errors; and the headline
# campaign's stored results keep their configuration fingerprint (the options enter it only when
# set).
source "$(dirname "$0")/cli_test_lib.sh"
root=$(cd "$(dirname "$0")/../.." && pwd)

sim=(simulate cluster --local --size 400 --seed 3 --threads 2)
check "default" 0 "$cli" "${sim[@]}" --no-noise --dtype float64 -o "$work/galsim.fits"
check "explicit defaults" 0 "$cli" "${sim[@]}" --no-noise --dtype float64 --render-fft galsim --noise-generator polar -o "$work/galsim2.fits"
check "compact" 0 "$cli" "${sim[@]}" --no-noise --dtype float64 --render-fft compact -o "$work/compact.fits"
check "noise polar" 0 "$cli" "${sim[@]}" --noise-image-out "$work/polar_noise.fits" -o "$work/polar.fits"
check "noise boxmuller" 0 "$cli" "${sim[@]}" --noise-generator boxmuller --noise-image-out "$work/bm_noise.fits" -o "$work/bm.fits"
pycheck "cards, compact accuracy, Box-Muller noise" "
from astropy.io import fits
import numpy as np
g, g2, c = (fits.open('$work/' + n + '.fits')[0] for n in ('galsim', 'galsim2', 'compact'))
assert g.header['RENDFFT'] == 'galsim' and g.header['NOISEGEN'] == 'polar', (g.header['RENDFFT'], g.header['NOISEGEN'])
assert c.header['RENDFFT'] == 'compact', c.header['RENDFFT']
assert np.array_equal(g.data, g2.data)
d = np.abs(c.data - g.data).max()
assert 0 < d < 1e-5 * np.abs(g.data).max(), (d, np.abs(g.data).max())
p, b = fits.open('$work/polar_noise.fits')[0], fits.open('$work/bm_noise.fits')[0]
assert p.header['NOISEGEN'] == 'polar' and b.header['NOISEGEN'] == 'boxmuller'
sigma = b.header['NOISESIG']
n = b.data.size
assert abs(b.data.std() / sigma - 1) < 5 / np.sqrt(2 * n), b.data.std()
assert abs(np.corrcoef(b.data.ravel(), p.data.ravel())[0, 1]) < 5 / np.sqrt(n)
"
check "bad render rule" 2 "$cli" "${sim[@]}" --render-fft fast -o "$work/x.fits"
expect_grep "bad render rule message" "render-fft" "$work/err"
check "bad generator" 2 "$cli" "${sim[@]}" --noise-generator ziggurat -o "$work/x.fits"
expect_grep "bad generator message" "noise-generator" "$work/err"

# The headline campaign (scripts/campaign-cluster.sh: noise-cancelling, the paper's selection):
# its stored files were made with the defaults, so the analysis of them reports their fingerprint;
# with an option set the fingerprint is another one.
headline=$root/campaign/headline
file=$(ls "$headline"/cluster_M1.000000e+14_exact_r000000.json)
stored=$("$py" -c "import json; print(json.load(open('$file'))['fingerprint'])")
campaign=(-q validate cluster --analyse-only --design noise-cancelling --preset paper_table1 --set fpfs.snr_min=5
          --set fpfs.r2_min=0.05 --lens-mode exact --masses 1e14 --realisations 2 --bootstrap 0 --format json)
check "headline analysis" 0 "$cli" "${campaign[@]}" --results-dir "$headline"
pycheck "headline fingerprint unchanged" "
import json
j = json.load(open('$work/out'))
assert j['fingerprint'] == '$stored', (j['fingerprint'], '$stored')
assert j['realisations_used'] == 2, j['realisations_used']
"
for opt in "--render-fft compact" "--noise-generator boxmuller"; do
  "$cli" "${campaign[@]}" $opt --results-dir "$headline" >"$work/out" 2>"$work/err"
  pycheck "fingerprint with $opt" "
import json
text = open('$work/out').read()
if text.strip():
    j = json.loads(text)
    assert j['fingerprint'] != '$stored'
    assert j['realisations_used'] == 0, j['realisations_used']
"
done

finish
