#!/usr/bin/python3
"""Plots of an `anacal-cli validate cluster --format json` summary for docs/validation.md.

usage: /usr/bin/python3 scripts/plot_validation.py SUMMARY.json OUTDIR
Writes profile.png (g_T with the model), shear_bias.png (m vs g_true with the a + b g^2 fit),
response.png (response vs radius and vs kappa, exact and no-kappa), mass_bias.png (vs the inner
scale cut) and masses.png (fitted vs true mass per realisation). Needs Debian's matplotlib.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(path, outdir):
    d = json.load(open(path))
    exact = [h for h in d["haloes"] if h["lens_mode"] == "exact"]
    nokappa = [h for h in d["haloes"] if h["lens_mode"] == "no-kappa"]
    h = exact[0]
    n = h["realisations"]
    prof = h["profile"]
    t = np.array([b["theta_mean"] for b in prof])

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.errorbar(t, [b["g_t"] for b in prof], [b["g_t_err"] for b in prof], fmt="o", label="g_T, per-bin response")
    ax.plot(t, [b["g_t_global"] for b in prof], "s", mfc="none", label="g_T, global response")
    ax.plot(t, [b["g_true"] for b in prof], "k-", label="true reduced shear (NFW)")
    ax.errorbar(t, [b["g_x"] for b in prof], [b["g_x_err"] for b in prof], fmt="x", label="g_X")
    ax.set(xlabel="theta [arcsec]", ylabel="shear", title=f"M200c = {h['mass']:.2g} Msun, {n} realisations x 2")
    ax.axhline(0, color="grey", lw=0.5)
    ax.legend()
    fig.tight_layout()
    fig.savefig(f"{outdir}/profile.png", dpi=110)

    sb = h["shear_bias"]
    fig, ax = plt.subplots(figsize=(6, 4))
    g = np.array([b["g_true"] for b in prof])
    ax.errorbar(g, [b["m"] for b in prof], [b["m_err"] for b in prof], fmt="o", label="m per radial bin")
    gg = np.linspace(0, g.max() * 1.05, 100)
    ax.plot(gg, sb["a"] + sb["b"] * gg**2, "C0-", label=f"a + b g^2: b = {sb['b']:.2f} +- {sb['b_err']:.2f}")
    ax.plot(gg, 0.845 * gg**2, "k--", label="seed paper: b = 0.845 +- 0.277")
    ax.set(xlabel="g_true", ylabel="m", title="shear bias vs true shear")
    ax.axhline(0, color="grey", lw=0.5)
    ax.legend()
    fig.tight_layout()
    fig.savefig(f"{outdir}/shear_bias.png", dpi=110)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for hh, style in [(h, "o"), (nokappa[0] if nokappa else None, "s")]:
        if hh is None:
            continue
        rb = hh["response_vs_radius"]["bins"]
        a1.errorbar([(b["theta_lo"] + b["theta_hi"]) / 2 for b in rb], [b["ratio"] for b in rb],
                    [b["ratio_err"] for b in rb], fmt=style, mfc="none" if style == "s" else None, label=hh["lens_mode"])
        kb = [b for b in hh["response_vs_kappa"]["bins"] if b["n"] > 0]
        a2.errorbar([(b["kappa_lo"] + b["kappa_hi"]) / 2 for b in kb], [b["ratio"] for b in kb],
                    [b["ratio_err"] for b in kb], fmt=style, mfc="none" if style == "s" else None, label=hh["lens_mode"])
    a1.set(xlabel="theta [arcsec]", ylabel="<R_T> / <R_T>(outermost bin)", title="response vs radius")
    a2.set(xlabel="kappa", ylabel="<R> / <R>(lowest kappa bin)", title="response vs kappa")
    for a in (a1, a2):
        a.axhline(1, color="grey", lw=0.5)
        a.legend()
    fig.tight_layout()
    fig.savefig(f"{outdir}/response.png", dpi=110)

    fig, ax = plt.subplots(figsize=(6, 4))
    for conc in ("fixed", "free"):
        for resp, style in (("per-bin", "o-"), ("global", "s--")):
            fs = sorted((f for f in h["fits"] if f["concentration"] == conc and f["response"] == resp),
                        key=lambda f: f["rmin_mpc"])
            ax.plot([f["rmin_mpc"] for f in fs], [100 * f["stack"]["mass_bias"] for f in fs], style,
                    label=f"c {conc}, {resp} response (stack)")
    ax.set(xlabel="inner scale cut [Mpc]", ylabel="mass bias [%]", title=f"mass bias of the stack of {n}")
    ax.axhline(0, color="grey", lw=0.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{outdir}/mass_bias.png", dpi=110)

    fig, ax = plt.subplots(figsize=(6, 4))
    for hh in exact:
        for conc, style in (("fixed", "o"), ("free", "s")):
            f = next(f for f in hh["fits"] if f["concentration"] == conc and f["response"] == "per-bin"
                     and abs(f["rmin_mpc"] - 0.2) < 1e-9)
            mb = np.array(f["realisations"]["mass_bias"])
            ax.plot(np.full(mb.size, hh["mass"]) * (1.02 if conc == "free" else 1.0), hh["mass"] * (1 + mb), style,
                    mfc="none", label=f"c {conc}: scatter {100 * f['realisations']['mass_bias_scatter']:.0f}%")
    lim = [min(x["mass"] for x in exact) / 2, max(x["mass"] for x in exact) * 2]
    ax.plot(lim, lim, "k-", lw=0.5)
    ax.set(xscale="log", yscale="log", xlabel="true M200c [Msun]", ylabel="fitted M200c [Msun]",
           title="per-realisation fits, 0.2 Mpc cut")
    ax.legend()
    fig.tight_layout()
    fig.savefig(f"{outdir}/masses.png", dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
