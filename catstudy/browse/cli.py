"""``catstudy browse [STORE] [--port N]``: a local web page over a result store.

It serves the page on 127.0.0.1 (this machine only) and prints its address in one line:
the experiments of the store (rows, models, physics versions, when they ran); for one
experiment any numeric column against any other, coloured by a key, with filters; the rows
as a sortable, searchable table; a row's TSI / EN 50367 verdict with its reasons, its stored
time series and FE figures; the Optuna studies in the store's folder. The view (experiment,
axes, colour, filters, the case) is in the page's address, so it can be shared. The store
is only read. Ctrl-C stops it.
"""
from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from ..errors import ParameterError

DEFAULT_PORT = 8050
EXAMPLES = """examples:
  catstudy browse                   the store results/ on http://127.0.0.1:8050/
  catstudy browse tour --port 0     the store tour/ on any free port
  catstudy browse results --assessment dc_3kv --runs outputs --runs /scratch/runs

the address may carry the view, e.g.
  http://127.0.0.1:8050/?experiment=paper_sweep&x=speed_kmh&y=f_std_lp_N&color=model&f=model:NSWC&f=speed_kmh:200..300
  (f=column:value, column:a,b for any of, column:low..high for a numeric range; case=CASE_ID opens a case)"""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as every refusal
        print(f"{self.prog}: {message}", file=sys.stderr)
        sys.exit(2)


def parser() -> Parser:
    ap = Parser(prog="catstudy browse", description=__doc__, epilog=EXAMPLES,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("store", nargs="?", default="results", metavar="STORE", help="the store folder (default: results)")
    ap.add_argument("--port", default=str(DEFAULT_PORT),
                    help=f"the port on 127.0.0.1 (default {DEFAULT_PORT}; 0: any free port)")
    ap.add_argument("--assessment", default="ac_25kv",
                    help="the TSI / EN 50367 criteria of the verdicts (conf/assessment/: ac_25kv, dc_3kv, dc_1_5kv)")
    ap.add_argument("--runs", action="append", metavar="DIR",
                    help="a folder of run folders searched for FE figures (repeatable; default: outputs, multirun)")
    return ap


def port_of(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise ParameterError("--port", text, "must be an integer in 0..65535 (0: any free port)")
    return port


def check_store(path: Path) -> None:
    if not path.exists():
        raise ParameterError("STORE", str(path), "no such folder: give the folder of a result store (store.path)")
    if not path.is_dir():
        raise ParameterError("STORE", str(path), "is not a folder: give the folder of a result store (store.path)")


def start(args):
    """The server of ``args``, bound but not serving yet; every refusal before it binds."""
    from .data import FIGURE_ROOTS, Browser
    from .server import BrowseServer

    store = Path(args.store)
    check_store(store)
    port = port_of(args.port)
    browser = Browser(store, assessment=args.assessment, runs=args.runs or FIGURE_ROOTS)
    try:
        return BrowseServer(browser, port)
    except OSError as e:
        raise ParameterError("--port", port, f"cannot serve on 127.0.0.1:{port} ({e.strerror}); choose another port, "
                             "or --port 0 for any free one") from None


def stop(signum, frame):
    raise KeyboardInterrupt  # SIGTERM stops the server as Ctrl-C does


def main(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    try:
        server = start(args)
    except ParameterError as e:
        print(f"catstudy browse: invalid configuration: {e}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, signal.default_int_handler)  # also where a shell started it with Ctrl-C ignored
    print(f"catstudy browse: the store {args.store} at {server.url} (Ctrl-C stops)", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        print("interrupted: catstudy browse stopped (it only reads the store: nothing to save)", file=sys.stderr)
        return 130
    finally:
        server.server_close()
    return 0
