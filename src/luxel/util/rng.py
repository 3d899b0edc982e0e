"""Counter-based hashing: random numbers as pure functions of integer coordinates.

Nothing here has state. A random number is ``hash_to_float(hash4(seed, pixel, index,
dim))``: the same coordinates always give the same bits, whatever the thread count or the
order in which samples are drawn: determinism depends on nothing but those four.

Integer representation
    Every value is an unsigned 32-bit word carried in a Python ``int`` (pure Python,
    ``NUMBA_DISABLE_JIT=1``) or a Numba ``int64`` (compiled), kept in ``[0, 2^32)`` by
    masking with ``M32`` after every multiply and add. Numba's int64 multiply wraps modulo
    2^64 and Python's never overflows; in both the low 32 bits are the exact unsigned
    32-bit product, so the two builds give the same bits. (numpy ``uint64`` scalars would
    warn on overflow in the pure-Python build, and Numba turns ``uint64 op int64`` into
    float64.) Inputs wider than 32 bits are folded modulo 2^32: pixel indices alias beyond
    2^32 pixels.

Functions
    ``mix32(x)``
        Chris Wellons' *lowbias32* finaliser (hash-prospector, "lowbias32", measured
        avalanche bias 0.17; https://nullprogram.com/blog/2018/07/31/). A bijection of
        32-bit words.
    ``hash_combine(h, v)``
        Folds the word ``v`` into the running hash ``h``.
    ``hash2(a, b)``, ``hash3(a, b, c)``, ``hash4(a, b, c, d)``
        Hashes of 2, 3 and 4 words, folded one at a time into a running hash that starts
        at a constant; each is a bijection in its last argument.
    ``hash_to_float(h)``
        A 32-bit hash to a float in ``[0, 1)`` with a 24-bit mantissa: the value is a
        multiple of 2^-24, exact in float32 and float64, at most ``ONE_MINUS_EPSILON``;
        it is never 1.0, even after a cast to float32.

Example
    >>> from luxel.util.rng import hash4, hash_to_float
    >>> u = hash_to_float(hash4(seed, pixel, index, dim))   # doctest: +SKIP
"""

from __future__ import annotations

from luxel.util.jit import device

__all__ = [
    "M32",
    "ONE_MINUS_EPSILON",
    "mix32",
    "hash_combine",
    "hash2",
    "hash3",
    "hash4",
    "hash_to_float",
]

#: Mask of the low 32 bits.
M32 = 0xFFFFFFFF
#: Largest float32 below 1, 0x1.fffffep-1 = 1 - 2^-24 (pbrt-v4 ``FloatOneMinusEpsilon``);
#: every sample luxel's samplers return is at most this.
ONE_MINUS_EPSILON = 1.0 - 2.0**-24
#: 2^-24, the spacing of the floats ``hash_to_float`` returns.
_INV_2_24 = 2.0**-24
#: floor(2^32 / golden ratio), Knuth's multiplicative-hashing constant; added before
#: mixing so that the all-zero input does not map to the fixed point ``mix32(0) == 0``.
_GOLDEN = 0x9E3779B9
#: Starting value of the running hash: the first 32 fractional bits of pi (Blowfish's
#: P-array). Starting from a constant rather than from ``mix32(a)`` keeps ``hash2(a, b)``
#: asymmetric: ``mix32(a') ^ mix32(b')`` style openings collide for every swapped pair.
_HASH_INIT = 0x243F6A88


@device
def mix32(x):
    """Wellons' lowbias32: a 32-bit to 32-bit bijection with strong avalanche.

    Parameters
    ----------
    x : int
        Word in ``[0, 2^32)`` (higher bits are dropped).

    Returns
    -------
    int
        Hash in ``[0, 2^32)``.
    """
    x &= M32
    x ^= x >> 16
    x = (x * 0x7FEB352D) & M32  # multipliers and shifts: lowbias32, hash-prospector
    x ^= x >> 15
    x = (x * 0x846CA68B) & M32
    x ^= x >> 16
    return x


@device
def hash_combine(h, v):
    """Fold the word ``v`` into the running hash ``h``; both in ``[0, 2^32)``.

    ``v`` is mixed before the xor: with a raw xor, two running hashes that differ by
    ``d`` would map word ``w`` of one onto word ``w ^ d`` of the other, and for small
    ``d`` whole runs of sample indices of two pixels would coincide.
    """
    return mix32(h ^ mix32((v + _GOLDEN) & M32))


@device
def hash2(a, b):
    """Hash of two words, in ``[0, 2^32)``."""
    return hash_combine(hash_combine(_HASH_INIT, a), b)


@device
def hash3(a, b, c):
    """Hash of three words, in ``[0, 2^32)``."""
    return hash_combine(hash2(a, b), c)


@device
def hash4(a, b, c, d):
    """Hash of four words, in ``[0, 2^32)``; e.g. ``(seed, pixel, index, dim)``."""
    return hash_combine(hash3(a, b, c), d)


@device
def hash_to_float(h):
    """Map a 32-bit hash to ``[0, 1)`` using its top 24 bits.

    Parameters
    ----------
    h : int
        Hash in ``[0, 2^32)`` (higher bits are dropped).

    Returns
    -------
    float
        ``floor(h / 2^8) * 2^-24``, in ``[0, 1 - 2^-24]``; exact in float32, so it stays
        below 1 after any cast.
    """
    return ((h & M32) >> 8) * _INV_2_24
