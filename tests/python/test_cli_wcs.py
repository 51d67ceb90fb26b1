"""`anacal-cli measure --local` on images whose WCS astropy writes (issue 15 item 1):

- the issue's bug: a PC + CDELT header (astropy's WCS.to_header() default) was read as 3600"/pixel,
  0 detections, g1 = -nan, exit 0; now the pixel scale is the WCS's and the sources are found;
- ra/dec columns equal astropy's all_pix2world at the catalogue x, y (1e-9 deg) for PC + CDELT,
  CROTA2, SIP and a SIN projection; the catalogue header's WCS cards give the same positions;
- the refusals (exit 3): --pixel-scale or PIXSCALE disagreeing with the WCS, a pixel scale varying
  more than 1 % across the image, non-square pixels, WCS cards without celestial axes, galactic
  axes, --shear-frame sky without a WCS; --ignore-wcs measures with PIXSCALE and writes NaN ra/dec;
- --shear-frame sky: a constant shear drawn in the pixel frame under a rotated (and a mirrored) WCS
  is measured as the sky-frame shear the documented convention gives (e1 > 0 east-west, e2 > 0
  north-east/south-west).

Run by CTest with /usr/bin/python3; env: ANACAL_CLI. Prints 'N passed, N failed'.
"""
import os
import subprocess
import sys
import tempfile
import traceback
import warnings

import numpy as np
from astropy.io import fits
from astropy.wcs import WCS, Sip, FITSFixedWarning

warnings.simplefilter("ignore", FITSFixedWarning)

CLI = os.environ.get("ANACAL_CLI", "build/client/cli/anacal-cli")
TMP = tempfile.mkdtemp(prefix="anacal-wcs-test-")
results = []


def check(name):
    def wrap(fn):
        try:
            fn()
            results.append((name, None))
        except Exception:  # noqa: BLE001 - report every failure
            results.append((name, traceback.format_exc()))
        return fn

    return wrap


def run(*args, expect=0):
    p = subprocess.run([CLI, *args], capture_output=True, text=True)
    if p.returncode != expect:
        raise AssertionError(f"{' '.join(args)}: exit {p.returncode}, expected {expect}\n{p.stdout}\n{p.stderr}")
    return p.stdout + p.stderr


def path(name):
    return os.path.join(TMP, name)


# One small noiseless hex field and its rotated twin (shape noise cancels in the pair), g2 = 0.03.
for r in (0, 1):
    run("simulate", "constant-shear", "--local", "--size", "512", "--seed", "3", "--rotation", str(r), "--layout", "hex",
        "--spacing", "10", "--no-noise", "--g", "0.03", "--component", "2", "-o", path(f"field{r}.fits"),
        "--psf-out", path("psf.fits"), "--overwrite")
PIXEL_SCALE = 0.2


def with_wcs(source, target, wcs_header, keep_pixscale=False):
    """Copies an image with its WCS cards replaced by `wcs_header`'s."""
    with fits.open(source) as h:
        hdr = h[0].header.copy()
        for key in list(hdr.keys()):
            if key.startswith(("CTYPE", "CRPIX", "CRVAL", "CD1_", "CD2_", "CUNIT", "CDELT", "PC", "CROTA", "A_", "B_")) or key in (
                    "WCSAXES", "RADESYS", "LONPOLE", "LATPOLE"):
                del hdr[key]
        if not keep_pixscale:
            del hdr["PIXSCALE"]
        hdr.extend(wcs_header.cards, update=True)
        fits.writeto(target, h[0].data, hdr, overwrite=True)


def tan(rot_deg=0.0, scale=PIXEL_SCALE, mirrored=False, ctype=("RA---TAN", "DEC--TAN"), aspect=1.0):
    w = WCS(naxis=2)
    w.wcs.ctype = list(ctype)
    w.wcs.crval = [30.0, -20.0]
    w.wcs.crpix = [256.5, 256.5]
    s = scale / 3600.0
    w.wcs.cdelt = [s if mirrored else -s, s * aspect]
    t = np.deg2rad(rot_deg)
    w.wcs.pc = [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]
    w.wcs.radesys = "ICRS"
    return w


def measure(image, output, *extra, expect=0):
    return run("measure", "--local", image, "--psf", path("psf.fits"), "--noise-variance", "0.01", "--no-renoise",
               "-o", output, "--overwrite", *extra, expect=expect)


def shear(*catalogues):
    s = np.zeros(4)
    for c in catalogues:
        d = fits.getdata(c, 1)
        s += [np.sum(d["fpfs_w"] * d["fpfs_e1"]), np.sum(d["fpfs_dw_dg1"] * d["fpfs_e1"] + d["fpfs_w"] * d["fpfs_de1_dg1"]),
              np.sum(d["fpfs_w"] * d["fpfs_e2"]), np.sum(d["fpfs_dw_dg2"] * d["fpfs_e2"] + d["fpfs_w"] * d["fpfs_de2_dg2"])]
    return s[0] / s[1], s[2] / s[3]


@check("PC + CDELT (astropy's default) gives 0.2 arcsec/pixel and detections, not 3600 and -nan")
def _():
    with_wcs(path("field0.fits"), path("pc.fits"), tan(0.0).to_header())
    out = measure(path("pc.fits"), path("pc_cat.fits"))
    assert "nan" not in out, out
    h = fits.getheader(path("pc_cat.fits"), 1)
    assert abs(h["PIXSCALE"] - PIXEL_SCALE) < 1e-9, h["PIXSCALE"]
    assert h["PIXSRC"] == "WCS Jacobian at the image centre", h["PIXSRC"]
    d = fits.getdata(path("pc_cat.fits"), 1)
    assert len(d) > 20 and np.sum(d["fpfs_w"] > 0) > 20, len(d)
    # The WCS does not change the measurement: the same rows as the image measured with PIXSCALE only.
    with fits.open(path("field0.fits")) as f:
        hdr = f[0].header.copy()
        for key in ("CTYPE1", "CTYPE2", "CRPIX1", "CRPIX2", "CRVAL1", "CRVAL2", "CD1_1", "CD1_2", "CD2_1", "CD2_2",
                    "CUNIT1", "CUNIT2", "WCSAXES", "RADESYS"):
            del hdr[key]
        fits.writeto(path("nowcs.fits"), f[0].data, hdr, overwrite=True)
    measure(path("nowcs.fits"), path("nowcs_cat.fits"))
    n = fits.getdata(path("nowcs_cat.fits"), 1)
    assert len(n) == len(d)
    # (the WCS scale is 0.2 to ~3e-11, not exactly PIXSCALE's 0.2)
    np.testing.assert_allclose(d["fpfs_e1"], n["fpfs_e1"], rtol=1e-6, atol=1e-8)
    assert np.all(np.isnan(n["ra"])) and np.all(np.isnan(n["dec"]))
    assert fits.getheader(path("nowcs_cat.fits"), 1)["WCSUSED"] == "none"


def sip_header():
    w = tan(5.0, ctype=("RA---TAN-SIP", "DEC--TAN-SIP"))
    a = np.zeros((4, 4))
    b = np.zeros((4, 4))
    a[2, 0], a[0, 2], a[1, 1], a[3, 0] = 2e-7, -1.5e-7, 3e-7, 1e-10
    b[0, 2], b[2, 0], b[1, 2] = 2.5e-7, -1e-7, 2e-10
    w.sip = Sip(a, b, None, None, w.wcs.crpix)
    return w.to_header(relax=True)


def crota_header():
    h = tan(0.0).to_header()
    h["CROTA2"] = 23.0
    return h


@check("ra, dec equal astropy's all_pix2world at x, y (PC+CDELT, CROTA2, SIP, SIN) to 1e-9 deg")
def _():
    cases = {"pc_rot": tan(37.0).to_header(), "crota": crota_header(), "sip": sip_header(),
             "sin": tan(-65.0, ctype=("RA---SIN", "DEC--SIN")).to_header()}
    for name, header in cases.items():
        with_wcs(path("field0.fits"), path(f"{name}.fits"), header)
        measure(path(f"{name}.fits"), path(f"{name}_cat.fits"))
        with fits.open(path(f"{name}.fits")) as f:
            w = WCS(f[0].header)
        d = fits.getdata(path(f"{name}_cat.fits"), 1)
        ra, dec = w.all_pix2world(d["x"], d["y"], 0)
        assert np.max(np.abs(d["ra"] - ra)) < 1e-9, (name, np.max(np.abs(d["ra"] - ra)))
        assert np.max(np.abs(d["dec"] - dec)) < 1e-9, name
        # The catalogue header carries the image's WCS: the same positions from it alone.
        ch = fits.getheader(path(f"{name}_cat.fits"), 1)
        wc = WCS({k: ch[k] for k in ch if k and (k.startswith(("CTYPE", "CRPIX", "CRVAL", "CDELT", "PC", "CD1_", "CD2_", "CUNIT",
                                                                   "CROTA", "A_", "B_", "AP_", "BP_")) or k in ("RADESYS",))})
        ra2, dec2 = wc.all_pix2world(d["x"], d["y"], 0)
        assert np.max(np.abs(ra2 - ra)) < 1e-9 and np.max(np.abs(dec2 - dec)) < 1e-9, name
        assert ch["WCSUSED"] == "image header" and ch["SKYFRAME"] == "ICRS", name


@check("position angle and parity in the header")
def _():
    ch = fits.getheader(path("pc_rot_cat.fits"), 1)
    # CD = diag(-s, s) R(37 deg): the +y axis steps (xi, eta) = (s sin t, s cos t), 37 deg east of north.
    assert abs(ch["WCSPA"] - 37.0) < 1e-6, ch["WCSPA"]
    assert ch["WCSPARIT"] == 1
    with_wcs(path("field0.fits"), path("mirror.fits"), tan(10.0, mirrored=True).to_header())
    measure(path("mirror.fits"), path("mirror_cat.fits"))
    mh = fits.getheader(path("mirror_cat.fits"), 1)
    # CD = diag(s, s) R(10 deg): +y steps (-s sin t, s cos t), 10 deg west of north.
    assert mh["WCSPARIT"] == -1 and abs(mh["WCSPA"] - (-10.0)) < 1e-6, (mh["WCSPARIT"], mh["WCSPA"])


@check("refusals: exit 3 with a message naming the numbers")
def _():
    out = measure(path("pc.fits"), path("x.fits"), "--pixel-scale", "0.3", expect=3)
    assert "0.3" in out and "0.2" in out and "--ignore-wcs" in out, out
    with_wcs(path("field0.fits"), path("pixscale_off.fits"), tan(0.0, scale=0.21).to_header(), keep_pixscale=True)
    out = measure(path("pixscale_off.fits"), path("x.fits"), expect=3)
    assert "PIXSCALE" in out and "0.21" in out, out
    # A strongly distorted SIP: the scale at a corner differs by several %.
    w = tan(0.0, ctype=("RA---TAN-SIP", "DEC--TAN-SIP"))
    a = np.zeros((3, 3))
    a[2, 0] = 1e-4
    w.sip = Sip(a, np.zeros((3, 3)), None, None, w.wcs.crpix)
    with_wcs(path("field0.fits"), path("distorted.fits"), w.to_header(relax=True))
    out = measure(path("distorted.fits"), path("x.fits"), expect=3)
    assert "varies across the image" in out and "1 %" in out, out
    with_wcs(path("field0.fits"), path("rect.fits"), tan(0.0, aspect=1.01).to_header())
    out = measure(path("rect.fits"), path("x.fits"), expect=3)
    assert "not square" in out, out
    with fits.open(path("nowcs.fits")) as f:
        hdr = f[0].header.copy()
        del hdr["PIXSCALE"]
        hdr["CDELT1"], hdr["CDELT2"] = 1.0, 1.0
        fits.writeto(path("linear.fits"), f[0].data, hdr, overwrite=True)
    out = measure(path("linear.fits"), path("x.fits"), expect=3)
    assert "no celestial axes" in out, out
    with_wcs(path("field0.fits"), path("galactic.fits"), tan(0.0, ctype=("GLON-TAN", "GLAT-TAN")).to_header())
    out = measure(path("galactic.fits"), path("x.fits"), expect=3)
    assert "GLON" in out, out
    out = measure(path("nowcs.fits"), path("x.fits"), "--shear-frame", "sky", expect=3)
    assert "celestial WCS" in out, out
    for bad in ("distorted", "rect", "galactic"):  # no half-written catalogue
        assert not os.path.exists(path("x.fits")), bad


@check("--ignore-wcs: PIXSCALE or --pixel-scale, NaN ra/dec, no WCS checks")
def _():
    measure(path("pixscale_off.fits"), path("ign.fits"), "--ignore-wcs")
    h = fits.getheader(path("ign.fits"), 1)
    assert h["PIXSRC"] == "header PIXSCALE" and h["WCSUSED"].startswith("ignored"), (h["PIXSRC"], h["WCSUSED"])
    assert np.all(np.isnan(fits.getdata(path("ign.fits"), 1)["ra"]))
    out = measure(path("pc.fits"), path("x.fits"), "--ignore-wcs", expect=3)
    assert "--ignore-wcs" in out and "PIXSCALE" in out, out
    measure(path("pc.fits"), path("ign2.fits"), "--ignore-wcs", "--pixel-scale", "0.2")
    out = measure(path("pc.fits"), path("x.fits"), "--ignore-wcs", "--shear-frame", "sky", expect=3)
    assert "drop --ignore-wcs" in out, out


@check("--shear-frame sky: the pixel-frame shear (0, 0.03) under rotated / mirrored WCS")
def _():
    g = 0.03

    # The sky-frame shear by geometry: g2 > 0 elongates along the pixel diagonal (1, 1); its direction
    # on the sky (xi east, eta north) is J (1, 1), J = CD in arcsec, and e_sky = g e^{2 i angle}.
    def sky_shear(w):
        xi, eta = w.wcs.get_cdelt()[:, None] * w.wcs.get_pc() @ np.array([1.0, 1.0])
        angle = np.arctan2(eta, xi)
        return g * np.cos(2 * angle), g * np.sin(2 * angle)

    expected = {m: sky_shear(tan(30.0, mirrored=m)) for m in (False, True)}
    # 30 deg east-left: the diagonal points 105 deg from east, e = g (cos 210, sin 210); mirrored: 75 deg.
    np.testing.assert_allclose(expected[False], (g * np.cos(np.deg2rad(210)), g * np.sin(np.deg2rad(210))), atol=1e-12)
    np.testing.assert_allclose(expected[True], (g * np.cos(np.deg2rad(150)), g * np.sin(np.deg2rad(150))), atol=1e-12)
    for mirrored, (e1, e2) in expected.items():
        cats = []
        for r in (0, 1):
            img = path(f"rot{r}_{int(mirrored)}.fits")
            with_wcs(path(f"field{r}.fits"), img, tan(30.0, mirrored=mirrored).to_header())
            measure(img, path(f"rot{r}_{int(mirrored)}_sky.fits"), "--shear-frame", "sky")
            measure(img, path(f"rot{r}_{int(mirrored)}_pix.fits"))
            cats.append(r)
        g1, g2 = shear(*(path(f"rot{r}_{int(mirrored)}_sky.fits") for r in cats))
        p1, p2 = shear(*(path(f"rot{r}_{int(mirrored)}_pix.fits") for r in cats))
        assert abs(p1) < 0.006 and abs(p2 - g) < 0.006, ("pixel frame", p1, p2)
        assert abs(g1 - e1) < 0.006 and abs(g2 - e2) < 0.006, ("sky frame", mirrored, g1, g2, e1, e2)
        h = fits.getheader(path(f"rot0_{int(mirrored)}_sky.fits"), 1)
        assert h["SHFRAME"] == "sky", h["SHFRAME"]
        # Positions, weights and the spin-0 moments do not move.
        a = fits.getdata(path(f"rot0_{int(mirrored)}_sky.fits"), 1)
        b = fits.getdata(path(f"rot0_{int(mirrored)}_pix.fits"), 1)
        for col in ("x", "y", "fpfs_w", "fpfs_m00", "ra", "dec"):
            np.testing.assert_array_equal(a[col], b[col])
        np.testing.assert_allclose(a["fpfs_e1"] ** 2 + a["fpfs_e2"] ** 2, b["fpfs_e1"] ** 2 + b["fpfs_e2"] ** 2, rtol=1e-9,
                                   atol=1e-15)


@check("simulate writes a TAN WCS: north up, east left, centre at --center-radec")
def _():
    run("simulate", "constant-shear", "--local", "--size", "64", "--no-noise", "--center-radec", "210.5,-30.25", "-o",
        path("small.fits"), "--overwrite")
    h = fits.getheader(path("small.fits"))
    w = WCS(h)
    ra, dec = w.all_pix2world([31.5], [31.5], 0)
    assert abs(ra[0] - 210.5) < 1e-12 and abs(dec[0] + 30.25) < 1e-12, (ra, dec)
    assert h["CD1_1"] < 0 and h["CD2_2"] > 0 and h["CD1_2"] == 0 and h["CTYPE1"] == "RA---TAN"
    assert abs(h["CD2_2"] * 3600 - PIXEL_SCALE) < 1e-15
    run("simulate", "constant-shear", "--local", "--size", "64", "--no-noise", "-o", path("small2.fits"), "--overwrite")
    h2 = fits.getheader(path("small2.fits"))
    assert (h2["CRVAL1"], h2["CRVAL2"]) == (150.1, 2.2), (h2["CRVAL1"], h2["CRVAL2"])
    np.testing.assert_array_equal(fits.getdata(path("small.fits")), fits.getdata(path("small2.fits")))
    out = run("simulate", "constant-shear", "--local", "--size", "64", "--center-radec", "400,0", "-o",
              path("bad.fits"), expect=3)
    assert "RA" in out, out


@check("profile / fit catalog --center-radec: the same profile as the pixel centre; refused without a WCS")
def _():
    common = ["--bins", "linear:5:50:3", "--no-model", "--overwrite"]
    run("profile", path("pc_cat.fits"), "--center", "255.5,255.5", "-o", path("p_pix.csv"), *common)
    # CRVAL (30, -20) sits at CRPIX 256.5 (1-based) = pixel 255.5.
    run("profile", path("pc_cat.fits"), "--center-radec", "30,-20", "-o", path("p_sky.csv"), *common)
    assert open(path("p_pix.csv")).read() == open(path("p_sky.csv")).read()
    out = run("profile", path("nowcs_cat.fits"), "--center-radec", "30,-20", "-o", path("p_x.csv"), *common, expect=3)
    assert "WCS" in out and "--center X,Y" in out, out
    out = run("profile", path("pc_cat.fits"), "--center-radec", "30", "-o", path("p_x.csv"), *common, expect=3)
    assert "RA,DEC" in out, out
    # Two catalogues whose WCS put the centre on different pixels cannot share one pixel frame.
    out = run("profile", path("pc_cat.fits"), path("pc_rot_cat.fits"), "--center-radec", "30.001,-20", "-o",
              path("p_x.csv"), *common, expect=3)
    assert "one pixel frame" in out, out
    out = run("fit", "catalog", path("pc_cat.fits"), "--z-lens", "0.3", "--z-source", "1", "--local", expect=2)
    assert "--center-radec" in out, out


failed = [r for r in results if r[1]]
for name, err in results:
    print(("FAIL " if err else "ok   ") + name)
    if err:
        print(err)
print(f"{len(results) - len(failed)} passed, {len(failed)} failed")
sys.exit(1 if failed else 0)
