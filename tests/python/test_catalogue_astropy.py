"""Reads a project-written catalogue (FITS BINTABLE and ECSV) with astropy and checks columns,
dtypes, values, units, header/meta cards, checksums and fitsverify.

Run by CTest with /usr/bin/python3; env: ANACAL_SAMPLE_CATALOGUE_TOOL (writer), FITSVERIFY.
Plain script: prints 'N passed, N failed' and exits non-zero on any failure.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import traceback
import warnings

import numpy as np
import astropy.units as u
from astropy.io import fits
from astropy.table import Table

# The rows tests/tools/write_sample_catalogue.cpp writes.
EXPECTED = {
    "id": (np.int64, [1, 2, 3, 2**40, -(2**62)], None),
    "y": (np.float64, [1.5, 2.5, 3.5, 4.5, 5.5], u.pix),
    "x": (np.float64, [0.0, 1.0 / 3.0, -2.5, 1e-300, 12345.678901234567], u.pix),
    "fpfs_e1": (np.float64, [0.01, -0.02, 0.0, 0.5, -0.5], None),
    "fpfs_m00": (np.float32, [0.1, 1.5, -3.25, 1e-20, 3.4e38], u.arcsec**-2),
    "mask_value": (np.int32, [0, -1, 2147483647, -2147483648, 7], None),
    "is_peak": (np.bool_, [True, False, True, True, False], None),
}
DESCRIPTIONS = {"x": "column position", "fpfs_m00": "flux mode m00", "is_peak": "detection is a peak"}
STANDARD_KEYS = ["ORIGIN", "ANACALV", "GITSHA", "DATE", "PIXCONV", "XAXIS", "YAXIS", "SHEARCON"]

results = []


def check(name):
    def wrap(fn):
        try:
            fn()
            results.append((name, None))
            print(f"PASS {name}")
        except Exception:  # noqa: BLE001 - report every failure, keep going
            results.append((name, traceback.format_exc()))
            print(f"FAIL {name}\n{traceback.format_exc()}")
        return fn

    return wrap


def check_columns(t, native_dtypes):
    assert t.colnames == list(EXPECTED), t.colnames
    for name, (dtype, values, unit) in EXPECTED.items():
        col = t[name]
        want = np.dtype(dtype)
        got = col.dtype
        if native_dtypes:
            assert got == want, f"{name}: dtype {got} != {want}"
        else:  # FITS data are big-endian
            assert got.kind == want.kind and got.itemsize == want.itemsize, f"{name}: dtype {got} != {want}"
        assert np.array_equal(np.asarray(col), np.array(values, dtype=dtype)), f"{name}: {list(col)} != {values}"
        if unit is None:
            assert col.unit is None or col.unit == u.dimensionless_unscaled, f"{name}: unit {col.unit}"
        else:
            assert col.unit == unit, f"{name}: unit {col.unit!r} != {unit!r}"


def check_meta(meta):
    for key in STANDARD_KEYS:
        assert key in meta, f"missing {key} in {list(meta)}"
    assert meta["ORIGIN"] == "anacald"
    assert meta["XAXIS"] == "column" and meta["YAXIS"] == "row"
    assert meta["SHEARCON"].startswith("g1>0 stretches along x"), meta["SHEARCON"]
    assert "eX=" in meta["SHEARCON"], meta["SHEARCON"]  # the long string survived in full
    assert meta["PIXCONV"].startswith("0-based"), meta["PIXCONV"]
    assert len(meta["DATE"]) == 19 and meta["DATE"][10] == "T", meta["DATE"]
    assert meta["PRESET"] == "paper"
    assert meta["SIGMA_SH"] == 0.52 and isinstance(meta["SIGMA_SH"], float)
    assert meta["NPIX"] == 64 and isinstance(meta["NPIX"], int)
    assert meta["RENOISE"] is True or meta["RENOISE"] == True  # noqa: E712 (numpy bool in FITS)
    assert meta["PIXSCALE"] == 0.2


def main():
    tool = os.environ.get("ANACAL_SAMPLE_CATALOGUE_TOOL", "")
    if not tool or not os.path.exists(tool):
        print(f"ANACAL_SAMPLE_CATALOGUE_TOOL not set or missing: {tool!r}")
        print("0 passed, 1 failed")
        return 1
    fitsverify = os.environ.get("FITSVERIFY", "")
    if not fitsverify or fitsverify.endswith("NOTFOUND"):
        fitsverify = shutil.which("fitsverify") or ""
    tmp = tempfile.mkdtemp(prefix="anacal-astropy-")
    fits_path = os.path.join(tmp, "sample.fits")
    ecsv_path = os.path.join(tmp, "sample.ecsv")
    try:
        run = subprocess.run([tool, tmp], capture_output=True, text=True, timeout=60)

        @check("writer tool runs")
        def _():
            assert run.returncode == 0, run.stderr
            assert os.path.exists(fits_path) and os.path.exists(ecsv_path)
            assert not [f for f in os.listdir(tmp) if ".tmp." in f], os.listdir(tmp)  # no temp files left

        @check("FITS: Table.read(hdu='CATALOG') columns, dtypes, values, units")
        def _():
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # e.g. unparseable units would warn
                t = Table.read(fits_path, hdu="CATALOG")
            check_columns(t, native_dtypes=False)

        @check("FITS: header cards as meta")
        def _():
            check_meta(Table.read(fits_path, hdu="CATALOG").meta)

        @check("FITS: layout, TUNIT and TTYPE comments")
        def _():
            with fits.open(fits_path) as hdul:
                assert len(hdul) == 2
                assert hdul[0].header["NAXIS"] == 0 and hdul[0].header["ORIGIN"] == "anacald"
                h = hdul["CATALOG"].header
                assert h["XTENSION"] == "BINTABLE"
                assert [h[f"TFORM{i}"] for i in range(1, 8)] == ["1K", "1D", "1D", "1D", "1E", "1J", "1L"]
                assert h["TUNIT2"] == "pix" and h["TUNIT5"] == "arcsec-2"
                assert "TUNIT1" not in h
                for i, name in enumerate(EXPECTED, start=1):
                    if name in DESCRIPTIONS:
                        assert h.comments[f"TTYPE{i}"] == DESCRIPTIONS[name], h.comments[f"TTYPE{i}"]

        @check("FITS: CHECKSUM/DATASUM verify on both HDUs (strict)")
        def _():
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # astropy reports bad checksums as warnings
                with fits.open(fits_path, checksum=True) as hdul:
                    for hdu in hdul:
                        assert "CHECKSUM" in hdu.header and "DATASUM" in hdu.header
                        hdu.data  # noqa: B018 - forces the data checksum
            # The check has teeth: a flipped data byte must be reported.
            bad = os.path.join(tmp, "corrupt.fits")
            data = bytearray(open(fits_path, "rb").read())
            data[-2880 + 3] ^= 0x01  # inside the table's data block
            open(bad, "wb").write(bytes(data))
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                with fits.open(bad, checksum=True) as hdul:
                    _ = hdul[1].data
            assert any("checksum" in str(w.message).lower() or "datasum" in str(w.message).lower()
                       for w in caught), [str(w.message) for w in caught]

        @check("FITS: fitsverify -q")
        def _():
            if not fitsverify:
                print("  (fitsverify not installed: skipped)")
                return
            out = subprocess.run([fitsverify, "-q", fits_path], capture_output=True, text=True, timeout=60)
            assert out.returncode == 0, out.stdout + out.stderr
            assert "verification OK" in out.stdout, out.stdout

        @check("ECSV: Table.read(format='ascii.ecsv') columns, dtypes, values, units")
        def _():
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                t = Table.read(ecsv_path, format="ascii.ecsv")
            check_columns(t, native_dtypes=True)
            for name, text in DESCRIPTIONS.items():
                assert t[name].description == text, (name, t[name].description)

        @check("ECSV: header cards as meta")
        def _():
            t = Table.read(ecsv_path, format="ascii.ecsv")
            check_meta(t.meta)
            assert t.meta["RENOISE"] is True

        @check("ECSV: text layout")
        def _():
            lines = open(ecsv_path).read().splitlines()
            assert lines[0] == "# %ECSV 1.0" and lines[1] == "# ---"
            assert "# schema: astropy-2.0" in lines
            header_line = lines[lines.index("# schema: astropy-2.0") + 1]
            assert header_line == " ".join(EXPECTED), header_line
            assert lines[-1].split()[-1] == "False"
            assert "0.33333333333333331" in lines[-4]  # 17 significant digits
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    failed = sum(1 for _, err in results if err)
    print(f"{len(results) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
