#!/usr/bin/env python3
"""Opens the pages of `sil report` in headless Chromium over the DevTools protocol and checks
them: no console error, no uncaught exception, no failed load and no request to anything but
the page's own files; the tables and figures rendered (row counts through the DOM, SVGs with
paths); every link to a case page resolves; a case page's slider moves its vehicles. Saves a
screenshot of each page opened.

Standard library only: the DevTools protocol is JSON over one WebSocket, and the few lines of
a WebSocket client below are all it needs (RFC 6455: masked client frames, no extensions).

usage: report_check.py --chromium BIN --report DIR --shots DIR [--table-v-rows N]
"""

import argparse
import base64
import json
import os
import pathlib
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request

ALLOWED_SCHEMES = ("file:", "data:", "about:", "blob:")


class WebSocket:
    """A WebSocket client, just enough for the DevTools protocol."""

    def __init__(self, url, timeout=60.0):
        assert url.startswith("ws://"), url
        hostport, _, path = url[len("ws://"):].partition("/")
        host, _, port = hostport.partition(":")
        self.sock = socket.create_connection((host, int(port)), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        self.sock.sendall(request.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise RuntimeError("the DevTools endpoint closed during the handshake")
            head += chunk
        status, _, rest = head.partition(b"\r\n\r\n")
        if b" 101 " not in status.split(b"\r\n")[0]:
            raise RuntimeError(f"no WebSocket upgrade: {status[:200]!r}")
        self.buf = rest

    def _read(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(max(65536, n - len(self.buf)))
            if not chunk:
                raise RuntimeError("the DevTools connection closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def send(self, text):
        data = text.encode()
        head = bytearray([0x81])
        n = len(data)
        if n < 126:
            head.append(0x80 | n)
        elif n < 1 << 16:
            head.append(0x80 | 126)
            head += struct.pack(">H", n)
        else:
            head.append(0x80 | 127)
            head += struct.pack(">Q", n)
        mask = os.urandom(4)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
        self.sock.sendall(bytes(head) + mask + masked)

    def recv(self):
        message = b""
        while True:
            b0, b1 = self._read(2)
            opcode, n = b0 & 0x0F, b1 & 0x7F
            if n == 126:
                (n,) = struct.unpack(">H", self._read(2))
            elif n == 127:
                (n,) = struct.unpack(">Q", self._read(8))
            mask = self._read(4) if b1 & 0x80 else None
            payload = self._read(n)
            if mask:
                payload = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
            if opcode == 0x8:
                raise RuntimeError("the DevTools connection was closed by the browser")
            if opcode == 0x9:  # ping: answer it, keep reading
                continue
            if opcode in (0x0, 0x1, 0x2):
                message += payload
                if b0 & 0x80:
                    return message.decode()


class Page:
    """One page target: commands, and the events that say what went wrong."""

    def __init__(self, ws_url):
        self.ws = WebSocket(ws_url)
        self.next_id = 0
        self.problems = []
        self.requests = []
        self.loaded = False

    def call(self, method, **params):
        self.next_id += 1
        my_id = self.next_id
        self.ws.send(json.dumps({"id": my_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self._event(msg)

    def _event(self, msg):
        method, p = msg.get("method"), msg.get("params", {})
        if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", []))
            self.problems.append(f"console.{p['type']}: {text}")
        elif method == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            desc = d.get("exception", {}).get("description") or d.get("text")
            self.problems.append(f"uncaught exception: {desc}")
        elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            e = p["entry"]
            self.problems.append(f"log error ({e.get('source')}): {e.get('text')} {e.get('url', '')}")
        elif method == "Network.loadingFailed":
            self.problems.append(f"failed load: {p.get('errorText')} ({p.get('requestId')})")
        elif method == "Network.requestWillBeSent":
            url = p.get("request", {}).get("url", "")
            self.requests.append(url)
            if not url.startswith(ALLOWED_SCHEMES):
                self.problems.append(f"network request: {url}")
        elif method == "Page.loadEventFired":
            self.loaded = True

    def open(self, url, timeout=60.0):
        self.loaded = False
        self.call("Page.navigate", url=url)
        end = time.monotonic() + timeout
        while not self.loaded:
            if time.monotonic() > end:
                raise RuntimeError(f"{url} did not finish loading in {timeout} s")
            self._event(json.loads(self.ws.recv()))
        # Let the page's script run and late errors arrive.
        self.eval("new Promise(r => setTimeout(r, 300))", await_promise=True)

    def eval(self, expr, await_promise=False):
        r = self.call(
            "Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=await_promise
        )
        if "exceptionDetails" in r:
            raise RuntimeError(f"evaluating {expr[:60]}…: {r['exceptionDetails']}")
        return r.get("result", {}).get("value")

    def screenshot(self, path, width=1280, height=1000):
        self.call(
            "Emulation.setDeviceMetricsOverride",
            width=width, height=height, deviceScaleFactor=1, mobile=False,
        )
        data = self.call("Page.captureScreenshot", format="png")["data"]
        pathlib.Path(path).write_bytes(base64.b64decode(data))


# What the index holds, read through the DOM.
INDEX_FACTS = """(() => {
  const rows = id => { const t = document.getElementById(id); return t ? t.tBodies[0].rows.length : -1; };
  const svgs = [...document.querySelectorAll('svg')];
  return {
    tableV: rows('table-v'), v2x: rows('v2x-profiles'), attribution: rows('attribution'),
    falseActivations: rows('false-activations'), faults: rows('faults'), ncap: rows('ncap'),
    curves: rows('curves'), inputs: rows('inputs'),
    svgs: svgs.length, svgsWithPaths: svgs.filter(s => s.querySelector('path,rect,polyline,polygon')).length,
    caseLinks: [...document.querySelectorAll('a[href^="cases/"]')].map(a => a.getAttribute('href')),
    notRun: [...document.querySelectorAll('.not-run')].map(p => p.textContent),
    height: document.documentElement.scrollHeight,
  };
})()"""

# What a case page holds, and whether its slider moves the ego.
CASE_FACTS = """(() => {
  const charts = [...document.querySelectorAll('svg.chart')];
  const s = document.getElementById('slider');
  const ego = document.getElementById('ego');
  const before = ego.getAttribute('transform');
  s.value = 0; s.dispatchEvent(new Event('input'));
  const after = ego.getAttribute('transform');
  const cursor = charts.length ? charts[0].querySelector('.cursor').getAttribute('x1') : null;
  return {
    charts: charts.length,
    chartsWithSeries: charts.filter(c => c.querySelector('path.series')).length,
    top: !!document.getElementById('top'), slots: +s.max + 1,
    moved: before !== after, cursor: cursor, events: document.getElementById('events').tBodies[0].rows.length,
  };
})()"""


def start_chromium(binary, profile):
    args = [
        binary, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
        "--no-default-browser-check", "--disable-extensions", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--remote-debugging-port=0",
        f"--user-data-dir={profile}", "about:blank",
    ]
    log = open(os.path.join(profile, "chromium.log"), "w")
    proc = subprocess.Popen(args, stdout=log, stderr=log)
    port_file = pathlib.Path(profile, "DevToolsActivePort")
    end = time.monotonic() + 30
    while not port_file.exists() or not port_file.read_text().strip():
        if proc.poll() is not None or time.monotonic() > end:
            proc.kill()
            raise RuntimeError(f"Chromium did not start (see {profile}/chromium.log)")
        time.sleep(0.1)
    port = int(port_file.read_text().split()[0])
    return proc, port


def page_target(port):
    end = time.monotonic() + 10
    while True:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list") as r:
            targets = [t for t in json.load(r) if t.get("type") == "page"]
        if targets:
            return targets[0]["webSocketDebuggerUrl"]
        if time.monotonic() > end:
            raise RuntimeError("Chromium has no page target")
        time.sleep(0.1)


def check(args):
    report = pathlib.Path(args.report).resolve()
    shots = pathlib.Path(args.shots)
    shots.mkdir(parents=True, exist_ok=True)
    index = report / "index.html"
    failures = []
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        proc, port = start_chromium(args.chromium, profile)
        try:
            page = Page(page_target(port))
            for domain in ("Runtime", "Log", "Network", "Page"):
                page.call(f"{domain}.enable")
            page.call("Emulation.setDeviceMetricsOverride", width=1280, height=1000,
                      deviceScaleFactor=1, mobile=False)
            page.open(index.as_uri())
            facts = page.eval(INDEX_FACTS)
            page.screenshot(shots / "index.png")
            print(f"index: {json.dumps({k: v for k, v in facts.items() if k != 'caseLinks'})}, "
                  f"{len(facts['caseLinks'])} case links")
            if facts["tableV"] != args.table_v_rows:
                failures.append(f"Table V has {facts['tableV']} rows, not {args.table_v_rows}")
            if facts["v2x"] < 1:
                failures.append("the V2X profiles table is missing or empty")
            if facts["inputs"] != 8:
                failures.append(f"the inputs table has {facts['inputs']} rows, not 8")
            for name in args.require:
                if facts.get(name, -1) < 1:
                    failures.append(f"table {name} is missing or empty")
            if facts["svgsWithPaths"] < args.min_svgs:
                failures.append(f"{facts['svgsWithPaths']} SVGs with paths, fewer than {args.min_svgs}")
            missing = [h for h in facts["caseLinks"] if not (report / h).is_file()]
            if missing:
                failures.append(f"links to missing case pages: {missing[:5]}")
            if args.min_case_links and len(set(facts["caseLinks"])) < args.min_case_links:
                failures.append(f"{len(set(facts['caseLinks']))} case links, fewer than {args.min_case_links}")
            failures += [f"index: {p}" for p in page.problems]
            page.problems = []
            case = report / facts["caseLinks"][0] if facts["caseLinks"] else None
            if args.case:
                case = pathlib.Path(args.case).resolve()
            if case is None:
                failures.append("no case page to open")
            else:
                page.open(case.as_uri())
                page.screenshot(shots / "case.png")
                cf = page.eval(CASE_FACTS)
                print(f"case page {case.name}: {json.dumps(cf)}")
                if cf["charts"] != 4 or cf["chartsWithSeries"] != 4:
                    failures.append(f"case page: {cf['chartsWithSeries']}/{cf['charts']} charts with lines, not 4")
                if not cf["top"] or cf["slots"] < 10 or not cf["moved"]:
                    failures.append(f"case page: the top view or its slider does not work: {cf}")
                if cf["events"] < 1:
                    failures.append("case page: no events")
                failures += [f"case page: {p}" for p in page.problems]
            page.ws.sock.close()
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--chromium", required=True)
    ap.add_argument("--report", required=True, help="the directory sil report wrote")
    ap.add_argument("--shots", required=True, help="where the screenshots go")
    ap.add_argument("--case", help="the case page to open (default: the first linked one)")
    ap.add_argument("--table-v-rows", type=int, default=12)
    ap.add_argument("--min-svgs", type=int, default=3)
    ap.add_argument("--min-case-links", type=int, default=1)
    ap.add_argument("--require", action="append", default=[],
                    help="a table (tableV, attribution, falseActivations, faults, ncap, curves) that must have rows")
    args = ap.parse_args()
    failures = check(args)
    for f in failures:
        print(f"FAIL {f}", file=sys.stderr)
    if failures:
        sys.exit(1)
    print("report check: ok")


if __name__ == "__main__":
    main()
