"""The page and its JSON API over HTTP on 127.0.0.1 (the standard library's
ThreadingHTTPServer: one thread per request, so the page's requests run side by side).

Routes: ``/`` the page, ``/plotly.min.js`` Plotly.js from the installed ``plotly`` package,
``/api/<name>?...`` the answers of :class:`catstudy.browse.data.Browser` as JSON (a refused
query: status 400 and ``{"error": "<key>=<value>: <reason>"}``), ``/figure?case=ID&i=N`` a
case's FE figure (found by the browser, never a path from the query).
"""
from __future__ import annotations

import functools
import json
import sys
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from urllib.parse import parse_qs, urlsplit

from ..errors import ParameterError
from .data import Browser, count, one

HOST = "127.0.0.1"
API = {"/api/experiments": "experiments", "/api/columns": "columns", "/api/points": "points", "/api/rows": "rows",
       "/api/case": "case", "/api/timeseries": "timeseries"}


def page_html() -> bytes:
    return resources.files("catstudy.browse").joinpath("page.html").read_bytes()


@functools.cache
def plotly_js() -> bytes:
    from plotly.offline import get_plotlyjs

    return get_plotlyjs().encode()


class Handler(BaseHTTPRequestHandler):
    server: BrowseServer

    def do_GET(self):  # noqa: N802 - the standard library's name
        url = urlsplit(self.path)
        query = parse_qs(url.query, keep_blank_values=True)
        if not self.local_host():
            self.json(403, {"error": "catstudy browse answers pages of 127.0.0.1 and localhost only"})
            return
        try:
            if url.path in ("/", "/index.html"):
                self.send(200, page_html(), "text/html; charset=utf-8")
            elif url.path == "/plotly.min.js":
                self.send(200, plotly_js(), "application/javascript", cache=True)
            elif url.path == "/figure":
                self.figure(query)
            elif url.path in API:
                self.json(200, getattr(self.server.browser, API[url.path])(query))
            else:
                self.json(404, {"error": f"no such page: {url.path}"})
        except ParameterError as e:
            self.json(400, {"error": str(e)})
        except (BrokenPipeError, ConnectionResetError):
            pass  # the page went away
        except Exception as e:  # noqa: BLE001 - one line in the terminal and on the page, the server goes on
            print(f"catstudy browse: {url.path}: {type(e).__name__}: {e}", file=sys.stderr)
            self.json(500, {"error": f"{type(e).__name__}: {e}"})

    def local_host(self) -> bool:
        """The request names this machine (a page elsewhere whose name resolves to 127.0.0.1,
        DNS rebinding, sends its own name in Host and is refused)."""
        host = (self.headers.get("Host") or "").rsplit(":", 1)[0]
        return host in ("127.0.0.1", "localhost")

    def figure(self, query: dict) -> None:
        found = self.server.browser.figures(one(query, "case"))
        i = count(query, "i", 0)
        if i >= len(found):
            raise ParameterError("i", i, f"the case has {len(found)} figures")
        self.send(200, found[i].read_bytes(), "image/png")

    def json(self, status: int, body: dict) -> None:
        self.send(status, json.dumps(body, allow_nan=False).encode(), "application/json")

    def send(self, status: int, body: bytes, content_type: str, cache: bool = False) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "max-age=86400" if cache else "no-store")
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, format, *args):  # noqa: A002 - the standard library's signature
        pass  # a quiet terminal: the page shows what went wrong


class BrowseServer(ThreadingHTTPServer):
    daemon_threads = True  # a request in flight never holds the process at Ctrl-C

    def __init__(self, browser: Browser, port: int = 0):
        super().__init__((HOST, port), Handler)
        self.browser = browser

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.server_address[1]}/"
