"""anacal_client against a real anacald (TF Serving's subprocess pattern): health SERVING, info,
measure (upload, server path, numpy array) identical column by column to `anacal-cli measure
--local`, oversize message -> RESOURCE_EXHAUSTED, truncated / non-FITS / short uploads ->
INVALID_ARGUMENT or DATA_LOSS with health still SERVING, a path outside the roots ->
PERMISSION_DENIED, SIGTERM during a stream drains and exits 0; simulation, fit and jobs when the
daemon offers them.

Run by CTest with /usr/bin/python3; env: PYTHONPATH=<build>/python, ANACALD (set once the anacald
target exists; until then the whole file is skipped, exit 77), ANACAL_CLI.
"""
import hashlib
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import unittest

import grpc
import numpy as np
from astropy.io import fits
from astropy.table import Table

from anacal_client import AnacalError, Client
from anacal_client.daemon import Daemon
from anacal_client._proto.anacal.v1 import common_pb2, measure_pb2, measure_pb2_grpc

ANACALD = os.environ.get("ANACALD", "")
ANACAL_CLI = os.environ.get("ANACAL_CLI", "")
PSF = {"model": "moffat", "fwhm": 0.8, "beta": 2.5}
# Skip only while the anacald target does not exist (CTest then passes no ANACALD); once it
# exists, a missing binary is a failure, not a skip.
SKIP = None if ANACALD else "ANACALD is not set: the anacald target does not exist yet in this build"


def require_binaries():
    for name, path in (("ANACALD", ANACALD), ("ANACAL_CLI", ANACAL_CLI)):
        if not os.access(path, os.X_OK):
            raise AssertionError(f"{name}={path!r} is not built (cmake --build <build> --target "
                                 f"{'anacald' if name == 'ANACALD' else 'anacal-cli'})")

def run_cli(*args, check=True):
    out = subprocess.run([ANACAL_CLI, *args], capture_output=True, text=True, timeout=300)
    if check and out.returncode != 0:
        raise AssertionError(f"anacal-cli {' '.join(args)} -> {out.returncode}\n{out.stderr}")
    return out


def simulate(path, size=256, seed=1, *extra):
    run_cli("simulate", "constant-shear", "--local", "--g", "0.02", "--size", str(size), "--seed", str(seed),
            "-o", path, *extra)


def local_catalogue(image, out):
    run_cli("-q", "measure", "--local", image, "--psf-fwhm", str(PSF["fwhm"]), "--psf-beta", str(PSF["beta"]),
            "-o", out)
    return Table.read(out, hdu="CATALOG")


def assert_identical(test, got, want):
    test.assertEqual(got.colnames, want.colnames)
    test.assertEqual(len(got), len(want))
    for name in want.colnames:
        a, b = np.asarray(got[name]), np.asarray(want[name])
        test.assertEqual(a.dtype.kind, b.dtype.kind, name)
        test.assertEqual(a.dtype.itemsize, b.dtype.itemsize, name)
        test.assertTrue(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f"column {name} differs")


def start_daemon(root, *extra):
    return Daemon(ANACALD, args=["--allowed-root", root, "--threads", "1", "--exit-timeout", "30",
                                 *extra]).start()


@unittest.skipIf(SKIP, SKIP)
class DaemonTests(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        require_binaries()
        cls.tmp = tempfile.mkdtemp(prefix="anacal-client-daemon-")
        cls.root = os.path.join(cls.tmp, "root")
        os.makedirs(cls.root)
        cls.image = os.path.join(cls.root, "sim.fits")
        simulate(cls.image)
        cls.local = local_catalogue(cls.image, os.path.join(cls.tmp, "local_anacal.fits"))
        cls.daemon = start_daemon(cls.root)
        cls.client = Client(cls.daemon.target, timeout=120)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        rc = cls.daemon.stop()
        cls.daemon.cleanup()
        shutil.rmtree(cls.tmp, ignore_errors=True)
        assert rc == 0, f"anacald exited with {rc}"

    def assert_serving(self):
        self.assertEqual(self.client.health(), "SERVING")

    def test_health(self):
        self.assert_serving()
        self.assertEqual(self.client.health("anacal.v1.MeasurementService"), "SERVING")

    def test_info(self):
        info = self.client.info()
        self.assertEqual(info["api_version"], "anacal.v1")
        self.assertEqual(info["limits"]["max_message_bytes"], 8 << 20)
        self.assertIn(os.path.realpath(self.root), [os.path.realpath(r) for r in info["allowed_roots"]])
        self.assertTrue(info["build"]["server_version"])

    def test_measure_upload_is_identical_to_local(self):
        t = self.client.measure(self.image, psf=PSF)
        assert_identical(self, t, self.local)
        self.assertEqual(t.meta["summary"]["detections"], len(self.local))
        for key in ("CONFSHA", "PSFSHA", "IMAGESHA", "NOISEVAR", "PIXSCALE"):
            self.assertEqual(t.meta[key], self.local.meta[key], key)

    def test_schema_header_carries_the_fits_header_cards(self):
        # docs/design/service.md: the conventions are stated in every catalogue header, streamed or written.
        t = self.client.measure(self.image, psf=PSF, server_path=True)
        volatile = {"EXTNAME", "DATE", "CHECKSUM", "DATASUM", "COMMENT", "HISTORY", "comments", "LONGSTRN"}
        # TCOMMn (column descriptions, which astropy leaves in meta) are the streamed columns' descriptions.
        tcomm = re.compile(r"TCOMM\d+$")
        missing = [k for k in self.local.meta if k not in volatile and not tcomm.match(k) and k not in t.meta]
        self.assertEqual(missing, [], "schema header cards missing from the stream")
        names = self.local.colnames
        for k in self.local.meta:
            if tcomm.match(k):
                self.assertEqual(t[names[int(k[5:]) - 1]].description, self.local.meta[k], k)
        for key in ("PIXCONV", "XAXIS", "YAXIS", "SHEARCON"):
            self.assertEqual(t.meta[key], self.local.meta[key], key)

    def test_measure_server_path_is_identical_to_local(self):
        t = self.client.measure(self.image, psf=PSF, server_path=True)
        assert_identical(self, t, self.local)

    def test_mask_array_and_star_catalogue_uploads_equal_local(self):
        # Issue 15 item 2 through the API: MeasureImageRequest.mask (an array, uploaded as FITS) and
        # .star_catalog (a FITS table x, y, r) give the catalogue `measure --local --mask --star-catalog` gives.
        from astropy.io import fits
        mask = np.zeros((256, 256), np.uint8)
        mask[40:70, 100:180] = 1
        mask_path = os.path.join(self.tmp, "mask.fits")
        fits.PrimaryHDU(mask).writeto(mask_path, overwrite=True)
        stars = os.path.join(self.tmp, "stars.fits")
        fits.BinTableHDU.from_columns([fits.Column(name=n, format="E", array=v) for n, v in
                                       (("x", [128.0, -3.0]), ("y", [200.0, 20.0]), ("r", [9.0, 6.5]))],
                                      name="STARS").writeto(stars, overwrite=True)
        out = os.path.join(self.tmp, "masked_local.fits")
        run_cli("-q", "measure", "--local", self.image, "--psf-fwhm", str(PSF["fwhm"]), "--psf-beta", str(PSF["beta"]),
                "--mask", mask_path, "--star-catalog", stars, "-o", out)
        local = Table.read(out, hdu="CATALOG")
        t = self.client.measure(self.image, psf=PSF, mask=mask, star_catalog=stars)
        assert_identical(self, t, local)
        self.assertIn("mask_fraction", t.colnames)
        for key in ("NMASKPIX", "NSTARPIX", "NMASKED", "STARSHA", "NSTARDSC"):
            self.assertEqual(t.meta[key], local.meta[key], key)
        self.assertEqual(t.meta["STARCAT"], "stars.fits")

    def test_measure_to_a_fits_file(self):
        out = os.path.join(self.tmp, "streamed_anacal.fits")
        summary = self.client.measure_to_file(self.image, out, psf=PSF)
        streamed = self.client.measure(self.image, psf=PSF, output_format="ecsv")
        assert_identical(self, streamed, self.local)  # the Table comes from the streamed ECSV
        self.assertEqual(summary["detections"], len(self.local))
        assert_identical(self, Table.read(out, hdu="CATALOG"), self.local)
        fitsverify = os.environ.get("FITSVERIFY")
        if fitsverify:
            check = subprocess.run([fitsverify, "-q", out], capture_output=True, text=True)
            self.assertEqual(check.returncode, 0, check.stdout + check.stderr)
        with self.assertRaises(FileExistsError):
            self.client.measure_to_file(self.image, out, psf=PSF)

    def test_dry_run_reports_the_memory_estimate_and_measures_nothing(self):
        s = self.client.dry_run(self.image, psf=PSF, server_path=True)
        self.assertEqual((int(s["nx"]), int(s["ny"])), (256, 256))
        # image + generated noise image (float64) at least
        self.assertGreaterEqual(int(s["memory_estimate_bytes"]), 2 * 8 * 256 * 256)
        self.assertEqual(int(s.get("detections", 0)), 0)
        uploaded = self.client.dry_run(self.image, psf=PSF, no_renoise=True)
        self.assertLess(int(uploaded["memory_estimate_bytes"]), int(s["memory_estimate_bytes"]))
        with self.assertRaises(AnacalError) as e:
            self.client.dry_run(self.image, psf=PSF, server_path=True, overrides=["no_such_key=3"])
        self.assertEqual(e.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)

    def test_measure_typed_columns_equal_raw_columns(self):
        raw = self.client.measure(self.image, psf=PSF, server_path=True)
        typed = self.client.measure(self.image, psf=PSF, server_path=True, raw_columns=False)
        assert_identical(self, typed, raw)

    def test_measure_numpy_array(self):
        with fits.open(self.image) as hdul:
            hdu = next(h for h in hdul if h.data is not None and h.data.ndim == 2)
            data, header = hdu.data.copy(), hdu.header
        kw = {}
        for key, name in (("NOISEVAR", "noise_variance"), ("PIXSCALE", "pixel_scale")):
            if key in header:
                kw[name] = float(header[key])
        # Without a pixel scale the error names the keyword (the server's text keeps the CLI flag).
        self.assertIn("pixel_scale", kw)
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(data, psf=PSF, noise_variance=kw.get("noise_variance", 0.35))
        self.assertIn("pixel_scale=", str(ctx.exception))
        self.assertNotIn("--pixel-scale", str(ctx.exception))
        self.assertIn("--pixel-scale", ctx.exception.details())
        from_array = self.client.measure(data, psf=PSF, **kw)
        from_file = self.client.measure(self.image, psf=PSF, **kw)
        # A bare array carries no WCS: its ra/dec are NaN where the file's come from its TAN WCS.
        self.assertTrue(np.all(np.isnan(from_array["ra"])) and np.all(np.isnan(from_array["dec"])))
        self.assertFalse(np.any(np.isnan(from_file["ra"])))
        from_file["ra"], from_file["dec"] = from_array["ra"], from_array["dec"]
        assert_identical(self, from_array, from_file)
        self.assertGreater(len(from_array), 0)

    def test_measure_an_astropy_hdulist_or_hdu_equals_its_file(self):
        # Issue 15 item 4: measure(path_or_hdulist): an HDUList (or one HDU) is uploaded with its
        # headers, so the WCS, PIXSCALE and NOISEVAR of the file still apply: same catalogue bits.
        from_file = self.client.measure(self.image, psf=PSF)
        with fits.open(self.image) as hdul:
            from_hdulist = self.client.measure(hdul, psf=PSF)
            hdu = next(h for h in hdul if h.data is not None and h.data.ndim == 2)
            from_hdu = self.client.measure(fits.ImageHDU(data=hdu.data, header=hdu.header), psf=PSF)
        self.assertFalse(np.any(np.isnan(from_hdulist["ra"])))
        assert_identical(self, from_hdulist, from_file)
        assert_identical(self, from_hdu, from_file)
        with self.assertRaisesRegex(TypeError, "image: give a FITS path, an astropy HDUList"):
            self.client.measure(object(), psf=PSF)

    def test_an_uploaded_psf_is_named_by_its_file_name_never_by_the_spool_path(self):
        # The PSF card holds the PSF description, which names the PSF file: for an upload it must be
        # the client's name; no header card may tell a client where the server spools its files.
        psf = os.path.join(self.tmp, "my_psf.fits")
        run_cli("psf", "render", "--fwhm", str(PSF["fwhm"]), "--beta", str(PSF["beta"]), "--size", "64",
                "--pixel-scale", "0.2", "--normalize", "-o", psf)
        t = self.client.measure(self.image, psf=psf)
        self.assertIn("my_psf.fits", t.meta["PSF"])
        for key, value in t.meta.items():
            if isinstance(value, str):
                self.assertNotIn("spool", value, key)
                self.assertNotIn("anacald-", value, key)

    def test_wcs_options_reach_the_server(self):
        # The simulated image's TAN WCS (north up, east left): the sky frame flips e2 only, up to the
        # local frame's turn away from the centre (the meridians converge: ~1e-5 rad here).
        pixel = self.client.measure(self.image, psf=PSF)
        sky = self.client.measure(self.image, psf=PSF, shear_frame="sky")
        self.assertEqual(sky.meta["SHFRAME"], "sky")
        self.assertEqual(pixel.meta["SHFRAME"], "pixel")
        np.testing.assert_allclose(np.asarray(sky["fpfs_e1"]), np.asarray(pixel["fpfs_e1"]), rtol=0, atol=2e-5)
        np.testing.assert_allclose(np.asarray(sky["fpfs_e2"]), -np.asarray(pixel["fpfs_e2"]), rtol=0, atol=2e-5)
        self.assertFalse(np.allclose(np.asarray(sky["fpfs_e2"]), np.asarray(pixel["fpfs_e2"]), rtol=0, atol=1e-3))
        ignored = self.client.measure(self.image, psf=PSF, ignore_wcs=True)
        self.assertTrue(np.all(np.isnan(ignored["ra"])))
        self.assertTrue(ignored.meta["WCSUSED"].startswith("ignored"))
        with self.assertRaises(ValueError):
            self.client.measure(self.image, psf=PSF, shear_frame="radec")

    def test_oversize_message_is_resource_exhausted(self):
        channel = grpc.insecure_channel(self.daemon.target, options=[("grpc.max_send_message_length", 64 << 20)])
        stub = measure_pb2_grpc.MeasurementServiceStub(channel)
        blob = b"\0" * (9 << 20)
        reqs = iter([measure_pb2.UploadImageRequest(header=measure_pb2.UploadHeader(
                         file_name="big.fits", total_bytes=len(blob), sha256=hashlib.sha256(blob).hexdigest())),
                     measure_pb2.UploadImageRequest(chunk=blob)])
        with self.assertRaises(grpc.RpcError) as ctx:
            stub.UploadImage(reqs, timeout=60)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.RESOURCE_EXHAUSTED)
        channel.close()
        self.assert_serving()

    def test_truncated_fits_upload(self):
        with open(self.image, "rb") as f:
            data = f.read()
        truncated = data[: len(data) // 2 + 17]
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(truncated, psf=PSF)
        self.assertIn(ctx.exception.code(), (grpc.StatusCode.INVALID_ARGUMENT, grpc.StatusCode.DATA_LOSS),
                      str(ctx.exception))
        self.assert_serving()

    def test_non_fits_upload(self):
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(b"this is not a FITS file\n" * 200, psf=PSF)
        self.assertIn(ctx.exception.code(), (grpc.StatusCode.INVALID_ARGUMENT, grpc.StatusCode.DATA_LOSS),
                      str(ctx.exception))
        self.assert_serving()

    def test_upload_shorter_than_announced_is_data_loss(self):
        channel = grpc.insecure_channel(self.daemon.target)
        stub = measure_pb2_grpc.MeasurementServiceStub(channel)
        with open(self.image, "rb") as f:
            data = f.read()
        reqs = iter([measure_pb2.UploadImageRequest(header=measure_pb2.UploadHeader(
                         file_name="sim.fits", total_bytes=len(data), sha256=hashlib.sha256(data).hexdigest())),
                     measure_pb2.UploadImageRequest(chunk=data[:4096])])
        with self.assertRaises(grpc.RpcError) as ctx:
            stub.UploadImage(reqs, timeout=60)
        self.assertIn(ctx.exception.code(), (grpc.StatusCode.DATA_LOSS, grpc.StatusCode.INVALID_ARGUMENT))
        channel.close()
        self.assert_serving()

    def test_path_outside_roots_is_permission_denied(self):
        outside = os.path.join(self.tmp, "outside.fits")
        shutil.copyfile(self.image, outside)
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(outside, psf=PSF, server_path=True)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.PERMISSION_DENIED, str(ctx.exception))
        # A path that climbs out of the root is outside too.
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(os.path.join(self.root, "..", "outside.fits"), psf=PSF, server_path=True)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.PERMISSION_DENIED, str(ctx.exception))

    def test_missing_upload_is_not_found(self):
        from anacal_client._proto.anacal.v1 import common_pb2

        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(common_pb2.ImageSource(upload_id="no-such-upload"), psf=PSF)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.NOT_FOUND, str(ctx.exception))

    def test_unknown_setting_through_overrides_is_invalid_argument(self):
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(self.image, psf=PSF, server_path=True, overrides=["no_such_key=3"])
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.INVALID_ARGUMENT, str(ctx.exception))

    def optional(self, fn):
        try:
            return fn()
        except AnacalError as err:
            if err.code() == grpc.StatusCode.UNIMPLEMENTED:
                self.skipTest(f"anacald does not implement this yet: {err}")
            raise

    def test_simulation_matches_local(self):
        res = self.optional(lambda: self.client.simulate_constant_shear(0.02, size=128, seed=4))
        local = os.path.join(self.tmp, "sim_local.fits")
        run_cli("simulate", "constant-shear", "--local", "--g", "0.02", "--size", "128", "--seed", "4",
                "-o", local)
        np.testing.assert_array_equal(res.data("image"), fits.getdata(local))

    def test_fit_profile(self):
        theta_lo = np.array([60.0, 120.0, 240.0, 480.0])
        theta_hi = theta_lo * 2
        g_t = np.array([0.06, 0.04, 0.025, 0.012])
        res = self.optional(lambda: self.client.fit_profile(theta_lo, theta_hi, g_t, sigma=0.1 * g_t + 0.002,
                                                            z_lens=0.25, z_source=1.0, optimize_only=True))
        self.assertIn("log10_mass", res)
        self.assertTrue(13 < res["log10_mass"]["best_fit"] < 16.5, res["log10_mass"])

    def test_measure_job(self):
        out = os.path.join(self.root, "job_anacal.fits")
        job = self.optional(lambda: self.client.submit_job("measure", self.image, psf=PSF, server_path=True,
                                                           server_output_path=out))
        self.assertTrue(job["job_id"])
        self.assertIn(job["job_id"], [j["job_id"] for j in self.client.list_jobs()])
        final = self.client.wait_job(job["job_id"], timeout=120)
        self.assertEqual(final["state"], "JOB_STATE_SUCCEEDED", final)
        self.assertEqual(self.client.get_job(job["job_id"])["state"], "JOB_STATE_SUCCEEDED")
        written = final["result_location"][0] if final.get("result_location") else out
        assert_identical(self, Table.read(written, hdu="CATALOG"), self.local)
        # fetch_job: the bytes of the server's file, in memory and into a directory (not over an
        # existing file without overwrite=True).
        fetched = self.client.fetch_job(job["job_id"])
        with open(written, "rb") as f:
            self.assertEqual(fetched, {os.path.basename(written): f.read()})
        into = os.path.join(self.tmp, "fetched")
        paths = self.client.fetch_job(job["job_id"], into)
        self.assertEqual(paths, {os.path.basename(written): os.path.join(into, os.path.basename(written))})
        assert_identical(self, Table.read(paths[os.path.basename(written)], hdu="CATALOG"), self.local)
        with self.assertRaises(FileExistsError):
            self.client.fetch_job(job["job_id"], into)
        self.client.fetch_job(job["job_id"], into, overwrite=True)

    def test_the_same_request_as_a_stream_and_as_a_job_gives_the_same_catalogue(self):
        # One request path (issue 14): MeasureImage and a measure job build the request with the
        # same code, so every FpfsSettings field (EstimatorConfig.fpfs), every other EstimatorConfig
        # scalar, a preset and a PSF HDU give the same settings and the same catalogue bytes both ways.
        psf_path = os.path.join(self.root, "psf_in_hdu.fits")
        if not os.path.exists(psf_path):
            run_cli("psf", "render", "--model", "moffat", "--fwhm", "0.8", "--beta", "2.5", "--size", "64", "--normalize",
                    "-o", os.path.join(self.tmp, "psf_primary.fits"))
            stamp = fits.getdata(os.path.join(self.tmp, "psf_primary.fits"))
            fits.HDUList([fits.PrimaryHDU(), fits.ImageHDU(np.zeros((8, 8))),
                          fits.ImageHDU(stamp, name="PSF")]).writeto(psf_path)
        every_field = dict(preset="paper_table1", npix=48, sigma_shapelets=0.5, kmax_thres=1e-11, bound=30,
                           sigma_shapelets1=0.6, sigma_shapelets2=-1.0, threshold_units="sigma",
                           fthres=7.5, pthres=0.1, snr_min=6.5, r2_min=0.06, omega_r2=4.1, v_min=0.4,
                           omega_v=0.8, c0=7.1, m00_max=4000.0, mag_zero=30.5, noise_variance=0.3,
                           pixel_scale=0.2)
        scalar = [f.name for f in common_pb2.FpfsSettings.DESCRIPTOR.fields]
        scalar += [f.name for f in common_pb2.EstimatorConfig.DESCRIPTOR.fields
                   if f.label != f.LABEL_REPEATED and f.message_type is None and not f.GetOptions().deprecated]
        self.assertEqual(sorted(set(scalar) - set(every_field)), [], "set every FpfsSettings and EstimatorConfig field here")
        req = self.client.measure_request(self.image, psf_path, server_path=True, renoise_seed=3,
                                          output_format="fits", **every_field)
        self.assertEqual(sorted(f.name for f, _ in req.estimator.fpfs.ListFields()),
                         sorted(f.name for f in common_pb2.FpfsSettings.DESCRIPTOR.fields))
        req.psf.image.hdu = "PSF"
        streamed = self.client._run_measure(req, None, 120)
        job_req = measure_pb2.MeasureImageRequest()
        job_req.CopyFrom(req)
        out = os.path.join(self.root, "same_request_job_anacal.fits")
        job_req.output.server_output_path = out
        job_req.output.overwrite = True
        job = self.client.submit_job(job_req)
        final = self.client.wait_job(job["job_id"], timeout=120)
        self.assertEqual(final["state"], "JOB_STATE_SUCCEEDED", final)
        self.assertGreater(streamed.meta["summary"]["detections"], 10)
        self.assertEqual(final["measure_summary"]["settings_sha256"], streamed.meta["summary"]["settings_sha256"])
        with fits.open(out) as job_file, fits.open(io.BytesIO(next(iter(streamed.meta["files"].values())))) as s:
            self.assertEqual(job_file["CATALOG"].data.tobytes(), s["CATALOG"].data.tobytes())
            for key in ("CONFSHA", "PSFSHA", "IMAGESHA", "NOISEVAR", "PIXSCALE"):
                self.assertEqual(job_file["CATALOG"].header[key], s["CATALOG"].header[key], key)

    def psf_grid_files(self):
        """The varying_psf reference grid copied under the root, and the CLI's --local catalogue of
        the reference field measured with it."""
        ref = os.path.join(os.environ["ANACAL_REFERENCE_DIR"], "fpfs")
        d = os.path.join(self.root, "grid")
        if not os.path.isdir(d):
            os.makedirs(d)
            for name in ("psf_grid.json", "psf_grid.fits", "psf.fits"):
                shutil.copy(os.path.join(ref, "varying_psf", name), d)
            shutil.copy(os.path.join(ref, "isolated_exp", "image.fits"), d)
            run_cli("-q", "measure", "--local", os.path.join(d, "image.fits"), "--psf", os.path.join(d, "psf.fits"),
                    "--psf-grid", os.path.join(d, "psf_grid.json"), "--noise-seed", "2", "--noise-variance", "0.3549",
                    "--pixel-scale", "0.2", "-o", os.path.join(self.tmp, "grid_local.fits"))
        return d, Table.read(os.path.join(self.tmp, "grid_local.fits"), hdu="CATALOG")

    def test_psf_grid_layout_file_or_typed_is_identical_to_local(self):
        # measure(psf_grid="grid.json") sends the layout typed and uploads (or names) the cube; the
        # catalogue is --local's, psf_cell and the PSFG* cards included; (cube, x_edges, y_edges)
        # with an array cube gives the same columns.
        d, local = self.psf_grid_files()
        common = dict(noise_variance=0.3549, pixel_scale=0.2, renoise_seed=2)
        image, psf, layout = (os.path.join(d, n) for n in ("image.fits", "psf.fits", "psf_grid.json"))
        uploaded = self.client.measure(image, psf, psf_grid=layout, **common)
        assert_identical(self, uploaded, local)
        self.assertEqual(local.colnames[-1], "psf_cell")
        self.assertGreater(len(set(local["psf_cell"])), 1)
        for key in ("PSFGRID", "PSFGJSHA", "PSFGCUBE", "PSFGCSHA", "PSFGNX", "PSFGNY"):
            self.assertEqual(uploaded.meta[key], local.meta[key], key)
        with open(layout, "rb") as f:
            layout_bytes = f.read()
        self.assertEqual(uploaded.meta["PSFGJSHA"], hashlib.sha256(layout_bytes).hexdigest())
        assert_identical(self, self.client.measure(image, psf, psf_grid=layout, server_path=True, **common), local)
        spec = json.loads(layout_bytes)
        cube = fits.getdata(os.path.join(d, "psf_grid.fits"))
        typed = self.client.measure(image, psf, psf_grid=(cube, spec["x_edges"], spec["y_edges"]), **common)
        assert_identical(self, typed, local)
        self.assertEqual(typed.meta["PSFGRID"], "anacal.v1.PsfGrid")
        self.assertNotIn("PSFGJSHA", typed.meta)
        # A bad layout: INVALID_ARGUMENT with the message of --local.
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(image, psf, psf_grid=(cube, spec["x_edges"][::-1], spec["y_edges"]), **common)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("x_edges must be strictly increasing", str(ctx.exception))
        self.assert_serving()

    def test_psf_grid_as_a_stream_and_as_a_job_gives_the_same_catalogue(self):
        d, local = self.psf_grid_files()
        req = self.client.measure_request(os.path.join(d, "image.fits"), os.path.join(d, "psf.fits"),
                                          psf_grid=os.path.join(d, "psf_grid.json"), server_path=True,
                                          renoise_seed=2, noise_variance=0.3549, pixel_scale=0.2, output_format="fits")
        streamed = self.client._run_measure(req, None, 120)
        job_req = measure_pb2.MeasureImageRequest()
        job_req.CopyFrom(req)
        out = os.path.join(self.root, "grid_job_anacal.fits")
        job_req.output.server_output_path = out
        job_req.output.overwrite = True
        final = self.client.wait_job(self.client.submit_job(job_req)["job_id"], timeout=120)
        self.assertEqual(final["state"], "JOB_STATE_SUCCEEDED", final)
        with fits.open(out) as job_file, fits.open(io.BytesIO(next(iter(streamed.meta["files"].values())))) as s:
            self.assertEqual(job_file["CATALOG"].data.tobytes(), s["CATALOG"].data.tobytes())
            self.assertEqual(job_file["CATALOG"].columns.names[-1], "psf_cell")
            for key in ("PSFGRID", "PSFGJSHA", "PSFGCUBE", "PSFGCSHA", "PSFSHA", "IMAGESHA"):
                self.assertEqual(job_file["CATALOG"].header[key], s["CATALOG"].header[key], key)
        assert_identical(self, Table.read(out, hdu="CATALOG"), local)


@unittest.skipIf(SKIP, SKIP)
class TlsAndTokens(unittest.TestCase):
    """Client(root_certificates=..., token=...): TLS channel composed with access-token credentials."""

    def test_token_over_tls(self):
        require_binaries()
        openssl = shutil.which("openssl")
        if not openssl:
            self.skipTest("openssl is not installed: no certificate to test TLS with")
        with tempfile.TemporaryDirectory() as tmp:
            cert, key = os.path.join(tmp, "server.crt"), os.path.join(tmp, "server.key")
            subprocess.run([openssl, "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-subj",
                            "/CN=localhost", "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost",
                            "-keyout", key, "-out", cert], check=True, capture_output=True, timeout=60)
            tokens = os.path.join(tmp, "tokens")
            with open(tokens, "w") as f:
                f.write(hashlib.sha256(b"s3cret-token").hexdigest() + "\n")
            os.chmod(tokens, 0o600)
            d = Daemon(ANACALD, args=["--tls-cert", cert, "--tls-key", key, "--token-file", tokens]).start()
            try:
                with Client(d.target, token="s3cret-token", root_certificates=cert, timeout=30) as c:
                    self.assertEqual(c.info()["api_version"], "anacal.v1")
                for token in ("wrong", None):
                    with Client(d.target, token=token, root_certificates=cert, timeout=30) as c:
                        with self.assertRaises(AnacalError) as ctx:
                            c.info()
                        self.assertEqual(ctx.exception.code(), grpc.StatusCode.UNAUTHENTICATED, str(ctx.exception))
                self.assertEqual(d.stop(timeout=60), 0, d.log())
            finally:
                d.kill()
                d.cleanup()
            # Plaintext loopback: the token travels as call metadata.
            d = Daemon(ANACALD, args=["--token-file", tokens]).start()
            try:
                with Client(d.target, token="s3cret-token", timeout=30) as c:
                    self.assertEqual(c.health(), "SERVING")
                    self.assertEqual(c.info()["api_version"], "anacal.v1")
                with Client(d.target, token="wrong", timeout=30) as c:
                    with self.assertRaises(AnacalError) as ctx:
                        c.info()
                    self.assertEqual(ctx.exception.code(), grpc.StatusCode.UNAUTHENTICATED, str(ctx.exception))
                self.assertEqual(d.stop(timeout=60), 0, d.log())
            finally:
                d.kill()
                d.cleanup()


@unittest.skipIf(SKIP, SKIP)
class ShutdownTests(unittest.TestCase):
    def test_sigterm_during_a_stream_drains_and_exits_0(self):
        require_binaries()
        with tempfile.TemporaryDirectory() as tmp:
            image = os.path.join(tmp, "big.fits")
            simulate(image, 1024, 2, "--density", "20")  # a big, sparse field: quick to render, not to measure
            d = start_daemon(tmp)
            client = Client(d.target, timeout=300)
            stub = measure_pb2_grpc.MeasurementServiceStub(client.channel)
            req = client.measure_request(image, psf=PSF, server_path=True)
            health_after = []

            def watch_health():
                # After SIGTERM the daemon must stop reporting SERVING (NOT_SERVING, then gone).
                for _ in range(200):
                    try:
                        status = client.health(timeout=2)
                    except AnacalError as err:
                        status = err.code().name
                    if status != "SERVING":
                        health_after.append(status)
                        return
                    threading.Event().wait(0.05)

            try:
                kinds, watcher = [], None
                for ev in stub.MeasureImage(req, timeout=300):
                    kinds.append(ev.WhichOneof("event"))
                    if watcher is None and kinds[-1] != "summary":
                        os.kill(d.pid, signal.SIGTERM)  # the stream is open: drain must finish it
                        watcher = threading.Thread(target=watch_health)
                        watcher.start()
                self.assertIsNotNone(watcher, f"the first event was the summary: {kinds}")
                self.assertEqual(kinds[-1], "summary", kinds)
                self.assertIn("schema", kinds)
                rc = d.stop(timeout=60)
                watcher.join()
                self.assertEqual(rc, 0, d.log())
                self.assertTrue(health_after and health_after[0] in ("NOT_SERVING", "UNAVAILABLE"), health_after)
            finally:
                client.close()
                d.kill()
                d.cleanup()

if __name__ == "__main__":
    result = unittest.main(exit=False, verbosity=2).result
    if not result.wasSuccessful():
        sys.exit(1)
    sys.exit(77 if result.testsRun and len(result.skipped) == result.testsRun else 0)
