"""The viewer's page in a real headless Chromium (Selenium), against the synthetic frames of
view_test_server or against real ranks: `mpirun -n 2 sortlast view`.

  test_view_browser.py --server build/bin/view_test_server [--screenshot docs/images/viewer.png]
  test_view_browser.py --sortlast build/bin/sortlast --mpirun "mpirun --oversubscribe" [--volume V]

Starts the server on a free loopback port, checks that the page and the WebSocket refuse a
missing token and a foreign Origin, then loads the page and checks: the first frame arrives;
dragging changes the image; moving a transfer point sends a transfer message; the page
reconnects after its socket drops; every bad message is answered with its error and the
connection stays open; the page reports its latency.

Against the ranks it also checks that the full frame after the pointer rests is the image
`sortlast render` makes of the same camera, size and transfer function (within 1/255, its PNG
decoded here), that the moved transfer point changes the image as `sortlast render` with the
edited points would, and that SIGINT to mpirun ends every rank within 2 s with exit 0 and leaves
no files: each rank runs under this script's --rank-wrapper, which passes the signals on and
records the rank's exit code and when it came. Exits 77 (skipped) without Selenium or Chromium.
"""

import argparse
import base64
import hashlib
import json
import os
import queue
import shlex
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request
import zlib

SKIP = 77


def fail(message):
    print(f"FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def check(condition, message):
    if not condition:
        fail(message)
    print(f"ok: {message}")


def wait_for(predicate, what, timeout=20.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    fail(f"timed out waiting for {what}")


def upgrade_status(port, target, origin):
    """The HTTP status of a WebSocket upgrade request sent by hand."""
    key = base64.b64encode(os.urandom(16)).decode()
    request = (f"GET {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
               + (f"Origin: {origin}\r\n" if origin else "") + "\r\n")
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(request.encode())
        reply = s.recv(4096).decode(errors="replace")
    return int(reply.split()[1])


def http_status(url):
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, r.read().decode(errors="replace")
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode(errors="replace")


def read_lines(stream, lines):
    """Passes the lines of `stream` to the queue `lines` (None at its end)."""
    for line in stream:
        lines.put(line.rstrip("\n"))
    lines.put(None)


class Server:
    """The server under test and its output lines: view_test_server, or mpirun with the ranks of
    `sortlast view`, each under --rank-wrapper."""

    def __init__(self, cmd, env=None, cwd=None):
        self.process = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                        env=env, cwd=cwd)
        self.lines, self.errors = queue.Queue(), queue.Queue()
        threading.Thread(target=read_lines, args=(self.process.stdout, self.lines), daemon=True).start()
        threading.Thread(target=read_lines, args=(self.process.stderr, self.errors), daemon=True).start()

    def address(self, timeout):
        """The address the server prints: http://HOST:PORT/?token=T."""
        prefix = "sortlast view: open "
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                continue
            if line is None:
                break
            print(f"server: {line}")
            if line.startswith(prefix):
                return line[len(prefix):]
        self.process.kill()
        fail(f"the server printed no address; its errors: {self.stderr_lines()}")

    def stderr_lines(self):
        out = []
        while True:
            try:
                line = self.errors.get_nowait()
            except queue.Empty:
                return out
            if line is not None:
                out.append(line)


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1280,1000", "--force-device-scale-factor=1"):
        options.add_argument(arg)
    binary = shutil.which("chromium")
    if binary:
        options.binary_location = binary
    driver_path = shutil.which("chromedriver") or "/usr/bin/chromedriver"
    return webdriver.Chrome(service=Service(driver_path), options=options)


def decode_png(data):
    """The pixels of an 8-bit, non-interlaced grey, RGB or RGBA PNG file as a (H, W, C) array."""
    import numpy as np
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail("not a PNG file")
    at, idat, width, height, channels = 8, [], 0, 0, 0
    while at < len(data):
        n = int.from_bytes(data[at:at + 4], "big")
        kind, body = data[at + 4:at + 8], data[at + 8:at + 8 + n]
        at += 12 + n
        if kind == b"IHDR":
            width, height = int.from_bytes(body[0:4], "big"), int.from_bytes(body[4:8], "big")
            depth, colour, interlace = body[8], body[9], body[12]
            if depth != 8 or interlace != 0 or colour not in (0, 2, 6):
                fail(f"a PNG of depth {depth}, colour type {colour}, interlace {interlace}")
            channels = {0: 1, 2: 3, 6: 4}[colour]
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    raw = zlib.decompress(b"".join(idat))
    stride = width * channels
    out = np.zeros((height, stride), np.int64)
    previous = np.zeros(stride, np.int64)
    for y in range(height):
        start = y * (stride + 1)
        kind = raw[start]
        line = np.frombuffer(raw, np.uint8, stride, start + 1).astype(np.int64)
        if kind == 0:
            row = line
        elif kind == 1:  # each byte plus the one a pixel to its left: a running sum per channel
            row = np.empty_like(line)
            for c in range(channels):
                row[c::channels] = np.cumsum(line[c::channels]) & 255
        elif kind == 2:
            row = (line + previous) & 255
        else:
            row = [0] * stride
            up = previous.tolist()
            for i, v in enumerate(line.tolist()):
                left = row[i - channels] if i >= channels else 0
                if kind == 3:
                    row[i] = (v + (left + up[i]) // 2) & 255
                else:
                    corner = up[i - channels] if i >= channels else 0
                    p = left + up[i] - corner
                    pa, pb, pc = abs(p - left), abs(p - up[i]), abs(p - corner)
                    predictor = left if pa <= pb and pa <= pc else up[i] if pb <= pc else corner
                    row[i] = (v + predictor) & 255
            row = np.array(row, np.int64)
        out[y] = row
        previous = row
    return out.reshape(height, width, channels)


def rank_wrapper(report_dir, cmd):
    """Runs one rank's command, passing SIGINT and SIGTERM on to it; writes its pid, then its exit
    code and the moment it exited (time.monotonic(), the same clock in every process here)."""
    rank = os.environ.get("OMPI_COMM_WORLD_RANK", os.environ.get("PMI_RANK", "0"))
    child = None
    received = []

    def forward(number, _frame):
        received.append(time.monotonic())
        if len(received) == 1:  # at once: a rank killed before its command ends reports nothing else
            with open(os.path.join(report_dir, f"rank{rank}.signalled"), "w") as f:
                f.write(f"{received[0]} {number}")
        if child is not None:
            try:
                child.send_signal(number)
            except ProcessLookupError:
                pass

    signal.signal(signal.SIGINT, forward)
    signal.signal(signal.SIGTERM, forward)
    child = subprocess.Popen(cmd)
    with open(os.path.join(report_dir, f"rank{rank}.pid"), "w") as f:
        f.write(str(child.pid))
    code = child.wait()
    report = {"rank": int(rank), "pid": child.pid, "code": code, "exited": time.monotonic(),
              "signalled": received[0] if received else None}
    path = os.path.join(report_dir, f"rank{rank}.json")
    with open(path + ".part", "w") as f:
        json.dump(report, f)
    os.replace(path + ".part", path)
    return code


def check_paraview_preset(js, points):
    """The editor's points saved as a ParaView preset and loaded back: the same points, with
    points at the value range's ends added (ParaView rescales each curve from its own ends)."""
    saved = js("return sortlastView.paraviewPreset('round trip')")
    preset = saved[0]
    rgb, opacity = preset["RGBPoints"], preset["Points"]
    check(preset["ColorSpace"] == "RGB" and len(rgb) == len(opacity) and rgb[0::4] == opacity[0::4]
          and opacity[2::4] == [0.5] * (len(opacity) // 4) and opacity[3::4] == [0] * (len(opacity) // 4),
          "the saved ParaView preset has RGB colours and opacities at the same values, midpoints 0.5, sharpness 0")
    count = js("return sortlastView.loadPresetText(arguments[0])", json.dumps(saved))
    loaded = js("return sortlastView.transfer()")
    inside = [p for p in points if rgb[0] < p[0] < rgb[-4]]
    kept = all(any(all(abs(a - b) <= 1e-9 * max(1, abs(a)) for a, b in zip(p, q)) for q in loaded) for p in inside)
    check(count == len(loaded) == len(inside) + 2 and kept and loaded[0][0] == rgb[0] and loaded[-1][0] == rgb[-4],
          f"loading the saved preset gives the editor's {len(inside)} points back, and the range's two ends")


def last_message(js, key):
    """The last message the page sent that has field `key` (other than renders and latencies)."""
    for m in reversed(js("return sortlastView.messages")):
        if key in m:
            return m
    return None


def wait_settled(js, frames, what):
    """Waits for a full frame after `frames` frames, and then until no frame comes for 0.5 s."""
    wait_for_full_frame_after(js, frames, what)
    while True:
        seen = js("return sortlastView.frames")
        time.sleep(0.5)
        if js("return sortlastView.frames") == seen and js("return sortlastView.lastFrame.format") == "png":
            return


def view_pixel(js, fx, fy):
    """The RGB of the page's image at fractions (fx, fy) of its width and height."""
    return js("""const v = document.getElementById('view'), ctx = v.getContext('2d');
                 return Array.from(ctx.getImageData(Math.floor(arguments[0] * v.width), Math.floor(arguments[1] * v.height),
                                                    1, 1).data).slice(0, 3);""", fx, fy)


def click_at(ActionChains, driver, x, y, dx=0, dy=0):
    """A pointer press at page point (x, y), moved by (dx, dy) and released."""
    actions = ActionChains(driver)
    actions.w3c_actions.pointer_action.move_to_location(int(x), int(y))
    actions.w3c_actions.pointer_action.pointer_down()
    if dx or dy:
        actions.w3c_actions.pointer_action.move_to_location(int(x + dx), int(y + dy))
    actions.w3c_actions.pointer_action.pointer_up()
    actions.perform()


def lit_columns(pixels):
    """The first and last column of `pixels` with a pixel brighter than 8/255, or None."""
    import numpy as np
    columns = np.nonzero(pixels[..., :3].max(axis=(0, 2)) > 8)[0]
    return (int(columns[0]), int(columns[-1])) if len(columns) else None


def check_volume_controls(args, ranks, js, driver, ActionChains):
    """The Volume and Gradient opacity controls: each sends the setting it stands for, and against
    the ranks the frame is then `sortlast render` with that flag (within 1/255)."""
    hello = js("return (() => { const h = {}; for (const k of ['value_range', 'bounds', 'gradient_max', 'steps']) "
               "h[k] = sortlastView.hello()[k]; return h; })()")
    for name in ("range", "clip_box", "gradient_opacity", "legend"):
        check(js("return document.querySelector('#settings #setting-' + arguments[0]) === null", name),
              f"the Settings panel leaves out {name}, which has a control of its own")
    check(js("return document.getElementById('setting-clip_planes') !== null"), "clip planes stay a field of the panel")
    shading = PRESET_SHADING.get(args.transfer)

    def like_render(name, flags, what):
        """The settled full frame equals sortlast render with the page's points and `flags`."""
        if not ranks or shading is None:
            return None
        pixels, camera, width, height = full_frame(js, driver)
        edited = os.path.join(ranks.renders, name + ".json")
        with open(edited, "w") as f:
            f.write(transfer_json(js("return sortlastView.transfer()"), shading))
        reference = decode_png(ranks.render(camera, width, height, name + ".png", transfer=edited, extra=flags))
        worst = largest_difference(pixels, reference)
        check(worst <= 1, f"{what}: the frame equals sortlast render {' '.join(flags)} (largest difference {worst}/255)")
        return pixels

    # Back to the start view, so that the clip box's x is across the image.
    frames = js("return sortlastView.frames")
    driver.find_element("id", "reset").click()
    wait_settled(js, frames, "a full frame of the start view")
    unclipped = full_frame(js, driver)[0] if ranks else None

    # The value range: two fields, and the data's back.
    lo, hi = hello["value_range"]
    new_range = [lo + 0.1 * (hi - lo), lo + 0.8 * (hi - lo)]
    points = js("return sortlastView.transfer()")
    frames = js("return sortlastView.frames")
    js("document.getElementById('range-lo').value = arguments[0]", repr(new_range[0]))
    js("sortlastView.setControl('range-hi', arguments[0])", repr(new_range[1]))
    m = last_message(js, "range")
    check(m == {"type": "settings", "range": new_range}, f"the range fields send {m}")
    check(js("return sortlastView.valueRange()") == new_range, "the editor's axis is the range")
    legend = js("return sortlastView.legendDrawn")
    check([legend["lo"], legend["hi"]] == new_range, f"the legend beside the image spans it: {legend['labels']}")
    preset = js("return sortlastView.paraviewPreset('range')")[0]
    check(preset["RGBPoints"][0] == new_range[0] and preset["RGBPoints"][-4] == new_range[1],
          "a saved ParaView preset spans it")
    moved = js("return sortlastView.transfer()")
    scale = (new_range[1] - new_range[0]) / (hi - lo)
    check(all(abs(q[0] - (new_range[0] + (p[0] - lo) * scale)) <= 1e-9 * max(1, abs(q[0])) for p, q in zip(points, moved))
          and last_message(js, "points")["points"] == moved,
          "the edited points move with the range and are sent")
    wait_settled(js, frames, "a full frame with the range")
    like_render("range", ["--range", f"{new_range[0]!r},{new_range[1]!r}"], "the range")
    frames = js("return sortlastView.frames")
    driver.find_element("id", "range-reset").click()
    check(last_message(js, "range") == {"type": "settings", "range": []} and
          js("return sortlastView.valueRange()") == [lo, hi], "'data's' sends range [] and the axis is the data's again")
    wait_settled(js, frames, "a full frame with the data's range")

    # The clip box: the upper x slider to the middle keeps half of the volume.
    b = hello["bounds"]
    middle = (b[0] + b[1]) / 2
    frames = js("return sortlastView.frames")
    js("sortlastView.setControl('clip-x1', arguments[0], 'input')", repr(middle))
    m = last_message(js, "clip_box")
    check(m == {"type": "settings", "clip_box": [b[0], middle] + b[2:]}, f"the x1 slider sends the whole box {m}")
    wait_settled(js, frames, "a full frame with the clip box")
    if ranks:
        clipped = like_render("clip", ["--clip-box", ",".join(repr(v) for v in m["clip_box"])], "the clip box")
        if clipped is not None:
            whole, half = lit_columns(unclipped), lit_columns(clipped)
            kept = (half[1] - half[0] + 1) / (whole[1] - whole[0] + 1)
            check(0.35 <= kept <= 0.65 and (half[0] == whole[0] or half[1] == whole[1]),
                  f"the clip box blanks one side: columns {half} of {whole} keep {kept:.2f} of the width")
    else:
        check(max(view_pixel(js, 0.8, 0.5)) == 0 and max(view_pixel(js, 0.2, 0.5)) > 0,
              "the clip box blanks the right half of the synthetic frame")
    frames = js("return sortlastView.frames")
    driver.find_element("id", "clip-reset").click()
    check(last_message(js, "clip_box") == {"type": "settings", "clip_box": []} and
          float(js("return document.getElementById('clip-x1').value")) == b[1],
          "'no clip' sends clip_box [] and the sliders go back to the bounds")
    wait_settled(js, frames, "a full frame without the clip box")

    # Gradient opacity: one point of factor 0 blanks everything; a second of factor 1 keeps the
    # steep parts; "off" sends [].
    gmax = hello["gradient_max"]
    js("document.getElementById('gradient').scrollIntoView({block: 'center'})")
    frames = js("return sortlastView.frames")
    x, y = js("return sortlastView.gradientPointOnPage(arguments[0], -0.1)", 0.1 * gmax)  # below: factor 0
    click_at(ActionChains, driver, x, y)
    g = js("return sortlastView.gradient()")
    m = last_message(js, "gradient_opacity")
    check(len(g) == 1 and abs(g[0][0] - 0.1 * gmax) <= 0.01 * gmax and g[0][1] == 0 and
          m["gradient_opacity"] == g[0], f"a click on the gradient editor adds a point and sends it: {m}")
    wait_settled(js, frames, "a full frame with the gradient opacity")
    if ranks:
        pixels = full_frame(js, driver)[0]
        check(pixels[..., :3].max() == 0, "a factor of 0 everywhere leaves the image black")
    frames = js("return sortlastView.frames")
    x, y = js("return sortlastView.gradientPointOnPage(arguments[0], 1.05)", 0.3 * gmax)  # above: factor 1
    click_at(ActionChains, driver, x, y, dx=-10, dy=0)
    g = js("return sortlastView.gradient()")
    m = last_message(js, "gradient_opacity")
    check(len(g) == 2 and g[1][1] == 1 and g[1][0] < 0.3 * gmax and m["gradient_opacity"] == g[0] + g[1],
          f"a second point, added and dragged, is sent with the first: {m}")
    wait_settled(js, frames, "a full frame with two gradient points")
    like_render("gradient", ["--gradient-opacity", ",".join(repr(v) for v in m["gradient_opacity"])],
                "the gradient opacity")
    frames = js("return sortlastView.frames")
    driver.find_element("id", "gradient-off").click()
    check(last_message(js, "gradient_opacity") == {"type": "settings", "gradient_opacity": []} and
          js("return sortlastView.gradient()") == [], "'off' sends gradient_opacity []")
    wait_settled(js, frames, "a full frame without gradient opacity")
    if ranks:
        worst = largest_difference(full_frame(js, driver)[0], unclipped)
        check(worst <= 1, f"with the range, clip box and gradient opacity reset the frame is the first again "
                          f"(largest difference {worst}/255)")

    # The legend in the image, beside the page's own.
    frames = js("return sortlastView.frames")
    driver.find_element("id", "setting-legend").click()
    check(last_message(js, "legend") == {"type": "settings", "legend": True}, "'colour legend in the image' sends legend")
    wait_settled(js, frames, "a full frame with the legend")
    like_render("legend", ["--legend"], "the legend in the image")
    frames = js("return sortlastView.frames")
    driver.find_element("id", "setting-legend").click()
    check(last_message(js, "legend") == {"type": "settings", "legend": False}, "and unchecked, legend false")
    wait_settled(js, frames, "a full frame without the legend")


def check_step_slider(js, ActionChains, driver, steps, reference=None, missing=None):
    """The step slider sends {"type": "step"} and the frame shows that step (equal to `reference(k)`
    within 1/255 when given, else changed); a missing step's file comes back as the error line and
    the session goes on; play runs to the last step."""
    check(js("return !document.getElementById('series').hidden") and
          js("return document.getElementById('step').max") == str(len(steps) - 1),
          f"the page shows a step slider over the {len(steps)} steps {steps}")
    digests = {}
    for k in range(len(steps)):
        frames = js("return sortlastView.frames")
        errors = js("return sortlastView.errors.length")
        js("sortlastView.setControl('step', arguments[0], 'input')", k)
        check(last_message(js, "index") == {"type": "step", "index": k}, f"the slider at {k} sends step {k}")
        wait_settled(js, frames, f"a full frame of step {k}")
        if k == missing:
            wait_for(lambda: js("return sortlastView.errors.length") > errors, "the missing step's error")
            shown = js("return document.getElementById('error').textContent")
            check(f"step {steps[k]}" in shown and "step_" in shown, f"the missing step's file is the error line: {shown!r}")
            continue
        digests[k] = hashlib.sha256(js("return document.getElementById('view').toDataURL()").encode()).hexdigest()
        check(js("return document.getElementById('step-info').textContent").startswith(f"step {steps[k]} "),
              f"the page names step {steps[k]}")
        if reference:
            pixels, camera, width, height = full_frame(js, driver)
            worst = largest_difference(pixels, reference(k, camera, width, height))
            check(worst <= 1, f"step {steps[k]}: the frame equals sortlast render of its file (largest difference {worst}/255)")
    shown = [d for k, d in sorted(digests.items())]
    check(len(set(shown)) == len(shown), "every step shows another image")
    sent = len([m for m in js("return sortlastView.messages") if m["type"] == "step"])
    driver.find_element("id", "play").click()
    wait_for(lambda: js("return document.getElementById('play').textContent") == "play" and
             js("return sortlastView.step()") == len(steps) - 1, "play to reach the last step", timeout=120)
    played = [m["index"] for m in js("return sortlastView.messages")[-len(steps):] if m["type"] == "step"]
    check(len([m for m in js("return sortlastView.messages") if m["type"] == "step"]) >= sent + len(steps) and
          played == list(range(len(steps))), f"play from the last step starts again and sends every step: {played}")


def write_series(folder, count, missing):
    """A series of small NRRD volumes, step_00.nrrd ...: a bright 6-voxel cube moving along x in a
    dim box, the same value range (0..200) at every step; step `missing` is not written."""
    import numpy as np
    os.makedirs(folder, exist_ok=True)
    for k in range(count):
        if k == missing:
            continue
        v = np.full((16, 20, 24), 20, np.uint8)  # z, y, x
        v[0, 0, 0] = 0
        v[5:11, 7:13, 3 + 4 * k:9 + 4 * k] = 200
        header = ("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 24 20 16\nspacings: 1 1 1\n"
                  "encoding: raw\n\n")
        with open(os.path.join(folder, f"step_{k:02d}.nrrd"), "wb") as f:
            f.write(header.encode() + v.tobytes())


def check_refusals(port, token):
    status, body = http_status(f"http://127.0.0.1:{port}/")
    check(status == 403 and "<html" not in body, "the page without the token: 403 and no page")
    status, body = http_status(f"http://127.0.0.1:{port}/?token=wrong{token}")
    check(status == 403 and "<html" not in body, "the page with a wrong token: 403")
    check(http_status(f"http://127.0.0.1:{port}/viewer.js")[0] == 403, "the script without the token: 403")
    origin = f"http://127.0.0.1:{port}"
    check(upgrade_status(port, f"/ws?token={token}", "http://evil.example") == 403,
          "a WebSocket from another Origin: 403")
    check(upgrade_status(port, f"/ws?token={token}", None) == 403, "a WebSocket without Origin: 403")
    check(upgrade_status(port, "/ws", origin) == 403, "a WebSocket without the token: 403")


BAD_MESSAGES = [
    ("{not json", "malformed JSON"),
    ('{"type": "render", "id": 1, "camera": {"azimuth": 0, "elevation": 0, "zoom": 0}, '
     '"size": [64, 64], "quality": "full"}', "zoom"),
    ('{"type": "render", "id": -3, "camera": {"azimuth": 0, "elevation": 0, "zoom": 1}, '
     '"size": [64, 64], "quality": "full"}', "render.id"),
    ('{"type": "render", "id": 3, "camera": {"azimuth": 0, "elevation": 0, "zoom": 1}, '
     '"size": [8, 64], "quality": "full"}', "render.size"),
    ('{"type": "transfer", "points": [[5, 0, 0, 0, 0], [1, 0, 0, 0, 0]]}', "greater"),
    ('{"type": "transfer", "points": [[5, 0, 2, 0, 0]]}', "g must be in"),
    ('{"type": "transfer", "preset": "/etc/passwd"}', "not one of"),
    ('{"type": "settings", "threads": 100000}', "settings.threads"),
    ('{"type": "settings", "method": "fastest"}', "settings.method"),
    ('{"type": "render", "id": 1, "file": "/etc/passwd"}', "unknown field"),
    ('{"type": "quit"}', "message type"),
    (" " * (70 * 1024), "over the 64 KiB limit"),
]


class Ranks:
    """`sortlast render` and `sortlast view` through mpirun, with the folders the test watches."""

    def __init__(self, args, folder):
        self.args = args
        self.mpirun = shlex.split(args.mpirun)
        self.work = os.path.join(folder, "work")        # the ranks' working folder: must stay empty
        self.tmp = os.path.join(folder, "tmp")          # their TMPDIR (MPI's session folder): the same
        self.reports = os.path.join(folder, "reports")  # what --rank-wrapper writes
        self.renders = os.path.join(folder, "renders")
        for d in (self.work, self.tmp, self.reports, self.renders):
            os.makedirs(d)
        self.volume = ["--volume", args.volume, "--transfer", args.transfer]

    def env(self):
        env = dict(os.environ, TMPDIR=self.tmp)
        return env

    def start_view(self, volume=None):
        cmd = self.mpirun + ["-n", "2", sys.executable, os.path.abspath(__file__), "--rank-wrapper", self.reports,
                             "--", self.args.sortlast, "view", "--port", "0", "--size", str(self.args.size)]
        cmd += volume if volume is not None else self.volume
        print("running:", " ".join(cmd))
        return Server(cmd, env=self.env(), cwd=self.work)

    def render(self, camera, width, height, name, transfer=None, extra=(), volume=None):
        """The PNG `sortlast render` makes of `camera` at width x height (square only), with the
        flags `extra`, of `volume` (flags) or the test's own."""
        if width != height:
            fail(f"sortlast render makes square images, not {width}x{height}")
        out = os.path.join(self.renders, name)
        volume = list(volume if volume is not None else self.volume) + list(extra)
        if transfer is not None:
            volume[3] = transfer
        cmd = self.mpirun + ["-n", "2", self.args.sortlast, "render", "--quiet", "--size", str(width),
                             "--azimuth", repr(float(camera["azimuth"])),
                             "--elevation", repr(float(camera["elevation"])),
                             "--zoom", repr(float(camera["zoom"])), "--out", out] + volume
        if camera.get("perspective"):
            cmd.append("--perspective")
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=self.renders)
        if done.returncode != 0:
            fail(f"{' '.join(cmd)}: exit {done.returncode}: {done.stderr.strip()}")
        with open(out, "rb") as f:
            return f.read()

    def leftover_pids(self):
        pids = []
        for name in os.listdir(self.reports):
            if name.endswith(".pid"):
                with open(os.path.join(self.reports, name)) as f:
                    pid = int(f.read())
                if os.path.exists(f"/proc/{pid}"):
                    pids.append(pid)
        return pids


def full_frame(js, driver):
    """The last full frame the page drew: (pixels, camera, width, height)."""
    got = driver.execute_async_script(
        "const done = arguments[arguments.length - 1]; sortlastView.lastFullFrame().then(done);")
    if not got:
        fail("the page has no full frame")
    camera, width, height, quality = json.loads(got["key"])
    if quality != "full":
        fail(f"the last full frame was asked for as {quality}")
    return decode_png(base64.b64decode(got["png"])), camera, width, height


def largest_difference(a, b):
    import numpy as np
    if a.shape != b.shape:
        return float("inf")
    return int(np.abs(a[..., :3].astype(np.int64) - b[..., :3].astype(np.int64)).max())


THREADS_SHOWN = "return document.getElementById('threads').value"


def drag_through_devtools(driver, js, seconds):
    """An orbit drag as a mouse makes it: a move each 1/60 s for `seconds`, through the browser's
    own input pipeline (DevTools' Input.dispatchMouseEvent), which WebDriver's actions cannot pace
    (each of their moves took about 300 ms here)."""
    left, top, width, height = js("const r = document.getElementById('view').getBoundingClientRect();"
                                  "return [r.left, r.top, r.width, r.height];")
    x, y = left + width / 2, top + height / 2

    def mouse(kind, **extra):
        driver.execute_cdp_cmd("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y, "button": "left", **extra})

    mouse("mousePressed", clickCount=1, buttons=1)
    start, tick = time.monotonic(), 0
    while time.monotonic() - start < seconds:
        tick += 1
        x += 3 if (tick // 60) % 2 == 0 else -3  # a second one way, a second back
        y += 1 if (tick // 120) % 2 == 0 else -1
        mouse("mouseMoved", buttons=1)
        time.sleep(max(0.0, start + tick / 60 - time.monotonic()))
    mouse("mouseReleased", clickCount=1, buttons=0)


def drag_in_page(driver, seconds):
    """The same drag as drag_through_devtools, made by a script in the page: pointer events
    dispatched at 60 a second from a timer, so that neither WebDriver nor DevTools carries a
    message during the drag (here the driver, its DevTools calls and this script took about a
    fifth of the machine's two cores, which the ranks then lacked). The page's handlers see the
    same events; only the browser's hit testing of real input is left out."""
    driver.set_script_timeout(seconds + 30)
    driver.execute_async_script("""
        const [seconds, done] = arguments;
        const view = document.getElementById('view');
        const r = view.getBoundingClientRect();
        let x = r.left + r.width / 2, y = r.top + r.height / 2, tick = 0;
        const fire = (type, buttons) => view.dispatchEvent(new PointerEvent(type, {
            clientX: x, clientY: y, buttons, button: 0, pointerId: 1, pointerType: 'mouse', isPrimary: true,
            bubbles: true}));
        fire('pointerdown', 1);
        const start = performance.now();
        const timer = setInterval(() => {
            if (performance.now() - start >= seconds * 1000) {
                clearInterval(timer);
                fire('pointerup', 0);
                done();
                return;
            }
            tick += 1;
            x += Math.floor(tick / 60) % 2 === 0 ? 3 : -3;  // a second one way, a second back
            y += Math.floor(tick / 120) % 2 === 0 ? 1 : -1;
            fire('pointermove', 1);
        }, 1000 / 60);""", seconds)


def wait_for_full_frame_after(js, frames, what):
    wait_for(lambda: js("return sortlastView.frames") > frames and js("return sortlastView.lastFrame.format") == "png",
             what, timeout=60)


def transfer_json(points, shading):
    """A transfer function file of the page's points, in the volume's units."""
    return json.dumps({"domain": "value", "opacity": [[p[0], p[4]] for p in points],
                       "color": [[p[0], p[1], p[2], p[3]] for p in points], "shading": shading})


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--server", help="view_test_server (synthetic frames)")
    parser.add_argument("--sortlast", help="the sortlast command: real ranks through --mpirun")
    parser.add_argument("--mpirun", default="mpirun --oversubscribe")
    parser.add_argument("--volume", default="cube:64x40x24")
    parser.add_argument("--transfer", default="cube")
    parser.add_argument("--screenshot")
    parser.add_argument("--size", type=int, default=512, help="the page's full image size (sortlast view --size)")
    parser.add_argument("--drag-seconds", type=float, default=0.6,
                        help="how long the orbit drag lasts (the viewer benchmark of docs/viewer.md drags for 3 s)")
    parser.add_argument("--drag-input", choices=("actions", "cdp", "page"), default="actions",
                        help="how the drag is made: WebDriver's actions (about 3 moves a second here), "
                             "DevTools' input events at 60 a second (the benchmark), or pointer events at 60 a "
                             "second dispatched by a script in the page (the benchmark without the driver's load)")
    parser.add_argument("--preview", choices=("auto", "0.5", "0.25"), default="auto",
                        help="the page's resolution while moving: auto (about 10 previews a second), half, quarter")
    parser.add_argument("--rank-wrapper", metavar="FOLDER")
    parser.add_argument("command", nargs="*")
    args = parser.parse_args()
    if args.rank_wrapper:
        return rank_wrapper(args.rank_wrapper, args.command)
    if bool(args.server) == bool(args.sortlast):
        parser.error("give --server or --sortlast")
    try:
        from selenium.webdriver.common.action_chains import ActionChains
        from selenium.webdriver.common.by import By
    except ImportError:
        print("skipped: no selenium (Debian's python3-selenium)")
        return SKIP
    if not (shutil.which("chromium") and (shutil.which("chromedriver") or os.path.exists("/usr/bin/chromedriver"))):
        print("skipped: no chromium or chromedriver (Debian's chromium, chromium-driver)")
        return SKIP

    with tempfile.TemporaryDirectory() as folder:
        ranks = Ranks(args, folder) if args.sortlast else None
        if ranks:
            server = ranks.start_view()
            url = server.address(timeout=120)
        else:
            server = Server([args.server, "--port", "0", "--bind", "127.0.0.1", "--render-ms", "15"])
            url = server.address(timeout=30)
        driver = None
        try:
            driver = run_page(args, ranks, url, ActionChains, By)
            if ranks:
                stop_ranks(ranks, server, url)
                run_series(ranks, driver, folder, ActionChains)
        finally:
            if driver is not None:
                driver.quit()
            if server.process.poll() is None:
                server.process.terminate()
                try:
                    server.process.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    server.process.kill()
                    fail("the server did not stop within 5 s of SIGTERM")
            if ranks:
                for pid in ranks.leftover_pids():
                    os.kill(pid, signal.SIGKILL)
        if not ranks:
            check(server.process.returncode == 0, "the server stops on SIGTERM")
    return 0


def check_legend(js):
    """The colour legend beside the image: the numbers of the C++ legend (annotate/legend.hpp,
    tests/annotate) and the transfer function's colours at its bar's ends."""
    wait_for(lambda: js("return sortlastView.legendDrawn && sortlastView.legendDrawn.labels.length >= 1"),
             "the legend")
    for lo, hi, labels in [(0, 255, ["0", "100", "200", "255"]), (-1, 1, ["-1", "-0.5", "0", "0.5", "1"]),
                           (0, 0.003, ["0", "0.001", "0.002", "0.003"]),
                           (1e6, 2e6, ["1e6", "1.25e6", "1.5e6", "1.75e6", "2e6"])]:
        got = js("return sortlastView.legendTicks(arguments[0], arguments[1])", lo, hi)
        check(got == labels, f"the legend's numbers for {lo}..{hi} are {got}")
    drawn = js("return sortlastView.legendDrawn")
    ends = js("""const d = sortlastView.legendDrawn, c = document.getElementById('legend');
                 const ctx = c.getContext('2d'), r = window.devicePixelRatio || 1, [x, y, w, h] = d.bar;
                 const at = (py) => Array.from(ctx.getImageData(Math.floor((x + w / 2) * r), Math.floor(py * r), 1, 1).data);
                 return [at(y + h - 0.5), at(y + 0.5), sortlastView.transferAt(d.lo), sortlastView.transferAt(d.hi)];""")
    bottom, top, lo_colour, hi_colour = ends
    worst = max(abs(bottom[k] - round(lo_colour[k] * 255)) for k in range(3))
    worst = max(worst, max(abs(top[k] - round(hi_colour[k] * 255)) for k in range(3)))
    check(worst <= 1, f"the legend's bar shows the transfer function's colours at {drawn['lo']:g} and {drawn['hi']:g} "
                      f"(largest difference {worst}/255), labelled {drawn['labels']}")


def run_page(args, ranks, url, ActionChains, By):
    port = int(url.split(":")[2].split("/")[0])
    token = url.split("token=")[1]
    check(url.startswith("http://127.0.0.1:") and len(token) >= 22, f"the server prints its address {url}")
    check_refusals(port, token)

    driver = browser()
    js = driver.execute_script
    driver.get(url)
    wait_for(lambda: js("return window.sortlastView && window.sortlastView.frames >= 1"), "the first frame", 60)
    wait_for(lambda: js("return window.sortlastView.lastFrame.format === 'png'"), "the first full frame", 60)
    check(True, "the first frame arrived and was drawn")
    check_legend(js)

    def canvas_digest():
        return hashlib.sha256(js("return document.getElementById('view').toDataURL()").encode()).hexdigest()

    before = canvas_digest()
    frames = js("return sortlastView.frames")
    drawn = js("return sortlastView.drawn.length")
    view = driver.find_element(By.ID, "view")
    driver.execute_script("document.getElementById('preview').value = arguments[0]", args.preview)
    if args.drag_input == "cdp":
        drag_through_devtools(driver, js, args.drag_seconds)
    elif args.drag_input == "page":
        drag_in_page(driver, args.drag_seconds)
    else:
        chain = ActionChains(driver).click_and_hold(view)
        steps = max(12, round(args.drag_seconds / 0.05))  # one move each 50 ms
        for i in range(steps):
            chain = chain.move_by_offset(12 if (i // 12) % 2 == 0 else -12, 4 if (i // 24) % 2 == 0 else -4).pause(0.05)
        chain.release().perform()
    wait_for_full_frame_after(js, frames, "a full frame after the drag")
    released = js("return sortlastView.releasedAt")
    check(canvas_digest() != before, "dragging orbits the camera and changes the image")
    check("az=" in driver.current_url and "az=0.00&" not in driver.current_url, "the camera is in the URL's hash")
    check(js("return sortlastView.sent.includes('latency')"), "the page sends its latency")
    check(driver.find_element(By.ID, "s-latency").text.endswith("ms"), "the page shows its latency")
    during = js("return sortlastView.drawn")[drawn:]
    previews = [d for d in during if d["format"] == "jpeg" and (released is None or d["t"] <= released)]
    latencies = [d["latency"] for d in previews if d["latency"] is not None]
    if len(previews) >= 2 and latencies:
        span = (previews[-1]["t"] - previews[0]["t"]) / 1000
        rate = (len(previews) - 1) / span if span > 0 else 0
        fulls = [d for d in during if d["format"] == "png" and released is not None and d["t"] >= released]
        rest = f", the full frame drawn {fulls[0]['t'] - released:.0f} ms after the release" if fulls else ""
        full_during = sum(1 for d in during if d["format"] == "png" and released is not None and d["t"] < released)
        latencies.sort()
        print(f"observed, not checked: {len(previews)} previews drawn while dragging, "
              f"{rate:.1f} per second, latency from input to image median {statistics.median(latencies):.0f} ms, "
              f"90th percentile {latencies[int(0.9 * (len(latencies) - 1))]:.0f} ms over {len(latencies)} frames"
              f"{rest}; {full_during} full frames drawn during the drag")
        widths = sorted({d["width"] for d in previews})
        print(f"observed, not checked: the previews ({args.preview}: {', '.join(map(str, widths))} pixels wide) took "
              f"t_render median {statistics.median(d['render'] for d in previews):.0f} ms and "
              f"t_composite {statistics.median(d['composite'] for d in previews):.1f} ms on the ranks, "
              f"{js(THREADS_SHOWN)} ray-casting threads a rank")

    if ranks:
        # At rest: the full frame is `sortlast render` of the same camera, size and transfer function.
        pixels, camera, width, height = full_frame(js, driver)
        reference = decode_png(ranks.render(camera, width, height, "rest.png"))
        worst = largest_difference(pixels, reference)
        check(worst <= 1, f"the full frame at rest ({width}x{height}, azimuth {camera['azimuth']:.2f}) equals "
                          f"sortlast render within 1/255 (largest difference {worst}/255)")
        check(pixels[..., :3].max() > 40, "the full frame shows the volume")

    transfers = js("return sortlastView.sent.filter(t => t === 'transfer').length")
    points = js("return sortlastView.transfer()")
    frames = js("return sortlastView.frames")
    before = canvas_digest()
    x, y = js("return sortlastView.transferPointOnPage(2)")
    actions = ActionChains(driver)
    actions.w3c_actions.pointer_action.move_to_location(int(x), int(y))
    actions.w3c_actions.pointer_action.pointer_down()
    actions.w3c_actions.pointer_action.move_to_location(int(x) + 25, int(y) - 30)
    actions.w3c_actions.pointer_action.pointer_up()
    actions.perform()
    wait_for(lambda: js("return sortlastView.sent.filter(t => t === 'transfer').length") > transfers,
             "a transfer message")
    moved = js("return sortlastView.transfer()")
    check(len(moved) == len(points) and moved[2] != points[2], "moving a transfer point sends a transfer message")
    check_paraview_preset(js, moved)
    if ranks:
        wait_for_full_frame_after(js, frames, "a full frame after the transfer point moved")
        check(canvas_digest() != before, "moving a transfer point changes the image")
        pixels, camera, width, height = full_frame(js, driver)
        if args.transfer in PRESET_SHADING:
            edited = os.path.join(ranks.renders, "edited.json")
            with open(edited, "w") as f:
                f.write(transfer_json(moved, PRESET_SHADING[args.transfer]))
            reference = decode_png(ranks.render(camera, width, height, "edited.png", transfer=edited))
            worst = largest_difference(pixels, reference)
            check(worst <= 1, f"the frame with the moved point equals sortlast render of the edited points "
                              f"(largest difference {worst}/255)")

    check_volume_controls(args, ranks, js, driver, ActionChains)
    if not ranks:
        steps = js("return sortlastView.hello().steps")
        check_step_slider(js, ActionChains, driver, steps)

    frames = js("return sortlastView.frames")
    js("sortlastView.dropSocket()")
    wait_for(lambda: js("return sortlastView.connects") >= 2, "the page to reconnect")
    wait_for(lambda: js("return sortlastView.frames") > frames, "a frame after reconnecting", 60)
    check(True, "the page reconnects after its socket drops and gets frames again")

    errors = js("return sortlastView.errors.length")
    for text, _ in BAD_MESSAGES:
        js("sortlastView.sendRaw(arguments[0])", text)
    js("sortlastView.sendRaw(new Uint8Array([1, 2, 3]))")
    wait_for(lambda: js("return sortlastView.errors.length") >= errors + len(BAD_MESSAGES) + 1, "the errors")
    answers = js("return sortlastView.errors")[errors:]
    for (text, expected), answer in zip(BAD_MESSAGES, answers):
        check(expected in answer, f"{text[:60].strip() or 'a 70 KiB message'!r} -> {answer!r}")
    check("binary" in answers[len(BAD_MESSAGES)], f"a binary message -> {answers[len(BAD_MESSAGES)]!r}")
    frames = js("return sortlastView.frames")
    ActionChains(driver).click_and_hold(view).move_by_offset(-60, 0).release().perform()
    wait_for(lambda: js("return sortlastView.frames") > frames, "a frame after the bad messages", 60)
    check(js("return sortlastView.connects") == 2, "the connection stayed open through the bad messages")
    status, body = http_status(f"http://127.0.0.1:{port}/")
    check(status == 403 and "<html" not in body, "still 403 without the token while a page is connected")

    if args.screenshot:
        wait_for(lambda: js("return sortlastView.lastFrame.format === 'png'"), "a full frame to show")
        js("document.getElementById('error').textContent = ''; window.scrollTo(0, 0)")
        time.sleep(0.5)
        os.makedirs(os.path.dirname(os.path.abspath(args.screenshot)), exist_ok=True)
        driver.save_screenshot(args.screenshot)
        print(f"screenshot: {args.screenshot}")
    logs = [entry for entry in driver.get_log("browser") if entry.get("level") == "SEVERE"]
    check(not logs, f"no errors in the browser's console {logs}")
    return driver


# The presets' shading (src/sortlast/render/transfer_function.cpp), which the page's edited points
# keep.
PRESET_SHADING = {"cube": {"ambient": 0.35, "diffuse": 0.65, "specular": 0.2, "shininess": 20},
                  "ct-skin": {"ambient": 0.25, "diffuse": 0.75, "specular": 0.15, "shininess": 20}}


def run_series(ranks, driver, folder, ActionChains):
    """`sortlast view --volume 'series/step_%02d.nrrd' --steps 0:3` with step 2's file missing: the
    step slider shows each step as `sortlast render` of its file does, the missing one as an
    error, and play runs through them."""
    series = os.path.join(folder, "series")
    write_series(series, 4, missing=2)
    volume = ["--volume", os.path.join(series, "step_%02d.nrrd"), "--steps", "0:3", "--transfer", "cube"]
    server = ranks.start_view(volume)
    try:
        url = server.address(timeout=120)
        js = driver.execute_script
        driver.get(url)
        wait_for(lambda: js("return window.sortlastView && sortlastView.lastFrame && "
                            "sortlastView.lastFrame.format === 'png'"), "the series' first full frame", 60)

        def reference(k, camera, width, height):
            files = ["--volume", os.path.join(series, f"step_{k:02d}.nrrd"), "--transfer", "cube"]
            return decode_png(ranks.render(camera, width, height, f"step{k}.png", volume=files))

        check_step_slider(js, ActionChains, driver, [0, 1, 2, 3], reference=reference, missing=2)
    finally:
        server.process.send_signal(signal.SIGINT)
        try:
            server.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.process.kill()
            fail("the series' mpirun did not end within 10 s of SIGINT")


def stop_ranks(ranks, server, url):
    """SIGINT to mpirun: every rank exits 0 within 2 s of it, and no file is left behind."""
    signalled = time.monotonic()
    server.process.send_signal(signal.SIGINT)
    try:
        server.process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        fail("mpirun did not end within 10 s of SIGINT")
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and len([n for n in os.listdir(ranks.reports) if n.endswith(".json")]) < 2:
        time.sleep(0.05)
    reports = []
    for name in sorted(os.listdir(ranks.reports)):
        if name.endswith(".json"):
            with open(os.path.join(ranks.reports, name)) as f:
                reports.append(json.load(f))
    if len(reports) != 2:
        for name in sorted(os.listdir(ranks.reports)):
            if name.endswith(".signalled"):
                with open(os.path.join(ranks.reports, name)) as f:
                    at, number = f.read().split()
                print(f"{name[:-len('.signalled')]}: signal {number} {float(at) - signalled:.2f} s after SIGINT to mpirun")
    check(len(reports) == 2, f"both ranks reported how they ended (got {len(reports)}; a rank killed by mpirun "
                             f"reports nothing); stderr: {server.stderr_lines()}")
    for r in reports:
        after = r["exited"] - signalled
        reached = f"{r['signalled'] - signalled:.2f} s" if r["signalled"] is not None else "never"
        check(r["code"] == 0 and after <= 2.0,
              f"rank {r['rank']} exits with {r['code']} {after:.2f} s after SIGINT to mpirun (its signal came "
              f"after {reached})")
    check(not ranks.leftover_pids(), "no rank is left running")
    check(os.listdir(ranks.work) == [], f"the ranks leave no files in their folder: {os.listdir(ranks.work)}")
    left = [os.path.join(d, f) for d, dirs, files in os.walk(ranks.tmp) for f in files + dirs]
    check(not left, f"nor in their TMPDIR: {left}")
    print(f"mpirun exit code after SIGINT: {server.process.returncode} (Open MPI's own, for a job it ended)")


if __name__ == "__main__":
    sys.exit(main())
