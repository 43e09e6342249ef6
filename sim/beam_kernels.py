"""Fused per-beam loops of a batched scan (numba; the plain-Python twins are ``.py_func``).

Both kernels are elementwise over the ``N`` beams of a :class:`sim.beams.BeamPlan`; they
only fuse what would otherwise be some thirty numpy passes over ``(N,)`` arrays. Random
numbers are drawn from the run's generator by :func:`draw_scan_noise` and passed in.
"""

from __future__ import annotations

import math

import numba
import numpy as np

JITTER_CLIP = 4.0
#: Below this jitter angle (rad, 2 degrees) a jittered beam direction is the nominal one
#: turned by series for cos and sin; above it, a cosine and a sine of the angle.
SMALL_JITTER_RAD = 0.035
# The series' factors, multiplied by (divided by instead, the kernel takes 1.19 x as long).
_1_6, _1_12, _1_20, _1_30, _1_42 = 1.0 / 6.0, 1.0 / 12.0, 1.0 / 20.0, 1.0 / 30.0, 1.0 / 42.0


@numba.njit(cache=True)
def draw_scan_noise(rng, jittered, noisy, dropping, eps_jitter, eps_noise,
                    uniform):  # pragma: no cover - compiled
    """Draw one scan's random numbers from ``rng`` into the masked entries of the outputs.

    In this order: a standard normal for each beam with ``jittered``, then one for each
    beam with ``noisy``, then a uniform in [0, 1) for each beam with ``dropping`` (beam
    order each time). Entries outside a mask are left as they are.

    Numba's ``Generator`` methods run numpy's own algorithms on the generator's bit
    stream, so this consumes ``rng`` exactly as ``rng.standard_normal(k)`` twice and
    ``rng.random(k)`` would, and fills in the same numbers, bit for bit; compiled, the
    normals take 0.4 x numpy's time (8640 of them: 36 us against 92 us; the call itself
    costs about 7 us, to unbox the generator, so one call draws a whole scan).

    Parameters
    ----------
    rng : numpy.random.Generator
    jittered, noisy, dropping : (N,) bool
        Which beams draw a jitter normal, a range-noise normal, a dropout uniform.
    eps_jitter, eps_noise, uniform : (N,) float64, out
    """
    for i in range(jittered.shape[0]):
        if jittered[i]:
            eps_jitter[i] = rng.standard_normal()
    for i in range(noisy.shape[0]):
        if noisy[i]:
            eps_noise[i] = rng.standard_normal()
    for i in range(dropping.shape[0]):
        if dropping[i]:
            uniform[i] = rng.random()


@numba.njit(cache=True)
def ray_segments(lidar_of, poses, angles, cos0, sin0, jitter, eps, start, max_range, height,
                 domain, starts, ends, d1, wall):  # pragma: no cover - compiled
    """Fill beam segments in place.

    Parameters
    ----------
    lidar_of : (N,) int64
        Lidar index of each beam (row of ``poses``).
    poses : (k, 3) float64
        Sensor ``(x, y, yaw)`` per lidar, metres and radians.
    angles, cos0, sin0 : (N,) float64
        Nominal sensor-frame beam angles (rad) and their cosines and sines.
    jitter, eps : (N,) float64
        Jitter standard deviation (rad; 0 = none) and the standard normal draw of each beam.
    start, max_range, height : (N,) float64, metres
        Start distance from the sensor, maximum range, scan-plane height.
    domain : (4,) float64
        ``xmin, ymin, xmax, ymax`` of the walls, metres.
    starts, ends : (N, 3) float64, out
        Segment end points, metres, world frame.
    d1, wall : (N,) float64, out
        Distance from the sensor to the segment end and to the domain wall, metres.
    """
    xmin, ymin, xmax, ymax = domain[0], domain[1], domain[2], domain[3]
    k = -1
    ox = oy = cy = sy = 0.0
    for i in range(angles.shape[0]):
        if lidar_of[i] != k:  # the sensor's trigonometry once per lidar, not per beam
            k = lidar_of[i]
            ox, oy, yaw = poses[k, 0], poses[k, 1], poses[k, 2]
            cy, sy = math.cos(yaw), math.sin(yaw)
        if jitter[i] > 0.0:
            j = jitter[i] * min(max(eps[i], -JITTER_CLIP), JITTER_CLIP)
            if -SMALL_JITTER_RAD < j < SMALL_JITTER_RAD:
                # The nominal direction turned by j, with cos j and sin j from their
                # Taylor series (terms to j^6 and j^7: the first term left out is below
                # 6e-17 here), in place of a cosine and a sine per beam (the whole
                # kernel: 0.62 x the time on the benchmark's 8640 jittered beams).
                j2 = j * j
                cj = 1.0 - 0.5 * j2 * (1.0 - _1_12 * j2 * (1.0 - _1_30 * j2))
                sj = j * (1.0 - _1_6 * j2 * (1.0 - _1_20 * j2 * (1.0 - _1_42 * j2)))
                c = cos0[i] * cj - sin0[i] * sj
                s = sin0[i] * cj + cos0[i] * sj
            else:
                a = angles[i] + j
                c, s = math.cos(a), math.sin(a)
        else:
            c, s = cos0[i], sin0[i]
        ux = c * cy - s * sy
        uy = s * cy + c * sy
        tx = math.inf
        if ux > 0.0:
            tx = (xmax - ox) / ux
        elif ux < 0.0:
            tx = (xmin - ox) / ux
        ty = math.inf
        if uy > 0.0:
            ty = (ymax - oy) / uy
        elif uy < 0.0:
            ty = (ymin - oy) / uy
        w = max(min(tx, ty), 0.0)
        wall[i] = w
        d0 = start[i]
        end = max(min(w, max_range[i]), d0 + 1e-6)
        d1[i] = end
        starts[i, 0] = ox + d0 * ux
        starts[i, 1] = oy + d0 * uy
        starts[i, 2] = height[i]
        ends[i, 0] = ox + end * ux
        ends[i, 1] = oy + end * uy
        ends[i, 2] = height[i]


@numba.njit(cache=True)
def measured_ranges(fraction, d0, d1, wall, min_range, max_range, sigma_m, sigma_rel, eps,
                    quantum, uniform, dropout, out):  # pragma: no cover - compiled
    """Fill ``out`` with measured ranges (m; inf = no return) from ray hit fractions.

    ``eps`` are standard normal draws (0 where the lidar has no range noise), ``uniform``
    uniform draws in [0, 1) (1 where it has no dropout). See
    :class:`sim.lidar_config.LidarConfig` for the model.
    """
    for i in range(fraction.shape[0]):
        f = fraction[i]
        if f < 1.0:
            true = d0[i] + f * (d1[i] - d0[i])
        elif wall[i] <= max_range[i]:
            true = wall[i]
        else:
            out[i] = math.inf
            continue
        lo, hi = min_range[i], max_range[i]
        if true < lo or true > hi or uniform[i] < dropout[i]:
            out[i] = math.inf
            continue
        r = true + (sigma_m[i] + sigma_rel[i] * true) * eps[i]
        q = quantum[i]
        if q > 0.0:
            r = np.round(r / q) * q
        out[i] = r if lo <= r <= hi else math.inf
