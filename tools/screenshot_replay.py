"""Screenshot a Meshcat replay (the static HTML of ``nicol-drake demo``, ``simulate
--meshcat-html`` or ``show``) in headless Chromium.

Run: ``python tools/screenshot_replay.py demo/demo.html demo/replay.png``. Needs a Chromium
(``chromium``, ``chromium-browser`` or ``google-chrome`` on the PATH, or ``--browser PATH``; on
Debian ``apt-get install chromium``); WebGL runs on the CPU through SwiftShader, so no display
or GPU is needed. Exit codes: 0 the PNG was written, 1 the browser failed, 2 bad input or no
browser installed.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: Browser commands looked for on the PATH, in this order.
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


class ScreenshotError(Exception):
    """A one-line reason; ``code`` is the exit status (2 bad input or no browser, 1 a failed run)."""

    def __init__(self, message: str, code: int = 1):
        super().__init__(message)
        self.code = code


def find_browser(explicit: str | None = None) -> str:
    """The path of a Chromium to run; :class:`ScreenshotError` (code 2) when there is none."""
    if explicit:
        found = shutil.which(explicit)
        if found is None:
            raise ScreenshotError(f"--browser: {explicit!r} is not an executable", code=2)
        return found
    for name in BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    raise ScreenshotError(f"no Chromium found (looked for {', '.join(BROWSERS)} on the PATH); install one, "
                          "e.g. `apt-get install chromium` on Debian, or pass --browser PATH", code=2)


def _window_size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().replace("x", ",").split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTH,HEIGHT (e.g. 1280,800), got {text!r}") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise argparse.ArgumentTypeError(f"expected sizes in [16, 8192], got {text!r}")
    return width, height


def screenshot(html, png, *, window_size=(1280, 800), budget_ms: int = 15000, timeout_s: float = 180.0,
               browser: str | None = None) -> Path:
    """Load ``html`` in headless Chromium, let it draw for ``budget_ms`` of virtual time and write
    a screenshot to ``png`` (atomically). Returns the PNG's path."""
    from nicol_drake.io import atomic_path

    html, png = Path(html), Path(png)
    if html.is_dir():
        raise ScreenshotError(f"html: {html} is a directory, expected a file", code=2)
    if not html.is_file():
        raise ScreenshotError(f"html: {html}: no such file", code=2)
    if not png.parent.is_dir():
        raise ScreenshotError(f"png: the folder {png.parent} does not exist", code=2)
    if png.is_dir():
        raise ScreenshotError(f"png: {png} is a directory, expected a file name", code=2)
    if not budget_ms >= 0:
        raise ScreenshotError(f"--budget-ms: expected 0 or more, got {budget_ms!r}", code=2)
    if not timeout_s > 0:
        raise ScreenshotError(f"--timeout: expected a positive number of seconds, got {timeout_s!r}", code=2)
    executable = find_browser(browser)
    with tempfile.TemporaryDirectory(prefix="screenshot-profile-") as profile, \
            atomic_path(png, suffix=".png") as tmp:
        # WebGL through ANGLE's SwiftShader (on the CPU); the older --use-gl=swiftshader makes the GPU
        # process fail to start, and the browser then hangs now and then instead of exiting
        command = [executable, "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                   "--enable-unsafe-swiftshader", "--hide-scrollbars", "--no-first-run",
                   f"--user-data-dir={profile}", f"--window-size={window_size[0]},{window_size[1]}",
                   f"--virtual-time-budget={int(budget_ms)}", f"--screenshot={tmp}", html.resolve().as_uri()]
        # the output goes to a file, not a pipe: helper processes the browser leaves behind would
        # hold a pipe open after it has exited
        log = Path(profile) / "browser.log"
        with open(log, "w") as sink:
            try:
                run = subprocess.run(command, stdin=subprocess.DEVNULL, stdout=sink, stderr=subprocess.STDOUT,
                                     timeout=timeout_s)
            except subprocess.TimeoutExpired:
                raise ScreenshotError(f"{Path(executable).name} did not finish within {timeout_s:g} s") from None
        if run.returncode != 0 or not tmp.is_file() or tmp.stat().st_size == 0:
            last = (log.read_text(errors="replace").strip().splitlines() or ["(no output)"])[-1]
            raise ScreenshotError(f"{Path(executable).name} exited {run.returncode} without a screenshot: {last}")
    return png


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].replace("\n", " "))
    ap.add_argument("html", help="the Meshcat static HTML file")
    ap.add_argument("png", help="where to write the screenshot")
    ap.add_argument("--window-size", type=_window_size, default=(1280, 800), metavar="W,H",
                    help="the browser window in pixels (default 1280,800)")
    ap.add_argument("--budget-ms", type=int, default=15000,
                    help="virtual time the page gets to load and draw (default 15000)")
    ap.add_argument("--timeout", type=float, default=180.0, help="seconds before the browser is stopped")
    ap.add_argument("--browser", help="the Chromium executable (default: the first of "
                    f"{', '.join(BROWSERS)} on the PATH)")
    args = ap.parse_args(argv)
    try:
        out = screenshot(args.html, args.png, window_size=args.window_size, budget_ms=args.budget_ms,
                         timeout_s=args.timeout, browser=args.browser)
    except ScreenshotError as exc:
        print(f"screenshot_replay: {exc}", file=sys.stderr)
        return exc.code
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
