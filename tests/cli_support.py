"""What the command-line tests share: failures collected by check(), and a main() that takes the
binary and the mpirun command, gives each test function a fresh temporary folder and exits non-zero
when any check failed."""
import argparse
import sys
import tempfile

FAILURES = []


def check(condition, what):
    if not condition:
        FAILURES.append(what)
        print("FAIL:", what)


def run_tests(*tests):
    """Calls each test(args, folder) with --sortlast and --mpirun parsed from the command line."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--sortlast", required=True)
    parser.add_argument("--mpirun", required=True)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for test in tests:
            test(args, folder)
    print(f"{len(FAILURES)} failures")
    sys.exit(1 if FAILURES else 0)
