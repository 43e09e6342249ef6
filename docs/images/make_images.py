"""Regenerate the README's pictures in this folder.

- ``world-fig7.png``: ``fleet worlds show fig7 --png`` (the world, its obstacles and the
  robots' starts in their colours);
- ``reproduce-fig7.png``: the figure ``fleet reproduce fig7`` draws;
- ``viewer.png``: the default layout of a ``fig7`` recording in rerun's web viewer at the
  last step, taken by ``bench/viewer_check.py`` (headless Chromium; minutes with software
  rendering; ``--no-viewer`` skips it).

    python docs/images/make_images.py [--no-viewer]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def world_drawing() -> Path:
    import worlds
    from worlds.draw import render_png

    out = HERE / "world-fig7.png"
    render_png(worlds.load_world("fig7"), out, size_px=700)
    return out


def reproduced_figure(work: Path) -> Path:
    from fleet.experiments import reproduce

    folder, (report,) = reproduce(["fig7"], work, runs=1, jobs=1, seed=0, record=False)
    out = HERE / "reproduce-fig7.png"
    shutil.copyfile(folder / report["figures"][0], out)
    return out


def viewer_screenshot(work: Path) -> Path:
    shots = work / "viewer"
    subprocess.run([sys.executable, str(ROOT / "bench" / "viewer_check.py"), "--out", str(shots)],
                   check=True)
    out = HERE / "viewer.png"
    shutil.copyfile(shots / "viewer-last-step.png", out)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--no-viewer", action="store_true", help="skip the viewer screenshot")
    args = ap.parse_args()
    sys.path[0] = str(ROOT)
    with tempfile.TemporaryDirectory(prefix="images-") as tmp:
        work = Path(tmp)
        made = [world_drawing(), reproduced_figure(work)]
        if not args.no_viewer:
            made.append(viewer_screenshot(work))
    for path in made:
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
