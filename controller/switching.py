"""Switching sets ``S(N, Ns, last_sigma)`` (docs/controllers.md, paper Table 1).

``sigma = 1``: the amplifier serves motor 1 (``u2 = 0``); ``0``: motor 2.

- ``0 < Ns < N``: free choice of the first ``Ns`` entries, then strict
  alternation starting with the complement of ``sigma_{k+Ns-1}``
  (``2**Ns`` sequences; for ``N = 10, Ns = 3`` the paper's Table 1).
- ``Ns = 0``: one sequence, continuing the alternation from the last
  applied sigma (``[1 - last, last, 1 - last, ...]``).
- ``Ns = N``: all ``2**N`` sequences (the exact MIQP).

Fixed order (ties go to the first): the free prefix counts down in binary
with ``sigma_k`` as the most significant bit, so the first sequence starts
``1, 1, 1, ...`` (serve motor 1) and the last ``0, 0, 0, ...``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["switching_set", "alternation"]


def alternation(first: int, length: int) -> np.ndarray:
    """``[first, 1 - first, first, ...]`` of ``length`` entries."""
    return (np.arange(length) + first) % 2 if first == 0 else 1 - np.arange(length) % 2


def switching_set(N: int, Ns: int, last_sigma: int = 0) -> np.ndarray:
    """The admissible sequences, shape ``(2**Ns, N)``, dtype int8, in the documented order."""
    if not 0 <= Ns <= N:
        raise ValueError(f"need 0 <= Ns <= N, got N = {N}, Ns = {Ns}")
    if last_sigma not in (0, 1):
        raise ValueError(f"last_sigma must be 0 or 1, got {last_sigma!r}")
    if Ns == 0:
        return alternation(1 - last_sigma, N).astype(np.int8)[None, :]
    count = 2**Ns
    codes = np.arange(count - 1, -1, -1)
    prefix = (codes[:, None] >> np.arange(Ns - 1, -1, -1)[None, :]) & 1
    out = np.empty((count, N), dtype=np.int8)
    out[:, :Ns] = prefix
    for r in range(count):
        out[r, Ns:] = alternation(1 - int(prefix[r, -1]), N - Ns)
    return out
