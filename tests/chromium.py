"""Debian's chromium, headless, driven over its DevTools pipe: the browse page's test
(tests/test_browse.py) and its benchmark (benchmarks/browse.py) load the page in it."""
import base64
import json
import os
import shutil
import subprocess
import time

import pytest

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


class Chromium:
    """Debian's chromium, headless, driven over its DevTools pipe (``--remote-debugging-pipe``:
    JSON messages ending in a NUL byte, read on its fd 3, written on its fd 4): one browser
    start and one load of Plotly.js for the whole test, the page then used as a person would."""

    def __init__(self, profile, width=1400, height=1000):
        if not os.access(CHROMIUM, os.X_OK):
            pytest.fail("chromium is not installed: `apt-get install -y chromium` (.ci/run does it where it is absent)")
        to_browser, self.send_fd = os.pipe()
        self.recv_fd, from_browser = os.pipe()

        def as_fds_3_and_4():
            a, b = os.dup(to_browser), os.dup(from_browser)  # never 3 or 4 themselves: dup2 then makes them inheritable
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={profile}", f"--window-size={width},{height}", "--remote-debugging-pipe", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, close_fds=False,
            preexec_fn=as_fds_3_and_4)
        os.close(to_browser)
        os.close(from_browser)
        self.calls, self.pending = 0, b""
        page = next(t for t in self.call("Target.getTargets")["targetInfos"] if t["type"] == "page")
        self.session = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)["sessionId"]

    def call(self, method, session=None, **params):
        self.calls += 1
        message = {"id": self.calls, "method": method, "params": params, **({"sessionId": session} if session else {})}
        os.write(self.send_fd, json.dumps(message).encode() + b"\0")
        while True:
            while b"\0" not in self.pending:
                chunk = os.read(self.recv_fd, 1 << 20)
                assert chunk, f"chromium closed its pipe (exit {self.proc.poll()})"
                self.pending += chunk
            raw, self.pending = self.pending.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self.calls:
                assert "error" not in reply, (method, reply["error"])
                return reply["result"]

    def page(self, method, **params):
        return self.call(method, self.session, **params)

    def js(self, expression):
        return self.page("Runtime.evaluate", expression=expression, returnByValue=True)["result"].get("value")

    def wait(self, expression, timeout=60):
        """The value of ``expression`` once it is true (the page's requests are asynchronous)."""
        end = time.monotonic() + timeout
        while (value := self.js(expression)) in (None, False, "") and time.monotonic() < end:
            time.sleep(0.05)
        assert value not in (None, False, ""), f"{expression}: still false; {self.js('document.body.innerText')[:3000]}"
        return value

    def open(self, url, timeout=60) -> float:
        """Opens ``url`` and waits until the page says it is ready (its plot drawn, its table and
        case filled); the seconds that took."""
        self.js("window.previousPage = true")  # what the page before would answer is not the new page's
        t0 = time.monotonic()
        self.page("Page.navigate", url=url)
        ready = self.wait("!window.previousPage && document.body && document.body.dataset.ready", timeout)
        assert ready == "yes", f"{url}: {self.js('document.body.innerText')[:3000]}"
        return time.monotonic() - t0

    def screenshot(self, path):
        path.write_bytes(base64.b64decode(self.page("Page.captureScreenshot", format="png")["data"]))

    def close(self):
        try:
            self.call("Browser.close")
            self.proc.wait(timeout=30)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
            os.close(self.send_fd)
            os.close(self.recv_fd)
