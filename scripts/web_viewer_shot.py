#!/usr/bin/env python3
"""Opens a Rerun web viewer URL in headless Chromium, waits until the page shows data, and takes a
screenshot; prints the page's own console log.

    scripts/web_viewer_shot.py URL OUT.png [--wait-s 60] [--log OUT.log]

Drives Chromium through its DevTools protocol (websocket-client): software WebGL (SwiftShader),
a 1600x900 window. The page is judged from the screenshot's colours: the viewer's loading screen
is a few flat colours, the project's layout (titles, axes) many more. That tells a loaded,
connected viewer from a blank page, not yet plotted data from an empty layout (the browser test
of issue 16 is to tell them apart). Exits 0 with the screenshot written when the page passed
--min-colours within --wait-s, 1 otherwise (the last screenshot is written anyway).
"""

import argparse
import base64
import json
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
import zlib

import websocket


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def png_colours(data):
    """Distinct colours of an RGB(A) PNG (8-bit, non-interlaced, as Chromium writes them)."""
    pos, chunks, width, height, channels = 8, [], 0, 0, 4
    while pos < len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height = int.from_bytes(body[0:4], "big"), int.from_bytes(body[4:8], "big")
            channels = {2: 3, 6: 4}[body[9]]
        elif kind == b"IDAT":
            chunks.append(body)
        pos += 12 + length
    raw = zlib.decompress(b"".join(chunks))
    stride = width * channels
    prev = bytearray(stride)
    colours = set()
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        if y % 4 == 0:
            for x in range(0, width, 4):
                colours.add(bytes(line[x * channels:x * channels + 3]))
        prev = line
    return len(colours)


class Page:
    def __init__(self, ws_url):
        self.ws = websocket.create_connection(ws_url, timeout=30)
        self.next_id = 0
        self.console = []

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self.next_id:
                return msg.get("result", {})
            self.note(msg)

    def note(self, msg):
        method = msg.get("method")
        if method == "Runtime.consoleAPICalled":
            args = msg["params"].get("args", [])
            self.console.append(" ".join(str(a.get("value", a.get("description", ""))) for a in args))
        elif method == "Log.entryAdded":
            self.console.append(msg["params"]["entry"].get("text", ""))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("out")
    ap.add_argument("--wait-s", type=float, default=60.0)
    ap.add_argument("--log")
    ap.add_argument("--min-colours", type=int, default=40)
    a = ap.parse_args()
    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if not browser:
        sys.exit("web_viewer_shot.py: no chromium on PATH (apt-get install chromium)")
    port = free_port()
    profile = tempfile.mkdtemp(prefix="simbus-chromium-")
    proc = subprocess.Popen(
        [browser, "--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--window-size=1600,900", f"--remote-debugging-port={port}", "--remote-allow-origins=*", f"--user-data-dir={profile}", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 30
        while True:
            try:
                targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
                page = next(t for t in targets if t["type"] == "page")
                break
            except Exception:
                if time.time() > deadline:
                    sys.exit("web_viewer_shot.py: chromium did not open its DevTools port")
                time.sleep(0.2)
        p = Page(page["webSocketDebuggerUrl"])
        p.call("Runtime.enable")
        p.call("Log.enable")
        p.call("Page.enable")
        p.call("Page.navigate", url=a.url)
        started, colours, shot = time.time(), 0, b""
        while time.time() - started < a.wait_s:
            time.sleep(2.0)
            shot = base64.b64decode(p.call("Page.captureScreenshot", format="png")["data"])
            colours = png_colours(shot)
            if colours >= a.min_colours:
                break
        with open(a.out, "wb") as f:
            f.write(shot)
        log = "\n".join(p.console)
        if a.log:
            with open(a.log, "w") as f:
                f.write(log + "\n")
        print(f"colours {colours} after {time.time() - started:.1f} s; console lines {len(p.console)}")
        sys.exit(0 if colours >= a.min_colours else 1)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    main()
