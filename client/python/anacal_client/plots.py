"""Plots: a user's profile and its NFW fit, and the validation figures (docs/validation.md) from
the JSON summaries of `anacal-cli validate`.

    python3 -m anacal_client.plots profile PROFILE.csv FIT.json OUT.png
    python3 -m anacal_client.plots cluster SUMMARY.json OUTDIR
    python3 -m anacal_client.plots constant-shear SUMMARY.json OUTDIR

or, from Python, `profile_figure(profile, fit, out_png)`, `cluster_figures(summary, outdir)` /
`constant_shear_figures(summary, outdir)` with paths or the parsed data. Needs matplotlib (Debian: python3-matplotlib); it is imported
only here, so the rest of the client works without it. Each function returns the files written.
"""
import json
import math
import os
import sys
from typing import Any, Dict, List, Mapping, Optional, Union

PAPER_B = (0.845, 0.277)  # the seed paper's m = a + b g^2


def _load(summary: Union[str, os.PathLike, Mapping[str, Any]]) -> Mapping[str, Any]:
    if isinstance(summary, Mapping):
        return summary
    with open(summary) as f:
        return json.load(f)


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, outdir: str, name: str, written: List[str]) -> None:
    path = os.path.join(outdir, name)
    tmp = path + ".tmp.png"
    fig.tight_layout()
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)  # never a half-written plot under the final name
    written.append(path)


def _fit(halo: Mapping[str, Any], response: str, concentration: str, rmin: float) -> Optional[Mapping[str, Any]]:
    for f in halo["fits"]:
        if f["response"] == response and f["concentration"] == concentration and abs(f["rmin_mpc"] - rmin) < 1e-9:
            return f
    return None


def _nan(x):
    return float("nan") if x is None else x


def _err(values):
    """Error bars, or None when none is finite (matplotlib refuses an all-NaN yerr)."""
    import math
    values = [_nan(v) for v in values]
    return values if any(math.isfinite(v) for v in values) else None


def cluster_figures(summary, outdir: str, reference_mass: float = 1e15, rmin: float = 0.2,
                    estimator: Optional[str] = None) -> List[str]:
    """profile.png, shear_bias.png, response.png, mass_bias.png, masses.png from a
    `validate cluster --format json` summary. The profile and response plots use the halo of
    `reference_mass` (or the first); the others use every exact-mode halo. `estimator` ("paper" or
    "odd"; default: the summary's headline one) picks which estimator's haloes are drawn."""
    import numpy as np
    plt = _pyplot()
    d = _load(summary)
    os.makedirs(outdir, exist_ok=True)
    if estimator is None:
        estimator = next((h.get("estimator", "paper") for h in d["haloes"] if h.get("headline", True)), "paper")
    chosen = [h for h in d["haloes"] if h.get("estimator", "paper") == estimator]
    exact = [h for h in chosen if h["lens_mode"] == "exact"]
    if not exact:
        raise ValueError(f"the summary has no exact-mode halo for the {estimator} estimator")
    nokappa = {h["mass"]: h for h in chosen if h["lens_mode"] == "no-kappa"}
    ref = min(exact, key=lambda h: abs(np.log(h["mass"] / reference_mass)))
    written: List[str] = []

    prof = ref["profile"]
    t = np.array([_nan(b["theta_mean"]) for b in prof])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.errorbar(t, [_nan(b["g_t"]) for b in prof], _err(b["g_t_err"] for b in prof), fmt="o",
                label="g_T, per-bin response")
    ax.plot(t, [_nan(b["g_t_global"]) for b in prof], "s", mfc="none", label="g_T, global response")
    if any(b.get("g_t_smooth") is not None for b in prof):
        ax.plot(t, [_nan(b.get("g_t_smooth")) for b in prof], "^", mfc="none", label="g_T, smooth response R(theta)")
    ax.plot(t, [_nan(b["g_true"]) for b in prof], "k-", label="true reduced shear (NFW)")
    ax.errorbar(t, [_nan(b["g_x"]) for b in prof], _err(b["g_x_err"] for b in prof), fmt="x", label="g_X")
    if any(b.get("g_t_even") is not None for b in prof):  # the odd estimator's even part
        ax.errorbar(t, [_nan(b.get("g_t_even")) for b in prof], _err(b.get("g_t_even_err") for b in prof), fmt="d",
                    mfc="none", label="even part (g_T(+) + g_T(-))/2")
    ax.set(xlabel="theta [arcsec]", ylabel="shear",
           title=f"M200c = {ref['mass']:.3g} Msun, {ref.get('images', 2 * ref['realisations'])} images ({estimator})")
    ax.axhline(0, color="grey", lw=0.5)
    ax.legend()
    _save(fig, outdir, "profile.png", written)

    fig, ax = plt.subplots(figsize=(6, 4))
    gmax = 0.0
    for i, h in enumerate(exact):
        pts = [b for b in h["profile"] if b["m"] is not None and b["m_err"] is not None]
        g = np.array([b["g_true"] for b in pts])
        if g.size:
            gmax = max(gmax, g.max())
        ax.errorbar(g, [b["m"] for b in pts], _err(b["m_err"] for b in pts), fmt="o", ms=3, alpha=0.7,
                    color=f"C{i % 10}", label=f"{h['mass']:.2g}")
    sb = d["shear_bias"]
    gg = np.linspace(0, gmax * 1.05, 100)
    if sb.get("usable") and sb["a"] is not None:
        ax.plot(gg, sb["a"] + sb["b"] * gg ** 2, "k-",
                label=f"all: a + b g^2, b = {sb['b']:.2f} +- {sb['b_err']:.2f}")
    ax.plot(gg, PAPER_B[0] * gg ** 2, "k--", label=f"seed paper: b = {PAPER_B[0]} +- {PAPER_B[1]}")
    ax.set(xlabel="g_true", ylabel="m", title="shear bias per radial bin vs true shear", ylim=(-0.5, 0.5))
    ax.axhline(0, color="grey", lw=0.5)
    ax.legend(fontsize=7, ncol=2)
    _save(fig, outdir, "shear_bias.png", written)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for hh, style in ((ref, "o"), (nokappa.get(ref["mass"]), "s")):
        if hh is None:
            continue
        rb = hh["response_vs_radius"]["bins"]
        a1.errorbar([(b["theta_lo"] + b["theta_hi"]) / 2 for b in rb], [_nan(b["ratio"]) for b in rb],
                    _err(b["ratio_err"] for b in rb), fmt=style, mfc="none" if style == "s" else None,
                    label=hh["lens_mode"])
        kb = [b for b in hh["response_vs_kappa"]["bins"] if b["n"] > 0]
        a2.errorbar([(b["kappa_lo"] + b["kappa_hi"]) / 2 for b in kb], [_nan(b["ratio"]) for b in kb],
                    _err(b["ratio_err"] for b in kb), fmt=style, mfc="none" if style == "s" else None,
                    label=hh["lens_mode"])
    # The pooled R(kappa) line of all haloes (exact mode) and the inner/outer ratio it gives.
    # The pooled R(kappa) line of all haloes (exact mode; the summary's line is the headline
    # estimator's) and the inner/outer ratio it gives.
    pooled = d.get("response_across_haloes", {}).get("exact", {}).get("pooled_line", {})
    model = ref.get("response_ratio_model", {})
    if math.isfinite(_nan(model.get("value"))):
        rb = ref["response_vs_radius"]["bins"]
        a1.errorbar([(rb[0]["theta_lo"] + rb[0]["theta_hi"]) / 2], [model["value"]], _err([model.get("err")]),
                    fmt="*", color="C3", ms=10, label="from the R(kappa) line pooled over the masses")
        kb = [b for b in ref["response_vs_kappa"]["bins"] if b["n"] > 0]
        if kb and pooled.get("usable") and ref.get("headline", True):
            k0 = (kb[0]["kappa_lo"] + kb[0]["kappa_hi"]) / 2
            kk = [k0 + (kb[-1]["kappa_hi"] - k0) * i / 50 for i in range(51)]
            line = lambda k: pooled["intercept"] + pooled["slope"] * k
            a2.plot(kk, [line(k) / line(k0) for k in kk], "-", color="C3",
                    label=f"pooled line, {pooled['haloes']} haloes: dR/dkappa {pooled['slope']:.3f} +- "
                          f"{_nan(pooled['slope_err']):.3f}")
    a1.set(xlabel="theta [arcsec]", ylabel="<R_T> / <R_T>(outermost bin)",
           title=f"response vs radius, {ref['mass']:.3g} Msun")
    a2.set(xlabel="kappa", ylabel="<R> / <R>(lowest kappa bin)", title="response vs kappa")
    for a in (a1, a2):
        a.axhline(1, color="grey", lw=0.5)
        a.legend()
    _save(fig, outdir, "response.png", written)

    # Mass bias vs the inner cut: the mean over the masses (error: scatter / sqrt(masses)).
    fig, ax = plt.subplots(figsize=(6, 4))
    across = [a for a in d.get("across_masses", []) if a.get("estimator", "paper") == estimator]
    for conc in ("fixed", "free"):
        for resp, style in (("per-bin", "o-"), ("global", "s--"), ("smooth", "^:")):
            rows = sorted((a for a in across if a["concentration"] == conc and a["response"] == resp),
                          key=lambda a: a["rmin_mpc"])
            if not rows:
                continue
            ax.errorbar([a["rmin_mpc"] for a in rows], [100 * _nan(a["mean_mass_bias"]) for a in rows],
                        _err(100 * _nan(a["mean_mass_bias_err"]) for a in rows), fmt=style, capsize=2,
                        label=f"c {conc}, {resp} response")
    nm = max((a["masses"] for a in across), default=0)
    ax.set(xlabel="inner scale cut [Mpc]", ylabel="mass bias [%]",
           title=f"mean over {nm} masses of the stacked fits")
    ax.axhline(0, color="grey", lw=0.5)
    ax.legend(fontsize=8)
    _save(fig, outdir, "mass_bias.png", written)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    drawn, why_not = 0, []
    for conc, style, shift in (("fixed", "o", 1.0), ("free", "s", 1.03)):
        m_true, m_fit, lo, hi, m_err = [], [], [], [], []
        for h in exact:
            f = _fit(h, "per-bin", conc, rmin)
            if f is None:
                why_not.append(f"{h['mass']:.3g}, c {conc}: no fit at the {rmin} Mpc cut")
                continue
            if not f["stack"]["usable"]:
                why_not.append(f"{h['mass']:.3g}, c {conc}: {f['stack'].get('message') or 'not usable'}")
                continue
            drawn += 1
            s = f["stack"]
            m_true.append(h["mass"])
            m_fit.append(h["mass"] * (1 + s["mass_bias"]))
            sc = _nan(s.get("mass_bias_err", f["realisations"]["mean_mass_bias_err"]))
            m_err.append(100 * sc)
        m_true = np.array(m_true)
        a1.plot(m_true * shift, m_fit, style, mfc="none", label=f"stack, c {conc}")
        a2.errorbar(m_true * shift, 100 * (np.array(m_fit) / m_true - 1), _err(m_err), fmt=style, mfc="none",
                    capsize=2, label=f"c {conc} (error: jackknife over realisations)")
    lim = [min(h["mass"] for h in exact) / 1.5, max(h["mass"] for h in exact) * 1.5]
    a1.plot(lim, lim, "k-", lw=0.5)
    if why_not:  # an empty or partial panel says why
        text = ("no usable stack fit:\n" if drawn == 0 else "left out:\n") + "\n".join(why_not[:8]) + \
            (f"\n... and {len(why_not) - 8} more" if len(why_not) > 8 else "")
        for a in (a1, a2):
            a.text(0.02, 0.02 if drawn else 0.5, text, transform=a.transAxes, fontsize=7, va="bottom" if drawn else "center",
                   color="C3")
    a1.set(xscale="log", yscale="log", xlabel="true M200c [Msun]", ylabel="fitted M200c [Msun]",
           title=f"stacked fits, per-bin response, {rmin} Mpc cut")
    a2.set(xscale="log", xlabel="true M200c [Msun]", ylabel="mass bias [%]",
           title=f"{exact[0]['realisations']} realisations per mass")
    a2.axhline(0, color="grey", lw=0.5)
    for a in (a1, a2):
        a.legend(fontsize=8)
    _save(fig, outdir, "masses.png", written)
    plt.close("all")
    return written


def constant_shear_figures(summary, outdir: str) -> List[str]:
    """constant_shear_m.png: m (forced and detected) per (population, g, kappa) entry of a
    `validate constant-shear --format json` summary, with the m = a + b g^2 fits when given."""
    import numpy as np
    plt = _pyplot()
    d = _load(summary)
    os.makedirs(outdir, exist_ok=True)
    written: List[str] = []
    from matplotlib.ticker import MaxNLocator
    fig, axes = plt.subplots(1, 2, figsize=(11, 6), sharey=False)
    for ax, pop in zip(axes, ("isolated", "blended")):
        entries = [e for e in d["entries"] if e["population"] == pop]
        kappas = sorted({e["kappa"] for e in entries})
        for j, kappa in enumerate(kappas):
            es = sorted((e for e in entries if e["kappa"] == kappa), key=lambda e: e["g_true"])
            g = np.array([e["g_true"] for e in es])
            for est, style, dx in (("forced", "o", 0.0), ("detect", "s", 0.002)):
                ax.errorbar(g + dx + 0.0007 * j, [e[est]["m"] for e in es], _err(e[est]["m_err"] for e in es),
                            fmt=style, color=f"C{j}", mfc="none" if est == "detect" else None, capsize=2,
                            label=f"{est}, kappa {kappa:g}")
        for fit in d.get("fits", []):
            if fit.get("population") == pop and fit.get("estimate", "forced") == "forced" and "b" in fit:
                gg = np.linspace(0, max([e["g_true"] for e in entries] + [0.02]) * 1.05, 100)
                k = fit.get("kappa", "all")
                colour = f"C{kappas.index(k)}" if k in kappas else "k"
                ax.plot(gg, fit["a"] + fit["b"] * gg ** 2, "-" if colour == "k" else "--", color=colour, lw=0.8,
                        label=f"a + b g^2, forced, kappa {k}: b = {fit['b']:.2f} +- {fit['b_err']:.2f}")
        ax.axhline(0, color="grey", lw=0.5)
        ax.set(xlabel="g_true", ylabel="m", title=f"{pop} population, {d['groups']} groups")
        ax.xaxis.set_major_locator(MaxNLocator(6))
        ax.yaxis.set_major_locator(MaxNLocator(7))
        if not entries:
            ax.text(0.5, 0.5, f"no {pop} entries in this run", transform=ax.transAxes, ha="center", color="C3")
        elif ax.get_legend_handles_labels()[0]:  # below the axes: the points stay visible
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    _save(fig, outdir, "constant_shear_m.png", written)
    plt.close("all")
    return written


def _nfw_g_t(theta, mass: float, concentration: float, z_lens: float, z_source: float, constants: str):
    """g_T(theta) of the NFW halo from `anacal-cli model nfw` (the fit's own model code)."""
    import subprocess
    from .analysis import cli_path
    out = subprocess.run([cli_path(), "-q", "model", "nfw", "--mass", repr(float(mass)), "--concentration",
                          repr(float(concentration)), "--z-lens", repr(float(z_lens)), "--z-source",
                          repr(float(z_source)), "--constants", constants, "--theta",
                          ",".join(repr(float(t)) for t in theta), "--format", "json"],
                         check=True, capture_output=True, text=True).stdout
    return [row["g_t"] for row in json.loads(out)["profile"]]


def _model_weights(path: str):
    """The `.model` file `fit catalog -o` writes: per bin, the (theta, weight) nodes of its forward model."""
    bins: Dict[int, List] = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or line.startswith("bin,") or not line.strip():
                continue
            b, theta, w = line.split(",")
            bins.setdefault(int(b), []).append((float(theta), float(w)))
    return bins


def profile_figure(profile, fit, out_png: str, model: Optional[str] = None) -> str:
    """The tangential shear profile with its errors, the cross shear, the fitted NFW model (best
    fit; the forward model of each bin when `model` (the `.model` file beside a `fit catalog -o`
    profile) is there) and the band of models between the mass posterior's 16 and 84 % points.

    profile: a profile CSV (`anacal-cli profile` / `fit catalog -o`) or a Table from
    anacal_client.profile; fit: `fit ... --format json` output (path or dict) or a FitResult."""
    import numpy as np
    from .analysis import FitResult, _read_profile_csv
    plt = _pyplot()
    table = _read_profile_csv(os.fspath(profile)) if isinstance(profile, (str, os.PathLike)) else profile
    if model is None and isinstance(profile, (str, os.PathLike)) and os.path.exists(os.fspath(profile) + ".model"):
        model = os.fspath(profile) + ".model"
    f = fit.to_dict() if isinstance(fit, FitResult) else _load(fit)
    lo, hi = np.asarray(table["theta_lo"], float), np.asarray(table["theta_hi"], float)
    mid = np.asarray(table["theta_mean"], float) if "theta_mean" in table.colnames else np.sqrt(lo * hi)
    g_t, g_x = np.asarray(table["g_t"], float), np.asarray(table["g_x"], float) if "g_x" in table.colnames else None
    err = np.asarray(table["g_t_err"], float) if "g_t_err" in table.colnames else None
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    a1.errorbar(mid, g_t, _err(err) if err is not None else None, fmt="o", color="C0", capsize=2, label="g_T (data)")
    if g_x is not None:
        ex = np.asarray(table["g_x_err"], float) if "g_x_err" in table.colnames else None
        a2.errorbar(mid, g_x, _err(ex) if ex is not None else None, fmt="s", color="C1", mfc="none", capsize=2,
                    label="g_X (cross shear)")
    a2.axhline(0, color="grey", lw=0.5)
    title = "tangential shear profile"
    lm, cm = f.get("log10_mass") or {}, f.get("concentration") or {}
    best = f.get("best_fit") or {}
    zl, zs, constants = f.get("z_lens"), f.get("z_source"), f.get("constants", "lenstronomy")
    if zl and zs and best.get("m200c_msun"):
        c_best = best.get("concentration") or cm.get("median")
        tt = np.geomspace(max(lo.min(), 1e-3), hi.max(), 80)
        a1.plot(tt, _nfw_g_t(tt, best["m200c_msun"], c_best, zl, zs, constants), "-", color="C3",
                label=f"NFW best fit: M200c {best['m200c_msun']:.3g} Msun, c {c_best:.3g}")
        if lm.get("p16") is not None and lm.get("p84") is not None:
            c_med = cm.get("median", c_best)
            band = [_nfw_g_t(tt, 10 ** lm[q], c_med, zl, zs, constants) for q in ("p16", "p84")]
            a1.fill_between(tt, band[0], band[1], color="C3", alpha=0.2,
                            label=f"mass 16-84 %: 10^{lm['p16']:.3f} - 10^{lm['p84']:.3f} Msun")
        if model and os.path.exists(model):
            weights = _model_weights(model)
            nodes = sorted({t for nw in weights.values() for t, _ in nw})
            g_nodes = dict(zip(nodes, _nfw_g_t(nodes, best["m200c_msun"], c_best, zl, zs, constants)))
            mb = [sum(w * g_nodes[t] for t, w in weights[b]) for b in sorted(weights)]
            a1.plot([mid[b] for b in sorted(weights) if b < len(mid)], mb[:len(mid)], "D", color="C3", mfc="none",
                    label="model of each bin (forward model over its sources)")
        title += f" and NFW fit\n(chi2 {f.get('chi2', float('nan')):.1f} / {f.get('dof', '?')} dof" + \
            ("" if f.get("usable", True) else f"; NOT usable: {f.get('message', '')}") + ")"
    elif f:
        title += " (the fit has no best-fit mass or redshifts to draw)"
    if f.get("scale_cut_arcsec"):
        a1.axvline(f["scale_cut_arcsec"], color="grey", ls=":", label=f"scale cut {f['scale_cut_arcsec']:.0f}\"")
    a1.set(xscale="log", ylabel="g_T", title=title)
    a1.title.set_fontsize(9)
    a1.axhline(0, color="grey", lw=0.5)
    a1.legend(fontsize=7)
    a2.set(xlabel="theta [arcsec]", ylabel="g_X")
    a2.legend(fontsize=7)
    os.makedirs(os.path.dirname(os.path.abspath(out_png)), exist_ok=True)
    written: List[str] = []
    _save(fig, os.path.dirname(os.path.abspath(out_png)), os.path.basename(out_png), written)
    plt.close(fig)
    return written[0]


def main(argv: Optional[List[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 4 and argv[0] == "profile":
        print(profile_figure(argv[1], argv[2], argv[3]))
        return 0
    if len(argv) != 3 or argv[0] not in ("cluster", "constant-shear"):
        sys.stderr.write(__doc__)
        return 2
    kind, summary, outdir = argv
    files = cluster_figures(summary, outdir) if kind == "cluster" else constant_shear_figures(summary, outdir)
    for f in files:
        print(f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
