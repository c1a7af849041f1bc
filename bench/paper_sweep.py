#!/usr/bin/python3
"""The paper's experiment (section 4) on this machine, side by side with IceT and with the limit.

For every case (sample, image size, process count P) the driver renders once with the real
`sortlast render ... --save-subimages DIR`, then composites exactly those subimages R times per
method with `sortlast composite --repeat R`, and, when bench/icet_peer was built, with IceT's
`bswap` and `radixkr` strategies on the same files. Every final image is compared with the first
method's (IceT's must agree within 1e-5). Results go to OUT/sweep.csv and OUT/sweep.json, rewritten
after every case, so an interrupted sweep keeps what it measured.

The limit: at its start the sweep runs bench/limits (`mpirun -n 2`, next to the sortlast binary;
or reads --limits FILE) for the machine's memory and MPI bandwidths, and gives every case the lower
bound of bench/compositing_bound.py. Every row, IceT's too, carries frame_over_bound: its median
t_frame (the whole call, gather to rank 0 included: what the user waits for) over that bound. After
each case a table of t_frame, t_frame / IceT's best and t_frame / bound is printed.

Times are what the programs report (medians over the R runs of the largest over ranks); nothing is
estimated except the columns named *_model_*, which apply the network model of docs/results.md to
the measured per-stage message sizes. On a machine with fewer cores than ranks the runs are
oversubscribed; the JSON says how many cores there were.

    bench/paper_sweep.py [--samples cube,ct-skin] [--sizes 384,768] [--ranks 2,4,8]
                         [--methods paper|default|all|bs,bsbr,...] [--repeat 5] [--out DIR]
                         [--wire-formats half,rgba8] [--wire-method bs-auto] [--limits FILE]

Compact wire pixels: the method --wire-method runs once more per --wire-formats entry (rows named
"bs-auto+half", ...); those rows carry the PSNR of their final image against the float image of
the case's first method and the bytes they send against the same method's float run.
"""

import argparse
import csv
import datetime
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import compositing_bound

ROOT = Path(__file__).resolve().parent.parent

# The samples: the paper's dense and sparse cases on our volumes (scripts/get-data), the
# synthetic cube, which needs no download, and two dense scenes. In those a ball fills the image
# (zoom 3) and is viewed along the k-d tree's first cut (--split longest, the eye on +x), so every
# subimage is non-blank over all of it at P = 2, half at P = 4 and a quarter at P = 8: "sphere"
# opaque, "shell" a translucent shell (SHELL_TRANSFER) that every ray crosses twice.
DENSE_VIEW = ["--zoom", "3", "--split", "longest", "--azimuth", "90"]
SHELL_TRANSFER = {"domain": "normalized",
                  "opacity": [[0, 0], [0.2, 0], [0.5, 0.35], [0.8, 0], [1, 0]],
                  "color": [[0, 0.9, 0.5, 0.2], [1, 1.0, 0.8, 0.4]],
                  "shading": {"ambient": 0.35, "diffuse": 0.65, "specular": 0.2, "shininess": 20}}
SAMPLES = {
    "ct-skin": {"volume": "ct-head", "transfer": "ct-skin"},
    "ct-bone": {"volume": "ct-head", "transfer": "ct-bone"},
    "mri-head": {"volume": "mri-head", "transfer": "mri"},
    "cube": {"volume": "cube", "transfer": "cube"},
    "sphere": {"volume": "sphere:192", "transfer": "cube", "args": DENSE_VIEW},
    "shell": {"volume": "sphere:192", "transfer": SHELL_TRANSFER, "args": DENSE_VIEW},
}
SIZES = [384, 768]
LARGE_SIZE = 2048  # the larger case, only when asked for (--sizes 384,768,2048)
RANKS = [2, 4, 8, 16, 32, 64]

# The methods, in one place. "paper" is the paper's four; "default" adds the adaptive encoding on
# binary swap (bs-auto, whose goal is to match the better of bsbr and bsbrc) and, for every schedule
# the binary knows beyond the binary-swap ones, its rectangle + run-length and adaptive encodings; "all"
# is every name `sortlast composite --help` accepts. Only names the binary accepts are ever run.
PAPER_METHODS = ["bs", "bsbr", "bslc", "bsbrc"]
PAPER_ALIASES = {"bs-full": "bs", "bs-br": "bsbr", "bsir-rle": "bslc", "bs-brc": "bsbrc"}
BINARY_SWAP_SCHEDULES = ["bs", "bsi", "bsir"]
LATER_ENCODINGS = ["brc", "auto"]
ADAPTIVE = "bs-auto"
WIRE_FORMATS = ["half", "rgba8"]
ICET_STRATEGIES = ["bswap", "radixkr"]
IMAGE_TOLERANCE = 1e-5
# The pixel format every composite here runs with, and its bytes a pixel (the bound's s).
COMPOSITE_FORMAT = "rgba32"
PIXEL_BYTES = {"rgba32": 16}

# The network model: modelled communication time = sum over stages of the largest over ranks of
# (messages received * Ts + bytes received * Tc), as src/sortlast/composite/network_model.cpp has
# it. Sources in docs/results.md.
NETWORKS = {
    "sp2": {"ts": 40e-6, "tc": 1 / 40e6, "what": "IBM SP2, High Performance Switch: 40 us, 40 MB/s"},
    "cluster": {"ts": 1e-6, "tc": 1 / 12.5e9, "what": "current cluster interconnect: 1 us, 12.5 GB/s"},
}

COLUMNS = [
    "sample", "size", "ranks", "method", "t_frame", "t_frame_min", "frame_over_icet_best", "frame_over_bound",
    "t_bound", "bound_by", "t_comp", "t_comm", "t_total", "t_total_min", "t_gather", "m_max",
    "bytes_sent",
    "nonblank_fraction", "rect_fraction", "rect_density", "final_nonblank_fraction",
    "t_comm_model_sp2", "t_total_model_sp2", "t_comm_model_cluster", "t_total_model_cluster",
    "stages", "repeat", "max_abs_diff", "image_agrees", "over_icet_best", "min_over_icet_min", "wall_seconds",
    "wire_format", "psnr_db", "bytes_vs_float",
]


def log(message):
    print(f"paper_sweep: {message}", flush=True)


def mpirun_prefix(ranks, mpirun="mpirun"):
    cmd = [mpirun, "--oversubscribe"]
    if os.geteuid() == 0:
        cmd.append("--allow-run-as-root")
    return cmd + ["-n", str(ranks)]


def run(cmd, timeout):
    """Runs `cmd`; returns (seconds, None) or (seconds, error text)."""
    start = time.monotonic()
    try:
        done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return time.monotonic() - start, f"timed out after {timeout} s"
    seconds = time.monotonic() - start
    if done.returncode != 0:
        tail = "\n".join(done.stdout.strip().splitlines()[-5:])
        return seconds, f"exit code {done.returncode}: {tail}"
    return seconds, None


def accepted_methods(sortlast):
    """Every method name the binary's `composite --help` lists, patterns like <bs|bsi>-<full|br> expanded."""
    text = subprocess.run([sortlast, "composite", "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True).stdout
    line = next((l for l in text.splitlines() if "--method" in l), "")
    # CLI11 may wrap the description onto following lines; take until the next option.
    lines = text.splitlines()
    if line:
        i = lines.index(line) + 1
        while i < len(lines) and not lines[i].lstrip().startswith("-"):
            line += " " + lines[i].strip()
            i += 1
    names, schedules = [], []
    for a, b in re.findall(r"<([\w|]+)>-<([\w|]+)>", line):
        for s in a.split("|"):
            schedules.append(s)
            names += [f"{s}-{e}" for e in b.split("|")]
    line = re.sub(r"<[\w|]+>-<[\w|]+>", " ", line)
    line = re.sub(r"\([^)]*\)|\[[^]]*\]|TEXT|:|--method", " ", line)
    for word in re.split(r"[\s,]+", line):
        if re.fullmatch(r"[a-z][a-z0-9-]*", word) and word not in ("or", "serial") and word not in names:
            names.append(word)
    return names, schedules


def choose_methods(spec, sortlast):
    accepted, schedules = accepted_methods(sortlast)
    later = [s for s in schedules if s not in BINARY_SWAP_SCHEDULES]
    chosen = []
    for part in spec.split(","):
        if part == "paper":
            chosen += PAPER_METHODS
        elif part == "default":
            chosen += PAPER_METHODS + [ADAPTIVE] + [f"{s}-{e}" for s in later for e in LATER_ENCODINGS]
        elif part == "all":
            chosen += [m for m in accepted if m != "serial"]
        else:
            chosen.append(part)
    out = []
    for m in (PAPER_ALIASES.get(m, m) for m in chosen):
        if m not in out and (m in accepted or m in PAPER_METHODS):
            out.append(m)
        elif m not in accepted:
            log(f"skipping method {m}: `sortlast composite --help` does not list it")
    return out


def subimage_density(paths):
    """Mean over subimages of: non-blank pixels / all, bounding rectangle / all, non-blank / rectangle."""
    nonblank, rect, density = [], [], []
    for p in paths:
        a = np.load(p, mmap_mode="r")
        mask = np.any(a != 0, axis=2)
        count = int(mask.sum())
        nonblank.append(count / mask.size)
        if count == 0:
            rect.append(0.0)
            density.append(0.0)
            continue
        rows = np.flatnonzero(mask.any(axis=1))
        cols = np.flatnonzero(mask.any(axis=0))
        area = (rows[-1] - rows[0] + 1) * (cols[-1] - cols[0] + 1)
        rect.append(area / mask.size)
        density.append(count / area)
    return float(np.mean(nonblank)), float(np.mean(rect)), float(np.mean(density))


def psnr(image, reference):
    """Peak signal-to-noise ratio in dB over every channel, the peak being 1 (float pixels in
    [0, 1]); None for identical images."""
    mse = float(np.mean((image.astype(np.float64) - reference.astype(np.float64)) ** 2))
    return None if mse == 0 else float(10 * np.log10(1.0 / mse))


def modelled_comm(stats, network):
    """Sum over stages of the largest over ranks of (messages received * Ts + bytes received * Tc).

    Statistics without messages_received (older builds) count the messages sent instead: every
    schedule here exchanges, so a rank receives as many messages as it sends."""
    ts, tc = network["ts"], network["tc"]
    per_stage = {}
    for rank in stats.get("per_rank", []):
        for k, st in enumerate(rank.get("stages", [])):
            received = st.get("bytes_received", 0)
            messages = st.get("messages_received", st.get("messages_sent", 0))
            per_stage[k] = max(per_stage.get(k, 0.0), messages * ts + received * tc)
    return sum(per_stage.values()), len(per_stage)


def machine_description():
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(next(l for l in Path("/proc/meminfo").read_text().splitlines() if l.startswith("MemTotal")).split()[1])
        mem = f"{kb / 2**20:.1f} GiB"
    except (OSError, StopIteration, ValueError):
        pass
    mpi = subprocess.run(["mpirun", "--version"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True).stdout.splitlines()
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True).stdout.strip()
    return {
        "cpu": cpu, "cores": os.cpu_count(), "memory": mem,
        "os": f"{platform.system()} {platform.release()}", "python": platform.python_version(),
        "mpi": mpi[0] if mpi else "", "git_commit": commit + ("+changes" if dirty else ""),
    }


class Sweep:
    def __init__(self, args):
        self.args = args
        self.rows, self.failures = [], []
        self.out = Path(args.out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.meta = {
            "command": " ".join([sys.argv[0]] + sys.argv[1:]),
            "started": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": machine_description(),
            "samples": args.samples, "sizes": args.sizes, "ranks": args.ranks, "methods": args.methods,
            "icet": args.icet_strategies if args.icet_peer else [], "repeat": args.repeat,
            "wire_method": args.wire_method, "wire_formats": args.wire_list,
            "networks": NETWORKS, "image_tolerance": IMAGE_TOLERANCE,
        }
        cores = self.meta["machine"]["cores"] or 1
        self.meta["oversubscribed"] = [p for p in args.ranks if p > cores]
        self.limits = self.measure_limits()
        self.meta["limits"] = self.limits
        if self.limits:
            b = compositing_bound.bandwidths_from_limits(self.limits)
            self.meta["bound_bandwidths_gbps"] = {k: v / 1e9 for k, v in b.items()}

    def measure_limits(self):
        """bench/limits' figures: read from --limits, else measured now (mpirun -n 2), else None."""
        a = self.args
        if a.limits:
            return json.loads(Path(a.limits).read_text())
        if not a.limits_program or not Path(a.limits_program).is_file():
            log(f"no limits program at {a.limits_program} (built with the benchmarks): no bound")
            return None
        path = self.out / "limits.json"
        log("limits: memcpy, memory read and MPI bandwidths")
        _, error = run(mpirun_prefix(2) + [a.limits_program, "--json", str(path)], a.timeout)
        if error:
            self.fail("limits", "bench/limits", error)
            return None
        limits = json.loads(path.read_text())
        log("limits: memcpy {:.2f}, read {:.2f}, MPI exchange {:.2f} and one way {:.2f} GB/s (medians)".format(
            *(limits[k]["median_gbps"] for k in ("memcpy", "read", "mpi_exchange", "mpi_one_way"))))
        return limits

    def fail(self, case, what, error):
        log(f"FAILED {case} {what}: {error}")
        self.failures.append({"case": case, "what": what, "error": error})

    def save(self):
        self.meta["finished"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        tmp = self.out / ".sweep.csv.tmp"
        with tmp.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
            w.writeheader()
            for r in self.rows:
                w.writerow(r)
        tmp.replace(self.out / "sweep.csv")
        tmp = self.out / ".sweep.json.tmp"
        tmp.write_text(json.dumps({"meta": self.meta, "rows": self.rows, "failures": self.failures}, indent=1) + "\n")
        tmp.replace(self.out / "sweep.json")

    def row(self, base, method, stats, wall, diff, repeat):
        r = dict(base)
        r.update({k: stats.get(k) for k in ("t_frame", "t_comp", "t_comm", "t_total", "t_gather", "m_max",
                                            "bytes_sent")})
        r["method"] = method
        r["repeat"] = stats.get("repeat", repeat)
        # The fastest run too: on a machine shared with other work a median of few runs is noisy.
        runs = [x["t_total"] for x in stats.get("runs", []) if x.get("t_total") is not None]
        r["t_total_min"] = min(runs) if runs else stats["t_total"]
        r["t_total_runs"] = runs
        # t_frame: the whole wait for the final image on rank 0 (gather included), which the
        # paper's t_total leaves out; the sweep leads with it.
        frames = [x["t_frame"] for x in stats.get("runs", []) if x.get("t_frame") is not None]
        r["t_frame_min"] = min(frames) if frames else stats.get("t_frame")
        r["t_frame_runs"] = frames
        for name, net in NETWORKS.items():
            comm, stages = modelled_comm(stats, net)
            r[f"t_comm_model_{name}"] = comm
            r[f"t_total_model_{name}"] = stats["t_comp"] + comm
            r["stages"] = stages
        r["max_abs_diff"] = diff
        r["image_agrees"] = diff is not None and diff <= IMAGE_TOLERANCE
        r["wall_seconds"] = round(wall, 3)
        r["over_icet_best"] = None
        r["min_over_icet_min"] = None
        r["frame_over_icet_best"] = None
        r["frame_over_bound"] = compositing_bound.ratio(r.get("t_frame"), base.get("bound"))
        return r

    def case(self, sample, size, ranks):
        a = self.args
        name = f"{sample}-{size}-p{ranks}"
        work = Path(a.work) / name
        shutil.rmtree(work, ignore_errors=True)
        (work / "sub").mkdir(parents=True)
        spec = SAMPLES[sample]
        transfer = spec["transfer"]
        if isinstance(transfer, dict):  # a transfer function of the sweep's own, written for the run
            path = work / "transfer.json"
            path.write_text(json.dumps(transfer))
            transfer = str(path)
        cmd = mpirun_prefix(ranks) + [a.sortlast, "render", "--volume", spec["volume"], "--transfer",
                                      transfer, *spec.get("args", []), "--size", str(size), "--method", "bs", "--format", COMPOSITE_FORMAT,
                                      "--out", str(work / "render.png"), "--stats", str(work / "render.json"),
                                      "--save-subimages", str(work / "sub"), "--quiet"]
        if a.data_dir:
            cmd += ["--data-dir", a.data_dir]
        log(f"{name}: render")
        wall, error = run(cmd, a.timeout)
        subs = sorted((work / "sub").glob("sub_*.npy"))
        if error is None and len(subs) != ranks:
            error = f"{len(subs)} subimages saved for {ranks} ranks"
        if error:
            self.fail(name, "render", error)
            return
        # The picture of each sample (the paper's Figure 6), from the smallest process count.
        if ranks == min(a.ranks) and (work / "render.png").is_file():
            pictures = self.out / "images"
            pictures.mkdir(exist_ok=True)
            shutil.copy(work / "render.png", pictures / f"{sample}-{size}.png")
        nonblank, rect, density = subimage_density(subs)
        base = {"sample": sample, "size": size, "ranks": ranks, "nonblank_fraction": nonblank,
                "rect_fraction": rect, "rect_density": density}
        if self.limits:
            try:
                bound = compositing_bound.case_bound(subs, PIXEL_BYTES[COMPOSITE_FORMAT], self.limits,
                                                     self.meta["machine"]["cores"] or 1)
                base.update({"bound": bound, "t_bound": bound["t_bound"], "bound_by": bound["bound_by"]})
            except (OSError, ValueError) as e:
                self.fail(name, "bound", str(e))
        reference, case_rows = None, []

        jobs = [(m, [a.sortlast, "composite", "--method", m, "--format", COMPOSITE_FORMAT]) for m in a.method_list]
        jobs += [(f"{a.wire_method}+{w}", [a.sortlast, "composite", "--method", a.wire_method, "--format", COMPOSITE_FORMAT,
                                           "--wire-format", w]) for w in a.wire_list]
        if a.icet_peer:
            jobs += [(f"icet-{s}", [a.icet_peer, "--strategy", s]) for s in a.icet_strategies]
        for method, program in jobs:
            out_npy, out_json = work / f"{method}.npy", work / f"{method}.json"
            cmd = mpirun_prefix(ranks) + program + ["--repeat", str(a.repeat), "--out", str(out_npy),
                                                    "--stats", str(out_json)] + [str(s) for s in subs]
            log(f"{name}: {method} x{a.repeat}")
            wall, error = run(cmd, a.timeout)
            if error:
                self.fail(name, method, error)
                continue
            try:
                stats = json.loads(out_json.read_text())
                image = np.load(out_npy)
            except (OSError, ValueError) as e:
                self.fail(name, method, f"unreadable output: {e}")
                continue
            if reference is None:
                reference = image
                base["final_nonblank_fraction"] = float(np.any(image != 0, axis=2).mean())
            diff = float(np.max(np.abs(image.astype(np.float64) - reference))) if image.shape == reference.shape else None
            r = self.row(base, method, stats, wall, diff, a.repeat)
            r["wire_format"] = method.split("+", 1)[1] if "+" in method else "float"
            if r["wire_format"] != "float":
                # Lossy by design: no tolerance, but the error and the bytes saved.
                r["psnr_db"] = psnr(image, reference) if image.shape == reference.shape else None
                native = next((x for x in case_rows if x["method"] == a.wire_method), None)
                r["bytes_vs_float"] = r["bytes_sent"] / native["bytes_sent"] if native and native["bytes_sent"] else None
                r["image_agrees"] = None
                # The bound assumes pixels travel whole; a compact wire pixel does not.
                r["frame_over_bound"] = None
            elif not r["image_agrees"]:
                self.fail(name, method, f"image differs from {case_rows[0]['method'] if case_rows else 'reference'}"
                                        f" by {diff} (> {IMAGE_TOLERANCE})")
            case_rows.append(r)
        icet = [r for r in case_rows if r["method"].startswith("icet-") and r["image_agrees"]]
        for r in case_rows:
            if icet and not r["method"].startswith("icet-") and r["wire_format"] == "float":
                r["over_icet_best"] = r["t_total"] / min(x["t_total"] for x in icet)
                r["min_over_icet_min"] = r["t_total_min"] / min(x["t_total_min"] for x in icet)
                frames = [x["t_frame"] for x in icet if x.get("t_frame")]
                if frames and r.get("t_frame") is not None:
                    r["frame_over_icet_best"] = r["t_frame"] / min(frames)
            r.setdefault("final_nonblank_fraction", base.get("final_nonblank_fraction"))
        self.rows += case_rows
        self.save()
        self.print_case(name, base, case_rows)
        if not a.keep_work:
            shutil.rmtree(work, ignore_errors=True)

    def print_case(self, name, base, case_rows):
        """One line per row of the case: median t_frame, its ratio to IceT's best and to the bound."""
        bound = base.get("bound")
        if bound:
            log(f"{name}: bound {bound['t_bound'] * 1e3:.3f} ms, by the {bound['bound_by']} (wire "
                f"{bound['t_wire'] * 1e3:.3f} ms for {bound['wire_bytes'] / 1e6:.2f} MB, memory "
                f"{bound['t_memory'] * 1e3:.3f} ms for {bound['memory_bytes'] / 1e6:.2f} MB a core)")

        def fmt(x, form):
            return format(x, form) if x is not None else format("-", ">" + form.split(".")[0])
        log(f"{name}: {'method':<18} {'t_frame ms':>10} {'/ IceT best':>11} {'/ bound':>8}")
        for r in case_rows:
            t = r.get("t_frame")
            log(f"{name}: {r['method']:<18} {fmt(None if t is None else t * 1e3, '10.3f')} "
                f"{fmt(r.get('frame_over_icet_best'), '11.2f')} {fmt(r.get('frame_over_bound'), '8.2f')}")

    def run(self):
        a = self.args
        start = time.monotonic()
        for sample in a.samples:
            for size in a.sizes:
                for ranks in a.ranks:
                    self.case(sample, size, ranks)
        self.meta["sweep_seconds"] = round(time.monotonic() - start, 1)
        self.save()
        log(f"{len(self.rows)} rows, {len(self.failures)} failures, {self.meta['sweep_seconds']} s: "
            f"{self.out / 'sweep.csv'}, {self.out / 'sweep.json'}")
        return 1 if self.failures else 0


def int_list(text):
    return [int(x) for x in text.split(",") if x]


def main():
    build = Path(os.environ.get("SORTLAST_BUILD", ROOT / "build"))
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--samples", default=",".join(SAMPLES), help="comma-separated: " + ", ".join(SAMPLES))
    p.add_argument("--sizes", type=int_list, default=SIZES, help=f"image sizes (default 384,768; {LARGE_SIZE} too if asked)")
    p.add_argument("--ranks", type=int_list, default=RANKS, help="process counts (default 2,4,8,16,32,64)")
    p.add_argument("--methods", default="default", help="paper, default, all, or a comma-separated list of names")
    p.add_argument("--icet", default=",".join(ICET_STRATEGIES), help="IceT strategies (empty for none)")
    p.add_argument("--wire-formats", default=",".join(WIRE_FORMATS),
                   help="compact wire formats to run --wire-method with (empty for none)")
    p.add_argument("--wire-method", default=ADAPTIVE, help="the method run with each --wire-formats entry")
    p.add_argument("--repeat", type=int, default=5, help="compositing runs per method; times are medians")
    p.add_argument("--out", default=str(ROOT / "bench" / "results"), help="folder for sweep.csv and sweep.json")
    p.add_argument("--work", default=None, help="folder for subimages (default: a temporary folder)")
    p.add_argument("--sortlast", default=str(build / "bin" / "sortlast"))
    p.add_argument("--icet-peer", default=str(build / "bin" / "icet_peer"), help="the IceT peer, if built")
    p.add_argument("--data-dir", default=None, help="passed to sortlast render")
    p.add_argument("--limits", default=None, help="bench/limits' JSON to take the bandwidths from, instead of "
                                                  "measuring them at the start")
    p.add_argument("--limits-program", default=None, help="bench/limits (default: next to --sortlast)")
    p.add_argument("--timeout", type=int, default=3600, help="seconds allowed per mpirun")
    p.add_argument("--keep-work", action="store_true", help="keep every case's subimages and outputs")
    a = p.parse_args()
    a.samples = [s for s in a.samples.split(",") if s]
    for s in a.samples:
        if s not in SAMPLES:
            p.error(f"unknown sample {s} (expected {', '.join(SAMPLES)})")
    if not Path(a.sortlast).is_file():
        p.error(f"{a.sortlast} not found: build first, or pass --sortlast")
    if a.limits_program is None:
        a.limits_program = str(Path(a.sortlast).parent / "limits")
    if a.limits and not Path(a.limits).is_file():
        p.error(f"--limits {a.limits}: no such file")
    a.icet_strategies = [s for s in a.icet.split(",") if s]
    if not a.icet_strategies or not Path(a.icet_peer).is_file():
        if a.icet_strategies:
            log(f"no IceT peer at {a.icet_peer} (scripts/get-peers builds it): IceT rows left out")
        a.icet_peer = None
    a.method_list = choose_methods(a.methods, a.sortlast)
    a.wire_list = [w for w in a.wire_formats.split(",") if w]
    if a.wire_list and a.wire_method not in a.method_list:
        log(f"no compact wire formats: --wire-method {a.wire_method} is not among the methods run, and its float "
            "run is what they are compared with")
        a.wire_list = []
    a.methods = ",".join(a.method_list)
    temporary = None
    if a.work is None:
        temporary = tempfile.TemporaryDirectory(prefix="paper_sweep.")
        a.work = temporary.name
    try:
        return Sweep(a).run()
    finally:
        if temporary:
            temporary.cleanup()


if __name__ == "__main__":
    sys.exit(main())
