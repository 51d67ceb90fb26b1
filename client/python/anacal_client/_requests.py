"""Request builders: Python arguments -> anacal.v1 messages. No channel needed (unit-testable)."""
from __future__ import annotations

import hashlib
import io
import json
import os
from typing import Any, Dict, Iterable, Mapping, Optional

import numpy as np

from ._proto.anacal.v1 import common_pb2, fit_pb2, measure_pb2, simulate_pb2

# The FPFS settings a caller may set as keyword settings (FpfsSettings, sent as EstimatorConfig.fpfs;
# the flat EstimatorConfig fields of the same names are deprecated and not sent) ...
FPFS_FIELDS = tuple(f.name for f in common_pb2.FpfsSettings.DESCRIPTOR.fields)
# ... and the other EstimatorConfig fields (mag_zero, noise_variance, pixel_scale, yaml, overrides).
OTHER_ESTIMATOR_FIELDS = tuple(f.name for f in common_pb2.EstimatorConfig.DESCRIPTOR.fields
                               if f.name not in FPFS_FIELDS and f.message_type is None)
ESTIMATOR_FIELDS = FPFS_FIELDS + OTHER_ESTIMATOR_FIELDS


def _enum_value(desc, value: Any, what: str) -> int:
    """An enum (EnumDescriptor) value given as int, full name or short name ("moffat")."""
    if isinstance(value, int):
        return value
    names = [v.name for v in desc.values]
    prefix = next((n[: -len("UNSPECIFIED")] for n in names if n.endswith("_UNSPECIFIED")), "")
    text = str(value).upper().replace("-", "_")
    for name in (text, prefix + text):
        if name in desc.values_by_name:
            return desc.values_by_name[name].number
    squeezed = {n.replace("_", ""): v.number for n, v in desc.values_by_name.items()}
    for name in (text, prefix + text):  # "anacal071", the settings' name of ANACAL_071
        if name.replace("_", "") in squeezed:
            return squeezed[name.replace("_", "")]
    short = [n[len(prefix):].lower() for n in names if not n.endswith("UNSPECIFIED")]
    raise ValueError(f"{what}: unknown value '{value}' (one of {', '.join(short)})")


def estimator_config(settings: Mapping[str, Any]) -> common_pb2.EstimatorConfig:
    """EstimatorConfig from keyword settings; unknown names raise ValueError naming them all.
    FPFS settings (preset, snr_min, threshold_units, ...) go into .fpfs; m00_max=-1 switches the
    upper cut off."""
    unknown = sorted(k for k in settings if k not in ESTIMATOR_FIELDS)
    if unknown:
        raise ValueError(f"unknown estimator setting(s): {', '.join(unknown)} "
                         f"(known: {', '.join(ESTIMATOR_FIELDS)})")
    cfg = common_pb2.EstimatorConfig()
    for key, value in settings.items():
        if value is None:
            continue
        if key in ("yaml", "overrides"):
            items = [value] if isinstance(value, str) else list(value)
            getattr(cfg, key).extend(str(v) for v in items)
            continue
        msg = cfg.fpfs if key in FPFS_FIELDS else cfg
        field = msg.DESCRIPTOR.fields_by_name[key]
        if field.enum_type is not None:
            setattr(msg, key, _enum_value(field.enum_type, value, key))
            continue
        try:
            setattr(msg, key, int(value) if field.cpp_type in (1, 2, 3, 4) else float(value))
        except (TypeError, ValueError) as err:
            raise ValueError(f"estimator setting {key}: {err}") from None
    return cfg


def array_to_fits(array: Any, header: Optional[Mapping[str, Any]] = None, ndim: int = 2) -> bytes:
    """A 2-D (or `ndim`-D) numpy array as the bytes of a FITS file with one primary image HDU."""
    from astropy.io import fits

    data = np.asarray(array)
    if data.ndim != ndim:
        raise ValueError(f"image array must be {ndim}-D, got shape {data.shape}")
    if data.dtype.kind not in "fiu":
        raise ValueError(f"image array must be numeric, got dtype {data.dtype}")
    if data.dtype.kind in "iu" or data.dtype.itemsize < 4:
        data = data.astype(np.float32)
    hdu = fits.PrimaryHDU(data=np.ascontiguousarray(data))
    for key, value in (header or {}).items():
        hdu.header[key] = value
    buf = io.BytesIO()
    hdu.writeto(buf)
    return buf.getvalue()


def hdus_to_fits(value: Any) -> Optional[bytes]:
    """The bytes of an astropy HDUList or single HDU as a FITS file, headers kept (WCS, PIXSCALE,
    NOISEVAR, EXTNAMEs of mask/variance planes); None if `value` is no astropy HDU object. A lone
    ImageHDU or BinTableHDU goes after an empty primary HDU, as in a file."""
    try:
        from astropy.io import fits
    except ImportError:  # astropy absent: no HDU object can have been made
        return None
    if isinstance(value, fits.HDUList):
        hdul = value
    elif isinstance(value, fits.PrimaryHDU):
        hdul = fits.HDUList([value])
    elif isinstance(value, (fits.ImageHDU, fits.CompImageHDU, fits.BinTableHDU)):
        hdul = fits.HDUList([fits.PrimaryHDU(), value])
    else:
        return None
    buf = io.BytesIO()
    hdul.writeto(buf, output_verify="exception")
    return buf.getvalue()


def is_array(value: Any) -> bool:
    return isinstance(value, np.ndarray) or (hasattr(value, "__array__") and not isinstance(value, (str, bytes, os.PathLike)))


def psf_spec(psf: Any, image_source) -> Optional[common_pb2.PsfSpec]:
    """PsfSpec from None (server default), a dict(model=..., fwhm=..., beta=...), or an image
    (FITS path / array, turned into an ImageSource by `image_source`)."""
    if psf is None:
        return None
    if isinstance(psf, common_pb2.PsfSpec):
        return psf
    if isinstance(psf, Mapping):
        unknown = sorted(set(psf) - {"model", "fwhm", "beta"})
        if unknown:
            raise ValueError(f"psf: unknown key(s) {', '.join(unknown)} (model, fwhm, beta)")
        spec = common_pb2.PsfSpec(model=_enum_value(common_pb2.PsfModel.DESCRIPTOR,
                                                    psf.get("model", "moffat"), "psf model"))
        if spec.model == common_pb2.PSF_MODEL_IMAGE:
            raise ValueError("psf: give an image PSF as a FITS path or an array, not a dict")
        if psf.get("fwhm") is not None:
            spec.fwhm = float(psf["fwhm"])
        if psf.get("beta") is not None:
            spec.beta = float(psf["beta"])
        return spec
    spec = common_pb2.PsfSpec(model=common_pb2.PSF_MODEL_IMAGE)
    spec.image.CopyFrom(image_source(psf, "psf"))
    return spec


def psf_grid_message(grid: Any, image_source) -> Optional[measure_pb2.PsfGrid]:
    """PsfGrid from None, a layout JSON path (as `anacal-cli measure --psf-grid`: its psf_file is
    resolved relative to it and sent through `image_source`, its edges typed, its name and SHA-256
    for the PSFGRID / PSFGJSHA cards), a (cube, x_edges, y_edges) tuple or a dict with those keys
    (cube: FITS path or 3-D array [cell, y, x]), or a PsfGrid message."""
    if grid is None:
        return None
    if isinstance(grid, measure_pb2.PsfGrid):
        return grid
    if isinstance(grid, Mapping):
        unknown = sorted(set(grid) - {"cube", "x_edges", "y_edges"})
        if unknown or "cube" not in grid:
            raise ValueError("psf_grid: a dict needs cube, x_edges, y_edges" +
                             (f" (unknown key(s) {', '.join(unknown)})" if unknown else ""))
        grid = (grid["cube"], grid.get("x_edges", ()), grid.get("y_edges", ()))
    if isinstance(grid, tuple):
        if len(grid) != 3:
            raise ValueError("psf_grid: give (cube, x_edges, y_edges)")
        cube, xe, ye = grid
        msg = measure_pb2.PsfGrid(x_edges=[float(v) for v in xe], y_edges=[float(v) for v in ye])
        if is_array(cube):  # [cell, y, x]
            cube = array_to_fits(cube, ndim=3)
        msg.cube.CopyFrom(image_source(cube, "psf_grid_cube"))
        return msg
    path = os.fspath(grid)
    where = f"PSF grid {path}"
    with open(path, "rb") as f:
        data = f.read()
    try:
        layout = json.loads(data)
    except ValueError as e:
        raise ValueError(f"{where}: not valid JSON ({e})") from None
    if not isinstance(layout, dict):
        raise ValueError(f"{where}: must be a JSON object")
    for key, kind in (("psf_file", str), ("n_cells_x", int), ("n_cells_y", int), ("x_edges", list),
                      ("y_edges", list)):
        if key not in layout:
            raise ValueError(f'{where}: no "{key}" field')
        if not isinstance(layout[key], kind) or isinstance(layout[key], bool):
            raise ValueError(f'{where}: "{key}" has the wrong type ({type(layout[key]).__name__})')
    for axis in ("x", "y"):  # the counts are not sent: the edges carry them
        n, edges = layout[f"n_cells_{axis}"], layout[f"{axis}_edges"]
        if n >= 1 and len(edges) != n + 1:
            raise ValueError(f"{where}: {axis}_edges must have n_cells + 1 = {n + 1} values, got {len(edges)}")
    if not layout["psf_file"]:
        raise ValueError(f'{where}: "psf_file" is empty')
    cube = os.path.join(os.path.dirname(path), layout["psf_file"])
    msg = measure_pb2.PsfGrid(x_edges=[float(v) for v in layout["x_edges"]],
                              y_edges=[float(v) for v in layout["y_edges"]],
                              layout_file_name=path, layout_sha256=hashlib.sha256(data).hexdigest())
    msg.cube.CopyFrom(image_source(cube, "psf_grid_cube"))
    return msg


def renoise_fields(req: measure_pb2.MeasureImageRequest, *, noise_source, renoise_seed, no_renoise) -> None:
    chosen = [noise_source is not None, renoise_seed is not None, bool(no_renoise)]
    if sum(chosen) > 1:
        raise ValueError("give at most one of noise_image, renoise_seed, no_renoise")
    if noise_source is not None:
        req.renoise = measure_pb2.RENOISE_MODE_NOISE_IMAGE
        req.noise.CopyFrom(noise_source)
    elif renoise_seed is not None:
        req.renoise = measure_pb2.RENOISE_MODE_SEED
        req.noise_seed = int(renoise_seed)
    elif no_renoise:
        req.renoise = measure_pb2.RENOISE_MODE_NONE


def output_options(*, raw_columns: bool = True, columns: Optional[Iterable[str]] = None,
                   batch_bytes: int = 0, fmt: Any = None, server_output_path: Optional[str] = None,
                   overwrite: bool = False) -> common_pb2.OutputOptions:
    out = common_pb2.OutputOptions(raw_columns=raw_columns, batch_bytes=int(batch_bytes),
                                   overwrite=bool(overwrite))
    if fmt is not None:
        out.format = _enum_value(common_pb2.OutputFormat.DESCRIPTOR, fmt, "format")
    if columns:
        out.columns.extend(columns)
    if server_output_path:
        out.server_output_path = os.fspath(server_output_path)
    return out


def _set_fields(msg, values: Mapping[str, Any], what: str) -> None:
    """Set scalar/enum fields of `msg` by name; unknown names raise ValueError naming them."""
    fields = msg.DESCRIPTOR.fields_by_name
    unknown = sorted(k for k in values if k not in fields)
    if unknown:
        raise ValueError(f"unknown {what} option(s): {', '.join(unknown)} "
                         f"(known: {', '.join(sorted(fields))})")
    for key, value in values.items():
        if value is None:
            continue
        field = fields[key]
        if field.enum_type is not None:
            setattr(msg, key, _enum_value(field.enum_type, value, key))
        elif field.label == field.LABEL_REPEATED:
            getattr(msg, key).extend(value)
        elif field.message_type is not None:
            getattr(msg, key).CopyFrom(value)
        else:
            setattr(msg, key, value)


def field_spec(**options) -> simulate_pb2.FieldSpec:
    spec = simulate_pb2.FieldSpec()
    _set_fields(spec, options, "simulation field")
    return spec


def cluster_spec(**options) -> simulate_pb2.ClusterSpec:
    spec = simulate_pb2.ClusterSpec()
    _set_fields(spec, options, "cluster")
    return spec


def constant_shear_spec(**options) -> simulate_pb2.ConstantShearSpec:
    spec = simulate_pb2.ConstantShearSpec()
    _set_fields(spec, options, "constant-shear")
    return spec


def split_field_options(options: Dict[str, Any], kind_fields: Iterable[str]):
    """Split keyword options into FieldSpec options and the kind's (cluster/shear) options."""
    kind_fields = set(kind_fields)
    field_names = set(simulate_pb2.FieldSpec.DESCRIPTOR.fields_by_name)
    kind = {k: v for k, v in options.items() if k in kind_fields}
    field = {k: v for k, v in options.items() if k not in kind_fields}
    unknown = sorted(k for k in field if k not in field_names)
    if unknown:
        raise ValueError(f"unknown simulation option(s): {', '.join(unknown)} "
                         f"(known: {', '.join(sorted(field_names | kind_fields))})")
    return field, kind


def fit_profile_request(theta_lo, theta_hi, g_t, *, sigma=None, covariance=None,
                        covariance_server_path=None, source: str = "", **options) -> fit_pb2.FitProfileRequest:
    req = fit_pb2.FitProfileRequest()
    lo, hi, g = (np.asarray(a, dtype=float).ravel() for a in (theta_lo, theta_hi, g_t))
    if not (len(lo) == len(hi) == len(g)):
        raise ValueError(f"profile: theta_lo, theta_hi and g_t differ in length ({len(lo)}, {len(hi)}, {len(g)})")
    req.profile.theta_lo.extend(lo.tolist())
    req.profile.theta_hi.extend(hi.tolist())
    req.profile.g_t.extend(g.tolist())
    req.profile.source = source or "python"
    if sigma is not None:
        s = np.asarray(sigma, dtype=float).ravel()
        if len(s) != len(g):
            raise ValueError(f"profile: sigma has {len(s)} values for {len(g)} bins")
        req.profile.sigma.extend(s.tolist())
    if covariance is not None and covariance_server_path is not None:
        raise ValueError("give covariance or covariance_server_path, not both")
    if covariance is not None:
        c = np.asarray(covariance, dtype=float)
        if c.shape != (len(g), len(g)):
            raise ValueError(f"covariance: shape {c.shape}, expected {(len(g), len(g))}")
        req.covariance.values.extend(c.ravel().tolist())
    elif covariance_server_path is not None:
        req.covariance_server_path = os.fspath(covariance_server_path)
    if isinstance(options.get("nodes"), Mapping):
        nodes = options.pop("nodes")
        msg = fit_pb2.ModelNodes()
        msg.bin.extend(int(b) for b in nodes["bin"])
        msg.theta.extend(float(t) for t in nodes["theta"])
        msg.weight.extend(float(w) for w in nodes["weight"])
        options["nodes"] = msg
    _set_fields(req, options, "fit")
    return req
