"""Table and figure of bench/scaling.sh's CSV: medians over the repeats of the wall time, the CPU
time (user + sys) and the peak RSS of each (kind, side, density, threads); throughput in Mpix/s
and, for measure, detections/s.

    /usr/bin/python3 bench/scaling_plot.py RESULTS.csv OUT.png   # prints the markdown table
"""
import csv
import statistics
import sys
from collections import defaultdict


def load(path):
    groups = defaultdict(list)
    with open(path) as f:
        for row in csv.DictReader(f):
            key = (row["kind"], int(row["side"]), float(row["density_arcmin2"]), int(row["threads"]))
            groups[key].append(row)
    out = {}
    for key, rows in groups.items():
        wall = statistics.median(float(r["wall_s"]) for r in rows)
        cpu = statistics.median(float(r["user_s"]) + float(r["sys_s"]) for r in rows)
        rss = statistics.median(float(r["max_rss_kb"]) for r in rows) / 1024
        det = rows[0]["detections"]
        load = max(float(r["load1"]) for r in rows)
        out[key] = dict(wall=wall, cpu=cpu, rss=rss, detections=int(det) if det else None, n=len(rows),
                        load=load, commit=rows[0]["commit"])
    return out


def table(res):
    lines = ["| kind | side | density (arcmin⁻²) | threads | runs | wall (median) | CPU | Mpix/s (wall) | "
             "detections | detections/s | peak RSS | load (max) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for (kind, side, dens, thr), r in sorted(res.items(), key=lambda kv: (kv[0][0], kv[0][2] != 238.3, kv[0][1], kv[0][2], kv[0][3])):
        mpix = side * side / 1e6 / r["wall"]
        det = r["detections"]
        rate = "" if det is None else f"{det / r['wall']:,.0f}"
        lines.append(f"| {kind} | {side} | {dens:g} | {thr} | {r['n']} | {r['wall']:.2f} s | {r['cpu']:.2f} s | "
                     f"{mpix:.1f} | {det if det is not None else ''} | "
                     f"{rate} | {r['rss']:.0f} MB | {r['load']:.2f} |")
    return "\n".join(lines)


def figure(res, out_png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for kind, marker in (("measure", "o"), ("simulate", "s")):
        for thr, style in ((1, "--"), (2, "-")):
            pts = sorted((side, side * side / 1e6 / r["wall"]) for (k, side, dens, t), r in res.items()
                         if k == kind and t == thr and dens == 238.3)
            if pts:
                a1.plot([p[0] for p in pts], [p[1] for p in pts], style, marker=marker, label=f"{kind}, {thr} thread(s)")
            pts = sorted((dens, r["detections"] / r["wall"] if kind == "measure" else side * side / 1e6 / r["wall"])
                         for (k, side, dens, t), r in res.items() if k == kind and t == thr and side == 4096)
            if pts and kind == "measure":
                a2.plot([p[0] for p in pts], [p[1] for p in pts], style, marker=marker, label=f"{kind}, {thr} thread(s)")
    a1.set(xscale="log", xlabel="image side [pixels]", ylabel="Mpix per second (whole command, wall)",
           title="throughput vs image side (238 sources/arcmin², 0.2″ px)")
    a2.set(xlabel="source density [arcmin⁻²]", ylabel="detections per second (whole command, wall)",
           title="measure throughput vs density, 4096²")
    for a in (a1, a2):
        a.set_ylim(bottom=0)
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png + ".tmp.png", dpi=110)
    import os
    os.replace(out_png + ".tmp.png", out_png)


if __name__ == "__main__":
    res = load(sys.argv[1])
    print(table(res))
    if len(sys.argv) > 2:
        figure(res, sys.argv[2])
