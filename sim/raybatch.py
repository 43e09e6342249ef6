"""Batched pybullet ray tests: one batch per scan tick, handed over in pieces, fractions out."""

from __future__ import annotations

from operator import itemgetter

import numpy as np

from sim._quiet_import import import_pybullet

p = import_pybullet()  # pybullet, its import-time banner dropped

#: pybullet 3.2.7 silently returns a short result at 16384 rays per call and raises above.
MAX_RAYS_PER_CALL = 16383
#: Rays handed to pybullet per ``rayTestBatch`` call. A call builds one Python tuple (with
#: two nested ones) per ray; past about 1000 rays that result outgrows the caches and every
#: ray costs about a quarter more (measured on the 8 x 1080-beam benchmark scene: 512 rays
#: per call 0.80 x, 1080 0.84 x, 2048 0.97 x the time of one 8640-ray call). The extra
#: calls cost microseconds each. Results do not depend on the split: rays are independent.
RAYS_PER_CALL = 512

#: Broadphase group of Bullet's own ray callback (``DefaultFilter``, mask all). Bullet
#: narrowphase-tests a ray against a body only when the body's collision *mask* has this bit;
#: pybullet's ``collisionFilterMask`` is applied afterwards, to hits already computed. So a
#: body that beams must skip keeps this bit out of its mask (:data:`MASK_UNSEEN`) and costs a
#: ray nothing, where a body only excluded by ``collisionFilterMask`` costs a full ray test.
#: No body is in this group, so the bit never changes which bodies touch.
BEAM_PROBE = 1
#: Collision group of the ground (beams skip it: the scan plane is horizontal).
GROUP_GROUND = 2
#: Collision group of the domain walls: beams skip them, their hits are exact and analytic
#: (:func:`wall_distance`).
GROUP_WALLS = 4
#: Collision group of the wheels (below the scan plane; beams skip them).
GROUP_WHEELS = 8
#: Collision group of everything beams can hit (obstacles and robot chassis).
GROUP_SOLID = 16
MASK_ALL = 0xFFFF
#: Mask of the bodies beams skip: they touch every group but are never ray-tested.
MASK_UNSEEN = MASK_ALL & ~BEAM_PROBE

#: The hit fraction of pybullet's per-ray result tuple ``(objectUniqueId, linkIndex,
#: hitFraction, hitPosition, hitNormal)``. Read through Python (about 27 ns a ray): a
#: compiled reader of the tuples' memory saved about 2 % of the 8-tank benchmark loop and was
#: removed, its gain too small for code that reads CPython's object layout.
_fraction = itemgetter(2)


def ray_fractions(
    client_id: int, starts: np.ndarray, ends: np.ndarray, *, threads: int = 1,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Cast straight rays and return the fraction of each ray travelled to its first hit.

    Parameters
    ----------
    client_id : int
        pybullet physics client.
    starts, ends : (n, 3) float64, metres
        Ray start and end points in the world frame.
    threads : int
        ``numThreads`` for pybullet. With one thread the rays go in pieces of
        :data:`RAYS_PER_CALL`; with more, in pieces of :data:`MAX_RAYS_PER_CALL`, so that
        each call has enough rays to share out.
    out : (n,) float64, C-contiguous and writable, optional
        Where to write the result (a new array by default).

    Returns
    -------
    (n,) float64
        Hit fraction in ``[0, 1)``; exactly ``1.0`` where the ray hit nothing. Only bodies
        in :data:`GROUP_SOLID` are hit.
    """
    n = starts.shape[0]
    if ends.shape != starts.shape or starts.ndim != 2 or starts.shape[1] != 3:
        raise ValueError(f"ray starts {starts.shape} and ends {ends.shape} must both be (n, 3)")
    if out is None:
        out = np.empty(n, dtype=float)
    elif (out.shape != (n,) or out.dtype != np.float64 or not out.flags.c_contiguous
          or not out.flags.writeable):
        raise ValueError(f"ray fractions out is {out.dtype} {out.shape}, expected writable contiguous "
                         f"float64 ({n},)")
    step = RAYS_PER_CALL if threads == 1 else MAX_RAYS_PER_CALL
    for lo in range(0, n, step):
        hi = min(lo + step, n)
        res = p.rayTestBatch(
            starts[lo:hi], ends[lo:hi], numThreads=threads,
            collisionFilterMask=GROUP_SOLID, physicsClientId=client_id,
        )
        if len(res) != hi - lo:
            raise RuntimeError(f"pybullet returned {len(res)} ray results for {hi - lo} rays")
        out[lo:hi] = np.fromiter(map(_fraction, res), dtype=float, count=hi - lo)
        del res  # freed before the next call builds its result, which then reuses the memory
    return out


def wall_distance(ox: np.ndarray, oy: np.ndarray, ux: np.ndarray, uy: np.ndarray,
                  domain: tuple[float, float, float, float]) -> np.ndarray:
    """Distance from points inside the domain rectangle to its boundary along directions.

    Parameters
    ----------
    ox, oy : (n,) float64, metres
        Start points.
    ux, uy : (n,) float64
        Unit direction vectors.
    domain : (xmin, ymin, xmax, ymax), metres

    Returns
    -------
    (n,) float64, metres, >= 0
    """
    xmin, ymin, xmax, ymax = domain
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(ux > 0, xmax - ox, xmin - ox) / ux
        ty = np.where(uy > 0, ymax - oy, ymin - oy) / uy
    tx = np.where(ux == 0, np.inf, tx)
    ty = np.where(uy == 0, np.inf, ty)
    return np.maximum(np.minimum(tx, ty), 0.0)
