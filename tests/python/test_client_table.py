"""anacal_client without a server: catalogue batches -> astropy Table (typed columns and the raw_le
fast path, units, header meta, consistency checks), request builders (estimator settings, PSF,
renoise, fit), dict conversion and the round-robin service config.

Run by CTest with /usr/bin/python3 and PYTHONPATH=<build>/python.
"""
import json
import sys
import unittest

import numpy as np
import astropy.units as u

import anacal_client
from anacal_client import _requests as rq
from anacal_client import catalog_table
from anacal_client._convert import message_to_dict
from anacal_client._proto.anacal.v1 import common_pb2 as c
from anacal_client._proto.anacal.v1 import measure_pb2
from anacal_client._proto.anacal.v1 import simulate_pb2

COLUMNS = [("x", c.DATA_TYPE_FLOAT64, "pix"), ("fpfs_m00", c.DATA_TYPE_FLOAT32, "arcsec-2"),
           ("mask_value", c.DATA_TYPE_INT32, ""), ("id", c.DATA_TYPE_INT64, ""),
           ("is_peak", c.DATA_TYPE_BOOL, "")]
DTYPES = [np.float64, np.float32, np.int32, np.int64, np.bool_]
TYPED = ["f8", "f4", "i4", "i8", "b1"]


def schema(total_rows=0):
    s = c.CatalogSchema(name="catalog", total_rows=total_rows)
    for name, dtype, unit in COLUMNS:
        s.columns.add(name=name, dtype=dtype, unit=unit, description=f"{name} column")
    s.header.add(key="PRESET", value="anacal_071", kind=c.HeaderCard.KIND_STRING, comment="estimator preset")
    s.header.add(key="NPIX", value="64", kind=c.HeaderCard.KIND_INT)
    s.header.add(key="SNR_MIN", value="12.5", kind=c.HeaderCard.KIND_DOUBLE)
    s.header.add(key="RENOISE", value="T", kind=c.HeaderCard.KIND_BOOL)
    return s


def rows(first, n):
    r = np.arange(first, first + n)
    return [r * 0.5 + 1e-300 * (r % 3), (r * 0.25).astype(np.float32), (r * 7 - 3).astype(np.int32),
            (r.astype(np.int64) << 40) - 5, (r % 2 == 0)]


def batch(first, n, raw):
    b = c.CatalogBatch(name="catalog", first_row=first, n_rows=n)
    for values, dtype, case in zip(rows(first, n), DTYPES, TYPED):
        col = b.columns.add()
        if raw:
            col.raw_le = np.asarray(values, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()
        else:
            getattr(col, case).values.extend(np.asarray(values, dtype=dtype).tolist())
    return b


class TableTests(unittest.TestCase):
    def check_table(self, t, n):
        self.assertEqual(t.colnames, [name for name, _, _ in COLUMNS])
        self.assertEqual(len(t), n)
        want = rows(0, n)
        for (name, _, _), dtype, values in zip(COLUMNS, DTYPES, want):
            self.assertEqual(t[name].dtype, np.dtype(dtype), name)
            np.testing.assert_array_equal(np.asarray(t[name]), np.asarray(values, dtype=dtype), err_msg=name)
        self.assertEqual(t["x"].unit, u.pix)
        self.assertEqual(t["fpfs_m00"].unit, u.arcsec ** -2)
        self.assertIsNone(t["id"].unit)
        self.assertEqual(t["x"].description, "x column")
        self.assertEqual(t.meta["PRESET"], "anacal_071")
        self.assertEqual(t.meta["NPIX"], 64)
        self.assertIsInstance(t.meta["NPIX"], int)
        self.assertEqual(t.meta["SNR_MIN"], 12.5)
        self.assertIs(t.meta["RENOISE"], True)
        self.assertEqual(t.meta["header_comments"]["PRESET"], "estimator preset")

    def test_typed_batches(self):
        t = catalog_table(schema(7), [batch(0, 4, False), batch(4, 3, False)], summary={"detections": 7})
        self.check_table(t, 7)
        self.assertEqual(t.meta["summary"]["detections"], 7)

    def test_raw_le_batches(self):
        t = catalog_table(schema(), [batch(0, 5, True), batch(5, 0, True), batch(5, 6, True)])
        self.check_table(t, 11)
        self.assertTrue(t["x"].data.flags.writeable)

    def test_mixed_encodings_give_the_same_table(self):
        a = catalog_table(schema(), [batch(0, 3, True), batch(3, 5, False)])
        b = catalog_table(schema(), [batch(0, 8, False)])
        for name in a.colnames:
            np.testing.assert_array_equal(np.asarray(a[name]), np.asarray(b[name]))

    def test_big_endian_host_independence(self):
        # raw_le is little-endian by contract; the Table holds native-order arrays.
        t = catalog_table(schema(), [batch(0, 3, True)])
        self.assertTrue(t["id"].dtype.isnative)

    def test_empty_catalogue_keeps_columns_and_dtypes(self):
        t = catalog_table(schema(), [])
        self.assertEqual(len(t), 0)
        self.assertEqual(t["id"].dtype, np.int64)

    def test_batch_out_of_order_is_rejected(self):
        with self.assertRaisesRegex(ValueError, "starts at row 4, expected 3"):
            catalog_table(schema(), [batch(0, 3, True), batch(4, 2, True)])

    def test_raw_length_mismatch_names_the_column(self):
        b = batch(0, 3, True)
        b.columns[1].raw_le = b.columns[1].raw_le[:-1]
        with self.assertRaisesRegex(ValueError, "fpfs_m00"):
            catalog_table(schema(), [b])

    def test_wrong_typed_case_is_rejected(self):
        b = batch(0, 2, False)
        b.columns[0].f4.values.extend([1.0, 2.0])  # x is float64 in the schema
        with self.assertRaisesRegex(ValueError, "'x'.*f4"):
            catalog_table(schema(), [b])

    def test_total_rows_checked(self):
        with self.assertRaisesRegex(ValueError, "2 rows received, schema announced 5"):
            catalog_table(schema(5), [batch(0, 2, True)])

    def test_column_count_checked(self):
        b = batch(0, 2, True)
        del b.columns[-1]
        with self.assertRaisesRegex(ValueError, "4 columns, the schema 5"):
            catalog_table(schema(), [b])


class BuilderTests(unittest.TestCase):
    def test_estimator_settings(self):
        cfg = rq.estimator_config({"snr_min": 10, "npix": 32.0, "preset": "paper_table1",
                                   "overrides": "c0=4", "yaml": ["m00_max: 100"]})
        # The FPFS settings travel in the one FpfsSettings message, never in the deprecated flat fields.
        self.assertEqual(cfg.fpfs.snr_min, 10.0)
        self.assertEqual(cfg.fpfs.npix, 32)
        self.assertEqual(cfg.fpfs.preset, c.ESTIMATOR_PRESET_PAPER_TABLE1)
        self.assertEqual(list(cfg.overrides), ["c0=4"])
        self.assertEqual(list(cfg.yaml), ["m00_max: 100"])
        self.assertFalse(cfg.fpfs.HasField("c0"))
        self.assertFalse(cfg.HasField("snr_min") or cfg.HasField("npix") or cfg.preset)
        cfg = rq.estimator_config({"threshold_units": "sigma", "sigma_shapelets1": 0.6, "preset": "anacal071",
                                   "m00_max": -1, "mag_zero": 27})
        self.assertEqual(cfg.fpfs.threshold_units, c.FPFS_THRESHOLD_UNITS_SIGMA)
        self.assertEqual(cfg.fpfs.sigma_shapelets1, 0.6)
        self.assertEqual(cfg.fpfs.preset, c.ESTIMATOR_PRESET_ANACAL_071)  # the settings' name works too
        self.assertEqual(cfg.fpfs.m00_max, -1.0)
        self.assertEqual(cfg.mag_zero, 27.0)

    def test_unknown_settings_are_named(self):
        with self.assertRaises(ValueError) as ctx:
            rq.estimator_config({"snr_mn": 1, "sigma": 2, "c0": 4})
        self.assertIn("snr_mn", str(ctx.exception))
        self.assertIn("sigma", str(ctx.exception))
        self.assertNotIn("c0,", str(ctx.exception).split("(known")[0])

    def test_bad_values_and_presets(self):
        with self.assertRaisesRegex(ValueError, "npix"):
            rq.estimator_config({"npix": "many"})
        with self.assertRaisesRegex(ValueError, "preset: unknown value 'nope'"):
            rq.estimator_config({"preset": "nope"})

    def test_psf_specs(self):
        spec = rq.psf_spec({"model": "moffat", "fwhm": 0.8, "beta": 2.5}, None)
        self.assertEqual((spec.model, spec.fwhm, spec.beta), (c.PSF_MODEL_MOFFAT, 0.8, 2.5))
        spec = rq.psf_spec({"model": "gaussian", "fwhm": 0.7}, None)
        self.assertEqual(spec.model, c.PSF_MODEL_GAUSSIAN)
        self.assertIsNone(rq.psf_spec(None, None))
        spec = rq.psf_spec("/data/psf.fits", lambda v, what: c.ImageSource(server_path=v))
        self.assertEqual((spec.model, spec.image.server_path), (c.PSF_MODEL_IMAGE, "/data/psf.fits"))
        with self.assertRaisesRegex(ValueError, "fwmh"):
            rq.psf_spec({"fwmh": 0.8}, None)

    def test_renoise_modes(self):
        req = measure_pb2.MeasureImageRequest()
        rq.renoise_fields(req, noise_source=None, renoise_seed=7, no_renoise=False)
        self.assertEqual((req.renoise, req.noise_seed), (measure_pb2.RENOISE_MODE_SEED, 7))
        req = measure_pb2.MeasureImageRequest()
        rq.renoise_fields(req, noise_source=c.ImageSource(upload_id="u1"), renoise_seed=None, no_renoise=False)
        self.assertEqual((req.renoise, req.noise.upload_id), (measure_pb2.RENOISE_MODE_NOISE_IMAGE, "u1"))
        with self.assertRaisesRegex(ValueError, "at most one"):
            rq.renoise_fields(req, noise_source=None, renoise_seed=1, no_renoise=True)

    def test_array_to_fits(self):
        from astropy.io import fits
        import io

        img = np.arange(12.0).reshape(3, 4)
        data = rq.array_to_fits(img)
        with fits.open(io.BytesIO(data)) as hdul:
            np.testing.assert_array_equal(hdul[0].data, img)
        with self.assertRaisesRegex(ValueError, "2-D"):
            rq.array_to_fits(np.zeros(5))

    def test_fit_request(self):
        req = anacal_client.Client.fit_request([60, 120], [120, 240], [0.05, 0.03], covariance=np.eye(2) * 1e-4,
                                               z_lens=0.25, z_source=1.0, concentration="relation",
                                               relation="ishiyama21", rmin_mpc=0.2, seed=3, walkers=8)
        self.assertEqual(list(req.covariance.values), [1e-4, 0.0, 0.0, 1e-4])
        self.assertEqual(req.concentration, 3)
        self.assertEqual((req.walkers, req.seed, req.relation), (8, 3, "ishiyama21"))
        with self.assertRaisesRegex(ValueError, "unknown fit option.*zlens"):
            rq.fit_profile_request([1], [2], [0.1], zlens=0.3)
        with self.assertRaisesRegex(ValueError, "covariance: shape"):
            rq.fit_profile_request([1], [2], [0.1], covariance=np.eye(2))

    def test_simulation_options(self):
        client = anacal_client.Client("127.0.0.1:9")
        req = client.simulate_request("constant_shear", g=0.02, component=2, sign="-", size=256, seed=5,
                                      noise_image=True, layout="grid")
        self.assertEqual((req.constant_shear.g, req.constant_shear.component, req.constant_shear.sign),
                         (0.02, 2, "-"))
        self.assertEqual((req.field.size, req.field.seed, req.field.noise_image, req.field.layout),
                         (256, 5, True, 3))
        self.assertEqual(req.output.format, c.OUTPUT_FORMAT_FITS)
        req = client.simulate_request("cluster", mass=1e15, rotation=1, twin="shape", shear_sign=-1)
        self.assertEqual((req.field.rotation, req.field.twin, req.field.shear_sign), (1, simulate_pb2.TWIN_SHAPE, -1))
        self.assertEqual(client.simulate_request("cluster", twin="scene").field.twin, simulate_pb2.TWIN_SCENE)
        with self.assertRaisesRegex(ValueError, "twin: unknown value 'both'"):
            client.simulate_request("cluster", twin="both")
        # Issue 16's opt-in speed options by their CLI names; unset is the exact default.
        fast = client.simulate_request("cluster", render_fft="compact", noise_generator="boxmuller").field
        self.assertEqual((fast.render_fft, fast.noise_generator),
                         (c.RENDER_FFT_COMPACT, c.NOISE_GENERATOR_BOXMULLER))
        plain = client.simulate_request("cluster").field
        self.assertEqual((plain.render_fft, plain.noise_generator),
                         (c.RENDER_FFT_UNSPECIFIED, c.NOISE_GENERATOR_UNSPECIFIED))
        with self.assertRaisesRegex(ValueError, "render_fft: unknown value 'fast'"):
            client.simulate_request("cluster", render_fft="fast")
        with self.assertRaisesRegex(ValueError, "unknown simulation option.*sizee"):
            client.simulate_request("cluster", mass=1e15, sizee=10)
        client.close()

    def test_message_to_dict_keeps_ints_and_enum_names(self):
        s = measure_pb2.MeasureSummary(detections=2 ** 40, g1=0.01)
        s.warnings.append("w")
        d = message_to_dict(s)
        self.assertEqual(d["detections"], 2 ** 40)
        self.assertEqual(d["w_positive"], 0)
        self.assertEqual(d["warnings"], ["w"])
        self.assertNotIn("timings", d)
        cfg = message_to_dict(c.EstimatorConfig(preset=1, snr_min=0.0))
        self.assertEqual(cfg["preset"], "ESTIMATOR_PRESET_ANACAL_071")
        self.assertEqual(cfg["snr_min"], 0.0)      # explicitly set optional field
        self.assertNotIn("c0", cfg)                # unset optional field

    def test_service_config_round_robin_and_retry(self):
        self.assertTrue(anacal_client.is_multi_address("ipv4:127.0.0.1:1,127.0.0.1:2"))
        self.assertFalse(anacal_client.is_multi_address("127.0.0.1:1"))
        cfg = json.loads(json.dumps(anacal_client.service_config("round_robin")))
        self.assertEqual(cfg["loadBalancingConfig"], [{"round_robin": {}}])
        policy = cfg["methodConfig"][0]["retryPolicy"]
        self.assertEqual(policy["retryableStatusCodes"], ["UNAVAILABLE"])
        names = {n["service"] for n in cfg["methodConfig"][0]["name"]}
        self.assertIn("anacal.v1.MeasurementService", names)
        multi = anacal_client.Client("ipv4:127.0.0.1:1,127.0.0.1:2")
        self.assertEqual(multi.retries, 3)
        with self.assertRaisesRegex(ValueError, "single-address"):
            multi.upload(b"SIMPLE")
        multi.close()

    def test_error_names_the_code(self):
        import grpc

        err = anacal_client.AnacalError(grpc.StatusCode.PERMISSION_DENIED, "/etc is outside the allowed roots")
        self.assertIsInstance(err, grpc.RpcError)
        self.assertEqual(err.code(), grpc.StatusCode.PERMISSION_DENIED)
        self.assertEqual(str(err), "PERMISSION_DENIED: /etc is outside the allowed roots")


if __name__ == "__main__":
    result = unittest.main(exit=False, verbosity=1).result
    if not result.wasSuccessful():
        sys.exit(1)
    sys.exit(77 if result.testsRun and len(result.skipped) == result.testsRun else 0)
