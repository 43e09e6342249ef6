"""Fused loops of a batched scan (numba; the plain-Python twins are ``.py_func``).

The kernels run over the ``N`` beams of a :class:`sim.beams.BeamPlan`, lidar by lidar:
beam geometry comes in per beam, ``(N,)``, and the sensor's parameters per lidar, ``(k,)``
(so a scan reads about half the memory it would with every parameter repeated per beam).
They only fuse what would otherwise be some thirty numpy passes over ``(N,)`` arrays.
Random numbers are drawn from the run's generator by :func:`draw_scan_noise` and passed
in.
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
def draw_scan_noise(rng, offsets, jittered, noisy, dropout, eps_jitter, eps_noise,
                    dropped):  # pragma: no cover - compiled
    """Draw one scan's random numbers from ``rng`` into the beams of the lidars that use them.

    In this order: a standard normal for each beam of each lidar with ``jittered``, then one
    for each beam of each lidar with ``noisy`` (lidar order, beam order), then the dropped
    beams of each lidar with ``dropout > 0``, lidar by lidar. Beams of the other lidars are
    left as they are.

    Dropouts are independent per beam with probability ``p``; they are drawn as the gaps
    between dropped beams, which are then geometric: ``G = floor(E / -log(1 - p))`` beams
    kept before the next drop, ``E`` a standard exponential, so
    ``P(G >= g) = (1 - p) ** g``. One draw per dropped beam and one that runs past the
    lidar's last beam, where a uniform per beam took 8640 (at 1 % dropout, about 100).
    Gaps restart at each lidar's first beam: the geometric law has no memory, so the beams
    stay independent Bernoulli(``p``).

    Numba's ``Generator`` methods run numpy's own algorithms on the generator's bit
    stream, so the normals are ``rng.standard_normal(m)``'s, bit for bit; compiled, they
    take 0.4 x numpy's time (8640 of them: 36 us against 92 us; the call itself costs
    about 7 us, to unbox the generator, so one call draws a whole scan).

    Parameters
    ----------
    rng : numpy.random.Generator
    offsets : (k + 1,) int64
        Beams ``offsets[j]:offsets[j + 1]`` are lidar ``j``'s.
    jittered, noisy : (k,) bool
        Which lidars draw jitter normals and range-noise normals.
    dropout : (k,) float64
        Dropout probability of each lidar.
    eps_jitter, eps_noise : (N,) float64, out
    dropped : (N,) bool, out
        Whether each beam of a lidar with dropout returns nothing.
    """
    k = offsets.shape[0] - 1
    for j in range(k):
        if jittered[j]:
            for i in range(offsets[j], offsets[j + 1]):
                eps_jitter[i] = rng.standard_normal()
    for j in range(k):
        if noisy[j]:
            for i in range(offsets[j], offsets[j + 1]):
                eps_noise[i] = rng.standard_normal()
    for j in range(k):
        p = dropout[j]
        if p <= 0.0:
            continue
        lo, hi = offsets[j], offsets[j + 1]
        dropped[lo:hi] = False
        rate = -math.log1p(-p)  # inf at p = 1: every gap 0, every beam dropped
        i = lo
        while True:
            # The gap's floor taken after the test: x may be far beyond int64 at tiny p.
            x = rng.standard_exponential() / rate
            if x >= hi - i:
                break
            i += int(x)
            dropped[i] = True
            i += 1


@numba.njit(cache=True)
def ray_segments(offsets, poses, jitter, max_range, height, angles, cos0, sin0, eps, start,
                 domain, starts, ends, d1, wall, dirs):  # pragma: no cover - compiled
    """Fill beam segments in place.

    Parameters
    ----------
    offsets : (k + 1,) int64
        Beams ``offsets[j]:offsets[j + 1]`` are lidar ``j``'s.
    poses : (k, 3) float64
        Sensor ``(x, y, yaw)`` per lidar, metres and radians.
    jitter, max_range, height : (k,) float64
        Per lidar: jitter standard deviation (rad; 0 = none), maximum range and
        scan-plane height (metres).
    angles, cos0, sin0 : (N,) float64
        Nominal sensor-frame beam angles (rad) and their cosines and sines.
    eps : (N,) float64
        The standard normal draw of each beam (read only where its lidar has jitter).
    start : (N,) float64, metres
        Start distance of each beam from its sensor.
    domain : (4,) float64
        ``xmin, ymin, xmax, ymax`` of the walls, metres.
    starts, ends : (N, 3) float64, out
        Segment end points, metres, world frame.
    d1, wall : (N,) float64, out
        Distance from the sensor to the segment end and to the domain wall, metres.
    dirs : (N, 2) float64, out
        Unit direction of each beam, world frame.
    """
    xmin, ymin, xmax, ymax = domain[0], domain[1], domain[2], domain[3]
    for k in range(offsets.shape[0] - 1):
        # The sensor's trigonometry and parameters once per lidar, not per beam.
        ox, oy, yaw = poses[k, 0], poses[k, 1], poses[k, 2]
        cy, sy = math.cos(yaw), math.sin(yaw)
        sigma, reach, h = jitter[k], max_range[k], height[k]
        for i in range(offsets[k], offsets[k + 1]):
            if sigma > 0.0:
                j = sigma * min(max(eps[i], -JITTER_CLIP), JITTER_CLIP)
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
            dirs[i, 0] = ux
            dirs[i, 1] = uy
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
            end = max(min(w, reach), d0 + 1e-6)
            d1[i] = end
            starts[i, 0] = ox + d0 * ux
            starts[i, 1] = oy + d0 * uy
            starts[i, 2] = h
            ends[i, 0] = ox + end * ux
            ends[i, 1] = oy + end * uy
            ends[i, 2] = h


@numba.njit(cache=True)
def measured_ranges(offsets, fraction, d0, d1, wall, min_range, max_range, sigma_m, sigma_rel,
                    quantum, dropout, eps, dropped, out):  # pragma: no cover - compiled
    """Fill ``out`` with measured ranges (m; inf = no return) from ray hit fractions.

    Parameters
    ----------
    offsets : (k + 1,) int64
        Beams ``offsets[j]:offsets[j + 1]`` are lidar ``j``'s.
    fraction, d0, d1, wall : (N,) float64
        Hit fraction along each segment (1 = no hit), the segment's start and end distance
        from the sensor and the distance to the domain wall, metres.
    min_range, max_range, sigma_m, sigma_rel, quantum, dropout : (k,) float64
        The noise model of each lidar (:class:`sim.lidar_config.LidarConfig`).
    eps : (N,) float64
        Standard normal draws (read only where the lidar has range noise).
    dropped : (N,) bool
        Whether the beam dropped out (read only where the lidar has dropout).
    out : (N,) float64, out
    """
    for k in range(offsets.shape[0] - 1):
        lo, hi = min_range[k], max_range[k]
        s0, s1, q, p = sigma_m[k], sigma_rel[k], quantum[k], dropout[k]
        for i in range(offsets[k], offsets[k + 1]):
            f = fraction[i]
            if f < 1.0:
                true = d0[i] + f * (d1[i] - d0[i])
            elif wall[i] <= hi:
                true = wall[i]
            else:
                out[i] = math.inf
                continue
            if true < lo or true > hi or (p > 0.0 and dropped[i]):
                out[i] = math.inf
                continue
            r = true
            if s0 > 0.0 or s1 > 0.0:
                r = true + (s0 + s1 * true) * eps[i]
            if q > 0.0:
                r = np.round(r / q) * q
            out[i] = r if lo <= r <= hi else math.inf
