#!/usr/bin/env python3
"""The orbit statistics of `sortlast render --frames N --stats` in one line each: frames per second,
their ratio to 1 / median t_render (issue 34's goal: >= 0.95 at P = 2), mean over median t_render
(its inverse is the ratio's ceiling when nothing but rendering takes time), frames/s times the mean
t_render (the share of the loop spent rendering) and the medians of rank 0's output
split, where the run recorded them (t_composite, t_convert, t_wait_writer, t_encode, t_write).

    bench/orbit_summary.py STATS.json [LABEL]        one run
    bench/orbit_summary.py A.json B.json ...          several runs, then the median of each
                                                      variant (the NAME of rR_pP_NAME.json)
"""
import json
import re
import statistics
import sys
from pathlib import Path

SPLIT = ("t_composite", "t_convert", "t_wait_writer", "t_encode", "t_write")


def summary(path):
    s = json.loads(Path(path).read_text())["frame_summary"]
    row = {"fps": s["frames_per_second"], "ratio": s["frames_per_second"] * s["median_t_render"],
           "t_render": s["median_t_render"]}
    if "mean_t_render" in s:
        row["mean/median"] = s["mean_t_render"] / s["median_t_render"]
        # The share of the loop spent rendering (frame 0's tables, built before the loop, make it
        # a little high).
        row["render share"] = s["frames_per_second"] * s["mean_t_render"]
    for key in SPLIT:
        if "median_" + key in s:
            row[key] = s["median_" + key]
    return row


def line(label, row):
    text = f"{label} {row['fps']:.2f} frames/s, x median t_render {row['ratio']:.3f}, t_render {row['t_render'] * 1e3:.1f} ms"
    if "mean/median" in row:
        text += f", mean/median {row['mean/median']:.3f}, x mean t_render {row['render share']:.3f}"
    split = [f"{key} {row[key] * 1e3:.1f}" for key in SPLIT if key in row]
    return text + (" | ms: " + ", ".join(split) if split else "")


def main(paths):
    if len(paths) == 2 and not paths[1].endswith(".json"):
        print(line(paths[1], summary(paths[0])))
        return
    groups = {}
    for path in paths:
        match = re.match(r"r\d+_(p\d+)_(.+)\.json$", Path(path).name)
        key = f"{match.group(1)} {match.group(2)}" if match else Path(path).stem
        groups.setdefault(key, []).append(summary(path))
    for key, rows in sorted(groups.items()):
        median = {k: statistics.median(r[k] for r in rows) for k in rows[0] if all(k in r for r in rows)}
        print(line(f"median of {len(rows)} runs, {key}:", median))


if __name__ == "__main__":
    main(sys.argv[1:])
