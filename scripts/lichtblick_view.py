"""Load a line's generated layout into Lichtblick (its web build) connected to a live
``feeder-model view``, as a user does, and screenshot it.

Run by scripts/lichtblick_screenshot.sh (which builds the pinned Lichtblick web app) and by
the opt-in test in tests/test_view_layout.py. Steps: serve the web build on loopback, open
it in Debian's Chromium (headless, Playwright) with the live server as its data source
(``?ds=foxglove-websocket&ds.url=WS``), import the layout file through the app's own
*Layouts* > *Import layout* button (the File System Access picker answered with the file),
wait until every feeder's indicator shows a diagnostics level and the plots have drawn, and
write the screenshot. It returns what the app said: its console errors and warnings and the
problems it lists for the connection (e.g. a channel schema it cannot parse).

Usage::

    python scripts/lichtblick_view.py WEB_DIR WS_URL LAYOUT.json OUT.png [--settle S]
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import threading
import time
from dataclasses import dataclass, field
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import quote

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-background-networking", "--disable-gpu",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
#: The file picker of the app's "Import layout", answered with one file.
PICKER = """
window.showOpenFilePicker = async () => [{ getFile: async () =>
    new File([%s], %s, {type: "application/json"}) }];
"""


@dataclass
class AppReport:
    """What the app showed and said while the layout ran.

    Attributes
    ----------
    console : list
        ``(type, text)`` of the page's console errors and warnings, and uncaught errors.
    problems : list
        The texts of the connection's problems the app lists (its *Problems* panel).
    indicators : dict
        Each feeder indicator's label as the app shows it (``/line1/feeder_a OK``).
    """

    console: list = field(default_factory=list)
    problems: list = field(default_factory=list)
    indicators: dict = field(default_factory=dict)


class _Quiet(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def serve(web_dir: Path) -> tuple:
    """Serve ``web_dir`` on a free loopback port; ``(server, base_url)``."""
    handler = functools.partial(_Quiet, directory=str(web_dir))
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


def _import_layout(page, timeout_ms: int):
    """The app's Layouts panel, then its Import layout button."""
    page.get_by_role("button", name="Import layout").or_(
        page.get_by_text("Import from file…")).first.click(timeout=timeout_ms)


def _open_layouts(page, timeout_ms: int):
    layouts = page.get_by_role("tab", name="Layouts").or_(
        page.get_by_role("button", name="Layouts")).or_(page.get_by_title("Layouts"))
    layouts.first.click(timeout=timeout_ms)


def _problems(page) -> list:
    texts = page.evaluate("""() => Array.from(document.querySelectorAll(
        '[data-testid="problems-list"] li, [data-testid="problem"]'), e => e.innerText)""")
    return [t for t in texts if t.strip()]


def layout_feeders(layout: dict) -> list:
    """The feeders of a layout file: the namespaces its diagnostics indicators read."""
    return [c["path"].split("/view/status")[0] for i, c in layout["configById"].items()
            if i.startswith("Indicator!")]


def run(web_dir: Path, ws_url: str, layout_path: Path, out_png: Path, settle_s: float = 20.0, timeout_s: float = 180.0) -> AppReport:
    """Import ``layout_path`` into Lichtblick on ``ws_url``; write ``out_png``."""
    from playwright.sync_api import sync_playwright
    report = AppReport()
    server, base = serve(web_dir)
    timeout_ms = int(timeout_s * 1000)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, headless=True,
                                        args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            page.on("console", lambda m: m.type in ("error", "warning")
                    and report.console.append((m.type, m.text)))
            page.on("pageerror", lambda e: report.console.append(("pageerror", str(e))))
            text = Path(layout_path).read_text(encoding="utf-8")
            feeders = layout_feeders(json.loads(text))
            page.add_init_script(PICKER % (json.dumps(text), json.dumps(Path(layout_path).name)))
            page.goto(f"{base}?ds=foxglove-websocket&ds.url={quote(ws_url, safe='')}",
                      timeout=timeout_ms)
            _open_layouts(page, timeout_ms)
            _import_layout(page, timeout_ms)
            page.keyboard.press("Escape")
            for ns in feeders:
                label = page.get_by_text(f"{ns} OK").or_(page.get_by_text(f"{ns} WARN")).or_(
                    page.get_by_text(f"{ns} ERROR"))
                label.first.wait_for(timeout=timeout_ms)
                report.indicators[ns] = label.first.inner_text()
            deadline = time.monotonic() + settle_s   # the plots' traces grow for a while
            while time.monotonic() < deadline:
                page.wait_for_timeout(500)
            page.screenshot(path=str(out_png))
            report.problems = _problems(page)
            browser.close()
    finally:
        server.shutdown()
    return report


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("web_dir", type=Path)
    parser.add_argument("ws_url")
    parser.add_argument("layout", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--settle", type=float, default=20.0)
    args = parser.parse_args(argv)
    report = run(args.web_dir, args.ws_url, args.layout, args.out, args.settle)
    print(json.dumps({"console": report.console, "problems": report.problems,
                      "indicators": report.indicators}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
