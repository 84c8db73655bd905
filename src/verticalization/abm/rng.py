"""A small counter-free random generator whose whole state is one array.

The compiled step loop draws the per-step noise and the birth growth rates
itself.  Its generator must be reproducible and checkpointable bit for bit,
so it lives in a ``(4,) uint64`` array that the trajectory checkpoint stores:
xoshiro256** (Blackman & Vigna) seeded through splitmix64, with normal
deviates by the Box-Muller transform (one deviate per call; the second is
discarded to keep the state the only memory).
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel

__all__ = ["seed_state", "next_uint64", "uniform", "normal"]

_M64 = (1 << 64) - 1


def seed_state(seed: int) -> np.ndarray:
    """The generator state for an integer seed (splitmix64 expansion)."""
    x = int(seed) & _M64
    out = np.empty(4, dtype=np.uint64)
    for k in range(4):
        x = (x + 0x9E3779B97F4A7C15) & _M64
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
        out[k] = z ^ (z >> 31)
    return out


@kernel
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@kernel
def next_uint64(s):
    """Advance the state ``s`` (4,) uint64 in place; return the next 64-bit word."""
    result = _rotl(s[1] * np.uint64(5), 7) * np.uint64(9)
    t = s[1] << np.uint64(17)
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = _rotl(s[3], 45)
    return result


@kernel
def uniform(s):
    """A uniform deviate in (0, 1) with 53 random bits."""
    return ((next_uint64(s) >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@kernel
def normal(s):
    """A standard normal deviate (Box-Muller)."""
    u1 = uniform(s)
    u2 = uniform(s)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)
