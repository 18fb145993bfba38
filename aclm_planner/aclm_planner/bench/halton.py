"""Halton low-discrepancy sequence (radical inverse in prime bases), exact and vectorised.

The Halton point of index ``i`` (``i >= 0``) in bases ``(b_1, ..., b_d)`` is
``(phi_b1(i), ..., phi_bd(i))`` with the radical inverse ``phi_b(i) = sum_k a_k b^-(k+1)``
for the base-``b`` digits ``a_k`` of ``i``. Index 0 is the origin, which is why benchmark
protocols skip it. Points lie in ``[0, 1)^d``; the same index always gives the same point,
so a campaign is reproduced exactly from its start index.

>>> halton(4, (2, 3), start_index=1).round(4).tolist()
[[0.5, 0.3333], [0.25, 0.6667], [0.75, 0.1111], [0.125, 0.4444]]
"""
from __future__ import annotations

import numpy as np

__all__ = ["radical_inverse", "halton", "PRIME_BASES"]

#: The first primes, the usual Halton bases (dimension d uses the first d).
PRIME_BASES: tuple[int, ...] = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29)


def radical_inverse(indices: np.ndarray | int, base: int) -> np.ndarray:
    """Van der Corput radical inverse ``phi_base(i)`` of non-negative integer ``indices``.

    Parameters
    ----------
    indices : int or integer array (N,), >= 0
    base : int >= 2

    Returns
    -------
    ndarray (N,) float64 in [0, 1) (shape of ``indices``; 0-d for a scalar).

    >>> radical_inverse(np.arange(5), 2).tolist()
    [0.0, 0.5, 0.25, 0.75, 0.125]
    """
    if base < 2:
        raise ValueError(f"Halton base must be >= 2, got {base}")
    n = np.array(indices, dtype=np.int64, copy=True)
    if np.any(n < 0):
        raise ValueError("Halton indices must be non-negative")
    result = np.zeros(n.shape, dtype=np.float64)
    scale = 1.0 / base
    while np.any(n > 0):
        n, digit = np.divmod(n, base)
        result += digit * scale
        scale /= base
    return result


def halton(n_points: int, bases: tuple[int, ...] = (2, 3, 5, 7), start_index: int = 1) -> np.ndarray:
    """``n_points`` consecutive Halton points from ``start_index`` on.

    Parameters
    ----------
    n_points : number of points (>= 0).
    bases : one (prime) base per dimension; pairwise coprime for low discrepancy.
    start_index : index of the first point; 1 skips the origin.

    Returns
    -------
    ndarray (n_points, len(bases)) float64 in [0, 1).
    """
    if n_points < 0:
        raise ValueError(f"n_points must be >= 0, got {n_points}")
    if start_index < 0:
        raise ValueError(f"start_index must be >= 0, got {start_index}")
    idx = np.arange(start_index, start_index + n_points, dtype=np.int64)
    out = np.empty((n_points, len(bases)), dtype=np.float64)
    for j, b in enumerate(bases):
        out[:, j] = radical_inverse(idx, int(b))
    return out
