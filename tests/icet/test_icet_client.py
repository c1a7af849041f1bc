"""Runs tests/icet/icet_client.cpp (an IceT client built against Debian's IceT) at P ranks once on
stock IceT and once under sortlast-icet-run, and compares what every rank wrote for every scenario:
the same state, callbacks, errors and pixels, except for collection off, where IceT and sortlast
hand out different runs of pixels and the runs put together must make the same image. With
--errors, runs the client's refusals under sortlast-icet-run alone (stock IceT hangs on some)."""
import argparse
import glob
import os
import shlex
import subprocess
import sys
import tempfile


def run(cmd, timeout=240):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


def read(path):
    lines = {}
    with open(path) as f:
        for line in f:
            key, _, value = line.partition(" ")
            lines[key] = value.split()
    return lines


def assembled(folder, name, ranks):
    """The image of a frame kept distributed: each rank's run of pixels at its offset; None with
    the reason when the runs overlap or leave a gap."""
    pixels, covered = {}, 0
    for r in range(ranks):
        got = read(os.path.join(folder, f"{name}.rank{r}.txt"))
        tile, offset, count = (int(v) for v in got["valid"])
        if tile < 0:
            continue
        values = got["color"]
        if len(values) != 4 * count:
            return None, f"rank {r}: {len(values) // 4} pixels for a run of {count}"
        for i in range(count):
            if offset + i in pixels:
                return None, f"pixel {offset + i} is in two runs"
            pixels[offset + i] = tuple(values[4 * i:4 * i + 4])
        covered += count
    width, height = (int(v) for v in read(os.path.join(folder, f"{name}.rank0.txt"))["state"][2:4])
    if covered != width * height:
        return None, f"the runs cover {covered} of {width * height} pixels"
    return [pixels[i] for i in range(width * height)], ""


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--client", required=True)
    parser.add_argument("--run", required=True, help="sortlast-icet-run")
    parser.add_argument("--mpirun", required=True)
    parser.add_argument("--ranks", type=int, required=True)
    parser.add_argument("--errors", action="store_true")
    args = parser.parse_args()
    mpirun = shlex.split(args.mpirun) + ["-n", str(args.ranks)]
    failures = []
    with tempfile.TemporaryDirectory() as work:
        if args.errors:
            code, out = run(mpirun + [args.run, args.client, "--errors", work])
            print(out)
            checks = [line for line in out.splitlines() if line.startswith("check ")]
            if code != 0 or len(checks) != 6 or any(not line.endswith(" ok") for line in checks):
                failures.append(f"refusals: exit {code}, checks {checks}")
            # Every rank printed IceT's diagnostic for the bad order and for the unimplemented call.
            for r in range(args.ranks):
                for want in [f"ICET,{r}:ERROR: sortlast: icetCompositeOrder: invalid composite order",
                             f"ICET,{r}:ERROR: sortlast: icetSparseImageNull: this IceT developer function is not implemented"]:
                    if want not in out:
                        failures.append(f"no diagnostic on rank {r}: {want}")
        else:
            folders = {"stock": os.path.join(work, "stock"), "sortlast": os.path.join(work, "sortlast")}
            for name, folder in folders.items():
                os.makedirs(folder)
                cmd = mpirun + ([args.run] if name == "sortlast" else []) + [args.client, folder]
                code, out = run(cmd)
                if code != 0:
                    failures.append(f"{name} run failed ({code}):\n{out}")
            if not failures:
                stock = sorted(os.path.basename(p) for p in glob.glob(os.path.join(folders["stock"], "*.txt")))
                mine = sorted(os.path.basename(p) for p in glob.glob(os.path.join(folders["sortlast"], "*.txt")))
                if stock != mine or not stock:
                    failures.append(f"different outputs: {stock} and {mine}")
                for f in stock:
                    scenario = f.split(".rank")[0]
                    a, b = read(os.path.join(folders["stock"], f)), read(os.path.join(folders["sortlast"], f))
                    if scenario == "collect_off":
                        for key in ["state", "callbacks", "image"]:
                            if a.get(key) != b.get(key):
                                failures.append(f"{f}: {key} {a.get(key)} (IceT) against {b.get(key)} (sortlast)")
                        continue
                    for key in sorted(set(a) | set(b)):
                        if a.get(key) != b.get(key):
                            shown = lambda v: " ".join(v[:12]) + (" ..." if v and len(v) > 12 else "") if v else v
                            failures.append(f"{f}: {key} {shown(a.get(key))} (IceT) against {shown(b.get(key))} (sortlast)")
                whole = {n: assembled(folder, "collect_off", args.ranks) for n, folder in folders.items()}
                for n, (image, why) in whole.items():
                    if image is None:
                        failures.append(f"collect_off on {n}: {why}")
                if all(image is not None for image, _ in whole.values()) and whole["stock"][0] != whole["sortlast"][0]:
                    failures.append("collect_off: the runs put together differ from IceT's")
                print(f"{len(stock)} files compared at P = {args.ranks}")
    for f in failures:
        print("FAIL:", f)
    print(f"{len(failures)} failures")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
