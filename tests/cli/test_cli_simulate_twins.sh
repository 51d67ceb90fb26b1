#!/usr/bin/env bash
# anacal-cli simulate --twin scene|shape --rotation 0|1 --shear-sign 1|-1: the truth columns of
# each pairing (same names and order; the twin and the sign show in angle, g1, g2, gamma1, gamma2
# at identical x, y, kappa, mu), the header cards, the shared noise of the two shear signs, bad
# values, and through anacald the same files as --local.
set -u
source "$(dirname "$0")/cli_test_lib.sh"

base=(simulate cluster --local --mass 1e15 --size 300 --seed 9 --halo-x 4 --halo-y -3 --threads 2)
noisy=(--noise-sigma 0.3)
check plus 0 "$cli" "${base[@]}" "${noisy[@]}" -o "$work/p.fits" --truth-out "$work/p_t.fits" --noise-image-out "$work/p_n.fits"
check minus 0 "$cli" "${base[@]}" "${noisy[@]}" --shear-sign -1 -o "$work/m.fits" --truth-out "$work/m_t.fits" --noise-image-out "$work/m_n.fits"
check shape 0 "$cli" "${base[@]}" "${noisy[@]}" --twin shape --rotation 1 -o "$work/s.fits" --truth-out "$work/s_t.fits"
check shape-minus 0 "$cli" "${base[@]}" "${noisy[@]}" --twin shape --rotation 1 --shear-sign -1 -o "$work/sm.fits" --truth-out "$work/sm_t.fits"
check plus-noiseless 0 "$cli" "${base[@]}" --no-noise -o "$work/p0.fits"
check minus-noiseless 0 "$cli" "${base[@]}" --no-noise --shear-sign -1 -o "$work/m0.fits"
check scene 0 "$cli" "${base[@]}" "${noisy[@]}" --twin scene --rotation 1 -o "$work/r.fits" --truth-out "$work/r_t.fits"
pycheck truth-relations "
from astropy.io import fits
from astropy.table import Table
import numpy as np
w='$work'
T={k: Table.read(w+'/'+k+'_t.fits') for k in ['p','m','s','sm','r']}
p=T['p']
assert len(p)>150 and p['drawn'].sum()>100, len(p)
for k,t in T.items():
    assert t.colnames==p.colnames, (k, t.colnames)
# Centre of the halo in pixels: patch centre (n-1)/2 plus the offset / 0.2 arcsec.
cx, cy = 149.5 + 4/0.2, 149.5 - 3/0.2
def tangential(a1, a2, x, y):
    phi=np.arctan2(y-cy, x-cx)
    return -(a1*np.cos(2*phi)+a2*np.sin(2*phi)), a1*np.sin(2*phi)-a2*np.cos(2*phi)
def intrinsic_et(t):
    phi=np.arctan2(t['beta_y']+3, t['beta_x']-4)
    return -(t['e1_disk']*np.cos(2*phi)+t['e2_disk']*np.sin(2*phi))
same=['id','beta_x','beta_y','x','y','kappa','mu','drawn','flag','flux_disk','hlr_disk','mag']
# The shear flip, for either twin: gamma and g reversed at the same image position.
for a,b in [('p','m'),('s','sm')]:
    A,B=T[a],T[b]
    for c in same+['angle','e1_disk','e2_disk','e1_bulge','e2_bulge']:
        assert np.array_equal(A[c],B[c]), (a,b,c)
    for c in ['g1','g2','gamma1','gamma2']:
        assert np.array_equal(B[c],-A[c]), (a,b,c)
    d=A['drawn']
    gta,gxa=tangential(A['g1'],A['g2'],A['x'],A['y']); gtb,gxb=tangential(B['g1'],B['g2'],B['x'],B['y'])
    assert (gta[d]>0).all() and np.allclose(gtb,-gta,rtol=0,atol=1e-15) and np.allclose(gxb,-gxa,rtol=0,atol=1e-15)
# The shape twin: the same positions and lensing, every intrinsic shape turned in place.
s=T['s']
for c in same+['g1','g2','gamma1','gamma2']:
    assert np.array_equal(s[c],p[c]), c
for c in ['e1_disk','e2_disk','e1_bulge','e2_bulge']:
    assert np.array_equal(s[c],-p[c]), c
assert np.allclose(s['angle'],p['angle']+np.pi/2,rtol=0,atol=1e-12)
assert abs(np.sum(intrinsic_et(p)))>0.1 and np.sum(intrinsic_et(p))+np.sum(intrinsic_et(s))==0
# The scene twin (the default): positions turned about the halo, each intrinsic e_T kept.
r=T['r']
assert np.allclose(r['beta_x']-4,-(p['beta_y']+3),atol=1e-9) and np.allclose(r['beta_y']+3,p['beta_x']-4,atol=1e-9)
assert np.allclose(intrinsic_et(r),intrinsic_et(p),rtol=0,atol=1e-12)
# Cards; the two signs share the image noise and the renoising noise.
h=fits.getheader(w+'/p.fits'); hm=fits.getheader(w+'/m.fits'); hs=fits.getheader(w+'/sm.fits')
assert (h['TWINKIND'],h['SHEARSIG'],h['ROTATION'])==('scene',1,0)
assert (hm['TWINKIND'],hm['SHEARSIG'],hm['ROTATION'])==('scene',-1,0)
assert (hs['TWINKIND'],hs['SHEARSIG'],hs['ROTATION'])==('shape',-1,1)
assert p.meta['SHEARSIG']==1 and T['sm'].meta['TWINKIND']=='shape'
assert np.array_equal(fits.getdata(w+'/p_n.fits'),fits.getdata(w+'/m_n.fits'))
ip=fits.getdata(w+'/p.fits').astype(float); im=fits.getdata(w+'/m.fits').astype(float)
assert not np.array_equal(ip,im)
# Noise alone differs by 0.3 sqrt(2) per pixel: the signs' difference is the noiseless one's.
dp=fits.getdata(w+'/p0.fits').astype(float)-fits.getdata(w+'/m0.fits').astype(float)
assert np.abs((ip-im)-dp).max()<1e-3, np.abs((ip-im)-dp).max()
"
# Constant shear: the value flips at the positions of +value (--sign - shears the positions too).
cs=(simulate constant-shear --local --g 0.05 --kappa 0.1 --size 200 --no-noise --layout grid --spacing 3 --population fixed)
check cs-plus 0 "$cli" "${cs[@]}" -o "$work/cp.fits" --truth-out "$work/cp_t.fits"
check cs-flip 0 "$cli" "${cs[@]}" --shear-sign -1 -o "$work/cf.fits" --truth-out "$work/cf_t.fits"
check cs-sign 0 "$cli" "${cs[@]}" --sign - -o "$work/cm.fits" --truth-out "$work/cm_t.fits"
pycheck cs-truth "
from astropy.table import Table
import numpy as np
p,f,m=(Table.read('$work/'+k+'_t.fits') for k in ['cp','cf','cm'])
assert len(p)>100
assert np.array_equal(f['x'],p['x']) and np.array_equal(f['y'],p['y']) and np.array_equal(f['mu'],p['mu'])
assert np.array_equal(f['g1'],-p['g1']) and np.allclose(f['g1'],-0.05/0.9) and np.array_equal(f['g1'],m['g1'])
assert not np.array_equal(m['x'],p['x'])
"
check bad-sign 2 "$cli" "${base[@]}" --shear-sign 2 -o "$work/x.fits"
check bad-sign-0 2 "$cli" "${base[@]}" --shear-sign 0 -o "$work/x.fits"
check bad-twin 2 "$cli" "${base[@]}" --twin both -o "$work/x.fits"
[[ ! -e $work/x.fits ]] && pass || fail "a refused simulation left a file"

# Through anacald: the same files as --local (apart from DATE, CHECKSUM, DATASUM).
anacald=${ANACALD:-$(dirname "$cli")/../../server/anacald}
if [[ -x $anacald ]]; then
  mkdir -p "$work/root"
  "$anacald" --listen 127.0.0.1:0 --port-file "$work/port" --allowed-root "$work/root" --threads 2 \
    --spool-dir "$work/spool" --results-dir "$work/results" --log-level warn 2>"$work/daemon.log" &
  daemon=$!
  trap 'kill $daemon 2>/dev/null; wait $daemon 2>/dev/null; rm -rf "$work"' EXIT
  for _ in $(seq 100); do [[ -s $work/port ]] && break; sleep 0.1; done
  remote=("${base[@]:0:2}" "${base[@]:3}")  # without --local
  check remote 0 "$cli" --server "127.0.0.1:$(cat "$work/port")" "${remote[@]}" "${noisy[@]}" --twin shape --rotation 1 --shear-sign -1 \
    -o "$work/root/sm.fits" --truth-out "$work/root/sm_t.fits"
  pycheck remote-equals-local "
def cards(p):
    b=open(p,'rb').read()
    return b''.join(b' '*80 if b[i:i+8].rstrip().startswith((b'DATE',b'CHECKSUM',b'DATASUM')) else b[i:i+80] for i in range(0,len(b),80))
for s in ['', '_t']:
    a=cards('$work/root/sm'+s+'.fits'); b=cards('$work/sm'+s+'.fits')
    assert len(a)==len(b) and a==b, s
"
else
  echo "SKIP remote part: no anacald at $anacald"
fi
expect_no_temp_files
finish
