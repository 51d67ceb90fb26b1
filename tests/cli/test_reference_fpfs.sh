#!/usr/bin/env bash
# The shared reference checker, FPFS part: anacal-cli measure on the three AnaCal 0.7.1 datasets
# (same detections, every fpfs_* column within rel 1e-6 / abs 1e-9, shear within 1e-6).
set -u
out=$("${ANACAL_SHARED_DIR:?}/tools/check-reference" "${ANACAL_CLI:?}" fpfs); rc=$?
echo "$out"
n_ok=$(grep -c ': ok' <<<"$out"); n_bad=$(grep -vc ': ok' <<<"$out")
echo "$n_ok passed, $n_bad failed"
exit $rc
