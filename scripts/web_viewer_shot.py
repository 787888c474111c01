#!/usr/bin/env python3
"""Opens a Rerun web viewer URL in headless Chromium, waits until the viewer shows data, takes a
screenshot, and reports what the viewer holds and what its page logged.

    scripts/web_viewer_shot.py URL OUT.png [--wait-s 120] [--min-sim-s 1] [--result OUT.json] [--log OUT.log]

Drives Chromium (Debian's `chromium`) through its DevTools protocol (websocket-client), with
software WebGL (SwiftShader). Every --every-s it takes a screenshot and asks the viewer itself,
through its WebHandle, which recording is active and what span of `sim_time` it holds. The
viewer shows data when it holds at least --min-sim-s of flight and the screenshot has at least
--min-coloured of its pixels in plot colours (saturated; the viewer's chrome is grey). The
result (JSON: the viewer's state when first seen and last, the share of plot colour, whether the
page logged its gRPC stream connected, seconds waited) goes to --result, the page's console to
--log. Exits 0 when the viewer showed data within --wait-s, 1 otherwise (the last screenshot and
the result are written anyway), 2 when Chromium is missing or does not start.
"""

import argparse
import base64
import json
import os
import shutil
import signal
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


def coloured_fraction(data):
    """The share of an RGB(A) PNG's pixels in plot colours (8-bit, non-interlaced, as Chromium
    writes them; every 4th pixel of every 4th row): saturated, max - min channel > 80 of 255, the
    measure of the native viewer's test. The viewer's chrome is grey; plotted lines are coloured."""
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
    coloured = counted = 0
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
                px = line[x * channels:x * channels + 3]
                coloured += max(px) - min(px) > 80
                counted += 1
        prev = line
    return coloured / max(counted, 1)


# Read on the viewer's own WebHandle (re_viewer.js's wasm_bindgen.WebHandle, the object the page
# creates and starts; the page keeps it in no global, so it is found on the heap by its prototype).
VIEWER_STATE_JS = """function() {
  const h = this[0];
  if (!h) return null;
  const rec = h.get_active_recording_id();
  const range = rec ? h.get_timeline_time_range(rec, "sim_time") : null;
  return JSON.stringify({recording: rec || null, panicked: h.has_panicked(),
                         sim_time: range ? {min: Number(range.min), max: Number(range.max)} : null});
}"""


class Page:
    def __init__(self, ws_url):
        self.ws = websocket.create_connection(ws_url, timeout=180)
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

    def on_viewer(self, function, *args):
        """Calls `function` (JS, `this[0]` the viewer's WebHandle) with `args`; its value, or
        None while the viewer has not started."""
        proto = self.call("Runtime.evaluate", expression="wasm_bindgen.WebHandle.prototype").get("result", {})
        if "objectId" not in proto:
            return None
        handles = self.call("Runtime.queryObjects", prototypeObjectId=proto["objectId"])["objects"]
        result = self.call("Runtime.callFunctionOn", objectId=handles["objectId"], functionDeclaration=function,
                           arguments=[{"value": a} for a in args], returnByValue=True)
        return result.get("result", {}).get("value")

    def viewer_state(self):
        """What the viewer itself says it holds: the active recording, its sim_time range and
        whether it panicked; None while the viewer has not started."""
        value = self.on_viewer(VIEWER_STATE_JS)
        return json.loads(value) if value else None

    def note(self, msg):
        method = msg.get("method")
        if method == "Runtime.consoleAPICalled":
            args = msg["params"].get("args", [])
            self.console.append(" ".join(str(a.get("value", a.get("description", ""))) for a in args))
        elif method == "Log.entryAdded":
            self.console.append(msg["params"]["entry"].get("text", ""))


def shows_data(state, coloured, a):
    span = state and state["sim_time"]
    return bool(span) and span["max"] - span["min"] >= a.min_sim_s * 1e9 and coloured >= a.min_coloured


def devtools_page(port):
    """The DevTools websocket of Chromium's first page, once its port answers."""
    deadline = time.time() + 30
    while True:
        try:
            targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
            return next(t for t in targets if t["type"] == "page")["webSocketDebuggerUrl"]
        except Exception:
            if time.time() > deadline:
                print("web_viewer_shot.py: chromium did not open its DevTools port", file=sys.stderr)
                sys.exit(2)
            time.sleep(0.2)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("out")
    ap.add_argument("--wait-s", type=float, default=120.0)
    ap.add_argument("--min-sim-s", type=float, default=1.0)
    ap.add_argument("--min-coloured", type=float, default=0.004)
    ap.add_argument("--window", default="1280,800")
    ap.add_argument("--every-s", type=float, default=2.0)
    ap.add_argument("--result")
    ap.add_argument("--log")
    ap.add_argument("--expand", action="append", default=[], metavar="PANEL",
                    help="open a side panel of the viewer (blueprint: the recordings and entities; selection; time)")
    a = ap.parse_args()
    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if not browser:
        print("web_viewer_shot.py: no chromium on PATH (apt-get install chromium)", file=sys.stderr)
        sys.exit(2)
    port = free_port()
    profile = tempfile.mkdtemp(prefix="simbus-chromium-")
    proc = subprocess.Popen(
        [browser, "--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         f"--window-size={a.window}", f"--remote-debugging-port={port}", "--remote-allow-origins=*",
         f"--user-data-dir={profile}", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        p = Page(devtools_page(port))
        p.call("Runtime.enable")
        p.call("Log.enable")
        p.call("Page.enable")
        p.call("Page.navigate", url=a.url)
        started, coloured, shot, first, state = time.time(), 0.0, b"", None, None
        while time.time() - started < a.wait_s:
            time.sleep(a.every_s)
            shot = base64.b64decode(p.call("Page.captureScreenshot", format="png")["data"])
            coloured, state = coloured_fraction(shot), p.viewer_state()
            if state:
                for panel in a.expand:
                    p.on_viewer("function(panel) { this[0].override_panel_state(panel, 'expanded'); return true; }", panel)
            first = first or (state if state and state["sim_time"] else None)
            print(f"{time.time() - started:6.1f} s: {coloured * 100:.2f} % plot colour; viewer {state}", flush=True)
            if shows_data(state, coloured, a):
                break
        with open(a.out, "wb") as f:
            f.write(shot)
        if a.log:
            with open(a.log, "w") as f:
                f.write("\n".join(p.console) + "\n")
        result = {"seconds": round(time.time() - started, 1), "coloured": coloured, "first": first, "last": state,
                  "stream_connected": any("Streaming messages from gRPC endpoint" in line for line in p.console)}
        if a.result:
            with open(a.result, "w") as f:
                json.dump(result, f, indent=1)
        print(json.dumps(result))
        sys.exit(0 if shows_data(state, coloured, a) else 1)
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=10)
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    main()
