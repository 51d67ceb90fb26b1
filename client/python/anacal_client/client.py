"""anacal_client.Client: the anacal.v1 API without touching generated code."""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterator, List, Mapping, Optional, Union

import grpc

from . import _requests as rq
from ._convert import message_to_dict
from ._proto.anacal.v1 import (common_pb2, fit_pb2, fit_pb2_grpc, info_pb2, info_pb2_grpc,
                               jobs_pb2, jobs_pb2_grpc, measure_pb2, measure_pb2_grpc,
                               simulate_pb2, simulate_pb2_grpc)
from ._proto.grpc_health.v1 import health_pb2, health_pb2_grpc
from ._table import CatalogAssembler
from .errors import AnacalError, from_rpc_error, translated

CHUNK_BYTES = 1 << 20          # upload chunks: the server's limit is 1 MiB per chunk
MAX_MESSAGE_BYTES = 8 << 20    # the daemon's default receive/send limit
SERVICES = ("anacal.v1.InfoService", "anacal.v1.MeasurementService", "anacal.v1.SimulationService",
            "anacal.v1.FitService", "anacal.v1.JobService", "grpc.health.v1.Health")

ProgressCallback = Callable[[Dict[str, Any]], None]
PathLike = Union[str, "os.PathLike[str]"]


def is_multi_address(target: str) -> bool:
    """A static list like ipv4:127.0.0.1:5001,127.0.0.1:5002 (several backends, one channel)."""
    return "," in target


def service_config(load_balancing: Optional[str] = "round_robin", max_attempts: int = 5) -> Dict[str, Any]:
    """Round-robin over every resolved address, and transparent retries on UNAVAILABLE (a replica
    that is draining or gone). gRPC retries only until the first response arrives; Client retries
    whole idempotent calls beyond that (see `retries`)."""
    cfg: Dict[str, Any] = {
        "methodConfig": [{
            "name": [{"service": s} for s in SERVICES],
            "retryPolicy": {
                "maxAttempts": max_attempts,
                "initialBackoff": "0.1s",
                "maxBackoff": "1s",
                "backoffMultiplier": 2,
                "retryableStatusCodes": ["UNAVAILABLE"],
            },
        }],
    }
    if load_balancing:
        cfg["loadBalancingConfig"] = [{load_balancing: {}}]
    return cfg


def _progress_dict(p: common_pb2.Progress) -> Dict[str, Any]:
    return message_to_dict(p)


@dataclass
class SimulationResult:
    """The outputs of a simulation: FITS bytes per logical name ("image", "noise_image",
    "truth", "psf"), the server's suggested file names, the summary, and written paths."""
    files: Dict[str, bytes] = field(default_factory=dict)
    file_names: Dict[str, str] = field(default_factory=dict)
    summary: Dict[str, Any] = field(default_factory=dict)
    paths: Dict[str, str] = field(default_factory=dict)
    log: List[Dict[str, Any]] = field(default_factory=list)

    def hdus(self, name: str = "image"):
        """The named output as an astropy HDUList (read from memory)."""
        import io

        from astropy.io import fits

        return fits.open(io.BytesIO(self.files[name]))

    def data(self, name: str = "image"):
        with self.hdus(name) as hdul:
            for hdu in hdul:
                if hdu.data is not None:
                    return hdu.data.copy()
        raise ValueError(f"simulation output '{name}' has no data")


def _table_from_file(data: bytes, fmt: int):
    import io

    from astropy.table import Table

    if fmt == common_pb2.OUTPUT_FORMAT_ECSV:
        return Table.read(data.decode("utf-8"), format="ascii.ecsv")
    return Table.read(io.BytesIO(data), format="fits", hdu="CATALOG")


def _write_atomic(path: str, data: bytes, overwrite: bool) -> None:
    if os.path.exists(path) and not overwrite:
        raise FileExistsError(f"{path} exists (pass overwrite=True)")
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".fits", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


class _FileCollector:
    """FileChunk events -> whole files, with offset and SHA-256 checks."""

    def __init__(self):
        self.parts: Dict[str, List[bytes]] = {}
        self.sizes: Dict[str, int] = {}
        self.names: Dict[str, str] = {}
        self.done: Dict[str, bytes] = {}

    def add(self, chunk: common_pb2.FileChunk) -> None:
        name = chunk.name or "file"
        if name in self.done:
            raise ValueError(f"output '{name}': chunk after its last chunk")
        size = self.sizes.get(name, 0)
        if chunk.offset != size:
            raise ValueError(f"output '{name}': chunk at offset {chunk.offset}, expected {size}")
        self.parts.setdefault(name, []).append(chunk.data)
        self.sizes[name] = size + len(chunk.data)
        if chunk.file_name:
            self.names[name] = chunk.file_name
        if chunk.last:
            data = b"".join(self.parts.pop(name))
            if chunk.total_bytes and chunk.total_bytes != len(data):
                raise ValueError(f"output '{name}': {len(data)} bytes, server sent {chunk.total_bytes}")
            if chunk.sha256 and hashlib.sha256(data).hexdigest() != chunk.sha256.lower():
                raise ValueError(f"output '{name}': SHA-256 mismatch")
            self.done[name] = data

    def finish(self) -> Dict[str, bytes]:
        if self.parts:
            raise ValueError(f"output(s) {', '.join(self.parts)} ended without a last chunk")
        return self.done


class Client:
    """A connection to anacald.

    target: "host:port", "unix:/path.sock", "dns:///name:port", or a static list
    "ipv4:127.0.0.1:5001,127.0.0.1:5002" (round-robin with retries on UNAVAILABLE).
    token: bearer token (sent as `authorization: Bearer ...`); root_certificates: PEM bytes or a
    path, which switches to TLS. timeout: default deadline in seconds for every call (None = none).
    retries: how often an idempotent call that failed with UNAVAILABLE is re-run (default 3 for a
    multi-address target, 0 otherwise).
    """

    def __init__(self, target: str, token: Optional[str] = None,
                 root_certificates: Optional[Union[bytes, PathLike]] = None,
                 timeout: Optional[float] = None, *, retries: Optional[int] = None,
                 load_balancing: Optional[str] = None, options: Optional[List[tuple]] = None):
        self.target = target
        self.timeout = timeout
        self.multi_address = is_multi_address(target)
        self.retries = (3 if self.multi_address else 0) if retries is None else int(retries)
        opts = [("grpc.max_receive_message_length", MAX_MESSAGE_BYTES),
                ("grpc.max_send_message_length", MAX_MESSAGE_BYTES),
                ("grpc.enable_retries", 1)]
        # No client keepalive by default: pings the server's policy does not permit end in
        # GOAWAY(too_many_pings) and would kill long, silent measurement streams.
        lb = load_balancing or ("round_robin" if self.multi_address else None)
        opts.append(("grpc.service_config", json.dumps(service_config(lb))))
        opts.extend(options or [])
        self._metadata: Optional[List[tuple]] = None
        if root_certificates is not None:
            if not isinstance(root_certificates, (bytes, bytearray)):
                with open(root_certificates, "rb") as f:
                    root_certificates = f.read()
            creds = grpc.ssl_channel_credentials(root_certificates=bytes(root_certificates))
            if token:
                creds = grpc.composite_channel_credentials(
                    creds, grpc.access_token_call_credentials(token))
            self._channel = grpc.secure_channel(target, creds, options=opts)
        else:
            # Plaintext is for loopback and unix sockets; call credentials need TLS, so a token
            # goes into the metadata of each call instead.
            self._channel = grpc.insecure_channel(target, options=opts)
            if token:
                self._metadata = [("authorization", f"Bearer {token}")]
        self._info = info_pb2_grpc.InfoServiceStub(self._channel)
        self._measure = measure_pb2_grpc.MeasurementServiceStub(self._channel)
        self._simulate = simulate_pb2_grpc.SimulationServiceStub(self._channel)
        self._fit = fit_pb2_grpc.FitServiceStub(self._channel)
        self._jobs = jobs_pb2_grpc.JobServiceStub(self._channel)
        self._health = health_pb2_grpc.HealthStub(self._channel)

    # -- plumbing ---------------------------------------------------------------------------
    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def channel(self) -> grpc.Channel:
        return self._channel

    def _kw(self, timeout: Optional[float] = None) -> Dict[str, Any]:
        t = self.timeout if timeout is None else timeout
        kw: Dict[str, Any] = {}
        if t is not None:
            kw["timeout"] = t
        if self._metadata:
            kw["metadata"] = self._metadata
        return kw

    def _retrying(self, attempt: Callable[[], Any], idempotent: bool = True) -> Any:
        tries = self.retries + 1 if idempotent else 1
        for k in range(tries):
            try:
                return attempt()
            except grpc.RpcError as err:
                e = from_rpc_error(err)
                if e.code() != grpc.StatusCode.UNAVAILABLE or k + 1 == tries:
                    raise e from None
                time.sleep(min(0.1 * 2 ** k, 1.0))

    # -- info and health --------------------------------------------------------------------
    @translated
    def info(self, timeout: Optional[float] = None) -> Dict[str, Any]:
        """GetServerInfo as a dict (versions, effective estimator defaults, limits, features)."""
        return self._retrying(lambda: message_to_dict(
            self._info.GetServerInfo(info_pb2.GetServerInfoRequest(), **self._kw(timeout))))

    @translated
    def health(self, service: str = "", timeout: Optional[float] = 10.0) -> str:
        """grpc.health.v1 status name: "SERVING", "NOT_SERVING", "SERVICE_UNKNOWN", ..."""
        resp = self._health.Check(health_pb2.HealthCheckRequest(service=service), **self._kw(timeout))
        return health_pb2.HealthCheckResponse.ServingStatus.Name(resp.status)

    def wait_ready(self, timeout: float = 30.0) -> None:
        """Block until the channel connects (raises AnacalError UNAVAILABLE after `timeout`)."""
        try:
            grpc.channel_ready_future(self._channel).result(timeout=timeout)
        except grpc.FutureTimeoutError:
            raise AnacalError(grpc.StatusCode.UNAVAILABLE,
                              f"{self.target}: not ready after {timeout} s") from None

    # -- uploads ----------------------------------------------------------------------------
    @translated
    def upload(self, source: Union[PathLike, bytes], file_name: Optional[str] = None,
               progress: Optional[ProgressCallback] = None) -> str:
        """Upload a FITS file (path or bytes) in <= 1 MiB chunks; returns the upload id.

        The SHA-256 is computed while sending and goes in the trailer (one pass over the data)."""
        if isinstance(source, (bytes, bytearray, memoryview)):
            data: Optional[memoryview] = memoryview(bytes(source))
            path = None
            total = len(data)
            name = file_name or "array.fits"
        else:
            data = None
            path = os.fspath(source)
            total = os.path.getsize(path)
            name = file_name or os.path.basename(path)

        def requests():
            yield measure_pb2.UploadImageRequest(header=measure_pb2.UploadHeader(
                file_name=name, total_bytes=total, content_type="application/fits"))
            h = hashlib.sha256()
            sent = 0
            if data is not None:
                blocks = (data[i:i + CHUNK_BYTES] for i in range(0, total, CHUNK_BYTES))
            else:
                f = open(path, "rb")
                blocks = iter(lambda: f.read(CHUNK_BYTES), b"")
            try:
                for block in blocks:
                    h.update(block)
                    yield measure_pb2.UploadImageRequest(chunk=bytes(block))
                    sent += len(block)
                    if progress:
                        progress({"stage": "upload", "done": sent, "total": total})
            finally:
                if data is None:
                    f.close()
            yield measure_pb2.UploadImageRequest(trailer=measure_pb2.UploadTrailer(sha256=h.hexdigest()))

        if self.multi_address:
            raise ValueError(f"{self.target}: uploads are held by one server, so they need a "
                             "single-address Client; with several replicas pass server paths "
                             "(server_path=True) on a shared file system")
        resp = self._measure.UploadImage(requests(), **self._kw())
        return resp.upload_id

    @translated
    def delete_upload(self, upload_id: str) -> None:
        self._measure.DeleteUpload(measure_pb2.DeleteUploadRequest(upload_id=upload_id), **self._kw())

    def _source(self, value: Any, what: str, server_path: bool, uploads: List[str],
                progress: Optional[ProgressCallback]) -> common_pb2.ImageSource:
        if isinstance(value, common_pb2.ImageSource):
            return value
        hdus = rq.hdus_to_fits(value)
        if hdus is not None:
            uploads.append(self.upload(hdus, file_name=f"{what}.fits", progress=progress))
            return common_pb2.ImageSource(upload_id=uploads[-1])
        if rq.is_array(value):
            uploads.append(self.upload(rq.array_to_fits(value), file_name=f"{what}.fits", progress=progress))
            return common_pb2.ImageSource(upload_id=uploads[-1])
        if isinstance(value, (bytes, bytearray)):
            uploads.append(self.upload(bytes(value), file_name=f"{what}.fits", progress=progress))
            return common_pb2.ImageSource(upload_id=uploads[-1])
        try:
            path = os.fspath(value)
        except TypeError:
            raise TypeError(f"{what}: give a FITS path, an astropy HDUList or HDU, a numpy array or FITS bytes, "
                            f"not {type(value).__name__}") from None
        if server_path:
            return common_pb2.ImageSource(server_path=path if os.path.isabs(path) else os.path.abspath(path))
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{what}: {path} is not a file")
        uploads.append(self.upload(path, progress=progress))
        return common_pb2.ImageSource(upload_id=uploads[-1])

    def _forget(self, uploads: List[str]) -> None:
        for uid in uploads:
            try:
                self.delete_upload(uid)
            except AnacalError:
                pass  # expired or already gone: the TTL cleans up anyway
        uploads.clear()

    # -- measurement ------------------------------------------------------------------------
    def measure_request(self, image: Any, psf: Any = None, noise_image: Any = None,
                        noise_variance: Optional[float] = None, pixel_scale: Optional[float] = None,
                        renoise_seed: Optional[int] = None, no_renoise: bool = False,
                        server_path: bool = False, *, hdu: Optional[str] = None,
                        mask_hdu: Optional[str] = None, mask_bits: int = 0,
                        variance_hdu: Optional[str] = None, mask: Any = None, variance: Any = None,
                        star_catalog: Any = None, psf_grid: Any = None,
                        columns: Optional[List[str]] = None, raw_columns: bool = True,
                        batch_bytes: int = 0, server_output_path: Optional[str] = None,
                        overwrite: bool = False, threads: int = 0, request_id: Optional[str] = None,
                        output_format: Optional[str] = None, uploads: Optional[List[str]] = None,
                        progress: Optional[ProgressCallback] = None,
                        ignore_wcs: bool = False, shear_frame: str = "pixel",
                        **settings) -> measure_pb2.MeasureImageRequest:
        """The MeasureImageRequest `measure` sends (uploads images unless server_path)."""
        frames = {"pixel": measure_pb2.SHEAR_FRAME_PIXEL, "sky": measure_pb2.SHEAR_FRAME_SKY}
        if shear_frame not in frames:
            raise ValueError(f"shear_frame {shear_frame!r}: expected 'pixel' or 'sky'")
        if noise_variance is not None:
            settings["noise_variance"] = noise_variance
        if pixel_scale is not None:
            settings["pixel_scale"] = pixel_scale
        estimator = rq.estimator_config(settings)  # validates names before anything is uploaded
        uploads = [] if uploads is None else uploads
        req = measure_pb2.MeasureImageRequest(request_id=request_id or uuid.uuid4().hex,
                                              estimator=estimator, threads=int(threads))
        req.image.CopyFrom(self._source(image, "image", server_path, uploads, progress))
        if hdu is not None:
            req.image.hdu = str(hdu)
        # Mask and variance planes of the image's own file (anacal-cli --mask-hdu/--variance-hdu):
        # mask_bits = 0 masks every nonzero value; the variance plane's median over unmasked
        # pixels is the noise variance.
        if mask_hdu is not None:
            req.image.mask_hdu = str(mask_hdu)
        if mask_bits:
            req.image.mask_bits = int(mask_bits)
        if variance_hdu is not None:
            req.image.weight_hdu = str(variance_hdu)
        # ... or files of their own (FITS paths, uploaded unless server_path): then mask_hdu and
        # variance_hdu name their HDUs and mask_bits applies to the mask file.
        if mask is not None:
            req.mask.CopyFrom(self._source(mask, "mask", server_path, uploads, progress))
            req.image.mask_hdu, req.image.mask_bits = "", 0
            if mask_hdu is not None:
                req.mask.hdu = str(mask_hdu)
            req.mask.mask_bits = int(mask_bits)
        if variance is not None:
            req.variance.CopyFrom(self._source(variance, "variance", server_path, uploads, progress))
            req.image.weight_hdu = ""
            if variance_hdu is not None:
                req.variance.hdu = str(variance_hdu)
        if star_catalog is not None:
            req.star_catalog.CopyFrom(self._source(star_catalog, "star_catalog", server_path, uploads, progress))
        spec = rq.psf_spec(psf, lambda v, what: self._source(v, what, server_path, uploads, progress))
        if spec is not None:
            req.psf.CopyFrom(spec)
        grid = rq.psf_grid_message(psf_grid, lambda v, what: self._source(v, what, server_path, uploads, progress))
        if grid is not None:
            req.psf_grid.CopyFrom(grid)
        noise = None if noise_image is None else self._source(noise_image, "noise_image", server_path,
                                                               uploads, progress)
        rq.renoise_fields(req, noise_source=noise, renoise_seed=renoise_seed, no_renoise=no_renoise)
        req.wcs.ignore_wcs = bool(ignore_wcs)
        req.wcs.shear_frame = frames[shear_frame]
        req.output.CopyFrom(rq.output_options(raw_columns=raw_columns, columns=columns,
                                              batch_bytes=batch_bytes, fmt=output_format,
                                              server_output_path=server_output_path, overwrite=overwrite))
        return req

    def measure(self, image: Any, psf: Any = None, noise_image: Any = None,
                noise_variance: Optional[float] = None, pixel_scale: Optional[float] = None,
                renoise_seed: Optional[int] = None, no_renoise: bool = False,
                server_path: bool = False, *, progress: Optional[ProgressCallback] = None,
                timeout: Optional[float] = None, **options):
        """Measure an image; returns an astropy Table of the catalogue.

        image: a FITS path (uploaded unless server_path=True), an astropy HDUList or HDU (its headers kept: WCS, PIXSCALE, NOISEVAR, plane EXTNAMEs; uploaded) or a 2-D numpy array. psf: None
        (server default), a FITS path/array, or dict(model="moffat", fwhm=..., beta=...).
        psf_grid: a PSF varying across the field for each source's measurement (psf stays the
        average PSF): a layout JSON path as `anacal-cli measure --psf-grid` (its cube uploaded,
        or named on the server with server_path=True), or (cube, x_edges, y_edges).
        Keyword settings are the FpfsSettings fields (snr_min=10, preset="paper_table1",
        threshold_units="sigma", m00_max=-1 for no upper cut, ...; sent as EstimatorConfig.fpfs)
        and mag_zero, yaml, overrides; also
        hdu, mask_hdu, mask_bits, variance_hdu (planes of the image's file: masked pixels are zeroed
        in the image and renoising noise, the variance plane's median is the noise variance), mask,
        variance, star_catalog (FITS files of their own; the star catalogue a table with x, y, r in
        pixels), columns, raw_columns, batch_bytes, server_output_path, overwrite, threads,
        request_id, ignore_wcs (True: no WCS; pixel scale from pixel_scale or PIXSCALE, ra/dec NaN)
        and shear_frame ("pixel", AnaCal's, or "sky": e1 > 0 east-west, e2 > 0 north-east/south-west,
        docs/design/wcs.md). table.meta holds the header cards and table.meta['summary'] the summary.
        """
        uploads: List[str] = []

        def attempt():
            try:
                req = self.measure_request(image, psf, noise_image, noise_variance, pixel_scale,
                                           renoise_seed, no_renoise, server_path, uploads=uploads,
                                           progress=progress, **options)
                return self._run_measure(req, progress, timeout)
            finally:
                self._forget(uploads)

        return self._retrying(attempt)

    def dry_run(self, image: Any, psf: Any = None, noise_image: Any = None, server_path: bool = False, *,
                timeout: Optional[float] = None, **options) -> Dict[str, Any]:
        """Check a measurement without running it: the server validates the inputs, settings and
        limits and returns the summary with nx, ny, threads and memory_estimate_bytes (its
        estimated peak memory). Same arguments as `measure`."""
        uploads: List[str] = []

        def attempt():
            try:
                req = self.measure_request(image, psf, noise_image, server_path=server_path, uploads=uploads,
                                           **options)
                req.dry_run = True
                summary = None
                for ev in self._measure.MeasureImage(req, **self._kw(timeout)):
                    if ev.WhichOneof("event") == "summary":
                        summary = message_to_dict(ev.summary)
                if summary is None:
                    raise AnacalError(grpc.StatusCode.DATA_LOSS, f"request {req.request_id}: the dry run "
                                      "ended without a summary")
                return summary
            finally:
                self._forget(uploads)

        return self._retrying(attempt)

    def measure_to_file(self, image: Any, path: PathLike, output_format: str = "fits", *,
                        overwrite: bool = False, **kwargs) -> Dict[str, Any]:
        """Measure and write the catalogue file the server streams (FITS or ECSV: the bytes
        `anacal-cli measure --local` would write), atomically; returns the summary."""
        path = os.fspath(path)
        if os.path.exists(path) and not overwrite:
            raise FileExistsError(f"{path} exists (pass overwrite=True)")
        table = self.measure(image, output_format=output_format, **kwargs)
        files = table.meta.get("files", {})
        if len(files) != 1:
            raise AnacalError(grpc.StatusCode.INTERNAL, f"expected one catalogue file, got {sorted(files)}")
        _write_atomic(path, next(iter(files.values())), overwrite)
        return table.meta["summary"]

    def _run_measure(self, req: measure_pb2.MeasureImageRequest,
                     progress: Optional[ProgressCallback], timeout: Optional[float]):
        from astropy.table import Table

        acc: Optional[CatalogAssembler] = None
        log: List[Dict[str, Any]] = []
        summary = None
        files = _FileCollector()
        for ev in self._measure.MeasureImage(req, **self._kw(timeout)):
            kind = ev.WhichOneof("event")
            if kind == "batch":
                if acc is None:
                    raise AnacalError(grpc.StatusCode.INTERNAL, "catalogue batch before its schema")
                acc.add(ev.batch)
            elif kind == "schema":
                acc = CatalogAssembler(ev.schema)
            elif kind == "progress":
                if progress:
                    progress(_progress_dict(ev.progress))
            elif kind == "log":
                log.append(message_to_dict(ev.log))
            elif kind == "file":
                files.add(ev.file)
            elif kind == "summary":
                summary = message_to_dict(ev.summary)
        if summary is None:
            raise AnacalError(grpc.StatusCode.DATA_LOSS, f"request {req.request_id}: stream ended "
                              "without a summary")
        done = files.finish()
        if done and (acc is None or acc.rows == 0):
            # FITS/ECSV output: the file replaces the batches (the schema still comes first).
            table = _table_from_file(next(iter(done.values())), req.output.format)
        elif acc is not None:
            # With server_output_path the rows went to the server's file, not into the stream.
            written = bool(summary.get("server_output_path")) and acc.rows == 0
            table = acc.table(check_rows=not written)
        else:
            table = Table()
        table.meta["summary"] = summary
        table.meta["request_id"] = req.request_id
        if log:
            table.meta["log"] = log
        if done:
            table.meta["files"] = done
        return table

    # -- simulation -------------------------------------------------------------------------
    def _simulation_request(self, kind: str, spec, field_options: Mapping[str, Any],
                            server_output_path: Optional[str], output_stem: Optional[str],
                            overwrite: bool, threads: int,
                            request_id: Optional[str]) -> simulate_pb2.SimulateFieldRequest:
        req = simulate_pb2.SimulateFieldRequest(request_id=request_id or uuid.uuid4().hex,
                                                threads=int(threads))
        req.field.CopyFrom(rq.field_spec(**field_options))
        getattr(req, kind).CopyFrom(spec)
        req.output.CopyFrom(rq.output_options(raw_columns=False, fmt="fits",
                                              server_output_path=server_output_path,
                                              overwrite=overwrite))
        if output_stem:
            req.output_stem = output_stem
        return req

    def simulate_request(self, kind: str, **options) -> simulate_pb2.SimulateFieldRequest:
        """kind "cluster" or "constant_shear"; options as for simulate_cluster/constant_shear."""
        kind_fields = {"cluster": simulate_pb2.ClusterSpec, "constant_shear": simulate_pb2.ConstantShearSpec}
        if kind not in kind_fields:
            raise ValueError(f"simulation kind '{kind}': use 'cluster' or 'constant_shear'")
        common = {k: options.pop(k, d) for k, d in (("server_output_path", None), ("output_stem", None),
                                                    ("overwrite", False), ("threads", 0),
                                                    ("request_id", None))}
        field_opts, kind_opts = rq.split_field_options(options, kind_fields[kind].DESCRIPTOR.fields_by_name)
        spec = rq.cluster_spec(**kind_opts) if kind == "cluster" else rq.constant_shear_spec(**kind_opts)
        return self._simulation_request(kind, spec, field_opts, **common)

    def simulate_cluster(self, mass: Optional[float] = None, *, out: Union[None, PathLike, Mapping[str, PathLike]] = None,
                         progress: Optional[ProgressCallback] = None, timeout: Optional[float] = None,
                         **options) -> SimulationResult:
        """An NFW cluster field (ClusterSpec: mass, concentration, z_lens, z_source, lens_mode,
        halo_x, halo_y; FieldSpec: size, seed, rotation, twin ("scene" or "shape"), shear_sign
        (1 or -1), noise_image, truth, psf_image, render_fft ("galsim" or, faster, "compact"),
        noise_generator ("polar" or, faster, "boxmuller"), ...).
        out: an image path (other outputs beside it as <stem>_<name>.fits) or {name: path}."""
        if mass is not None:
            options["mass"] = mass
        overwrite = bool(options.get("overwrite", False))
        req = self.simulate_request("cluster", **options)
        return self._retrying(lambda: self._run_simulation(req, out, overwrite, progress, timeout))

    def simulate_constant_shear(self, g: Optional[float] = None, *, out=None,
                                progress: Optional[ProgressCallback] = None,
                                timeout: Optional[float] = None, **options) -> SimulationResult:
        """A constant-shear field (ConstantShearSpec: g, component, sign, kappa; FieldSpec options)."""
        if g is not None:
            options["g"] = g
        overwrite = bool(options.get("overwrite", False))
        req = self.simulate_request("constant_shear", **options)
        return self._retrying(lambda: self._run_simulation(req, out, overwrite, progress, timeout))

    def _run_simulation(self, req, out, overwrite, progress, timeout) -> SimulationResult:
        result = SimulationResult()
        files = _FileCollector()
        got_summary = False
        for ev in self._simulate.SimulateField(req, **self._kw(timeout)):
            kind = ev.WhichOneof("event")
            if kind == "file":
                files.add(ev.file)
            elif kind == "progress":
                if progress:
                    progress(_progress_dict(ev.progress))
            elif kind == "log":
                result.log.append(message_to_dict(ev.log))
            elif kind == "summary":
                result.summary = message_to_dict(ev.summary)
                got_summary = True
        if not got_summary:
            raise AnacalError(grpc.StatusCode.DATA_LOSS, f"request {req.request_id}: stream ended "
                              "without a summary")
        result.files = files.finish()
        result.file_names = dict(files.names)
        if out is not None:
            result.paths = self._write_outputs(result.files, out, overwrite)
        return result

    @staticmethod
    def _write_outputs(files: Mapping[str, bytes], out, overwrite: bool) -> Dict[str, str]:
        if isinstance(out, Mapping):
            targets = {name: os.fspath(p) for name, p in out.items()}
            missing = sorted(set(targets) - set(files))
            if missing:
                raise ValueError(f"out: no simulation output named {', '.join(missing)} "
                                 f"(got {', '.join(files)})")
        else:
            path = os.fspath(out)
            stem, ext = os.path.splitext(path)
            targets = {name: path if name == "image" else f"{stem}_{name}{ext or '.fits'}" for name in files}
        for name, path in targets.items():
            _write_atomic(path, files[name], overwrite)
        return targets

    # -- fits -------------------------------------------------------------------------------
    @translated
    def fit_profile(self, theta_lo, theta_hi, g_t, *, sigma=None, covariance=None,
                    covariance_server_path=None, timeout: Optional[float] = None,
                    **options) -> "FitResult":
        """NFW fit of a binned profile (arcsec bins) on the server; options are FitProfileRequest
        fields (z_lens, z_source, concentration="free"|"fixed"|"relation", rmin_mpc, walkers,
        steps, seed, optimize_only, ...). Returns a FitResult in the schema of `anacal-cli fit
        profile --format json` (the same as anacal_client.fit_profile, which runs in this process);
        `result["key"]` reads that JSON."""
        from .analysis import FitResult
        req = self.fit_request(theta_lo, theta_hi, g_t, sigma=sigma, covariance=covariance,
                               covariance_server_path=covariance_server_path, **options)
        resp = self._retrying(lambda: self._fit.FitProfile(req, **self._kw(timeout)))
        return FitResult.from_json(json.loads(resp.json))

    # The light steps run in this process (anacal_client.analysis) with the same results; they are
    # here too so that a notebook needs one object.
    @staticmethod
    def shear(catalogues, **options) -> "ShearResult":
        """anacal_client.shear (in this process)."""
        from .analysis import shear
        return shear(catalogues, **options)

    @staticmethod
    def profile(catalogues, center=None, **options):
        """anacal_client.profile (in this process): an astropy Table with units."""
        from .analysis import profile
        return profile(catalogues, center, **options)

    @staticmethod
    def fit_catalog(catalogues, center=None, **options) -> "FitResult":
        """anacal_client.fit_catalog (in this process)."""
        from .analysis import fit_catalog
        return fit_catalog(catalogues, center, **options)

    @staticmethod
    def covariance(richness_bin, **options) -> "CovarianceResult":
        """anacal_client.covariance (in this process)."""
        from .analysis import covariance
        return covariance(richness_bin, **options)

    @staticmethod
    def fit_request(theta_lo, theta_hi, g_t, **options) -> fit_pb2.FitProfileRequest:
        options.setdefault("request_id", uuid.uuid4().hex)
        return rq.fit_profile_request(theta_lo, theta_hi, g_t, **options)

    # -- jobs -------------------------------------------------------------------------------
    @translated
    def submit_job(self, work: Any, *args, request_id: Optional[str] = None, **kwargs) -> Dict[str, Any]:
        """Submit long-running work; returns the Job as a dict (job_id, state, ...).

        work: a MeasureImageRequest / SimulateFieldRequest / FitProfileRequest, or one of
        "measure", "simulate_cluster", "simulate_constant_shear", "fit_profile" with the arguments
        of that method. Jobs write their outputs on the server (result_location)."""
        req = jobs_pb2.SubmitJobRequest(request_id=request_id or uuid.uuid4().hex)
        if isinstance(work, str):
            if work == "measure":
                work = self.measure_request(*args, **kwargs)
            elif work in ("simulate_cluster", "simulate_constant_shear"):
                if args:
                    kwargs["mass" if work == "simulate_cluster" else "g"] = args[0]
                work = self.simulate_request(work[len("simulate_"):], **kwargs)
            elif work == "fit_profile":
                work = self.fit_request(*args, **kwargs)
            else:
                raise ValueError(f"job kind '{work}': use measure, simulate_cluster, "
                                 "simulate_constant_shear or fit_profile")
        elif args or kwargs:
            raise ValueError("extra arguments are only for a job given by kind name")
        if isinstance(work, measure_pb2.MeasureImageRequest):
            req.measure.CopyFrom(work)
        elif isinstance(work, simulate_pb2.SimulateFieldRequest):
            req.simulate.CopyFrom(work)
        elif isinstance(work, fit_pb2.FitProfileRequest):
            req.fit.CopyFrom(work)
        else:
            raise TypeError(f"submit_job: cannot submit {type(work).__name__}")
        # SubmitJob is idempotent via request_id, so retrying it is safe.
        return self._retrying(lambda: message_to_dict(self._jobs.SubmitJob(req, **self._kw())))

    @translated
    def get_job(self, job_id: str) -> Dict[str, Any]:
        return message_to_dict(self._jobs.GetJob(jobs_pb2.GetJobRequest(job_id=job_id), **self._kw()))

    @translated
    def list_jobs(self) -> List[Dict[str, Any]]:
        resp = self._jobs.ListJobs(jobs_pb2.ListJobsRequest(), **self._kw())
        return [message_to_dict(j) for j in resp.jobs]

    @translated
    def cancel_job(self, job_id: str) -> Dict[str, Any]:
        return message_to_dict(self._jobs.CancelJob(jobs_pb2.CancelJobRequest(job_id=job_id), **self._kw()))

    @translated
    def watch_job(self, job_id: str, timeout: Optional[float] = None) -> Iterator[Dict[str, Any]]:
        """Yield the job (as a dict) after each change until it ends. No deadline by default."""
        kw = self._kw(timeout)
        if timeout is None:
            kw.pop("timeout", None)
        for ev in self._jobs.WatchJob(jobs_pb2.WatchJobRequest(job_id=job_id), **kw):
            yield message_to_dict(ev.job)

    @translated
    def fetch_job(self, job_id: str, directory: Optional[PathLike] = None, *, overwrite: bool = False,
                  timeout: Optional[float] = None) -> Dict[str, Union[bytes, str]]:
        """The output files of a succeeded job (FetchJobResult), each checked against its size
        and SHA-256. Without `directory`: {file name: bytes}. With it: every file is written
        there atomically under its server name (the directory is created; existing files need
        overwrite=True, checked before anything is downloaded) and {file name: local path} is
        returned."""
        targets: Dict[str, str] = {}
        if directory is not None:
            job = self.get_job(job_id)
            if job.get("state") != "JOB_STATE_SUCCEEDED":
                raise ValueError(f"job {job_id} is {job.get('state')}: only a succeeded job has results to fetch")
            os.makedirs(os.fspath(directory), exist_ok=True)
            for p in job.get("result_location", []):
                name = os.path.basename(p)
                if name in ("", ".", "..") or name in targets:
                    raise ValueError(f"job {job_id}: the server lists an unusable result name '{p}'")
                targets[name] = os.path.join(os.fspath(directory), name)
                if os.path.exists(targets[name]) and not overwrite:
                    raise FileExistsError(f"{targets[name]} exists (pass overwrite=True)")
        files = _FileCollector()
        for chunk in self._jobs.FetchJobResult(jobs_pb2.FetchJobResultRequest(job_id=job_id), **self._kw(timeout)):
            files.add(chunk)
        done = files.finish()
        if directory is None:
            return dict(done)
        for name, data in done.items():
            if name not in targets or os.path.basename(name) != name:
                raise ValueError(f"job {job_id}: the server sent '{name}', which the job does not list")
            _write_atomic(targets[name], data, overwrite)
        return {name: targets[name] for name in done}

    def wait_job(self, job_id: str, timeout: Optional[float] = None) -> Dict[str, Any]:
        """Watch until the job ends; returns its last state."""
        last = self.get_job(job_id)
        if last.get("state") in FINAL_JOB_STATES:
            return last
        for job in self.watch_job(job_id, timeout=timeout):
            last = job
        return last


FINAL_JOB_STATES = ("JOB_STATE_SUCCEEDED", "JOB_STATE_FAILED", "JOB_STATE_CANCELLED")
