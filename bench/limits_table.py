#!/usr/bin/python3
"""The tables of docs/performance.md ("How far from the limit") from a sweep's sweep.json
(bench/paper_sweep.py): per case, the bound, IceT's best t_frame and each of our methods' t_frame
over IceT's best and over the bound; then, per method, how many cases it was the fastest of ours
and its worst and median ratio to IceT.

    bench/limits_table.py OUT/sweep.json [--methods bsbrc,radixk-auto,bslc]
"""

import argparse
import json
import statistics
import sys


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sweep")
    p.add_argument("--methods", default="bsbrc,radixk-auto,bslc")
    a = p.parse_args()
    with open(a.sweep) as f:
        sweep = json.load(f)
    methods = a.methods.split(",")
    cases = {}
    for r in sweep["rows"]:
        if r.get("wire_format", "float") != "float" or r.get("t_frame") is None:
            continue
        cases.setdefault((r["sample"], r["size"], r["ranks"]), {})[r["method"]] = r
    limits = sweep["meta"].get("bound_bandwidths_gbps") or {}
    print(f"Bandwidths of the bound (best of bench/limits' runs): "
          + ", ".join(f"{k} {v:.2f} GB/s" for k, v in limits.items()))
    print()
    print("| sample | size | P | non-blank | bound ms (by) | IceT best ms | IceT / bound | "
          + " | ".join(f"{m} / IceT, / bound" for m in methods) + " |")
    print("|---|---|---|---|---|---|---|" + "---|" * len(methods))
    fastest = {m: 0 for m in methods}
    over_icet = {m: [] for m in methods}
    best_over_icet, over_bound = [], []
    for (sample, size, ranks), rows in cases.items():
        icet = [r for name, r in rows.items() if name.startswith("icet-")]
        ours = [rows[m] for m in methods if m in rows]
        if not icet or not ours:
            continue
        icet_best = min(icet, key=lambda r: r["t_frame"])
        bound = ours[0].get("t_bound")
        cells = []
        for m in methods:
            r = rows.get(m)
            if r is None:
                cells.append("–")
                continue
            # The sweep's own ratios: t_frame over IceT's best and over the case's bound.
            q = r["frame_over_icet_best"]
            over_icet[m].append(q)
            b = f"{r['frame_over_bound']:.1f}" if r.get("frame_over_bound") else "–"
            cells.append(f"{q:.2f}, {b}")
        winner = min(ours, key=lambda r: r["t_frame"])
        fastest[winner["method"]] += 1
        best_over_icet.append(winner["frame_over_icet_best"])
        if winner.get("frame_over_bound"):
            over_bound.append(winner["frame_over_bound"])
        nonblank = ours[0].get("nonblank_fraction")
        print(f"| {sample} | {size}² | {ranks} | {nonblank:.2f} | {bound * 1e3:.2f} ({ours[0].get('bound_by')}) | "
              f"{icet_best['t_frame'] * 1e3:.2f} ({icet_best['method'][5:]}) | "
              f"{icet_best['t_frame'] / bound:.1f} | " + " | ".join(cells) + " |")
    print()
    print("| method | fastest of ours in | t_frame / IceT's best: median | worst |")
    print("|---|---|---|---|")
    for m in methods:
        if over_icet[m]:
            print(f"| `{m}` | {fastest[m]} of {len(best_over_icet)} cases | {statistics.median(over_icet[m]):.2f} | "
                  f"{max(over_icet[m]):.2f} |")
    if best_over_icet:
        print()
        print(f"The best of ours over IceT's best: median {statistics.median(best_over_icet):.2f}, worst "
              f"{max(best_over_icet):.2f}; over the bound: median {statistics.median(over_bound):.1f}, worst "
              f"{max(over_bound):.1f}.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
