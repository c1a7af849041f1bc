#!/usr/bin/python3
"""Runs bench/paper_sweep.py on its smallest case and checks the CSV it writes: every column, and
exactly one row for each process count and method the sweep says it ran (IceT's too when the peer
exists), with the numbers a row must have, and each row's lower bound against its formula. Times are checked for being numbers, never for size."""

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
    # The bound (bench/compositing_bound.py), when bench/limits was built next to sortlast: its bytes
    # against the formula, and every float row's ratio against its own t_frame.
    doc = json.loads((out / "sweep.json").read_text())
    if doc["meta"].get("limits") is None:
        print("no bench/limits next to sortlast: the bound is not checked")
    for r in doc["rows"] if doc["meta"].get("limits") else []:
        key = (r["sample"], r["size"], r["ranks"], r["method"])
        b = r.get("bound")
        if not b:
            errors.append(f"row {key}: no bound")
            continue
        cores = doc["meta"]["machine"]["cores"] or 1
        if b["wire_bytes"] != 16 * b["union_others"] or not max(b["nonblank"][1:]) <= b["union_others"] <= 384 * 384:
            errors.append(f"row {key}: wire bytes {b['wire_bytes']} for {b['union_others']} pixels of others")
        if b["memory_bytes"] != 16 * 384 * 384 * r["ranks"] / min(r["ranks"], cores):
            errors.append(f"row {key}: memory bytes {b['memory_bytes']}")
        if r["t_bound"] != max(b["t_wire"], b["t_memory"]) or not r["t_bound"] > 0:
            errors.append(f"row {key}: t_bound {r['t_bound']} is not the larger of wire and memory")
        if r["wire_format"] == "float" and r["frame_over_bound"] != r["t_frame"] / r["t_bound"]:
            errors.append(f"row {key}: frame_over_bound {r['frame_over_bound']} is not t_frame / t_bound")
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
