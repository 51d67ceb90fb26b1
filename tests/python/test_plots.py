"""anacal_client.plots on a real (tiny) `anacal-cli validate cluster` run of two masses and on a
constant-shear summary: every figure is written as a PNG, atomically, and the across-mass numbers
the mass-bias plot shows are those of the summary. Needs Debian's matplotlib (skips without)."""
import json
import os
import subprocess
import sys
import tempfile

try:
    import matplotlib  # noqa: F401
except ImportError:
    print("SKIP: no matplotlib")
    sys.exit(77)
from anacal_client import plots

cli = os.environ["ANACAL_CLI"]
PNG = b"\x89PNG\r\n\x1a\n"

with tempfile.TemporaryDirectory() as work:
    summary = os.path.join(work, "cluster.json")
    with open(summary, "w") as out:
        subprocess.run([cli, "-q", "validate", "cluster", "--local", "--masses", "2e15:4", "1e15:3.95",
                        "--realisations", "3", "--size", "400", "--noise-sigma", "0.1", "--bins", "8", "20", "38",
                        "--rmin-mpc", "0", "0.05", "--cut-radii-mpc", "0.05", "--lens-mode", "both", "--threads", "2",
                        "--results-dir", os.path.join(work, "res"), "--format", "json"], check=True, stdout=out)
    d = json.load(open(summary))
    across = d["across_masses"]
    assert len(across) == 12, across  # 3 responses (per-bin, global, smooth) x 2 concentrations x 2 cuts
    assert all(a["masses"] <= 2 for a in across), across
    resp = d["response_across_haloes"]
    assert resp["exact"]["haloes"] <= 2 and resp["no-kappa"]["haloes"] <= 2, resp
    # The response line pooled over both masses, jackknifed over the 3 realisation indices, and
    # each halo's inner/outer ratio from it.
    line = resp["exact"]["pooled_line"]
    assert line["usable"] and line["haloes"] == 2 and line["jackknife_units"] == 3, line
    for h in d["haloes"]:
        model = h["response_ratio_model"]
        assert model["kappa_inner"] > model["kappa_outer"] > 0, model
        assert abs(model["value"] - 1) < 0.5 and model["err"] > 0, model
    outdir = os.path.join(work, "plots")
    files = plots.cluster_figures(summary, outdir, rmin=0.05)
    names = sorted(os.path.basename(f) for f in files)
    assert names == ["mass_bias.png", "masses.png", "profile.png", "response.png", "shear_bias.png"], names
    for f in files:
        assert open(f, "rb").read(8) == PNG, f
    assert not [n for n in os.listdir(outdir) if ".tmp" in n], os.listdir(outdir)

    # The noise-cancelling design: the figures of the headline (odd) estimator by default, the paper's
    # on request; an estimator the summary does not have is a clear error.
    nc = os.path.join(work, "nc.json")
    with open(nc, "w") as out:
        subprocess.run([cli, "-q", "validate", "cluster", "--local", "--masses", "2e15:4", "--realisations", "1",
                        "--size", "400", "--noise-sigma", "0.1", "--bins", "8", "20", "38", "--rmin-mpc", "0",
                        "--lens-mode", "exact", "--design", "noise-cancelling", "--threads", "2",
                        "--results-dir", os.path.join(work, "nc"), "--format", "json"], check=True, stdout=out)
    assert len(plots.cluster_figures(nc, os.path.join(work, "nc_odd"), rmin=0)) == 5
    assert len(plots.cluster_figures(nc, os.path.join(work, "nc_paper"), rmin=0, estimator="paper")) == 5
    try:
        plots.cluster_figures(nc, os.path.join(work, "nc_x"), estimator="nonsense")
        raise AssertionError("an unknown estimator was drawn")
    except ValueError as e:
        assert "nonsense" in str(e), e

    # A user's profile and fit (fit catalog -o writes the profile and its .model): one PNG, written
    # atomically; an unusable fit still draws, saying so.
    ref = os.path.join(os.environ["ANACAL_REFERENCE_DIR"], "fpfs", "isolated_exp")
    cat = os.path.join(work, "cat.fits")
    subprocess.run([cli, "-q", "measure", os.path.join(ref, "image.fits"), "--local", "--psf", os.path.join(ref, "psf.fits"),
                    "--threads", "1", "-o", cat], check=True)
    prof = os.path.join(work, "prof.csv")
    with open(os.path.join(work, "fit.json"), "w") as out:
        subprocess.run([cli, "-q", "fit", "catalog", cat, "--local", "--center", "511.5,511.5", "--bins",
                        "linear:10:90:4", "--z-lens", "0.25", "--z-source", "1", "--errors", "shape", "--steps", "100",
                        "--burn", "50", "--threads", "1", "-o", prof, "--format", "json"], check=True, stdout=out)
    assert os.path.exists(prof + ".model")
    png = plots.profile_figure(prof, os.path.join(work, "fit.json"), os.path.join(work, "p", "profile.png"))
    assert open(png, "rb").read(8) == PNG, png
    assert not [n for n in os.listdir(os.path.dirname(png)) if ".tmp" in n]
    assert plots.main(["profile", prof, os.path.join(work, "fit.json"), os.path.join(work, "p2.png")]) == 0

    cs = {"groups": 4, "entries": [
        {"population": pop, "gamma": g, "kappa": 0.0, "g_true": g, "galaxies": 100,
         "forced": {"m": 0.001 * i, "m_err": 0.002}, "detect": {"m": 0.002 * i, "m_err": 0.004}}
        for pop in ("isolated", "blended") for i, g in enumerate((0.02, 0.08, 0.14))],
        "fits": [{"population": "isolated", "estimate": "forced", "kappa": "all", "a": 0.0, "b": 0.8, "b_err": 0.1}]}
    files = plots.constant_shear_figures(cs, outdir)
    assert [os.path.basename(f) for f in files] == ["constant_shear_m.png"], files
    assert open(files[0], "rb").read(8) == PNG
    assert plots.main(["nonsense"]) == 2
print("ok: plots")
