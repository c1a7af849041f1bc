#!/usr/bin/python3
"""Figures and tables from a sweep (bench/paper_sweep.py): the paper's Figures 7-10 on our data.

    bench/plot_results.py [--results DIR[,DIR2...]] [--doc docs/results.md]

Reads DIR/sweep.json (or DIR/sweep.csv) and writes, under DIR/figures/, for every sample and size:
  <sample>-<size>-frame.png   t_frame against P for every method and IceT: the whole wait for the
                              final image on rank 0 (gather included), which the tables lead with
  <sample>-<size>-times.png   t_comp, t_comm and t_total against P for every method (Figures 7-10)
  <sample>-<size>-mmax.png    Mmax against P
  <sample>-<size>-model.png   the modelled communication time on the SP2 and on a current cluster
Rows of compact wire formats ("bs-auto+half", ...) stay out of the figures and the IceT table;
they have a table of their own (PSNR and bytes against the float run), as has the adaptive
encoding's goal (bs-auto against bsbr and bsbrc).
Several folders (for example a separate run of the larger image size) are read together; the
figures and tables.md go to the first.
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
NUMERIC = {"size", "ranks", "t_frame", "t_frame_min", "frame_over_icet_best", "t_comp", "t_comm", "t_total", "t_total_min", "t_gather", "m_max", "bytes_sent", "nonblank_fraction",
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
        # Black, outside the colour cycle our methods use, so that no colour means two things.
        if method == "icet-bswap":
            return {"linestyle": ":", "marker": "s", "color": "black"}
        return {"linestyle": "-.", "marker": "D", "color": "black", "markerfacecolor": "white"}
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


def figure(case, methods, panels, title, path, width, scale="linear"):
    """One figure of len(panels) plots side by side, each (key, panel title, y label, factor):
    the key against P for every method, multiplied by factor; saved to path."""
    ranks = sorted({r["ranks"] for r in case})
    fig, axes = plt.subplots(1, len(panels), figsize=(width, 4.8), sharex=True, squeeze=False)
    for ax, (key, label, ylabel, factor) in zip(axes[0], panels):
        for m in methods:
            x, y = series(case, m, key)
            if x:
                ax.plot(x, [v * factor for v in y], label=m, **style(m))
        ax.set_title(label)
        ax.set_ylabel(ylabel)
        ax.set_yscale(scale)
        ranks_axis(ax, ranks)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_case(rows, sample, size, methods, figures):
    case = [r for r in rows if r["sample"] == sample and r["size"] == size]
    if not case:
        return []
    name = f"{sample}, {int(size)}x{int(size)}"
    stem = f"{sample}-{int(size)}"
    ms = "time (ms)"
    return [
        figure(case, methods, [("t_frame", "t_frame: until rank 0 holds the final image", ms, 1e3)],
               f"{name}: the whole call, ours and IceT (medians)",
               figures / f"{stem}-frame.png", 7.5),
        figure(case, methods, [(k, label, ms, 1e3) for k, label in
                               (("t_comp", "Tcomp"), ("t_comm", "Tcomm"), ("t_total", "Ttotal"))],
               f"The compositing time of every method for {name} (measured, medians)", figures / f"{stem}-times.png", 15),
        figure(case, methods, [("m_max", f"Mmax for {name}", "Mmax (KiB received by the busiest rank)", 1 / 1024)],
               "", figures / f"{stem}-mmax.png", 6.5, "log"),
        figure(case, methods, [("t_comm_model_sp2", "modelled Tcomm, IBM SP2 (40 us, 40 MB/s)", ms, 1e3),
                               ("t_comm_model_cluster", "modelled Tcomm, cluster (1 us, 12.5 GB/s)", ms, 1e3)],
               f"Modelled communication time for {name} (from measured message sizes)", figures / f"{stem}-model.png", 11, "log"),
    ]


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


def counted(condition_by_case):
    """'n of m' over the cases for which the condition is not None."""
    got = [c for c in condition_by_case if c is not None]
    return f"{sum(got)} of {len(got)}"


def claims_summary(rows):
    """The counts docs/results.md quotes, computed here so that the text and the data agree."""
    at = lookup(rows)
    paper = []
    for s, z, p in cases(rows):
        got = [at.get((s, z, p, m)) for m in PAPER_ORDER]
        if all(g is not None for g in got):
            paper.append((s, z, p, dict(zip(PAPER_ORDER, got))))
    if not paper:
        return ""
    out = []
    for key, what in (("t_total", "measured t_total (medians)"), ("t_total_min", "measured t_total (fastest runs)"),
                      ("t_total_model_sp2", "t_comp + SP2-modelled t_comm"),
                      ("t_total_model_cluster", "t_comp + cluster-modelled t_comm")):
        order = [g["bsbrc"][key] < g["bsbr"][key] < g["bslc"][key] < g["bs"][key] for *_, g in paper]
        fastest = {}
        for *_, g in paper:
            m = min(PAPER_ORDER, key=lambda x: g[x][key])
            fastest[m] = fastest.get(m, 0) + 1
        out.append(f"- {what}: BSBRC < BSBR < BSLC < BS in {counted(order)} cases; fastest of the four: " +
                   ", ".join(f"{m} {fastest.get(m, 0)}" for m in PAPER_ORDER) + ".")
    for key, what in (("m_max", "Mmax"), ("t_comm_model_sp2", "SP2-modelled t_comm"), ("t_comm", "measured t_comm")):
        least = [g["bslc"][key] == min(g[m][key] for m in PAPER_ORDER) for *_, g in paper]
        out.append(f"- BSLC has the least {what} of the four in {counted(least)} cases.")
    mmax_order = [g["bslc"]["m_max"] < g["bsbrc"]["m_max"] < g["bsbr"]["m_max"] < g["bs"]["m_max"] for *_, g in paper]
    out.append(f"- Mmax(BSLC) < Mmax(BSBRC) < Mmax(BSBR) < Mmax(BS) in {counted(mmax_order)} cases.")
    samples = list(dict.fromkeys(s for s, *_ in paper))
    for key, what in (("t_total", "measured medians"), ("t_total_model_sp2", "SP2 model")):
        out.append(f"- BSBR's t_total below BSBRC's ({what}): " + "; ".join(
            f"{s} {counted([g['bsbr'][key] < g['bsbrc'][key] for x, *_, g in paper if x == s])}" for s in samples) + ".")
    ratios = [(s, z, p, g["bsbrc"]["m_max"] / g["bsbr"]["m_max"]) for s, z, p, g in paper if g["bsbr"]["m_max"]]
    for smp in samples:
        r = [x for s, _, _, x in ratios if s == smp]
        if r:
            out.append(f"- Mmax(BSBRC) / Mmax(BSBR) on {smp}: {min(r):.2f}–{max(r):.2f}.")
    methods = method_order(rows)
    ours = [m for m in methods if not m.startswith("icet-")]
    icet = [m for m in methods if m.startswith("icet-")]
    if icet:
        by_median, by_fastest, by_p = [], [], {}
        for s, z, p in cases(rows):
            mine = [at[(s, z, p, x)] for x in ours if (s, z, p, x) in at]
            theirs = [at[(s, z, p, x)] for x in icet if (s, z, p, x) in at and at[(s, z, p, x)]["image_agrees"]]
            if not mine or not theirs:
                continue
            win = min(r["t_total"] for r in mine) < min(r["t_total"] for r in theirs)
            by_median.append(win)
            by_fastest.append(min(r.get("t_total_min") or r["t_total"] for r in mine) <
                              min(r.get("t_total_min") or r["t_total"] for r in theirs))
            by_p.setdefault(int(p), []).append(win)
            for key in ("m_max", "t_comm_model_sp2", "t_comm_model_cluster"):
                bslc = at.get((s, z, p, "bslc"))
                if bslc:
                    by_p.setdefault(key, []).append(bslc[key] < min(r[key] for r in theirs))
        out.append(f"- Our fastest method below IceT's fastest strategy: {counted(by_median)} cases by median, "
                   f"{counted(by_fastest)} by fastest run; by P (medians): " +
                   ", ".join(f"P = {p} {counted(v)}" for p, v in sorted((k, v) for k, v in by_p.items() if isinstance(k, int))) + ".")
        # The best of many noisy methods against the best of two flatters ours: each method alone too.
        alone = []
        for m in ours:
            wins = []
            for s, z, p in cases(rows):
                theirs = [at[(s, z, p, x)] for x in icet if (s, z, p, x) in at and at[(s, z, p, x)]["image_agrees"]]
                if (s, z, p, m) in at and theirs:
                    wins.append(at[(s, z, p, m)]["t_total"] < min(r["t_total"] for r in theirs))
            alone.append(f"{m} {counted(wins)}")
        out.append("- Each of our methods alone below IceT's fastest strategy (medians): " + ", ".join(alone) + ".")
        pairs = []
        for mine, theirs in (("bsbrc", "icet-bswap"), ("bslc", "icet-bswap"), ("bs-auto", "icet-bswap"),
                             ("radixk-auto", "icet-radixkr"), ("radixk-brc", "icet-radixkr")):
            wins = [at[(s, z, p, mine)]["t_total"] < at[(s, z, p, theirs)]["t_total"] for s, z, p in cases(rows)
                    if (s, z, p, mine) in at and (s, z, p, theirs) in at]
            if wins:
                pairs.append(f"{mine} < {theirs} {counted(wins)}")
        if pairs:
            out.append("- Like against like (medians): " + ", ".join(pairs) + ".")
        for key, what in (("m_max", "Mmax"), ("t_comm_model_sp2", "SP2-modelled t_comm"),
                          ("t_comm_model_cluster", "cluster-modelled t_comm")):
            if key in by_p:
                out.append(f"- BSLC's {what} below IceT's best: {counted(by_p[key])} cases.")
    return "\n".join(out)


# Like against like: which IceT strategy each family of our methods is held to.
LIKE_FOR_LIKE = (("bs", "icet-bswap"), ("radixk", "icet-radixkr"))
FRAME_GOAL_RATIO = 0.7


def family(method):
    """'bs' for bs, bsbr, bsbrc and bs-*; 'radixk' for radixk-*; None for the rest."""
    if method in ("bs", "bsbr", "bsbrc") or method.startswith("bs-"):
        return "bs"
    if method.startswith("radixk"):
        return "radixk"
    return None


def frame_goals(rows):
    """t_frame against IceT's whole icetCompositeImage time, case by case: goal 1 (our best at most
    0.7 x IceT's best) and goal 2 (each bs-family method at most IceT bswap, each radixk method at
    most IceT radixkr, at P = 2 and in at least 90 % of all cases), with a table per case."""
    at = lookup(rows)
    methods = method_order(rows)
    ours = [m for m in methods if not m.startswith("icet-")]
    icet = [m for m in methods if m.startswith("icet-")]
    if not icet:
        return ""
    lines, goal1, like, like_p2 = [], [], {}, {}
    for s, z, p in cases(rows):
        mine = [at[(s, z, p, x)] for x in ours if (s, z, p, x) in at and at[(s, z, p, x)].get("t_frame")]
        theirs = [at[(s, z, p, x)] for x in icet if (s, z, p, x) in at and at[(s, z, p, x)]["image_agrees"]
                  and at[(s, z, p, x)].get("t_frame")]
        if not mine or not theirs:
            continue
        a = min(mine, key=lambda r: r["t_frame"])
        b = min(theirs, key=lambda r: r["t_frame"])
        ratio = a["t_frame"] / b["t_frame"]
        goal1.append(ratio <= FRAME_GOAL_RATIO)
        for r in mine:
            fam = family(r["method"])
            peer = dict(LIKE_FOR_LIKE).get(fam)
            if peer and (s, z, p, peer) in at and at[(s, z, p, peer)].get("t_frame"):
                win = r["t_frame"] <= at[(s, z, p, peer)]["t_frame"]
                like.setdefault(r["method"], []).append(win)
                if int(p) == 2:
                    like_p2.setdefault(r["method"], []).append(win)
        lines.append([s, int(z), int(p), a["method"], fmt_ms(a["t_frame"]), fmt_ms(a.get("t_total")),
                      fmt_ms(a.get("t_gather")), b["method"], fmt_ms(b["t_frame"]), f"{ratio:.2f}",
                      "yes" if ratio <= FRAME_GOAL_RATIO else "no"])
    if not lines:
        return ""
    out = [f"- Goal 1, our fastest method's t_frame at most {FRAME_GOAL_RATIO} x IceT's fastest strategy's: "
           f"{counted(goal1)} cases."]
    for fam, peer in LIKE_FOR_LIKE:
        names = [m for m in like if family(m) == fam]
        if names:
            out.append(f"- Goal 2, {fam} family at most {peer} (t_frame medians), all cases / at P = 2: " +
                       ", ".join(f"{m} {counted(like[m])} / {counted(like_p2.get(m, []))}" for m in names) + ".")
    everything = [w for m in like for w in like[m]]
    at_p2 = [w for m in like_p2 for w in like_p2[m]]
    out.append(f"- Goal 2 over every like-for-like pair: {counted(everything)} of all cases "
               f"(goal: at least 90 %), {counted(at_p2)} at P = 2 (goal: all).")
    return "\n".join(out) + "\n\n" + table(
        ["sample", "size", "P", "ours best", "t_frame ms", "its t_total ms", "its t_gather ms", "IceT best",
         "t_frame ms", "ours / IceT", f"≤ {FRAME_GOAL_RATIO}"], lines)


def adaptive_goal(rows):
    """bs-auto against the better of bsbr and bsbrc, case by case: t_total (median and fastest run)
    at most the smaller, and Mmax at most either."""
    at = lookup(rows)
    lines, met_median, met_fastest, met_mmax, near, ratios = [], 0, 0, 0, 0, []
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
        near += auto["t_total"] <= 1.1 * best
        ratios.append(auto["t_total"] / best)
        lines.append([s, int(z), int(p), fmt_ms(auto["t_total"]), fmt_ms(rect[0]["t_total"]), fmt_ms(rect[1]["t_total"]),
                      f"{auto['t_total'] / best:.2f}", f"{auto_min / best_min:.2f}", fmt_kib(auto["m_max"]),
                      fmt_kib(rect[0]["m_max"]), fmt_kib(rect[1]["m_max"]), "yes" if mmax_ok else "no"])
    if not lines:
        return ""
    n = len(lines)
    return (f"bs-auto's t_total is at most the smaller of bsbr's and bsbrc's in {met_median} of {n} cases by median "
            f"and {met_fastest} of {n} by fastest run, and within 10 % of it in {near} of {n} (median ratio "
            f"{sorted(ratios)[n // 2]:.2f}); its Mmax is at most both in {met_mmax} of {n}.\n\n" +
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


def tables(rows, metas, failures, folders, figures_written):
    samples = list(dict.fromkeys(r["sample"] for r in rows))
    sizes = sorted({r["size"] for r in rows})
    methods = method_order(rows)
    ours = [m for m in methods if not m.startswith("icet-")]
    icet = [m for m in methods if m.startswith("icet-")]
    at = lookup(rows)
    doc = []
    for meta in metas:
        m = meta.get("machine", {})
        doc.append(f"Run: `{meta.get('command', '')}`, {meta.get('started', '')} to {meta.get('finished', '')} "
                   f"({meta.get('sweep_seconds', '?')} s), sizes {', '.join(str(z) for z in meta.get('sizes', []))}.  \n"
                   f"Machine: {m.get('cpu', '?')}, {m.get('cores', '?')} cores, {m.get('memory', '?')}, "
                   f"{m.get('os', '')}, {m.get('mpi', '')}; sortlast at {m.get('git_commit', '?')}. "
                   f"Repetitions per method: {meta.get('repeat', '?')} (times are medians). "
                   f"Oversubscribed process counts (more ranks than cores): "
                   f"{', '.join(str(p) for p in meta.get('oversubscribed', [])) or 'none'}.")
    if failures:
        doc.append("Failed runs (no row): " + "; ".join(f"{f['case']} {f['what']}: {f['error'].splitlines()[0]}"
                                                        for f in failures))
    rel = lambda p: os.path.relpath(p, ROOT / "docs")  # noqa: E731

    frame_runs = [(f"run {i + 1}, sizes {', '.join(str(z) for z in meta.get('sizes', []))}",
                   [r for r in rows if r["size"] in meta.get("sizes", [])]) for i, meta in enumerate(metas)] or [("", rows)]
    for name, part in frame_runs:
        text = frame_goals(part)
        if text:
            doc.append(f"### The whole frame against IceT (t_frame){', ' + name if name else ''}\n\n"
                       "`t_frame` is one compositing call from a common barrier until rank 0 holds the final image, "
                       "the largest over ranks, median of the R runs; IceT's is `icetCompositeImage` with "
                       "collection on, timed the same way. This is what the user waits for; the paper's "
                       "`t_total` (below) leaves out the gather.\n\n" + text)
    if icet:
        doc.append("### Ours against IceT, the paper's t_total (gather left out)\n\nFor every case the fastest of our methods against IceT's fastest "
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

    # Counts per run (each run is one set of image sizes), so that a run added later does not
    # change the counts quoted for an earlier one.
    runs = [(f"run {i + 1}, sizes {', '.join(str(z) for z in meta.get('sizes', []))}",
             [r for r in rows if r["size"] in meta.get("sizes", [])]) for i, meta in enumerate(metas)] or [("", rows)]
    summaries = [(name, claims_summary(part)) for name, part in runs]
    if any(text for _, text in summaries):
        doc.append("### Counts quoted in the text\n\n" +
                   "\n\n".join(f"{name}:\n\n{text}" if name else text for name, text in summaries if text))
    for name, part in runs:
        goal = adaptive_goal(part)
        if goal:
            doc.append(f"### The adaptive encoding's goal (bs-auto against bsbr and bsbrc){', ' + name if name else ''}"
                       "\n\n" + goal)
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
            picture = next((f / "images" / f"{s}-{int(z)}.png" for f in folders
                            if (f / "images" / f"{s}-{int(z)}.png").is_file()), None)
            if picture:
                doc.append(f"![{s} at {int(z)}x{int(z)}, as rendered]({rel(picture)})")
            for p in figures_written:
                if p.name.startswith(f"{s}-{int(z)}-"):
                    doc.append(f"![{p.stem}]({rel(p)})")
            for key, title, fmt in (("t_frame", "t_frame (ms), the whole call until rank 0 holds the image, median", fmt_ms),
                                    ("t_total", "t_total (ms), measured, median", fmt_ms),
                                    ("t_total_min", "t_total (ms), measured, fastest run", fmt_ms),
                                    ("t_comp", "t_comp (ms), measured", fmt_ms),
                                    ("t_comm", "t_comm (ms), measured", fmt_ms),
                                    ("m_max", "Mmax (KiB)", fmt_kib),
                                    ("t_comm_model_sp2", "t_comm (ms), SP2 model", fmt_ms),
                                    ("t_comm_model_cluster", "t_comm (ms), cluster model", fmt_ms)):
                lines = [[int(p)] + [fmt(at[(s, z, p, x)].get(key)) if (s, z, p, x) in at else "" for x in methods]
                         for p in ranks]
                doc.append(f"{title}:\n\n" + table(["P"] + methods, lines))
    return "\n\n".join(doc) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--results", default=str(ROOT / "bench" / "results"), help="folder holding sweep.json/sweep.csv")
    p.add_argument("--doc", default=None, help="Markdown file whose tables section is regenerated")
    a = p.parse_args()
    folders = [Path(x) for x in a.results.split(",") if x]
    rows, metas, failures = [], [], []
    for folder in folders:
        got, meta, failed = load(folder)
        rows += got
        failures += failed
        if meta:
            metas.append(meta)
    results = folders[0]
    if not rows:
        sys.exit(f"plot_results: no rows in {a.results}")
    figures = results / "figures"
    figures.mkdir(exist_ok=True)
    methods = method_order(rows)
    written = []
    for s in dict.fromkeys(r["sample"] for r in rows):
        for z in sorted({r["size"] for r in rows}):
            written += plot_case(rows, s, z, methods, figures)
    print(f"plot_results: {len(written)} figures in {figures}")
    text = tables(rows, metas, failures, folders, written)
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
