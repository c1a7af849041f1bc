"""The settings table reaches every command, and docs/options.md is that table.

- `sortlast options --markdown` is the table between the markers of docs/options.md, unchanged;
- every row is a flag of `render` and `view` (all but shading, whose transfer functions are
  files), every compositing row one of `composite` (all but rounding) and `simulate` (all but the
  rows that change no byte count);
- a bad value is refused with the row's message naming the flag, and a radix with a method that
  is not radix-k is refused by the command as by the API.
"""
import argparse
import pathlib
import re
import subprocess
import sys

parser = argparse.ArgumentParser()
parser.add_argument("--sortlast", required=True)
parser.add_argument("--docs", required=True)
args = parser.parse_args()
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def run(*argv):
    return subprocess.run([args.sortlast, *argv], capture_output=True, text=True, timeout=120)


table = run("options", "--markdown")
check(table.returncode == 0, f"sortlast options --markdown exits {table.returncode}: {table.stderr}")
doc = pathlib.Path(args.docs).read_text()
inside = re.search(r"<!-- options:begin -->\n(.*?)<!-- options:end -->", doc, re.S)
check(inside is not None, "docs/options.md has no <!-- options:begin --> ... <!-- options:end --> section")
if inside:
    check(inside.group(1) == table.stdout,
          "docs/options.md's table differs from `sortlast options --markdown` (regenerate it with that command)")

rows = [re.split(r"(?<!\\)\|", line) for line in table.stdout.splitlines()[2:]]
names = [r[1].strip().strip("`") for r in rows]
compositing = {r[1].strip().strip("`") for r in rows if r[7].strip() == "yes"}
check(len(names) >= 16, f"the table has {len(names)} rows")
for command, skip in (("render", {"shading"}), ("view", {"shading"}),
                      ("composite", set(names) - compositing | {"rounding"}),
                      ("simulate", set(names) - compositing | {"method", "background", "rounding"})):
    help_text = run(command, "--help").stdout
    for name in names:
        if name in skip:
            continue
        flag = "--" + name.replace("_", "-")
        check(re.search(re.escape(flag) + r"\b", help_text) is not None, f"sortlast {command} has no {flag}")

bad = run("render", "--volume", "cube:8", "--size", "16", "--out", "", "--step", "0")
check(bad.returncode != 0 and "--step must be in (0, 100]" in bad.stderr, f"--step 0: {bad.returncode} {bad.stderr!r}")
bad = run("render", "--volume", "cube:8", "--size", "16", "--out", "", "--method", "bs", "--radix", "2")
check(bad.returncode != 0 and "a radix is for the radixk methods" in bad.stderr,
      f"--method bs --radix 2: {bad.returncode} {bad.stderr!r}")
bad = run("render", "--volume", "cube:8", "--size", "16", "--out", "", "--skip-empty-ranks=maybe")
check(bad.returncode != 0 and "--skip-empty-ranks takes true or false" in bad.stderr,
      f"--skip-empty-ranks=maybe: {bad.returncode} {bad.stderr!r}")
good = run("render", "--volume", "cube:8", "--size", "16", "--out", "", "--quiet", "--format", "ga32", "--renderer",
           "scalar", "--termination", "0.99", "--compact-memory", "--background", "0,0,0,1", "--split", "longest")
check(good.returncode == 0, f"a render with every rendering flag: {good.returncode} {good.stderr!r}")

if failures:
    sys.exit(f"{len(failures)} failures")
print("options: every check passed")
