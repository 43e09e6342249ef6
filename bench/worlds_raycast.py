"""Benchmark: the exact world ray caster.

``fig7_720_ms``
    Median wall time (ms) of one 720-beam :func:`worlds.raycast` from the first start of
    ``fig7`` (edge arrays precomputed and cached per world).
``speedup_vs_all_pairs_<world>``
    Median time of a plain all-rays-against-all-edges numpy cast over that of
    :func:`worlds.raycast` (which pairs each edge only with the rays inside the angle it
    subtends), for 720 beams, on worlds from few edges (``fig7``) to thousands
    (``fig4c``, terrain).
``max_abs_diff_m``
    Largest difference between the two casters' ranges (they must agree).

The two sides alternate in one loop, so machine load hits both alike.
Run: ``python bench/worlds_raycast.py [--repeats 200]``. The last line printed is one JSON
object.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import worlds


def all_pairs_cast(caster: worlds.RayCaster, origin: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Reference: every ray against every edge ((n, e) arrays), circles analytic."""
    d = np.column_stack([np.cos(angles), np.sin(angles)])
    w = caster.p - origin
    e = caster.d
    denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / denom
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / denom
    ok = (denom != 0) & (t >= 0) & (u >= -1e-12) & (u <= 1 + 1e-12)
    best = np.where(ok, t, np.inf).min(axis=1)
    for cx, cy, r in caster.circles:
        b = d[:, 0] * (cx - origin[0]) + d[:, 1] * (cy - origin[1])
        c = (cx - origin[0]) ** 2 + (cy - origin[1]) ** 2 - r * r
        disc = b * b - c
        tc = np.where(disc >= 0, b - np.sqrt(np.maximum(disc, 0)), np.inf)
        best = np.minimum(best, np.where(tc >= 0, tc, np.inf))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    angles = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    result: dict[str, float] = {}
    worst = 0.0
    for name in ("fig7", "fig8", "fig5", "fig4c"):
        w = worlds.load_world(name)
        caster = worlds.ray_caster(w)
        origin = w.starts[0].xy
        fast, slow = [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            a = worlds.raycast(w, origin, angles)
            t1 = time.perf_counter()
            b = all_pairs_cast(caster, origin, angles)
            t2 = time.perf_counter()
            fast.append(t1 - t0)
            slow.append(t2 - t1)
        worst = max(worst, float(np.max(np.abs(a - b))))
        ratio = float(np.median(slow) / np.median(fast))
        print(f"{name:6s} edges {caster.n_edges:5d} circles {len(caster.circles):2d}  "
              f"raycast {1e3 * np.median(fast):7.3f} ms  all-pairs {1e3 * np.median(slow):8.3f} ms  "
              f"ratio {ratio:6.1f}")
        result[f"speedup_vs_all_pairs_{name}"] = round(ratio, 2)
        if name == "fig7":
            result["fig7_720_ms"] = round(1e3 * float(np.median(fast)), 4)
    result["max_abs_diff_m"] = worst
    print(json.dumps(result))


if __name__ == "__main__":
    main()
