#!/usr/bin/python3
"""Runs bench/paper_sweep.py on its smallest case and checks the CSV it writes: every column, and
exactly one row for each process count and method the sweep says it ran (IceT's too when the peer
exists), with the numbers a row must have. Times are checked for being numbers, never for size."""

import argparse
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

RANKS = [2, 4]
NUMBERS = ["t_comp", "t_comm", "t_total", "t_gather", "m_max", "bytes_sent", "nonblank_fraction",
           "t_comm_model_sp2", "t_total_model_sp2", "t_comm_model_cluster", "t_total_model_cluster"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--sweep", required=True)
    p.add_argument("--sortlast", required=True)
    p.add_argument("--icet-peer", required=True)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    out = Path(a.out)
    cmd = [sys.executable, a.sweep, "--samples", "cube", "--sizes", "384", "--ranks", ",".join(map(str, RANKS)),
           "--repeat", "1", "--sortlast", a.sortlast, "--icet-peer", a.icet_peer, "--out", str(out)]
    print(" ".join(cmd), flush=True)
    done = subprocess.run(cmd)
    errors = []
    if done.returncode != 0:
        errors.append(f"the sweep exited with {done.returncode}")

    sys.dont_write_bytecode = True
    sys.path.insert(0, str(Path(a.sweep).parent))
    import paper_sweep  # the column list lives there, in one place

    meta = json.loads((out / "sweep.json").read_text())["meta"]
    wire = [f"{meta['wire_method']}+{w}" for w in meta.get("wire_formats", [])]
    methods = meta["methods"].split(",") + wire + [f"icet-{s}" for s in meta["icet"]]
    if not wire:
        errors.append("the sweep ran no compact wire format")
    if Path(a.icet_peer).is_file() and not meta["icet"]:
        errors.append("the IceT peer exists but the sweep did not run it")
    with (out / "sweep.csv").open() as f:
        reader = csv.DictReader(f)
        columns = reader.fieldnames or []
        rows = list(reader)
    for c in paper_sweep.COLUMNS:
        if c not in columns:
            errors.append(f"column {c} missing")
    for c in ["sample", "size", "ranks", "method"] + NUMBERS:
        if c not in paper_sweep.COLUMNS:
            errors.append(f"column {c} is not among the sweep's columns")
    seen = {}
    for r in rows:
        key = (r["sample"], r["size"], r["ranks"], r["method"])
        seen[key] = seen.get(key, 0) + 1
        for c in NUMBERS:
            try:
                v = float(r[c])
            except (KeyError, ValueError):
                errors.append(f"row {key}: {c} = {r.get(c)!r} is not a number")
                continue
            if not math.isfinite(v) or v < 0:
                errors.append(f"row {key}: {c} = {v}")
        if r["method"] in wire:
            # Lossy: the error stays small (a 60 dB PSNR is 1/1000 of full scale) and bytes shrink.
            psnr, ratio = float(r["psnr_db"] or "nan"), float(r["bytes_vs_float"] or "nan")
            if not psnr > 40:
                errors.append(f"row {key}: PSNR {r['psnr_db']} dB against the float image")
            if not 0 < ratio < 1:
                errors.append(f"row {key}: sends {r['bytes_vs_float']} times the bytes of the float run")
        elif r["image_agrees"] != "True":
            errors.append(f"row {key}: image differs by {r['max_abs_diff']}")
    for p_ in RANKS:
        for m in methods:
            n = seen.get(("cube", "384", str(p_), m), 0)
            if n != 1:
                errors.append(f"{n} rows for cube 384 P={p_} {m}")
    if len(rows) != len(RANKS) * len(methods):
        errors.append(f"{len(rows)} rows, expected {len(RANKS) * len(methods)}")
    for e in errors:
        print("FAIL:", e)
    print(f"{len(rows)} rows, {len(columns)} columns, methods {', '.join(methods)}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
