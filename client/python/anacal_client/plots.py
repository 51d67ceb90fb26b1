"""Validation plots (docs/validation.md) from the JSON summaries of `anacal-cli validate`.

    python3 -m anacal_client.plots cluster SUMMARY.json OUTDIR
    python3 -m anacal_client.plots constant-shear SUMMARY.json OUTDIR

or, from Python, `cluster_figures(summary, outdir)` / `constant_shear_figures(summary, outdir)`
with a path or the parsed dict. Needs matplotlib (Debian: python3-matplotlib); it is imported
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
    for conc, style, shift in (("fixed", "o", 1.0), ("free", "s", 1.03)):
        m_true, m_fit, lo, hi, m_err = [], [], [], [], []
        for h in exact:
            f = _fit(h, "per-bin", conc, rmin)
            if f is None or not f["stack"]["usable"]:
                continue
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
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=False)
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
                ax.plot(gg, fit["a"] + fit["b"] * gg ** 2, "k-", lw=0.8,
                        label=f"a + b g^2 (forced, kappa {fit.get('kappa', 'all')}):"
                              f" b = {fit['b']:.2f} +- {fit['b_err']:.2f}")
        ax.axhline(0, color="grey", lw=0.5)
        ax.set(xlabel="g_true", ylabel="m", title=f"{pop} population, {d['groups']} groups")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    _save(fig, outdir, "constant_shear_m.png", written)
    plt.close("all")
    return written


def main(argv: Optional[List[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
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
