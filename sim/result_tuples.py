"""One float field of each of pybullet's ray-result tuples, read without boxing.

``rayTestBatch`` answers with a tuple of per-ray tuples ``(objectUniqueId, linkIndex,
hitFraction, hitPosition, hitNormal)``. Reading the 8640 fractions of a fleet scan through
Python (``np.fromiter`` over ``itemgetter(2)``, the fastest of the pure-Python ways) costs
about 27 ns a ray: some 2 ms of each simulated second of the 8-tank benchmark loop, an
eighth of the testbed's own time there. On CPython the objects' layout is fixed and public
(``Include/cpython/tupleobject.h``, ``floatobject.h``): a tuple's item pointers follow its
``tuple.__basicsize__``-byte head, a float's double is its last field. :func:`read_field` walks that memory in compiled code,
about 8 ns a ray, and gives the same doubles bit for bit.

Its safety rests on what it checks: the interpreter is CPython with the standard object head
(:data:`LAYOUT_OK`, worked out at import from the interpreter's own sizes), the result is a
tuple, and, in the walk itself, each item's type pointer is ``tuple``'s and its length long
enough, and the field's type pointer ``float``'s. From the first item that fails, it reads
through Python instead: the same numbers, slower (or Python's own error). With numba's JIT
disabled (``NUMBA_DISABLE_JIT``), where the walk cannot run, everything is read through
Python.
"""

from __future__ import annotations

import sys
from operator import itemgetter

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

#: Byte offset of a tuple's first item pointer.
_ITEMS = tuple.__basicsize__
#: Byte offset of a float's value.
_FVAL = float.__basicsize__ - 8
#: Byte offsets of an object's type pointer and of a tuple's length (after the reference
#: count, in the object head both share).
_TYPE = 8
_SIZE = 16
#: The addresses of the two type objects, which the walk compares type pointers with.
_TUPLE_TYPE = id(tuple)
_FLOAT_TYPE = id(float)

#: Whether this interpreter lays out tuples and floats as the reader assumes, and the
#: walk is compiled: CPython with the plain object head (reference count, type pointer:
#: 16 bytes; any debug build is left out, though only its trace-refs variant adds head
#: fields), 8-byte pointers, a tuple's length right after the head, a float a head and a
#: double.
LAYOUT_OK = (
    sys.implementation.name == "cpython"
    and not hasattr(sys, "gettotalrefcount")
    and not numba.config.DISABLE_JIT
    and object.__basicsize__ == 16
    and tuple.__itemsize__ == 8
    and _ITEMS == 24
    and _FVAL == 16
)


@intrinsic
def _load_word(typingctx, address):  # pragma: no cover - compiled
    """The 8-byte integer at ``address``."""
    def codegen(context, builder, signature, args):
        return builder.load(builder.inttoptr(args[0], ir.IntType(64).as_pointer()))
    return types.int64(types.int64), codegen


@intrinsic
def _load_double(typingctx, address):  # pragma: no cover - compiled
    """The double at ``address``."""
    def codegen(context, builder, signature, args):
        return builder.load(builder.inttoptr(args[0], ir.DoubleType().as_pointer()))
    return types.float64(types.int64), codegen


@numba.njit(cache=True)
def _walk(address, n, field, tuple_type, float_type, out):  # pragma: no cover - compiled
    """``out[i] = outer[i][field]`` for the ``n`` tuples of the tuple at ``address``.

    Returns the number of items read: ``n``, or the index of the first one that is not a
    tuple (exactly, as ``tuple_type``, the address of ``tuple``) of more than ``field``
    items whose item ``field`` is exactly a float (``float_type``).
    """
    items = address + _ITEMS
    offset = _ITEMS + 8 * field
    for i in range(n):
        inner = _load_word(items + 8 * i)
        if inner == 0 or _load_word(inner + _TYPE) != tuple_type or _load_word(inner + _SIZE) <= field:
            return i
        value = _load_word(inner + offset)
        if _load_word(value + _TYPE) != float_type:
            return i
        out[i] = _load_double(value + _FVAL)
    return n


def read_field(outer: tuple, field: int, out: np.ndarray) -> np.ndarray:
    """Write ``float(outer[i][field])`` into ``out[i]`` for every tuple of ``outer``.

    Parameters
    ----------
    outer : tuple of tuples
        Each inner tuple longer than ``field``, its item ``field`` a float (other items
        are read through Python: any number, or an error).
    field : int, >= 0
    out : (len(outer),) float64, C-contiguous and writable
        Written in place.

    Returns
    -------
    out
    """
    n = len(outer)
    if out.shape != (n,) or out.dtype != np.float64 or not out.flags.c_contiguous or not out.flags.writeable:
        raise ValueError(f"read_field: out is {out.dtype} {out.shape}, expected writable contiguous float64 ({n},)")
    done = 0
    if LAYOUT_OK and type(outer) is tuple and field >= 0:
        done = _walk(id(outer), n, field, _TUPLE_TYPE, _FLOAT_TYPE, out)
    if done < n:
        out[done:] = np.fromiter(map(itemgetter(field), outer[done:]), dtype=float, count=n - done)
    return out
