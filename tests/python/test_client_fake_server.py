"""anacal_client.Client against an in-process Python stand-in of the anacal.v1 services (no
anacald needed): chunked upload with size and SHA-256, measure from a path and from a numpy array,
progress callbacks, the catalogue Table, error translation, bearer metadata, whole-call retry on
UNAVAILABLE, simulation outputs written to paths, health and info.

Run by CTest with /usr/bin/python3 and PYTHONPATH=<build>/python.
"""
import hashlib
import io
import os
import sys
import tempfile
import unittest
from concurrent import futures

import grpc
import numpy as np
from astropy.io import fits

from anacal_client import AnacalError, Client
from anacal_client._proto.anacal.v1 import common_pb2 as c
from anacal_client._proto.anacal.v1 import (info_pb2, info_pb2_grpc, measure_pb2, measure_pb2_grpc,
                                            simulate_pb2, simulate_pb2_grpc)
from anacal_client._proto.grpc_health.v1 import health_pb2, health_pb2_grpc


class FakeMeasurement(measure_pb2_grpc.MeasurementServiceServicer):
    def __init__(self):
        self.uploads = {}
        self.chunk_sizes = []
        self.metadata = []
        self.fail_next_with_unavailable = 0
        self.deleted = []
        self.last_request = None

    def UploadImage(self, request_iterator, context):
        self.metadata.append(dict(context.invocation_metadata()))
        header = None
        trailer_sha = None
        data = bytearray()
        for part in request_iterator:
            kind = part.WhichOneof("part")
            if kind == "header":
                header = part.header
            elif kind == "trailer":
                trailer_sha = part.trailer.sha256
            else:
                self.chunk_sizes.append(len(part.chunk))
                data.extend(part.chunk)
        claimed = trailer_sha or (header.sha256 if header else "")
        if header is None or header.total_bytes != len(data) or \
                hashlib.sha256(data).hexdigest() != claimed:
            context.abort(grpc.StatusCode.DATA_LOSS, "upload: size or SHA-256 mismatch")
        if not bytes(data).startswith(b"SIMPLE"):
            context.abort(grpc.StatusCode.INVALID_ARGUMENT, f"upload {header.file_name}: not a FITS file")
        uid = f"u{len(self.uploads) + 1}"
        self.uploads[uid] = bytes(data)
        return measure_pb2.UploadImageResponse(upload_id=uid, bytes=len(data), sha256=claimed)

    def DeleteUpload(self, request, context):
        self.deleted.append(request.upload_id)
        self.uploads.pop(request.upload_id, None)
        return measure_pb2.DeleteUploadResponse()

    def MeasureImage(self, request, context):
        self.last_request = request
        src = request.image
        if src.WhichOneof("source") == "server_path":
            if not src.server_path.startswith("/data/"):
                context.abort(grpc.StatusCode.PERMISSION_DENIED, f"{src.server_path}: outside the allowed roots")
            image = np.ones((4, 6))
        else:
            if src.upload_id not in self.uploads:
                context.abort(grpc.StatusCode.NOT_FOUND, f"upload {src.upload_id} not found")
            with fits.open(io.BytesIO(self.uploads[src.upload_id])) as hdul:
                image = hdul[0].data.astype(float)
        rid = request.request_id
        yield measure_pb2.MeasureEvent(request_id=rid, progress=c.Progress(stage="measure", done=0, total=2))
        schema = c.CatalogSchema(name="catalog", total_rows=image.shape[0])
        schema.columns.add(name="y", dtype=c.DATA_TYPE_FLOAT64, unit="pix")
        schema.columns.add(name="row_sum", dtype=c.DATA_TYPE_FLOAT64)
        schema.header.add(key="NX", value=str(image.shape[1]), kind=c.HeaderCard.KIND_INT)
        yield measure_pb2.MeasureEvent(request_id=rid, schema=schema)
        if self.fail_next_with_unavailable:
            self.fail_next_with_unavailable -= 1
            context.abort(grpc.StatusCode.UNAVAILABLE, "draining")
        ys = np.arange(image.shape[0], dtype=float)
        sums = image.sum(axis=1)
        half = len(ys) // 2
        for lo, hi in ((0, half), (half, len(ys))):
            b = c.CatalogBatch(name="catalog", first_row=lo, n_rows=hi - lo)
            b.columns.add().raw_le = ys[lo:hi].astype("<f8").tobytes()
            b.columns.add().f8.values.extend(sums[lo:hi].tolist())
            yield measure_pb2.MeasureEvent(request_id=rid, batch=b)
        yield measure_pb2.MeasureEvent(request_id=rid, log=c.LogRecord(level=c.LOG_LEVEL_WARNING, message="fake"))
        yield measure_pb2.MeasureEvent(request_id=rid, progress=c.Progress(stage="measure", done=2, total=2))
        yield measure_pb2.MeasureEvent(request_id=rid, summary=measure_pb2.MeasureSummary(
            request_id=rid, nx=image.shape[1], ny=image.shape[0], detections=image.shape[0],
            noise_variance=request.estimator.noise_variance))


class FakeSimulation(simulate_pb2_grpc.SimulationServiceServicer):
    corrupt = False

    def SimulateField(self, request, context):
        for name in ["image"] + (["noise_image"] if request.field.noise_image else []):
            hdu = fits.PrimaryHDU(np.full((8, 8), 1.0 if name == "image" else 2.0, dtype=np.float32))
            buf = io.BytesIO()
            hdu.writeto(buf)
            data = buf.getvalue()
            digest = hashlib.sha256(data).hexdigest()
            if self.corrupt:
                digest = "0" * 64
            half = len(data) // 2
            yield simulate_pb2.SimulateEvent(file=c.FileChunk(name=name, file_name=f"sim_{name}.fits",
                                                              offset=0, data=data[:half]))
            yield simulate_pb2.SimulateEvent(file=c.FileChunk(name=name, offset=half, data=data[half:], last=True,
                                                              total_bytes=len(data), sha256=digest))
        yield simulate_pb2.SimulateEvent(summary=simulate_pb2.SimulateSummary(request_id=request.request_id,
                                                                              sources=3))


class FakeInfo(info_pb2_grpc.InfoServiceServicer):
    def GetServerInfo(self, request, context):
        info = info_pb2.ServerInfo(api_version="anacal.v1", threads=2)
        info.limits.max_pixels = 100000000
        return info


class FakeHealth(health_pb2_grpc.HealthServicer):
    def Check(self, request, context):
        if request.service not in ("", "anacal.v1.MeasurementService"):
            context.abort(grpc.StatusCode.NOT_FOUND, "unknown service")
        return health_pb2.HealthCheckResponse(status=health_pb2.HealthCheckResponse.SERVING)


class ClientAgainstFakeServer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = grpc.server(futures.ThreadPoolExecutor(max_workers=4),
                                 options=[("grpc.max_receive_message_length", 8 << 20)])
        cls.measurement = FakeMeasurement()
        cls.simulation = FakeSimulation()
        measure_pb2_grpc.add_MeasurementServiceServicer_to_server(cls.measurement, cls.server)
        simulate_pb2_grpc.add_SimulationServiceServicer_to_server(cls.simulation, cls.server)
        info_pb2_grpc.add_InfoServiceServicer_to_server(FakeInfo(), cls.server)
        health_pb2_grpc.add_HealthServicer_to_server(FakeHealth(), cls.server)
        port = cls.server.add_insecure_port("127.0.0.1:0")
        cls.server.start()
        cls.target = f"127.0.0.1:{port}"
        cls.client = Client(cls.target, token="s3cret", timeout=30)
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.stop(None)
        cls.tmp.cleanup()

    def test_health_and_info(self):
        self.assertEqual(self.client.health(), "SERVING")
        self.assertEqual(self.client.health("anacal.v1.MeasurementService"), "SERVING")
        with self.assertRaises(AnacalError) as ctx:
            self.client.health("nope")
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.NOT_FOUND)
        info = self.client.info()
        self.assertEqual(info["api_version"], "anacal.v1")
        self.assertEqual(info["limits"]["max_pixels"], 100000000)

    def test_measure_a_file_upload_in_chunks(self):
        image = np.random.default_rng(1).normal(size=(600, 600))  # 2.9 MB as float64: 3 chunks
        path = os.path.join(self.tmp.name, "big.fits")
        fits.PrimaryHDU(image).writeto(path)
        before = len(self.measurement.chunk_sizes)
        seen = []
        t = self.client.measure(path, noise_variance=0.25, progress=seen.append)
        sizes = self.measurement.chunk_sizes[before:]
        self.assertEqual(sum(sizes), os.path.getsize(path))
        self.assertTrue(all(0 < s <= 1 << 20 for s in sizes), sizes)
        self.assertEqual(len(sizes), 3)
        self.assertEqual(len(t), 600)
        np.testing.assert_allclose(np.asarray(t["row_sum"]), image.sum(axis=1))
        np.testing.assert_array_equal(np.asarray(t["y"]), np.arange(600.0))
        self.assertEqual(str(t["y"].unit), "pix")
        self.assertEqual(t.meta["NX"], 600)
        self.assertEqual(t.meta["summary"]["detections"], 600)
        self.assertEqual(t.meta["summary"]["noise_variance"], 0.25)
        self.assertEqual(t.meta["log"][0]["message"], "fake")
        stages = [p["stage"] for p in seen]
        self.assertIn("upload", stages)
        self.assertEqual(seen[-1], {"stage": "measure", "done": 2, "total": 2, "rows_emitted": 0,
                                    "elapsed_s": 0.0, "eta_s": 0.0})
        # The upload is deleted once the measurement is done.
        self.assertNotIn(self.measurement.deleted[-1], self.measurement.uploads)
        # The token went into the call metadata (plaintext channel).
        self.assertEqual(self.measurement.metadata[-1].get("authorization"), "Bearer s3cret")

    def test_measure_a_numpy_array(self):
        image = np.arange(20.0, dtype=np.float32).reshape(4, 5)
        t = self.client.measure(image, psf={"model": "moffat", "fwhm": 0.8, "beta": 2.5}, snr_min=8,
                                renoise_seed=11)
        np.testing.assert_allclose(np.asarray(t["row_sum"]), image.sum(axis=1))
        req = self.measurement.last_request
        self.assertEqual(req.psf.model, c.PSF_MODEL_MOFFAT)
        self.assertEqual(req.estimator.fpfs.snr_min, 8.0)  # the FpfsSettings message, not the deprecated flat field
        self.assertFalse(req.estimator.HasField("snr_min"))
        self.assertEqual((req.renoise, req.noise_seed), (measure_pb2.RENOISE_MODE_SEED, 11))
        self.assertTrue(req.output.raw_columns)

    def test_server_path_and_permission_denied(self):
        t = self.client.measure("/data/field.fits", server_path=True)
        self.assertEqual(len(t), 4)
        self.assertEqual(self.measurement.last_request.image.server_path, "/data/field.fits")
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure("/etc/passwd", server_path=True)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.PERMISSION_DENIED)
        self.assertIn("PERMISSION_DENIED", str(ctx.exception))

    def test_bad_upload_surfaces_the_status(self):
        path = os.path.join(self.tmp.name, "not.fits")
        with open(path, "wb") as f:
            f.write(b"plain text, not FITS")
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure(path)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)

    def test_unknown_setting_is_refused_before_upload(self):
        before = len(self.measurement.uploads)
        with self.assertRaisesRegex(ValueError, "snr_mim"):
            self.client.measure(np.zeros((4, 4)), snr_mim=3)
        self.assertEqual(len(self.measurement.uploads), before)

    def test_unavailable_mid_stream_is_retried_when_asked(self):
        retrying = Client(self.target, retries=2, timeout=30)
        self.measurement.fail_next_with_unavailable = 1
        t = retrying.measure("/data/x.fits", server_path=True)
        self.assertEqual(len(t), 4)
        self.measurement.fail_next_with_unavailable = 1
        with self.assertRaises(AnacalError) as ctx:
            self.client.measure("/data/x.fits", server_path=True)  # retries=0
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.UNAVAILABLE)
        retrying.close()

    def test_simulation_outputs(self):
        out = os.path.join(self.tmp.name, "sim.fits")
        res = self.client.simulate_constant_shear(0.02, size=8, noise_image=True, out=out)
        self.assertEqual(sorted(res.files), ["image", "noise_image"])
        self.assertEqual(res.paths["noise_image"], os.path.join(self.tmp.name, "sim_noise_image.fits"))
        self.assertEqual(fits.getdata(out)[0, 0], 1.0)
        self.assertEqual(fits.getdata(res.paths["noise_image"])[0, 0], 2.0)
        self.assertEqual(res.data("noise_image").shape, (8, 8))
        self.assertEqual(res.summary["sources"], 3)
        with self.assertRaises(FileExistsError):
            self.client.simulate_constant_shear(0.02, size=8, out=out)
        FakeSimulation.corrupt = True
        try:
            with self.assertRaisesRegex(ValueError, "SHA-256"):
                self.client.simulate_cluster(1e15, size=8)
        finally:
            FakeSimulation.corrupt = False

    def test_unimplemented_service_is_a_clean_error(self):
        with self.assertRaises(AnacalError) as ctx:
            self.client.fit_profile([60], [120], [0.05], sigma=[0.01], z_lens=0.25, z_source=1.0)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.UNIMPLEMENTED)
        with self.assertRaises(AnacalError) as ctx:
            self.client.list_jobs()
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.UNIMPLEMENTED)

    def test_examples(self):
        import subprocess

        examples = os.path.join(os.path.dirname(__file__), "..", "..", "client", "python", "examples")
        names = sorted(n for n in os.listdir(examples) if n.endswith(".py"))
        self.assertEqual(names, ["fit_profile.py", "jobs.py", "measure_image.py", "simulate_and_measure.py"])
        import py_compile

        for name in names:
            py_compile.compile(os.path.join(examples, name), cfile=os.path.join(self.tmp.name, name + "c"),
                               doraise=True)
        out = subprocess.run([sys.executable, os.path.join(examples, "measure_image.py"), "/data/field.fits",
                              "--server", self.target, "--server-path"], capture_output=True, text=True, timeout=60)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertIn("/data/field.fits: 4 detections", out.stdout)


if __name__ == "__main__":
    result = unittest.main(exit=False, verbosity=2).result
    if not result.wasSuccessful():
        sys.exit(1)
    sys.exit(77 if result.testsRun and len(result.skipped) == result.testsRun else 0)
