"""The viewer's page in a real headless Chromium (Selenium), served by view_test_server.

  test_view_browser.py --server build/bin/view_test_server [--screenshot docs/images/viewer.png]

Starts the server on a free loopback port, checks that the page and the WebSocket refuse a
missing token and a foreign Origin, then loads the page and checks: the first frame arrives;
dragging changes the image; moving a transfer point sends a transfer message; the page
reconnects after its socket drops; every bad message is answered with its error and the
connection stays open; the page reports its latency. Exits 77 (skipped) without Selenium or
Chromium.
"""

import argparse
import base64
import hashlib
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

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


def start_server(path):
    server = subprocess.Popen([path, "--port", "0", "--bind", "127.0.0.1", "--render-ms", "15"],
                              stdout=subprocess.PIPE, text=True)
    line = server.stdout.readline().strip()
    prefix = "sortlast view: open "
    if not line.startswith(prefix):
        server.kill()
        fail(f"the server printed {line!r}, not its address")
    return server, line[len(prefix):]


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


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--server", required=True)
    parser.add_argument("--screenshot")
    args = parser.parse_args()
    try:
        from selenium.webdriver.common.action_chains import ActionChains
        from selenium.webdriver.common.by import By
    except ImportError:
        print("skipped: no selenium (Debian's python3-selenium)")
        return SKIP
    if not (shutil.which("chromium") and (shutil.which("chromedriver") or os.path.exists("/usr/bin/chromedriver"))):
        print("skipped: no chromium or chromedriver (Debian's chromium, chromium-driver)")
        return SKIP

    server, url = start_server(args.server)
    driver = None
    try:
        port = int(url.split(":")[2].split("/")[0])
        token = url.split("token=")[1]
        check(url.startswith("http://127.0.0.1:") and len(token) >= 22, f"the server prints its address {url}")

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

        driver = browser()
        js = driver.execute_script
        driver.get(url)
        wait_for(lambda: js("return window.sortlastView && window.sortlastView.frames >= 1"), "the first frame")
        wait_for(lambda: js("return window.sortlastView.lastFrame.format === 'png'"), "the first full frame")
        check(True, "the first frame arrived and was drawn")

        def canvas_digest():
            return hashlib.sha256(js("return document.getElementById('view').toDataURL()").encode()).hexdigest()

        before = canvas_digest()
        frames = js("return sortlastView.frames")
        view = driver.find_element(By.ID, "view")
        ActionChains(driver).click_and_hold(view).move_by_offset(90, 40).move_by_offset(40, 10).release().perform()
        wait_for(lambda: js("return sortlastView.frames") > frames and js("return sortlastView.lastFrame.format") == "png",
                 "a full frame after the drag")
        check(canvas_digest() != before, "dragging orbits the camera and changes the image")
        check("az=" in driver.current_url and "az=0.00&" not in driver.current_url,
              "the camera is in the URL's hash")
        check(js("return sortlastView.sent.includes('latency')"), "the page sends its latency")
        check(driver.find_element(By.ID, "s-latency").text.endswith("ms"), "the page shows its latency")

        transfers = js("return sortlastView.sent.filter(t => t === 'transfer').length")
        points = js("return sortlastView.transfer()")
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

        frames = js("return sortlastView.frames")
        js("sortlastView.dropSocket()")
        wait_for(lambda: js("return sortlastView.connects") >= 2, "the page to reconnect")
        wait_for(lambda: js("return sortlastView.frames") > frames, "a frame after reconnecting")
        check(True, "the page reconnects after its socket drops and gets frames again")

        bad = [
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
            ('{"type": "settings", "threads": 1000}', "settings.threads"),
            ('{"type": "render", "id": 1, "file": "/etc/passwd"}', "unknown field"),
            ('{"type": "quit"}', "message type"),
            (" " * (70 * 1024), "over the 64 KiB limit"),
        ]
        errors = js("return sortlastView.errors.length")
        for text, _ in bad:
            js("sortlastView.sendRaw(arguments[0])", text)
        js("sortlastView.sendRaw(new Uint8Array([1, 2, 3]))")
        wait_for(lambda: js("return sortlastView.errors.length") >= errors + len(bad) + 1, "the errors")
        answers = js("return sortlastView.errors")[errors:]
        for (text, expected), answer in zip(bad, answers):
            check(expected in answer, f"{text[:60].strip() or 'a 70 KiB message'!r} -> {answer!r}")
        check("binary" in answers[len(bad)], f"a binary message -> {answers[len(bad)]!r}")
        frames = js("return sortlastView.frames")
        ActionChains(driver).click_and_hold(view).move_by_offset(-60, 0).release().perform()
        wait_for(lambda: js("return sortlastView.frames") > frames, "a frame after the bad messages")
        check(js("return sortlastView.connects") == 2, "the connection stayed open through the bad messages")

        if args.screenshot:
            wait_for(lambda: js("return sortlastView.lastFrame.format === 'png'"), "a full frame to show")
            js("document.getElementById('error').textContent = ''")
            time.sleep(0.5)
            os.makedirs(os.path.dirname(os.path.abspath(args.screenshot)), exist_ok=True)
            driver.save_screenshot(args.screenshot)
            print(f"screenshot: {args.screenshot}")
        logs = [entry for entry in driver.get_log("browser") if entry.get("level") == "SEVERE"]
        check(not logs, f"no errors in the browser's console {logs}")
    finally:
        if driver is not None:
            driver.quit()
        server.terminate()
        try:
            server.wait(timeout=5)
        except subprocess.TimeoutExpired:
            server.kill()
            fail("the server did not stop within 5 s of SIGTERM")
    check(server.returncode == 0, "the server stops on SIGTERM")
    return 0


if __name__ == "__main__":
    sys.exit(main())
