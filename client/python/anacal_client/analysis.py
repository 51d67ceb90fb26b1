"""The light analysis steps in this process, no server needed: shear, tangential profile,
covariance and NFW mass fits, with the numbers `anacal-cli` gives (they run its `--local` code
path: the `anacal-cli` program on PATH, or $ANACAL_CLI).

    import anacal_client as ac
    g = ac.shear(["field_anacal.fits"])                          # ShearResult: g1, g1_err, ...
    prof = ac.profile(["field_anacal.fits"], center=(2499.5, 2499.5), bins="linear:15:495:15")
    fit = ac.fit_profile(prof, z_lens=0.25, z_source=1.0, concentration="fixed:3.95")
    fit.log10_mass.median, fit.usable, fit.to_dict()              # FitResult: the CLI's JSON schema
    cov = ac.covariance((120, 200), bins="linear:15:495:15")     # CovarianceResult: matrix, sigma

Catalogues may be paths or astropy Tables (e.g. from Client.measure; written to a temporary FITS
file with their header). Errors are Python exceptions (ValueError for bad input, FileNotFoundError,
MemoryError) whose messages name the keyword arguments, not the CLI's flags.
"""
from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import subprocess
import tempfile
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]
CatalogueLike = Union[PathLike, Any]  # a path or an astropy Table


class AnacalCommandError(ValueError):
    """`anacal-cli` refused or failed: `exit_code` is its exit status (docs/cli.md), `stderr` its text."""

    def __init__(self, message: str, exit_code: int, stderr: str):
        super().__init__(message)
        self.exit_code = exit_code
        self.stderr = stderr


def cli_path() -> str:
    """The anacal-cli these functions run: $ANACAL_CLI, else the one on PATH."""
    path = os.environ.get("ANACAL_CLI") or shutil.which("anacal-cli")
    if not path or not os.access(path, os.X_OK):
        raise FileNotFoundError("anacal_client's local analysis needs the anacal-cli program: put it on PATH "
                                "or set ANACAL_CLI to its path (it is in the same installation as anacald)")
    return path


def _pythonic(message: str, flags: Mapping[str, str]) -> str:
    """CLI wording -> Python wording: '--pixel-scale' -> 'pixel_scale=' for the flags we map."""
    for flag, kw in sorted(flags.items(), key=lambda kv: -len(kv[0])):
        message = re.sub(re.escape(flag) + r"(?![\w-])", kw + "=", message)
    return message


def _run(args: Sequence[str], flags: Mapping[str, str]) -> subprocess.CompletedProcess:
    out = subprocess.run([cli_path(), "-q", *args], capture_output=True, text=True)
    if out.returncode == 0:
        return out
    lines = [l for l in out.stderr.splitlines() if l.strip() and not l.startswith("Run with --help")]
    text = _pythonic("; ".join(l.replace("anacal-cli: error: ", "") for l in lines) or "failed", flags)
    if out.returncode == 5:
        raise MemoryError(text)
    if "does not exist" in text or "No such file" in text:
        raise FileNotFoundError(text)
    raise AnacalCommandError(text, out.returncode, out.stderr)


class _Inputs:
    """Paths for catalogue arguments: Tables are written to a temporary directory (removed after)."""

    def __init__(self):
        self.tmp: Optional[tempfile.TemporaryDirectory] = None

    def path(self, item: CatalogueLike, what: str) -> str:
        if isinstance(item, (str, os.PathLike)):
            return os.fspath(item)
        from astropy.table import Table
        if isinstance(item, Table):
            if self.tmp is None:
                self.tmp = tempfile.TemporaryDirectory(prefix="anacal-")
            path = os.path.join(self.tmp.name, f"{what}{len(os.listdir(self.tmp.name))}.fits")
            t = item.copy(copy_data=False)
            t.meta = {k: v for k, v in item.meta.items() if isinstance(k, str) and len(k) <= 8 and k.isupper()}
            t.write(path, format="fits")
            return path
        raise TypeError(f"{what}: expected a path or an astropy Table, got {type(item).__name__}")

    def scratch(self, name: str) -> str:
        if self.tmp is None:
            self.tmp = tempfile.TemporaryDirectory(prefix="anacal-")
        return os.path.join(self.tmp.name, name)

    def __enter__(self) -> "_Inputs":
        return self

    def __exit__(self, *exc) -> None:
        if self.tmp is not None:
            self.tmp.cleanup()


def _catalogue_list(catalogues: Union[CatalogueLike, Iterable[CatalogueLike]]) -> List[CatalogueLike]:
    from astropy.table import Table
    if isinstance(catalogues, (str, os.PathLike, Table)):
        return [catalogues]
    items = list(catalogues)
    if not items:
        raise ValueError("catalogues: give at least one catalogue")
    return items


def _bins(bins: Union[str, Sequence[float]]) -> str:
    """bins as the CLI grammar: 'linear:LO:HI:N', 'log:LO:HI:N', 'edges:A,B,...', or a list of edges."""
    if isinstance(bins, str):
        return bins
    edges = [float(e) for e in bins]
    if len(edges) < 2:
        raise ValueError("bins: give at least two edges")
    return "edges:" + ",".join(repr(e) for e in edges)


# -- results ----------------------------------------------------------------------------------
@dataclasses.dataclass
class ShearResult:
    """The shear of catalogues (`anacal-cli shear --format json`): g = Σ w e / Σ R, jackknife errors."""
    g1: Optional[float]
    g1_err: Optional[float]
    g2: Optional[float]
    g2_err: Optional[float]
    usable: bool
    catalogues: int
    rows: int
    w_positive: int
    jackknife_groups: int
    sum_w: float
    extra: Dict[str, Any] = dataclasses.field(default_factory=dict)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "ShearResult":
        names = {f.name for f in dataclasses.fields(cls)} - {"extra"}
        return cls(**{k: d.get(k) for k in names}, extra={k: v for k, v in d.items() if k not in names})


@dataclasses.dataclass
class Parameter:
    """One fitted parameter: posterior median, 16/84 % points, mean, std and the optimiser's best fit."""
    median: float
    p16: float
    p84: float
    best_fit: float
    mean: float
    std: float
    free: bool

    @classmethod
    def from_json(cls, d: Optional[Mapping[str, Any]]) -> Optional["Parameter"]:
        if not d:
            return None
        return cls(**{f.name: d.get(f.name) for f in dataclasses.fields(cls)})


@dataclasses.dataclass
class FitResult:
    """An NFW fit, in the schema of `anacal-cli fit profile|catalog --format json` (the same JSON the
    server's FitProfileResponse.json carries): `to_dict()` gives that JSON back, `result["key"]`
    reads it. `usable` is the flag to check before using the numbers (`message` says why not)."""
    log10_mass: Optional[Parameter]
    concentration: Optional[Parameter]
    best_fit: Dict[str, float]
    chi2: float
    dof: int
    usable: bool
    converged: bool
    message: str
    acceptance: Optional[float] = None
    autocorr_time: List[float] = dataclasses.field(default_factory=list)
    effective_samples: Optional[float] = None
    samples: int = 0
    walkers: int = 0
    steps: int = 0
    burn: int = 0
    seed: int = 0
    raw: Dict[str, Any] = dataclasses.field(default_factory=dict, repr=False)
    # With chains=True: the MCMC chain (`--chain-out`): one row per kept step x walker, columns
    # step, walker, log10_mass, [concentration], log_prob; the run's walkers/steps/burn in meta.
    chain: Any = dataclasses.field(default=None, repr=False)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "FitResult":
        return cls(log10_mass=Parameter.from_json(d.get("log10_mass")),
                   concentration=Parameter.from_json(d.get("concentration")),
                   best_fit=dict(d.get("best_fit", {})), chi2=d.get("chi2", float("nan")), dof=d.get("dof", 0),
                   usable=bool(d.get("usable", False)), converged=bool(d.get("converged", False)),
                   message=d.get("message", ""), acceptance=d.get("acceptance"),
                   autocorr_time=list(d.get("autocorr_time", [])), effective_samples=d.get("effective_samples"),
                   samples=d.get("samples", 0), walkers=d.get("walkers", 0), steps=d.get("steps", 0),
                   burn=d.get("burn", 0), seed=d.get("seed", 0), raw=dict(d))

    @property
    def m200c_msun(self) -> float:
        """The posterior median mass in Msun (10**log10_mass.median)."""
        return 10 ** self.log10_mass.median if self.log10_mass else float("nan")

    def to_dict(self) -> Dict[str, Any]:
        return dict(self.raw)

    def __getitem__(self, key: str) -> Any:
        return self.raw[key]

    def __contains__(self, key: str) -> bool:
        return key in self.raw


@dataclasses.dataclass
class CovarianceResult:
    """The analytic g_T covariance of one richness bin (`anacal-cli covariance --format json`)."""
    matrix: np.ndarray
    sigma: np.ndarray
    theta_edges_arcsec: np.ndarray
    n_clusters: float
    mean_bias: float
    terms: Dict[str, np.ndarray]
    inputs: Dict[str, str]


# -- the steps --------------------------------------------------------------------------------
_SHEAR_FLAGS = {"--jackknife-groups": "jackknife_groups"}


def shear(catalogues: Union[CatalogueLike, Iterable[CatalogueLike]], *, jackknife_groups: int = 64) -> ShearResult:
    """The mean shear of one or more FPFS catalogues, g = Σ w e / Σ R (AnaCal's estimator), with
    jackknife errors over `jackknife_groups` groups of sources; the same numbers as `anacal-cli shear`."""
    with _Inputs() as inputs:
        paths = [inputs.path(c, "catalogue") for c in _catalogue_list(catalogues)]
        out = _run(["shear", *paths, "--jackknife-groups", str(jackknife_groups), "--format", "json"], _SHEAR_FLAGS)
    return ShearResult.from_json(json.loads(out.stdout))


_PROFILE_FLAGS = {"--center": "center", "--center-radec": "center_radec", "--bins": "bins",
                  "--bins-unit": "bins_unit", "--z-lens": "z_lens", "--pixel-scale": "pixel_scale",
                  "--errors": "errors", "--sectors": "sectors", "--twins": "twins", "--group-size": "group_size",
                  "--seed": "seed", "--cosmology": "cosmology", "--set": "settings"}


def _profile_args(center, center_radec, bins, bins_unit, z_lens, pixel_scale, errors, sectors, twins, group_size,
                  seed, cosmology) -> List[str]:
    if (center is None) == (center_radec is None):
        raise ValueError("give center=(x, y) in pixels or center_radec=(ra, dec) in degrees (one of them)")
    args = ["--bins", _bins(bins), "--bins-unit", bins_unit, "--errors", errors, "--sectors", str(sectors),
            "--twins", twins, "--group-size", str(group_size), "--seed", str(seed), "--cosmology", cosmology]
    if center is not None:
        x, y = center
        args += ["--center", f"{float(x)!r},{float(y)!r}"]
    else:
        ra, dec = center_radec
        args += ["--center-radec", f"{float(ra)!r},{float(dec)!r}"]
    if z_lens is not None:
        args += ["--z-lens", repr(float(z_lens))]
    if pixel_scale is not None:
        args += ["--pixel-scale", repr(float(pixel_scale))]
    return args


def _read_profile_csv(path: str):
    """The CLI's profile table as an astropy Table: a (commented) CSV (`# key: value` header lines,
    then a CSV table) with units (radii in arcsec) and the header lines in `meta`, or an ECSV."""
    from astropy.table import Table
    import astropy.units as u
    with open(path) as f:
        if f.readline().startswith("# %ECSV"):  # `profile -o P.ecsv`: units and meta in the file
            return Table.read(path, format="ascii.ecsv")
    meta: Dict[str, str] = {}
    body: List[str] = []
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                key, sep, value = line[1:].strip().partition(":")
                if sep:
                    meta[key.strip()] = value.strip()
            elif line.strip():
                body.append(line.rstrip("\n"))
    table = Table.read(body, format="ascii.csv") if body else Table()
    for name in table.colnames:
        if name.startswith("theta"):
            table[name].unit = u.arcsec
    table.meta.update(meta)
    return table


def profile(catalogues: Union[CatalogueLike, Iterable[CatalogueLike]], center: Optional[Tuple[float, float]] = None,
            *, center_radec: Optional[Tuple[float, float]] = None, bins: Union[str, Sequence[float]] = "linear:15:495:15",
            bins_unit: str = "arcsec", z_lens: Optional[float] = None, pixel_scale: Optional[float] = None,
            errors: str = "auto", sectors: int = 1, twins: str = "none", group_size: int = 1, seed: int = 1,
            cosmology: str = "planck18"):
    """The tangential shear profile of FPFS catalogues about a lens centre (the numbers of
    `anacal-cli profile`): an astropy Table with one row per bin (theta_lo, theta_hi, theta_mean in
    arcsec, g_t, g_t_err, g_x, g_x_err, n_sources, ...) and the run's description in `meta`.

    center: (x, y) in pixels (0-based, x = column), or center_radec=(ra, dec) in degrees with the
    catalogues' WCS. bins: "linear:LO:HI:N", "log:LO:HI:N", "edges:A,B,..." or a list of edges, in
    `bins_unit` ("arcsec", or "mpc" with z_lens). errors: "auto", "shape", "jackknife",
    "bootstrap:N" or "none"."""
    with _Inputs() as inputs:
        paths = [inputs.path(c, "catalogue") for c in _catalogue_list(catalogues)]
        out_path = inputs.scratch("profile.csv")
        _run(["profile", *paths, *_profile_args(center, center_radec, bins, bins_unit, z_lens, pixel_scale, errors,
                                                  sectors, twins, group_size, seed, cosmology),
              "--format", "commented-csv", "-o", out_path],
             _PROFILE_FLAGS)
        return _read_profile_csv(out_path)


_FIT_FLAGS = {"--z-lens": "z_lens", "--z-source": "z_source", "--concentration": "concentration",
              "--relation": "relation", "--walkers": "walkers", "--steps": "steps", "--burn": "burn",
              "--thin": "thin", "--seed": "seed", "--model": "model", "--rmin-mpc": "rmin_mpc",
              "--rmin-arcsec": "rmin_arcsec", "--threads": "threads", "--covariance": "covariance",
              "--covariance-units": "covariance_units", "--profile": "profile", "--richness-bin": "richness_bin"}


def _fit_args(z_lens, z_source, concentration, relation, walkers, steps, burn, thin, seed, rmin_mpc, rmin_arcsec,
              threads) -> List[str]:
    args = ["--z-lens", repr(float(z_lens)), "--z-source", repr(float(z_source)), "--concentration", concentration,
            "--relation", relation, "--walkers", str(walkers), "--steps", str(steps), "--burn", str(burn),
            "--thin", str(thin), "--seed", str(seed), "--threads", str(threads), "--format", "json"]
    if rmin_mpc is not None and rmin_arcsec is not None:
        raise ValueError("give rmin_mpc or rmin_arcsec, not both")
    if rmin_mpc is not None:
        args += ["--rmin-mpc", repr(float(rmin_mpc))]
    if rmin_arcsec is not None:
        args += ["--rmin-arcsec", repr(float(rmin_arcsec))]
    return args


def _write_profile(table, path: str) -> None:
    """A profile Table (from profile(), or any with theta_lo, theta_hi, g_t and g_t_err or sigma
    columns; radii in arcsec or with angular units) as the CSV `fit profile` reads."""
    import astropy.units as u
    missing = [c for c in ("theta_lo", "theta_hi", "g_t") if c not in table.colnames]
    if missing or not ({"g_t_err", "sigma"} & set(table.colnames)):
        raise ValueError("profile: needs columns theta_lo, theta_hi, g_t and g_t_err (or sigma); "
                         f"missing {missing or ['g_t_err']}")
    err = "g_t_err" if "g_t_err" in table.colnames else "sigma"

    def arcsec(col):
        c = table[col]
        return (c.quantity.to_value(u.arcsec) if c.unit is not None else np.asarray(c, dtype=float))
    with open(path, "w") as f:
        f.write("theta_lo,theta_hi,g_t,g_t_err\n")
        for lo, hi, g, e in zip(arcsec("theta_lo"), arcsec("theta_hi"), np.asarray(table["g_t"], float),
                                np.asarray(table[err], float)):
            f.write(f"{lo!r},{hi!r},{g!r},{e!r}\n")


def fit_profile(profile, *, z_lens: float, z_source: float, concentration: str = "free", relation: str = "table",
                covariance: Optional[Union[PathLike, np.ndarray]] = None, covariance_units: Optional[int] = None,
                walkers: int = 32, steps: int = 10000, burn: int = 5000, thin: int = 1, seed: int = 1,
                rmin_mpc: Optional[float] = None, rmin_arcsec: Optional[float] = None, model: str = "area-average",
                threads: int = 0, chains: bool = False) -> FitResult:
    """NFW fit of a tangential shear profile (the paper's ensemble MCMC with an optimiser start; the
    numbers of `anacal-cli fit profile --local`). profile: a Table from profile() or a CSV path.
    concentration: "free", "fixed:C" or "relation" (c(M) of `relation`). covariance: an N x N
    array or CSV path replacing the g_t_err diagonal (covariance_units = K divides a K-unit
    resampling estimate by the Hartlap factor). chains=True also returns the MCMC chain as
    `fit.chain` (an astropy Table)."""
    from astropy.table import Table
    with _Inputs() as inputs:
        if isinstance(profile, Table):
            path = inputs.scratch("profile_in.csv")
            _write_profile(profile, path)
        else:
            path = os.fspath(profile)
        args = ["fit", "profile", "--local", "--profile", path, "--model", model,
                *_fit_args(z_lens, z_source, concentration, relation, walkers, steps, burn, thin, seed, rmin_mpc,
                           rmin_arcsec, threads)]
        if covariance is not None:
            if not isinstance(covariance, (str, os.PathLike)):
                cov_path = inputs.scratch("covariance.csv")
                np.savetxt(cov_path, np.asarray(covariance, dtype=float), delimiter=",", fmt="%.17g")
                covariance = cov_path
            args += ["--covariance", os.fspath(covariance)]
            if covariance_units is not None:
                args += ["--covariance-units", str(covariance_units)]
        chain_path = inputs.scratch("chain.fits") if chains else None
        if chain_path:
            args += ["--chain-out", chain_path]
        out = _run(args, {**_FIT_FLAGS, "--chain-out": "chains"})
        return _with_chain(FitResult.from_json(json.loads(out.stdout)), chain_path)


def fit_catalog(catalogues: Union[CatalogueLike, Iterable[CatalogueLike]], center: Optional[Tuple[float, float]] = None,
                *, z_lens: float, z_source: float, center_radec: Optional[Tuple[float, float]] = None,
                bins: Union[str, Sequence[float]] = "linear:15:495:15", bins_unit: str = "arcsec",
                pixel_scale: Optional[float] = None, errors: str = "auto", sectors: int = 1, twins: str = "none",
                group_size: int = 1, richness_bin: Optional[Tuple[float, float]] = None,
                concentration: str = "free", relation: str = "table", walkers: int = 32, steps: int = 10000,
                burn: int = 5000, thin: int = 1, seed: int = 1, rmin_mpc: Optional[float] = None,
                rmin_arcsec: Optional[float] = None, model: str = "galaxies", threads: int = 0,
                chains: bool = False) -> FitResult:
    """Profile, covariance and NFW fit of catalogues in one step (`anacal-cli fit catalog --local`):
    the profile's own resampling covariance (Hartlap-corrected), or the analytic one of
    `richness_bin`; model "galaxies" forward-models the response-weighted sources."""
    if (center is None) == (center_radec is None):
        raise ValueError("give center=(x, y) in pixels or center_radec=(ra, dec) in degrees (one of them)")
    with _Inputs() as inputs:
        paths = [inputs.path(c, "catalogue") for c in _catalogue_list(catalogues)]
        args = ["fit", "catalog", "--local", *paths, "--model", model, "--errors", errors, "--bins", _bins(bins),
                "--bins-unit", bins_unit, "--sectors", str(sectors), "--twins", twins, "--group-size", str(group_size),
                *_fit_args(z_lens, z_source, concentration, relation, walkers, steps, burn, thin, seed, rmin_mpc,
                           rmin_arcsec, threads)]
        if center is not None:
            args += ["--center", f"{float(center[0])!r},{float(center[1])!r}"]
        else:
            args += ["--center-radec", f"{float(center_radec[0])!r},{float(center_radec[1])!r}"]
        if pixel_scale is not None:
            args += ["--pixel-scale", repr(float(pixel_scale))]
        if richness_bin is not None:
            lo, hi = richness_bin
            args += ["--richness-bin", f"{float(lo)!r},{float(hi)!r}"]
        chain_path = inputs.scratch("chain.fits") if chains else None
        if chain_path:
            args += ["--chain-out", chain_path]
        out = _run(args, {**_PROFILE_FLAGS, **_FIT_FLAGS, "--chain-out": "chains"})
        return _with_chain(FitResult.from_json(json.loads(out.stdout)), chain_path)


def _with_chain(fit: FitResult, chain_path: Optional[str]) -> FitResult:
    """Reads the chain file (before the temporary directory goes) into fit.chain."""
    if chain_path:
        from astropy.table import Table
        fit.chain = Table.read(chain_path, hdu="CHAIN")
        fit.chain = fit.chain.copy()  # detached from the file
    return fit


_COV_FLAGS = {"--richness-bin": "richness_bin", "--bins": "bins", "--z-lens-range": "z_lens_range",
              "--z-source": "z_source", "--variant": "variant", "--area": "area_deg2", "--n-source": "n_source",
              "--sigma-gamma": "sigma_gamma", "--threads": "threads"}


def covariance(richness_bin: Tuple[float, float], *, bins: Union[str, Sequence[float]] = "linear:15:495:15",
               z_lens_range: Tuple[float, float] = (0.2, 0.4), z_source: float = 1.0, variant: str = "paper",
               area_deg2: float = 18000, n_source: float = 27, sigma_gamma: float = 0.3,
               threads: int = 0) -> CovarianceResult:
    """The analytic covariance of the stacked g_T of one richness bin (shape noise, LSS and halo
    terms of Wu et al. 2019; `anacal-cli covariance`). bins in arcsec as for profile()."""
    lo, hi = richness_bin
    zl0, zl1 = z_lens_range
    with _Inputs() as inputs:
        path = inputs.scratch("covariance.json")
        _run(["covariance", "--local", "--richness-bin", f"{float(lo)!r},{float(hi)!r}", "--bins", _bins(bins),
              "--z-lens-range", f"{float(zl0)!r},{float(zl1)!r}", "--z-source", repr(float(z_source)),
              "--variant", variant, "--area", repr(float(area_deg2)), "--n-source", repr(float(n_source)),
              "--sigma-gamma", repr(float(sigma_gamma)), "--threads", str(threads), "--format", "json",
              "-o", path], _COV_FLAGS)
        with open(path) as f:
            d = json.load(f)
    return CovarianceResult(matrix=np.asarray(d["covariance"], dtype=float), sigma=np.asarray(d["sigma"], dtype=float),
                            theta_edges_arcsec=np.asarray(d["theta_edges_arcsec"], dtype=float),
                            n_clusters=d["n_clusters"], mean_bias=d["mean_bias"],
                            terms={k: np.asarray(v, dtype=float) for k, v in d.get("sigma_diag", {}).items()},
                            inputs=dict(d.get("inputs", {})))
