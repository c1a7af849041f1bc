"""Figures of a `sortlast simulate` CSV: m_max and the modelled communication time (SP2 and a
current cluster) against the number of virtual ranks, one line per method.

    /usr/bin/python3 bench/plot_simulation.py sim.csv --out-dir docs/images --prefix sim-ct-skin-768 [--tables]

--tables also prints Markdown tables of Mmax (kB), the SP2- and cluster-modelled communication
(ms) and the computation of the slowest rank (ms), one row per P and one column per method.
"""
import argparse
import csv
import os
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    series = defaultdict(list)
    with open(path) as f:
        for row in csv.DictReader(f):
            series[row["method"]].append(row)
    for rows in series.values():
        rows.sort(key=lambda r: int(r["ranks"]))
    return series


def plot(series, column, ylabel, title, path, scale=1.0):
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for method, rows in series.items():
        ax.plot([int(r["ranks"]) for r in rows], [float(r[column]) * scale for r in rows], marker="o", ms=3,
                label=method)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("number of (virtual) processors P")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def tables(series):
    methods = list(series)
    ranks = sorted({int(r["ranks"]) for rows in series.values() for r in rows})
    at = {(m, int(r["ranks"])): r for m, rows in series.items() for r in rows}
    for column, title, scale, digits in (("m_max", "Mmax in kB", 1e-3, 0), ("t_model_sp2", "SP2-modelled communication, ms", 1e3, 1),
                                         ("t_model_cluster", "cluster-modelled communication, ms", 1e3, 3),
                                         ("t_comp", "computation of the slowest rank, ms", 1e3, 1)):
        print(f"{title}:\n")
        print("| P | " + " | ".join(methods) + " |")
        print("|---|" + "---|" * len(methods))
        for p in ranks:
            cells = [f"{float(at[(m, p)][column]) * scale:.{digits}f}" if (m, p) in at else "" for m in methods]
            print(f"| {p} | " + " | ".join(cells) + " |")
        print()


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("csv")
    parser.add_argument("--out-dir", default=".")
    parser.add_argument("--prefix", default="sim")
    parser.add_argument("--tables", action="store_true", help="also print Markdown tables")
    args = parser.parse_args()
    series = read(args.csv)
    first = next(iter(series.values()))[0]
    what = f"{first['sample']}, {first['size']}²"
    os.makedirs(args.out_dir, exist_ok=True)
    out = lambda name: os.path.join(args.out_dir, f"{args.prefix}-{name}.png")  # noqa: E731
    plot(series, "m_max", "Mmax (bytes)", f"Mmax against P ({what})", out("mmax"))
    plot(series, "t_model_sp2", "modelled communication (ms)", f"SP2 network model ({what})", out("sp2"), 1e3)
    plot(series, "t_model_cluster", "modelled communication (ms)", f"cluster network model ({what})", out("cluster"), 1e3)
    plot(series, "t_comp", "computation, slowest rank (ms)", f"measured computation ({what})", out("comp"), 1e3)
    for name in ("mmax", "sp2", "cluster", "comp"):
        print(out(name))
    if args.tables:
        print()
        tables(series)


if __name__ == "__main__":
    main()
