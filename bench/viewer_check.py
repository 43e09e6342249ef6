"""A recording as a user sees it: rerun's web viewer in headless Chromium, screenshots, pixels.

Runs ``fig7`` (or takes ``--rrd FILE``), serves the recording with ``rerun --serve-web``,
opens it in Debian's Chromium driven by Playwright (``pip install -e ".[bench]"`` and
``apt-get install chromium``; Playwright's own browser download is not used), waits for the
recording to load (software rendering: minutes), and saves screenshots of the default
layout at the first and the last step. Then it checks the Map (top-down) view against the
world (:func:`map_check`): inside the obstacles the map must show its cells (unknown
interiors, occupied boundaries), in open space it must not, and the same pixels read
upside down (a mirrored map) must score clearly worse.

    python bench/viewer_check.py [--rrd FILE] [--out DIR] [--timeout-s 900]

Prints what it measured and, last, one JSON line with ``screenshots``, ``load_s``,
``obstacle_px_as_map`` (the fraction of pixels inside the obstacles that show map cells,
unknown or occupied), ``open_px_as_map`` (the same in open space), both also
``_mirrored``, and ``ok``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

import numpy as np

# Run as a script, this folder comes first on sys.path, and its perception.py would hide
# the package of that name: the repository root goes first instead.
sys.path[0] = str(Path(__file__).resolve().parents[1])

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]
VIEWPORT = {"width": 1600, "height": 1000}
#: The Map (top-down) view in the default layout, as fractions of the page (x0, y0, x1, y1):
#: the lower half of the left column (3/5 of the width), below its title bar and above the
#: time panel. Only a search window: the map is found inside it by its cells.
MAP_WINDOW = (0.0, 0.55, 0.60, 0.95)
#: Obstacle outlines are drawn in this colour (fleet.recording.colors.OBSTACLE).
OUTLINE_RGB = (40, 40, 40)
#: The map's occupied and unknown cells as the web viewer draws them (rerun's RvizMap
#: colours at the map's opacity over the light background; free cells are white), read
#: off a screenshot of this layout.
OCCUPIED_RGB = (170, 170, 170)
UNKNOWN_RGB = (187, 196, 195)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _record(out: Path, max_steps: int = 100) -> tuple[Path, object]:
    import worlds
    from fleet.config import OutputConfig, RunConfig
    from fleet.run import run

    result = run(RunConfig(world="fig7", max_steps=max_steps),
                 OutputConfig(out_dir=out, run_id="viewer-check", progress=False))
    print(f"recorded {result.recording} ({result.summary['steps']['total']} steps)")
    return Path(result.recording), worlds.load_world("fig7")


def _serve(rrd: Path) -> tuple[subprocess.Popen, str]:
    from fleet.recording.viewer import find_viewer

    exe = find_viewer()
    if exe is None:
        raise SystemExit("no rerun viewer: pip install rerun-sdk")
    web, grpc = _free_port(), _free_port()
    proc = subprocess.Popen([str(exe), "--serve-web", str(rrd), "--web-viewer-port", str(web),
                             "--port", str(grpc)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    for _ in range(120):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=2).read(16)
            break
        except OSError:
            time.sleep(0.5)
    source = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc}/relay", safe="")
    return proc, f"http://127.0.0.1:{web}/?url={source}&renderer=webgl"


def _pixels(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(np.int16)


def _loaded(img: np.ndarray) -> bool:
    """The layout is drawn: the map window holds obstacle outlines and map cells."""
    win = _window(img)
    return _colour_mask(win, OUTLINE_RGB, 6).sum() > 200 and _colour_mask(win, OCCUPIED_RGB).sum() > 200


def _window(img: np.ndarray) -> np.ndarray:
    h, w, _ = img.shape
    x0, y0, x1, y1 = MAP_WINDOW
    return img[int(y0 * h):int(y1 * h), int(x0 * w):int(x1 * w)]


def _colour_mask(win: np.ndarray, rgb: tuple[int, int, int], tol: int = 4) -> np.ndarray:
    return np.all(np.abs(win - np.array(rgb)) <= tol, axis=2)


def map_check(img: np.ndarray, world) -> dict[str, float]:
    """Register the Map view on the map's own cells and score its pixels on the world.

    The top-down camera looks straight down with +y up, so world -> pixel is
    ``u = u0 + s (x - xmin)``, ``v = v0 - s (y - ymax)``. The map's occupied cells line
    the arena's walls, so their pixels' bounding box is the domain (the same whichever
    way up the map is drawn): that gives ``u0``, ``v0`` and ``s``. Then inside the
    obstacles (3 pixels in from their outlines) the map must show its unknown or occupied
    colours (never-seen interiors, seen boundaries), and in open space (6 pixels away from
    them, inside the walls) it must not. The same pixels read with y mirrored about the
    arena's centre line are the reference: a map drawn upside down scores as that.
    """
    import shapely

    win = _window(img)
    occ = _colour_mask(win, OCCUPIED_RGB)
    cells = occ | _colour_mask(win, UNKNOWN_RGB, 5)
    vs, us = np.nonzero(occ)
    u_lo, u_hi = np.percentile(us, [0.2, 99.8])
    v_lo, v_hi = np.percentile(vs, [0.2, 99.8])
    dx0, dy0, dx1, dy1 = world.domain
    sx, sy = (u_hi - u_lo) / (dx1 - dx0), (v_hi - v_lo) / (dy1 - dy0)
    s = 0.5 * (sx + sy)
    vv, uu = np.mgrid[0:win.shape[0], 0:win.shape[1]]
    x = dx0 + (uu - u_lo) / s
    y = dy1 - (vv - v_lo) / s
    union = world.obstacle_union()
    inner = shapely.buffer(union, -3.0 / s)
    outer = shapely.buffer(union, 6.0 / s)
    walls = (x > dx0 + 0.2) & (x < dx1 - 0.2) & (y > dy0 + 0.2) & (y < dy1 - 0.2)
    out: dict[str, float] = {"px_per_m": round(float(s), 1),
                             "aspect": round(float(sx / sy), 3)}
    for key, yy in (("", y), ("_mirrored", (dy0 + dy1) - y)):
        inside = shapely.contains_xy(inner, x, yy)
        open_space = ~shapely.contains_xy(outer, x, yy) & walls
        out["obstacle_px_as_map" + key] = round(float(np.mean(cells[inside])), 3)
        out["open_px_as_map" + key] = round(float(np.mean(cells[open_space])), 3)
    return out


#: The collapsed time panel, as fractions of the page: its row and the x of the
#: scrubber's first time (read off a screenshot of this layout at 1600 x 1000).
SCRUB_Y = 0.986
SCRUB_X0 = 0.213


def _to_start(page) -> None:
    """Try to put the time cursor on the first step: a slow drag to the scrubber's start,
    then the keyboard."""
    w, h = VIEWPORT["width"], VIEWPORT["height"]
    page.mouse.move(w * 0.5, h * SCRUB_Y, steps=5)
    page.mouse.down()
    page.mouse.move(w * SCRUB_X0, h * SCRUB_Y, steps=20)
    time.sleep(2)
    page.mouse.up()
    time.sleep(5)
    page.keyboard.press("Home")


def _wait_loaded(page, path: Path, timeout_s: float) -> None:
    """Screenshot every 10 s until the map view shows the world and the map."""
    t0 = time.monotonic()
    while True:
        time.sleep(10)
        page.screenshot(path=str(path), timeout=timeout_s * 1000)
        if _loaded(_pixels(path)):
            return
        if time.monotonic() - t0 > timeout_s:
            raise SystemExit(f"the recording did not load in {timeout_s:.0f} s: see {path}")


def _settle(page, path: Path, timeout_s: float, every_s: float = 15.0) -> None:
    """Screenshot every ``every_s`` until two in a row are the same (the viewer is done
    streaming and drawing), at most ``timeout_s``."""
    t0 = time.monotonic()
    before = None
    while True:
        page.screenshot(path=str(path), timeout=timeout_s * 1000)
        now = _pixels(path)
        if before is not None and np.mean(np.any(now != before, axis=2)) < 1e-4:
            return
        if time.monotonic() - t0 > timeout_s:
            print(f"warning: {path.name} still changing after {timeout_s:.0f} s")
            return
        before = now
        time.sleep(every_s)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rrd", type=Path, default=None, help="a recording of fig7 (default: run one)")
    ap.add_argument("--out", type=Path, default=Path("logs/viewer-check"))
    ap.add_argument("--timeout-s", type=float, default=900.0)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    import worlds

    args.out.mkdir(parents=True, exist_ok=True)
    if args.rrd is None:
        rrd, world = _record(Path(tempfile.mkdtemp(prefix="viewer-check-")))
    else:
        rrd, world = args.rrd, worlds.load_world("fig7")
    server, url = _serve(rrd)
    shots: dict[str, str] = {}
    result: dict[str, object] = {}
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                                         args=CHROMIUM_FLAGS)
            page = browser.new_page(viewport=VIEWPORT)
            t0 = time.monotonic()
            page.goto(url, timeout=args.timeout_s * 1000)
            loading = args.out / "loading.png"
            _wait_loaded(page, loading, args.timeout_s)
            _settle(page, loading, args.timeout_s)  # every chunk in, drawn
            load_s = time.monotonic() - t0
            print(f"loaded in {load_s:.0f} s")
            last = args.out / "viewer-last-step.png"
            shutil.copyfile(loading, last)  # the viewer follows the recording to its end
            first = args.out / "viewer-first-step.png"
            _to_start(page)
            time.sleep(20)
            _settle(page, first, args.timeout_s / 3)
            scene = slice(0, int(0.6 * VIEWPORT["width"]))  # the 3-D and map views
            moved = float(np.mean(np.any(_pixels(first)[:, scene] != _pixels(last)[:, scene],
                                         axis=2)))
            if moved < 0.005:
                # Headless, the viewer has been seen to take no synthetic input: show the
                # first round instead as its own recording, the same world and seed.
                print("the viewer's time cursor did not move; the first-step picture is a "
                      "recording of the run's first round (--max-steps 1)")
                one, _ = _record(Path(tempfile.mkdtemp(prefix="viewer-first-")), max_steps=1)
                server2, url2 = _serve(one)
                try:
                    page2 = browser.new_page(viewport=VIEWPORT)
                    page2.goto(url2, timeout=args.timeout_s * 1000)
                    _wait_loaded(page2, first, args.timeout_s)
                    _settle(page2, first, args.timeout_s)
                finally:
                    os.killpg(server2.pid, signal.SIGTERM)
                    server2.wait(timeout=10)
            browser.close()
        shots = {"first": str(first), "last": str(last)}
        result = map_check(_pixels(last), world)
        print(f"map view at {result['px_per_m']:.0f} px/m (aspect {result['aspect']:.3f}): "
              f"pixels inside the obstacles drawn as map cells "
              f"{100 * result['obstacle_px_as_map']:.1f} % (mirrored "
              f"{100 * result['obstacle_px_as_map_mirrored']:.1f} %), in open space "
              f"{100 * result['open_px_as_map']:.1f} % (mirrored "
              f"{100 * result['open_px_as_map_mirrored']:.1f} %)")
        result["load_s"] = round(load_s, 1)
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=10)
    ok = bool(result) and abs(result["aspect"] - 1.0) < 0.03 \
        and result["obstacle_px_as_map"] >= 0.5 and result["open_px_as_map"] <= 0.05 \
        and result["obstacle_px_as_map"] >= 2.0 * result["obstacle_px_as_map_mirrored"]
    print(json.dumps({"screenshots": shots, **result, "ok": ok}))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
