#!/usr/bin/env python3
"""Reference sky positions for tests/core/wcs: astropy.wcs (wcslib underneath, plus astropy's own SIP
handling) on headers written the way astropy writes them. Run with Debian's /usr/bin/python3:

    /usr/bin/python3 tests/data/reference/wcs/make_wcs_reference.py > tests/data/reference/wcs/astropy_wcs.json

Pixel positions are 0-based (origin 0 of all_pix2world), the project's convention."""
import json
import sys

import astropy
import numpy as np
from astropy.wcs import WCS


def tan_pc(rot_deg, scale_arcsec, ctype=("RA---TAN", "DEC--TAN"), flip=False):
    w = WCS(naxis=2)
    w.wcs.ctype = list(ctype)
    w.wcs.crval = [150.1, 2.2]
    w.wcs.crpix = [257.5, 240.0]
    s = scale_arcsec / 3600.0
    w.wcs.cdelt = [s if flip else -s, s]
    t = np.deg2rad(rot_deg)
    w.wcs.pc = [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]
    w.wcs.radesys = "ICRS"
    return w


def header_text(hdr):
    return "".join(card.image for card in hdr.cards)


cases = []


def add(name, hdr, note):
    w = WCS(hdr)
    rng = np.random.default_rng(len(cases) + 1)
    pix = np.column_stack([rng.uniform(-20, 520, 12), rng.uniform(-20, 500, 12)])
    pix = np.vstack([pix, [[0, 0], [511, 0], [0, 479], [511, 479], [256.5, 239.0]]])
    world = w.all_pix2world(pix, 0)
    cases.append({"name": name, "note": note, "header": header_text(hdr), "pixels": pix.tolist(),
                  "sky": world.tolist()})


# astropy's default: PC + CDELT, rotated 30 degrees
add("pc_cdelt_rot30", tan_pc(30.0, 0.2).to_header(), "WCS.to_header(): PC + CDELT, TAN, rotated 30 deg")
# the same as a CD matrix
h = tan_pc(-50.0, 0.168).to_header()
cd = tan_pc(-50.0, 0.168).wcs.cd if tan_pc(-50.0, 0.168).wcs.has_cd() else None
w = tan_pc(-50.0, 0.168)
m = np.diag(w.wcs.cdelt) @ w.wcs.pc
for k in ["PC1_1", "PC1_2", "PC2_1", "PC2_2", "CDELT1", "CDELT2"]:
    h.remove(k, ignore_missing=True)
for i in range(2):
    for j in range(2):
        h[f"CD{i + 1}_{j + 1}"] = m[i, j]
add("cd_rot-50", h, "CD matrix, TAN, rotated -50 deg, 0.168 arcsec")
# CROTA2 (AIPS convention)
h = tan_pc(0.0, 0.26).to_header()
h.remove("PC1_1", ignore_missing=True)
h.remove("PC2_2", ignore_missing=True)
h["CROTA2"] = 17.0
add("crota2_17", h, "CDELT + CROTA2 = 17 deg")
# mirrored image (east right)
add("pc_flipped_rot10", tan_pc(10.0, 0.2, flip=True).to_header(), "CDELT1 > 0: east right of north, rotated 10 deg")
# other projections
for proj in ["SIN", "ZEA", "ARC", "STG", "CAR"]:
    add(f"{proj.lower()}_rot20", tan_pc(20.0, 0.5, ctype=(f"RA---{proj}", f"DEC--{proj}")).to_header(),
        f"{proj} projection, rotated 20 deg, 0.5 arcsec")
# SIP distortion (astropy writes A_p_q / B_p_q with CTYPE ...-SIP)
w = tan_pc(5.0, 0.2, ctype=("RA---TAN-SIP", "DEC--TAN-SIP"))
from astropy.wcs import Sip

a = np.zeros((4, 4))
b = np.zeros((4, 4))
a[2, 0] = 2.0e-6
a[0, 2] = -1.5e-6
a[1, 1] = 3.0e-6
a[3, 0] = 1.0e-9
b[0, 2] = 2.5e-6
b[2, 0] = -1.0e-6
b[1, 2] = 2.0e-9
w.sip = Sip(a, b, None, None, w.wcs.crpix)
add("sip_order3", w.to_header(relax=True), "TAN-SIP, order 3 forward polynomial (no inverse)")

json.dump({"astropy": astropy.__version__, "convention": "pixels 0-based (all_pix2world origin 0); sky [ra, dec] deg",
           "cases": cases}, sys.stdout, indent=1)
