"""`mpirun -n 2 sortlast view` without a browser: bad input gets one error line and a non-zero exit
on every rank (no hang); --bind 0.0.0.0 warns; ranks waiting for a page do not spin a core; a
signal to one rank other than 0 stops them all with exit 0; SIGINT to mpirun ends every rank
within 2 s. (tests/view/test_view_browser.py drives the page.)"""
import os
import queue
import shlex
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from cli_support import check, run_tests  # noqa: E402

VOLUME = ["--volume", "cube:48x32x20", "--transfer", "cube"]
TICKS = os.sysconf("SC_CLK_TCK")


def view(args, extra, cwd):
    cmd = shlex.split(args.mpirun) + ["-n", "2", args.sortlast, "view"] + extra
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180, cwd=cwd)


def error_lines(stderr):
    """What the ranks wrote to stderr: without mpirun's own report of the exit code (between lines
    of dashes) and CLI11's hint after a parse error."""
    lines, inside = [], False
    for line in stderr.splitlines():
        if line.startswith("-----"):
            inside = not inside
        elif not inside and line.strip() and line != "Run with --help for more information.":
            lines.append(line)
    return lines


def test_bad_input(args, folder):
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen()
    busy = taken.getsockname()[1]
    cases = [
        (["--volume", "no-such-volume", "--port", "0"], "no-such-volume"),
        (VOLUME + ["--port", "70000"], "--port"),
        (VOLUME + ["--port", str(busy)], f"cannot listen on 127.0.0.1:{busy}"),
        (VOLUME + ["--port", "0", "--bind", "not-an-address"], "not-an-address"),
        (VOLUME + ["--port", "0", "--size", "8x8"], "--size 8x8"),
        (VOLUME + ["--port", "0", "--size", "wide"], "--size wide"),
        (VOLUME + ["--port", "0", "--method", "fastest"], "fastest"),
        (["--volume", "cube:48x32x20", "--transfer", "no-such-transfer", "--port", "0"], "no-such-transfer"),
        (VOLUME + ["--port", "0", "--steps", "3:1"], "--steps 3:1: needs 0 <= A <= B"),
        (VOLUME + ["--port", "0", "--steps", "0:2"], "--steps needs a file pattern"),
        (["--volume", os.path.join(folder, "none_%02d.nrrd"), "--steps", "0:2", "--port", "0"], "none_00.nrrd"),
    ]
    for extra, expected in cases:
        what = " ".join(extra)
        try:
            p = view(args, extra, folder)
        except subprocess.TimeoutExpired:
            check(False, f"{what}: hangs")
            continue
        lines = error_lines(p.stderr)
        check(p.returncode != 0, f"{what}: exit {p.returncode}")
        check(len(lines) == 1 and expected in lines[0], f"{what}: one error line naming {expected!r}: {lines}")
        check("open http" not in p.stdout, f"{what}: no address printed")
    taken.close()


class Viewer:
    """`sortlast view` running under mpirun, its output read as it comes."""

    def __init__(self, args, extra, cwd):
        cmd = shlex.split(args.mpirun) + ["-n", "2", args.sortlast, "view", "--port", "0"] + VOLUME + extra
        self.process = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd,
                                        env=dict(os.environ, TMPDIR=cwd))
        self.out, self.err = queue.Queue(), []
        threading.Thread(target=lambda: [self.out.put(line) for line in self.process.stdout], daemon=True).start()
        threading.Thread(target=lambda: [self.err.append(line) for line in self.process.stderr], daemon=True).start()

    def address(self):
        try:
            line = self.out.get(timeout=120)
        except queue.Empty:
            return None
        return line.strip() if line.startswith("sortlast view: open http://") else None

    def ranks(self):
        """{rank: pid} of the ranks, mpirun's children."""
        found = {}
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                stat = Path(f"/proc/{pid}/stat").read_text()
                environ = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) != self.process.pid:
                continue
            for entry in environ:
                if entry.startswith(b"OMPI_COMM_WORLD_RANK="):
                    found[int(entry.split(b"=")[1])] = int(pid)
        return found

    def stop(self):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


def cpu_seconds(pid):
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS  # utime + stime


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_idle_and_one_rank_signalled(args, folder):
    work = os.path.join(folder, "idle")
    os.makedirs(work)
    v = Viewer(args, [], work)
    try:
        url = v.address()
        check(url is not None and "127.0.0.1:" in url and "token=" in url, f"prints its address: {url}")
        if url is None:
            return
        ranks = v.ranks()
        check(sorted(ranks) == [0, 1], f"two ranks under mpirun: {ranks}")
        if sorted(ranks) != [0, 1]:
            return
        # Waiting for a page, no rank holds a core (a spinning MPI_Bcast would use about as much
        # CPU time as the time waited, or what the load leaves it).
        before = {r: cpu_seconds(p) for r, p in ranks.items()}
        time.sleep(2)
        used = {r: cpu_seconds(p) - before[r] for r, p in ranks.items()}
        check(all(u < 0.25 for u in used.values()), f"ranks waiting 2 s for a page use little CPU time: {used}")
        print(f"CPU seconds used by each rank in 2 s without a page: {used}")
        # SIGTERM to rank 1 alone: it tells rank 0, which stops them all; every rank exits 0 (else
        # mpirun's exit code says otherwise).
        os.kill(ranks[1], signal.SIGTERM)
        try:
            code = v.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            check(False, "SIGTERM to rank 1 alone: the job did not end within 10 s")
            return
        check(code == 0, f"SIGTERM to rank 1 alone ends the job with exit 0: {code}; {''.join(v.err).strip()}")
        check(os.listdir(work) == [], f"no files left: {os.listdir(work)}")
    finally:
        v.stop()


def test_bind_everywhere_and_sigint_to_mpirun(args, folder):
    work = os.path.join(folder, "sigint")
    os.makedirs(work)
    v = Viewer(args, ["--bind", "0.0.0.0"], work)
    try:
        url = v.address()
        check(url is not None, f"prints its address: {url}")
        if url is None:
            return
        time.sleep(0.3)
        check(any("warning" in line and "0.0.0.0" in line for line in v.err), f"--bind 0.0.0.0 warns: {v.err}")
        ranks = v.ranks()
        check(sorted(ranks) == [0, 1], f"two ranks under mpirun: {ranks}")
        signalled = time.monotonic()
        v.process.send_signal(signal.SIGINT)
        while time.monotonic() - signalled < 5 and any(alive(p) for p in ranks.values()):
            time.sleep(0.02)
        gone = time.monotonic() - signalled
        print(f"the ranks were gone {gone:.2f} s after SIGINT to mpirun")
        check(not any(alive(p) for p in ranks.values()) and gone <= 2.0,
              f"SIGINT to mpirun ends every rank within 2 s ({gone:.2f} s)")
        try:
            v.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            check(False, "mpirun did not end within 10 s of SIGINT")
        killed = [line for line in v.err if "signal 9" in line or "Killed" in line]
        check(not killed, f"no rank was killed: {killed}")
        check(os.listdir(work) == [], f"no files left: {os.listdir(work)}")
    finally:
        v.stop()


if __name__ == "__main__":
    run_tests(test_bad_input, test_idle_and_one_rank_signalled, test_bind_everywhere_and_sigint_to_mpirun)
