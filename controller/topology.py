"""Who is served: the service topology of ``K`` motors on shared amplifiers (docs/controllers.md, Service topology).

``amplifiers`` is a partition of the motors ``1..K``, e.g. ``((1, 2), (3, 4))``. Every controller sample each
amplifier serves exactly one of its motors; a motor alone on its amplifier is always served.

- A **pattern** is one served motor per amplifier. Patterns are numbered lexicographically by each amplifier's
  served motor, amplifiers in the order listed: pattern 0 serves the first motor of every amplifier. The index
  is the one encoding that travels (commands, recordings, reports, the controller FMU's output).
- The **default successor** hands every amplifier over to its next motor, round robin: for ``((1, 2),)`` the
  alternation of the paper.
- The **switching set** ``S(N, Ns)``: a free pattern at each of the first ``Ns`` steps of the horizon, then the
  default successor (``n_pat ** Ns`` sequences); ``Ns = 0`` continues the default successor from the pattern
  last applied; ``Ns = N`` is every sequence. Rows in a fixed order: the free prefix counts up in pattern index,
  first step most significant, so ties go to the first row.

The C library mirrors this type in ``csrc/topology.h`` (``Topology``, filled by :meth:`Topology.to_c`), and
computes the same switching sets row for row.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Topology", "TopologyError", "TOPO_MAX_MOTORS", "TOPO_MAX_PAT", "partitions"]

TOPO_MAX_MOTORS = 16  # TOPO_MAX_MOTORS in csrc/topology.h
TOPO_MAX_PAT = 64  # TOPO_MAX_PAT: patterns of one topology


class TopologyError(ValueError):
    """A wiring that is not a partition of the plant's motors, or one the C library cannot hold."""


class CTopology(ctypes.Structure):
    """``Topology`` of ``csrc/topology.h``."""

    _fields_ = [
        ("K", ctypes.c_int),
        ("n_amp", ctypes.c_int),
        ("n_pat", ctypes.c_int),
        ("amp_of", ctypes.c_int * TOPO_MAX_MOTORS),
        ("size", ctypes.c_int * TOPO_MAX_MOTORS),
        ("served", ctypes.c_byte * (TOPO_MAX_PAT * TOPO_MAX_MOTORS)),
        ("successor", ctypes.c_int * TOPO_MAX_PAT),
    ]


@dataclass(frozen=True)
class Topology:
    """``K`` motors on the amplifiers ``amplifiers`` (tuples of 1-based motor numbers), validated when built.

    Examples
    --------
    >>> t = Topology(((1, 2), (3, 4)), K=4)
    >>> t.n_pat, t.served(1).astype(int).tolist(), t.successor(1)
    (4, [1, 0, 0, 1], 2)
    """

    amplifiers: tuple[tuple[int, ...], ...]
    K: int

    def __post_init__(self) -> None:
        amps = tuple(tuple(int(m) for m in a) for a in self.amplifiers)
        object.__setattr__(self, "amplifiers", amps)
        if not isinstance(self.K, int) or not 1 <= self.K <= TOPO_MAX_MOTORS:
            raise TopologyError(f"expected 1 to {TOPO_MAX_MOTORS} motors, got {self.K!r}")
        shown = [list(a) for a in amps]
        where = f"{shown} is not a partition of the plant's motors 1..{self.K}"
        if not amps or any(not a for a in amps):
            raise TopologyError(f"{where}: every amplifier needs at least one motor")
        seen: dict[int, int] = {}
        for a in amps:
            for m in a:
                if not 1 <= m <= self.K:
                    raise TopologyError(f"{where}: motor {m} does not exist")
                if m in seen:
                    raise TopologyError(f"{where}: motor {m} is on two amplifiers")
                seen[m] = 1
        missing = [m for m in range(1, self.K + 1) if m not in seen]
        if missing:
            raise TopologyError(f"{where}: motor {missing[0]} is on no amplifier")
        n_pat = int(np.prod([len(a) for a in amps]))
        if n_pat > TOPO_MAX_PAT:
            raise TopologyError(f"{shown} has {n_pat} service patterns; at most {TOPO_MAX_PAT} are supported")

    # -- construction ----------------------------------------------------------
    @classmethod
    def from_sharing(cls, sharing: bool, K: int = 2) -> Topology:
        """``sharing: true`` on a two-motor machine: one amplifier for both; ``false``: one per motor."""
        return cls((tuple(range(1, K + 1)),) if sharing else tuple((m,) for m in range(1, K + 1)), K)

    @classmethod
    def of(cls, amplifiers: Iterable[Sequence[int]], K: int) -> Topology:
        return cls(tuple(tuple(a) for a in amplifiers), K)

    # -- patterns --------------------------------------------------------------
    @property
    def n_amp(self) -> int:
        return len(self.amplifiers)

    @functools.cached_property
    def sizes(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.amplifiers)

    @functools.cached_property
    def amp_of(self) -> tuple[int, ...]:
        """Per motor (0-based), the index of its amplifier."""
        return tuple(next(a for a, motors in enumerate(self.amplifiers) if m in motors) for m in range(1, self.K + 1))

    @functools.cached_property
    def share_sizes(self) -> tuple[int, ...]:
        """Per motor, how many motors its amplifier serves in turn (1 for a motor of its own)."""
        return tuple(self.sizes[a] for a in self.amp_of)

    @functools.cached_property
    def n_pat(self) -> int:
        return int(np.prod(self.sizes))

    @property
    def shares(self) -> bool:
        """Whether some amplifier serves more than one motor (more than one pattern)."""
        return self.n_pat > 1

    @functools.cached_property
    def digits(self) -> np.ndarray:
        """``(n_pat, n_amp)``: per pattern, the position of each amplifier's served motor in its list."""
        out = np.zeros((self.n_pat, self.n_amp), np.int64)
        rest = np.arange(self.n_pat)
        for a in range(self.n_amp - 1, -1, -1):  # the last amplifier is the least significant digit
            out[:, a] = rest % self.sizes[a]
            rest //= self.sizes[a]
        return out

    @functools.cached_property
    def patterns(self) -> np.ndarray:
        """``(n_pat, K)`` int8: 1 where the pattern serves the motor."""
        out = np.zeros((self.n_pat, self.K), np.int8)
        for p in range(self.n_pat):
            for a, d in enumerate(self.digits[p]):
                out[p, self.amplifiers[a][d] - 1] = 1
        out.flags.writeable = False
        return out

    @functools.cached_property
    def successors(self) -> np.ndarray:
        """``(n_pat,)`` int32: the default successor of every pattern (each amplifier to its next motor)."""
        nxt = (self.digits + 1) % np.array(self.sizes)
        out = self._index(nxt).astype(np.int32)
        out.flags.writeable = False
        return out

    def _index(self, digits: np.ndarray) -> np.ndarray:
        idx = np.zeros(digits.shape[:-1], np.int64)
        for a in range(self.n_amp):
            idx = idx * self.sizes[a] + digits[..., a]
        return idx

    def served(self, pattern: int) -> np.ndarray:
        """``(K,)`` booleans: the motors ``pattern`` serves."""
        return self.patterns[pattern].astype(bool)

    def serving(self, pattern: int) -> tuple[int, ...]:
        """The motor (1-based) each amplifier serves in ``pattern``."""
        return tuple(self.amplifiers[a][d] for a, d in enumerate(self.digits[pattern]))

    def successor(self, pattern: int) -> int:
        return int(self.successors[pattern])

    @property
    def first_pattern(self) -> int:
        """The pattern taken to precede sample 0: the one whose successor is pattern 0 (every amplifier at its
        last motor), so that a schedule started from it begins by serving every amplifier's first motor."""
        return int(np.flatnonzero(self.successors == 0)[0])

    # -- switching sets ----------------------------------------------------------
    def switching_set(self, N: int, Ns: int, last: int | None = None) -> np.ndarray:
        """``S(N, Ns)`` after the pattern ``last`` (default: :attr:`first_pattern`), ``(n_pat ** Ns, N)`` int32
        pattern indices in the documented order."""
        if not (isinstance(N, int) and isinstance(Ns, int) and 0 <= Ns <= N and N >= 1):
            raise ValueError(f"need 0 <= Ns <= N and N >= 1, got N = {N}, Ns = {Ns}")
        last = self.first_pattern if last is None else int(last)
        if not 0 <= last < self.n_pat:
            raise ValueError(f"last pattern {last} out of 0..{self.n_pat - 1}")
        rows = self.n_pat**Ns
        out = np.empty((rows, N), np.int32)
        code = np.arange(rows)
        for i in range(Ns - 1, -1, -1):  # the first step is the most significant digit
            out[:, i] = code % self.n_pat
            code //= self.n_pat
        prev = out[:, Ns - 1] if Ns > 0 else np.full(rows, last, np.int32)
        for i in range(Ns, N):
            prev = self.successors[prev]
            out[:, i] = prev
        return out

    def sequence(self, row: int, N: int) -> np.ndarray:
        """Row ``row`` of the full set ``S(N, N)`` without building it: the digits of ``row`` in base ``n_pat``."""
        out = np.empty(N, np.int32)
        for i in range(N - 1, -1, -1):
            out[i] = row % self.n_pat
            row //= self.n_pat
        return out

    def switching_sets(self, N: int, Ns: int) -> list[np.ndarray]:
        """Per previous pattern, its switching set (identical unless ``Ns = 0``)."""
        return [np.ascontiguousarray(self.switching_set(N, Ns, p)) for p in range(self.n_pat)]

    def schedule(self, n: int, start: int = 0) -> np.ndarray:
        """``n`` patterns by the default successor from ``start``: the periodic switching of the LTI."""
        out = np.empty(n, np.int32)
        p = int(start)
        for i in range(n):
            out[i] = p
            p = int(self.successors[p])
        return out

    # -- checks ------------------------------------------------------------------
    @functools.cached_property
    def unserved_masks(self) -> np.ndarray:
        """``(n_pat, K)`` booleans: the motors a pattern leaves unserved (they must be at exactly 0 V)."""
        return self.patterns == 0

    @functools.cached_property
    def _unserved(self) -> tuple[tuple[int, ...], ...]:
        return tuple(tuple(int(m) for m in np.flatnonzero(row)) for row in self.unserved_masks)

    def violation(self, u: np.ndarray, pattern: int | None) -> str | None:
        """Why the command ``u`` breaks the topology, or ``None``: an unserved motor of the declared ``pattern`` not
        at exactly 0 V, or (no pattern declared) an amplifier with two motors under voltage."""
        if pattern is None:
            for a in self.amplifiers:
                live = [m for m in a if u[m - 1] != 0.0]
                if len(live) > 1:
                    return f"amplifier {list(a)} drives motors {live} at once"
            return None
        if not 0 <= pattern < self.n_pat:
            return f"pattern {pattern} does not exist (0..{self.n_pat - 1})"
        for m in self._unserved[pattern]:  # a loop over a few ints: this runs every controller sample
            if u[m] != 0.0:
                return f"motor {m + 1} is unserved in pattern {pattern} but at u{m + 1} = {float(u[m]):g} V"
        return None

    # -- C ----------------------------------------------------------------------
    def to_c(self) -> CTopology:
        """The C mirror (``csrc/topology.h``), filled from this object."""
        t = CTopology()
        t.K, t.n_amp, t.n_pat = self.K, self.n_amp, self.n_pat
        for a, size in enumerate(self.sizes):
            t.size[a] = size
        for m, a in enumerate(self.amp_of):
            t.amp_of[m] = a
        flat = self.patterns.ravel()
        for i, v in enumerate(flat):
            t.served[i] = int(v)
        for p, s in enumerate(self.successors):
            t.successor[p] = int(s)
        return t

    def as_list(self) -> list[list[int]]:
        """The wiring as a scenario writes it, ``[[1, 2], [3, 4]]``."""
        return [list(a) for a in self.amplifiers]

    def __str__(self) -> str:
        return str(self.as_list())


def partitions(K: int, amplifiers: int | Iterable[int] | None = None) -> list[tuple[tuple[int, ...], ...]]:
    """Every wiring of the motors ``1..K``: the set partitions (Bell(K): 2 for two motors, 15 for four), or
    those with ``amplifiers`` amplifiers (a count or several).

    In a fixed order: fewer amplifiers first, then lexicographically; motors in each amplifier ascending, the
    amplifiers by their first motor.

    Examples
    --------
    >>> partitions(3)
    [((1, 2, 3),), ((1,), (2, 3)), ((1, 2), (3,)), ((1, 3), (2,)), ((1,), (2,), (3,))]
    >>> len(partitions(4)), len(partitions(4, 2))
    (15, 7)
    """
    if not isinstance(K, int) or not 1 <= K <= TOPO_MAX_MOTORS:
        raise TopologyError(f"expected 1 to {TOPO_MAX_MOTORS} motors, got {K!r}")
    counts = None if amplifiers is None else {amplifiers} if isinstance(amplifiers, int) else set(amplifiers)
    if counts is not None and not all(isinstance(m, int) and 1 <= m <= K for m in counts):
        raise TopologyError(f"amplifiers: expected counts in 1..{K}, got {sorted(counts, key=str)}")

    def grow(m: int, blocks: list[list[int]]):
        if m > K:
            yield tuple(tuple(b) for b in blocks)
            return
        for b in blocks:  # motor m joins an amplifier already there
            b.append(m)
            yield from grow(m + 1, blocks)
            b.pop()
        blocks.append([m])  # or gets one of its own
        yield from grow(m + 1, blocks)
        blocks.pop()

    out = [p for p in grow(1, []) if counts is None or len(p) in counts]
    return sorted(out, key=lambda p: (len(p), p))
