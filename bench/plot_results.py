#!/usr/bin/python3
"""Figures and tables from a sweep (bench/paper_sweep.py): the paper's Figures 7-10 on our data.

    bench/plot_results.py [--results DIR] [--doc docs/results.md]

Reads DIR/sweep.json (or DIR/sweep.csv) and writes, under DIR/figures/, for every sample and size:
  <sample>-<size>-times.png   t_comp, t_comm and t_total against P for every method (Figures 7-10)
  <sample>-<size>-mmax.png    Mmax against P
  <sample>-<size>-model.png   the modelled communication time on the SP2 and on a current cluster
Rows of compact wire formats ("bs-auto+half", ...) stay out of the figures and the IceT table;
they have a table of their own (PSNR and bytes against the float run), as has the adaptive
encoding's goal (bs-auto against bsbr and bsbrc).
With --doc, the generated tables replace what stands between the lines
"<!-- tables:begin -->" and "<!-- tables:end -->" of that Markdown file; the rest is left alone.
"""

import argparse
import csv
import json
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PAPER_ORDER = ["bs", "bsbr", "bslc", "bsbrc"]
BEGIN, END = "<!-- tables:begin -->", "<!-- tables:end -->"
NUMERIC = {"size", "ranks", "t_comp", "t_comm", "t_total", "t_total_min", "t_gather", "m_max", "bytes_sent", "nonblank_fraction",
           "rect_fraction", "rect_density", "final_nonblank_fraction", "t_comm_model_sp2", "t_total_model_sp2",
           "t_comm_model_cluster", "t_total_model_cluster", "stages", "repeat", "max_abs_diff", "over_icet_best", "min_over_icet_min",
           "wall_seconds", "psnr_db", "bytes_vs_float"}
ADAPTIVE, RECT_METHODS = "bs-auto", ("bsbr", "bsbrc")


def load(results):
    path = results / "sweep.json"
    if path.is_file():
        data = json.loads(path.read_text())
        return data["rows"], data.get("meta", {}), data.get("failures", [])
    rows = []
    with (results / "sweep.csv").open() as f:
        for r in csv.DictReader(f):
            for k in NUMERIC & r.keys():
                r[k] = float(r[k]) if r[k] not in ("", "None") else None
            r["image_agrees"] = r.get("image_agrees") == "True"
            rows.append(r)
    return rows, {}, []


def is_wire_variant(method):
    return "+" in method


def method_order(rows):
    names = {r["method"] for r in rows if not is_wire_variant(r["method"])}
    ours = [m for m in PAPER_ORDER if m in names] + sorted(m for m in names if m not in PAPER_ORDER and not m.startswith("icet-"))
    return ours + sorted(m for m in names if m.startswith("icet-"))


def style(method):
    if method.startswith("icet-"):
        return {"linestyle": ":", "marker": "s"}
    if method in PAPER_ORDER:
        return {"linestyle": "-", "marker": "o"}
    return {"linestyle": "--", "marker": "^"}


def series(rows, method, key):
    pts = sorted((r["ranks"], r[key]) for r in rows if r["method"] == method and r.get(key) is not None)
    return [p for p, _ in pts], [v for _, v in pts]


def ranks_axis(ax, ranks):
    ax.set_xscale("log", base=2)
    ax.set_xticks(ranks)
    ax.set_xticklabels([str(int(p)) for p in ranks])
    ax.set_xlabel("number of processors")
    ax.grid(True, which="major", alpha=0.3)


def plot_case(rows, sample, size, methods, figures):
    case = [r for r in rows if r["sample"] == sample and r["size"] == size]
    if not case:
        return []
    ranks = sorted({r["ranks"] for r in case})
    written = []

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), sharex=True)
    for ax, key, label in zip(axes, ("t_comp", "t_comm", "t_total"), ("Tcomp", "Tcomm", "Ttotal")):
        for m in methods:
            x, y = series(case, m, key)
            if x:
                ax.plot(x, [v * 1e3 for v in y], label=m, **style(m))
        ax.set_title(f"{label}")
        ax.set_ylabel("time (ms)")
        ranks_axis(ax, ranks)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"The compositing time of every method for {sample}, {int(size)}x{int(size)} (measured, medians)")
    fig.tight_layout()
    path = figures / f"{sample}-{int(size)}-times.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    for m in methods:
        x, y = series(case, m, "m_max")
        if x:
            ax.plot(x, [v / 1024 for v in y], label=m, **style(m))
    ax.set_yscale("log")
    ax.set_ylabel("Mmax (KiB received by the busiest rank)")
    ranks_axis(ax, ranks)
    ax.legend(fontsize=8)
    ax.set_title(f"Mmax for {sample}, {int(size)}x{int(size)}")
    fig.tight_layout()
    path = figures / f"{sample}-{int(size)}-mmax.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), sharex=True)
    for ax, key, label in zip(axes, ("t_comm_model_sp2", "t_comm_model_cluster"),
                              ("modelled Tcomm, IBM SP2 (40 us, 40 MB/s)", "modelled Tcomm, cluster (1 us, 12.5 GB/s)")):
        for m in methods:
            x, y = series(case, m, key)
            if x:
                ax.plot(x, [v * 1e3 for v in y], label=m, **style(m))
        ax.set_title(label)
        ax.set_ylabel("time (ms)")
        ax.set_yscale("log")
        ranks_axis(ax, ranks)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Modelled communication time for {sample}, {int(size)}x{int(size)} (from measured message sizes)")
    fig.tight_layout()
    path = figures / f"{sample}-{int(size)}-model.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    return written


def fmt_ms(v):
    return "" if v is None else f"{v * 1e3:.2f}"


def fmt_kib(v):
    return "" if v is None else f"{v / 1024:.0f}"


def table(header, lines):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---:" if i else "---" for i in range(len(header))) + "|"]
    out += ["| " + " | ".join(str(c) for c in line) + " |" for line in lines]
    return "\n".join(out)


def lookup(rows):
    return {(r["sample"], r["size"], r["ranks"], r["method"]): r for r in rows}


def paper_claims(rows, samples, sizes, key):
    """Per case: whether BSBRC < BSBR < BSLC < BS in `key`, BSLC's Tcomm is the least of the four,
    and BSBR beats BSBRC."""
    at = lookup(rows)
    lines = []
    for s in samples:
        for z in sizes:
            for p in sorted({r["ranks"] for r in rows if r["sample"] == s and r["size"] == z}):
                got = [at.get((s, z, p, m)) for m in PAPER_ORDER]
                if any(g is None for g in got):
                    continue
                bs, bsbr, bslc, bsbrc = (g[key] for g in got)
                order = bsbrc < bsbr < bslc < bs
                comm = [g["t_comm" if key == "t_total" else key.replace("t_total", "t_comm")] for g in got]
                least_comm = comm[2] == min(comm)
                fastest = PAPER_ORDER[[g[key] for g in got].index(min(g[key] for g in got))]
                lines.append([s, int(z), int(p), "yes" if order else "no", fastest,
                              "yes" if least_comm else "no", "yes" if bsbr < bsbrc else "no"])
    return table(["sample", "size", "P", "BSBRC < BSBR < BSLC < BS", "fastest", "BSLC least Tcomm",
                  "BSBR beats BSBRC"], lines)


def cases(rows):
    for s in dict.fromkeys(r["sample"] for r in rows):
        for z in sorted({r["size"] for r in rows}):
            for p in sorted({r["ranks"] for r in rows if r["sample"] == s and r["size"] == z}):
                yield s, z, p


def adaptive_goal(rows):
    """bs-auto against the better of bsbr and bsbrc, case by case: t_total (median and fastest run)
    at most the smaller, and Mmax at most either."""
    at = lookup(rows)
    lines, met_median, met_fastest, met_mmax = [], 0, 0, 0
    for s, z, p in cases(rows):
        auto = at.get((s, z, p, ADAPTIVE))
        rect = [at.get((s, z, p, m)) for m in RECT_METHODS]
        if auto is None or any(r is None for r in rect):
            continue
        best = min(r["t_total"] for r in rect)
        best_min = min(r.get("t_total_min") or r["t_total"] for r in rect)
        auto_min = auto.get("t_total_min") or auto["t_total"]
        mmax_ok = all(auto["m_max"] <= r["m_max"] for r in rect)
        met_median += auto["t_total"] <= best
        met_fastest += auto_min <= best_min
        met_mmax += mmax_ok
        lines.append([s, int(z), int(p), fmt_ms(auto["t_total"]), fmt_ms(rect[0]["t_total"]), fmt_ms(rect[1]["t_total"]),
                      f"{auto['t_total'] / best:.2f}", f"{auto_min / best_min:.2f}", fmt_kib(auto["m_max"]),
                      fmt_kib(rect[0]["m_max"]), fmt_kib(rect[1]["m_max"]), "yes" if mmax_ok else "no"])
    if not lines:
        return ""
    n = len(lines)
    return (f"bs-auto's t_total is at most the smaller of bsbr's and bsbrc's in {met_median} of {n} cases by median "
            f"and {met_fastest} of {n} by fastest run; its Mmax is at most both in {met_mmax} of {n}.\n\n" +
            table(["sample", "size", "P", "bs-auto ms", "bsbr ms", "bsbrc ms", "auto / best (medians)",
                   "auto / best (fastest runs)", "Mmax auto KiB", "bsbr KiB", "bsbrc KiB", "Mmax ≤ both"], lines))


def wire_formats(rows):
    """Compact wire pixels against the float run of the same method: PSNR, bytes, time."""
    variants = sorted({r["method"] for r in rows if is_wire_variant(r["method"])})
    if not variants:
        return ""
    base = variants[0].split("+", 1)[0]
    at = lookup(rows)
    lines = []
    for s, z, p in cases(rows):
        native = at.get((s, z, p, base))
        got = [at.get((s, z, p, v)) for v in variants]
        if native is None or any(g is None for g in got):
            continue
        line = [s, int(z), int(p), fmt_kib(native["bytes_sent"]), fmt_ms(native["t_total"])]
        for g in got:
            psnr = g.get("psnr_db")
            line += [f"{g['bytes_vs_float']:.3f}" if g.get("bytes_vs_float") is not None else "",
                     "exact" if psnr is None else f"{psnr:.1f}", fmt_ms(g["t_total"])]
        lines.append(line)
    header = ["sample", "size", "P", f"{base} bytes sent KiB", f"{base} t_total ms"]
    for v in variants:
        w = v.split("+", 1)[1]
        header += [f"{w} bytes / float", f"{w} PSNR dB", f"{w} t_total ms"]
    return table(header, lines)


def tables(rows, meta, failures, results, figures_written):
    samples = list(dict.fromkeys(r["sample"] for r in rows))
    sizes = sorted({r["size"] for r in rows})
    methods = method_order(rows)
    ours = [m for m in methods if not m.startswith("icet-")]
    icet = [m for m in methods if m.startswith("icet-")]
    at = lookup(rows)
    doc = []
    m = meta.get("machine", {})
    if meta:
        doc.append(f"Run: `{meta.get('command', '')}`, {meta.get('started', '')} to {meta.get('finished', '')} "
                   f"({meta.get('sweep_seconds', '?')} s).  \n"
                   f"Machine: {m.get('cpu', '?')}, {m.get('cores', '?')} cores, {m.get('memory', '?')}, "
                   f"{m.get('os', '')}, {m.get('mpi', '')}; sortlast at {m.get('git_commit', '?')}. "
                   f"Repetitions per method: {meta.get('repeat', '?')} (times are medians). "
                   f"Oversubscribed process counts (more ranks than cores): "
                   f"{', '.join(str(p) for p in meta.get('oversubscribed', [])) or 'none'}.")
    if failures:
        doc.append("Failed runs (no row): " + "; ".join(f"{f['case']} {f['what']}: {f['error'].splitlines()[0]}"
                                                        for f in failures))
    rel = lambda p: os.path.relpath(p, ROOT / "docs")  # noqa: E731

    if icet:
        doc.append("### Ours against IceT\n\nFor every case the fastest of our methods against IceT's fastest "
                   "strategy on the same subimages, by the median `t_total` and by the fastest of the R runs "
                   "(`t_total_min`, less exposed to other work on the machine); a ratio below 1 means ours is faster.")
        lines = []
        for s in samples:
            for z in sizes:
                for p in sorted({r["ranks"] for r in rows if r["sample"] == s and r["size"] == z}):
                    mine = [at[(s, z, p, x)] for x in ours if (s, z, p, x) in at]
                    theirs = [at[(s, z, p, x)] for x in icet if (s, z, p, x) in at and at[(s, z, p, x)]["image_agrees"]]
                    if not mine or not theirs:
                        continue
                    a = min(mine, key=lambda r: r["t_total"])
                    b = min(theirs, key=lambda r: r["t_total"])
                    am = min(mine, key=lambda r: r.get("t_total_min") or r["t_total"])
                    bm = min(theirs, key=lambda r: r.get("t_total_min") or r["t_total"])
                    ratio_min = ""
                    if am.get("t_total_min") and bm.get("t_total_min"):
                        ratio_min = f"{am['t_total_min'] / bm['t_total_min']:.2f} ({am['method']} / {bm['method']})"
                    lines.append([s, int(z), int(p), a["method"], fmt_ms(a["t_total"]), b["method"],
                                  fmt_ms(b["t_total"]), f"{a['t_total'] / b['t_total']:.2f}", ratio_min,
                                  f"{max(r['max_abs_diff'] for r in theirs):.1e}"])
        doc.append(table(["sample", "size", "P", "ours best", "t_total ms", "IceT best", "t_total ms",
                          "ours / IceT (medians)", "ours / IceT (fastest runs)", "max image diff"], lines))

    goal = adaptive_goal(rows)
    if goal:
        doc.append("### The adaptive encoding's goal (bs-auto against bsbr and bsbrc)\n\n" + goal)
    wire = wire_formats(rows)
    if wire:
        doc.append("### Compact wire pixels (PSNR of the final image against the float run; bytes sent in all)\n\n"
                   + wire)
    doc.append("### The paper's claims, case by case (measured t_total)\n\n" +
               paper_claims(rows, samples, sizes, "t_total"))
    doc.append("### The same claims with the SP2 network model (t_comp measured + modelled SP2 t_comm)\n\n" +
               paper_claims(rows, samples, sizes, "t_total_model_sp2"))

    for s in samples:
        for z in sizes:
            case = [r for r in rows if r["sample"] == s and r["size"] == z]
            if not case:
                continue
            ranks = sorted({r["ranks"] for r in case})
            r0 = case[0]
            doc.append(f"### {s}, {int(z)}x{int(z)}\n\n"
                       f"Subimages: {100 * r0['nonblank_fraction']:.1f}% of pixels non-blank on average, bounding "
                       f"rectangle {100 * r0['rect_fraction']:.1f}% of the image, {100 * r0['rect_density']:.1f}% "
                       f"dense (at P = {int(r0['ranks'])}); final image {100 * (r0.get('final_nonblank_fraction') or 0):.1f}% "
                       "non-blank.")
            picture = results / "images" / f"{s}-{int(z)}.png"
            if picture.is_file():
                doc.append(f"![{s} at {int(z)}x{int(z)}, as rendered]({rel(picture)})")
            for p in figures_written:
                if p.name.startswith(f"{s}-{int(z)}-"):
                    doc.append(f"![{p.stem}]({rel(p)})")
            for key, title, fmt in (("t_total", "t_total (ms), measured, median", fmt_ms),
                                    ("t_total_min", "t_total (ms), measured, fastest run", fmt_ms),
                                    ("t_comp", "t_comp (ms), measured", fmt_ms),
                                    ("t_comm", "t_comm (ms), measured", fmt_ms),
                                    ("m_max", "Mmax (KiB)", fmt_kib),
                                    ("t_comm_model_sp2", "t_comm (ms), SP2 model", fmt_ms),
                                    ("t_comm_model_cluster", "t_comm (ms), cluster model", fmt_ms)):
                lines = [[int(p)] + [fmt(at[(s, z, p, x)][key]) if (s, z, p, x) in at else "" for x in methods]
                         for p in ranks]
                doc.append(f"{title}:\n\n" + table(["P"] + methods, lines))
    return "\n\n".join(doc) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--results", default=str(ROOT / "bench" / "results"), help="folder holding sweep.json/sweep.csv")
    p.add_argument("--doc", default=None, help="Markdown file whose tables section is regenerated")
    a = p.parse_args()
    results = Path(a.results)
    rows, meta, failures = load(results)
    if not rows:
        sys.exit(f"plot_results: no rows in {results}")
    figures = results / "figures"
    figures.mkdir(exist_ok=True)
    methods = method_order(rows)
    written = []
    for s in dict.fromkeys(r["sample"] for r in rows):
        for z in sorted({r["size"] for r in rows}):
            written += plot_case(rows, s, z, methods, figures)
    print(f"plot_results: {len(written)} figures in {figures}")
    text = tables(rows, meta, failures, results, written)
    (results / "tables.md").write_text(text)
    print(f"plot_results: tables in {results / 'tables.md'}")
    if a.doc:
        doc = Path(a.doc)
        old = doc.read_text()
        if BEGIN not in old or END not in old:
            sys.exit(f"plot_results: {doc} has no {BEGIN} ... {END} section")
        head, rest = old.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        doc.write_text(head + BEGIN + "\n" + text + END + tail)
        print(f"plot_results: tables written into {doc}")


if __name__ == "__main__":
    main()
