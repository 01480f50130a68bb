"""Orienteering search on a distance matrix: the sequence engine of ``method="lookahead"``.

The problem: index 0 is the base, indices ``1 .. n-1`` are targets with a
prize; a *tour* is a list ``[0, i1, ..., ik, 0]`` (``[0, i1, ..., ik, e]``
when the flight lands at index ``e``: ``solve(..., end=e)``; every move keeps
both ends in place) of distinct targets whose
cost (the sum of ``D`` over its legs) is at most ``lim``; its value is the sum
of the prizes of its targets. ``D`` must be symmetric with the triangle
inequality (a shortest-path closure); a missing leg is any value above ``lim``.

:func:`solve` runs an iterated local search:

* **local search** until nothing improves: tour shortening by 2-opt and
  or-opt (segments of 1-3 targets moved, either way round, best move
  first), greedy insertion of the target with the best
  ``prize / extra cost ** power`` at its cheapest position while it fits, and
  1-1 swaps (a target out, an unvisited one in at its best position: more
  prize, or the same prize for less cost). A shorter tour frees cost, so
  insertion runs again after every shortening.
* **perturbation**: remove a random run of consecutive targets, or random
  targets, or the targets that cost the most per prize; repair without them,
  then with them.
* **acceptance**: record-to-record (walk on from any tour within
  ``deviation`` of the best value); back to the best tour after ``restart``
  rounds without a new best.

The moves are evaluated on arrays: a symmetric ``D`` is gathered once per
move (its rows serve both legs), the swap evaluates only the candidates whose
lower bound (cheapest edge, or in place) fits, the insertion keeps each
candidate's cheapest edge up to date without an (edges x candidates) matrix,
and tours a move left unchanged are remembered, so meeting one again costs
nothing; none of this changes a tour.

Everything random is drawn from ``numpy.random.default_rng(seed)``; ties go to
the smallest position / index (``argmin`` / ``argmax`` take the first), so the
same input gives the same tour.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["solve"]

EPS = 1e-9
#: Exponents of the extra cost in the insertion score ``prize / extra ** power``.
POWERS = (0.5, 1.0, 1.5, 2.0, 3.0)
#: Most tours each of the search's sets of known fixed points holds.
_KNOWN = 2_000


class _Search:
    def __init__(
        self,
        D: np.ndarray,
        prize: np.ndarray,
        lim: float,
        seed: int,
        stop: Callable[[], bool] | None = None,
    ) -> None:
        self.stop = stop or _never
        self.D = D
        self.P = prize
        self.lim = lim
        self.n = len(prize)
        self.rng = np.random.default_rng(seed)
        self._tri: dict[int, np.ndarray] = {}
        self.sym = bool(np.array_equal(D, D.T))  # D[j, i] is D[i, j]: one gather, not two
        # tours (their bytes) known to be left as they are by shorten, by insert (nothing
        # fits: no draws either) and by swap; the rounds meet the same tours again and again
        self._short: set[bytes] = set()
        self._full: set[bytes] = set()
        self._noswap: set[bytes] = set()

    # ------------------------------------------------------------ basics
    def cost(self, t: np.ndarray) -> float:
        return float(self.D[t[:-1], t[1:]].sum())

    def value(self, t: np.ndarray) -> float:
        return float(self.P[t[1:-1]].sum())

    def key(self, t: np.ndarray) -> tuple[float, float]:
        return (self.value(t), self.cost(t))

    def _mask(self, m: int) -> np.ndarray:
        got = self._tri.get(m)
        if got is None:
            got = np.tril(np.ones((m, m), dtype=bool), 1)
            self._tri[m] = got
        return got

    def _band(self, m: int, size: int) -> np.ndarray:
        """Flat indices of an ``(m - size, m)`` array's ``[r, k]``, ``r <= k <= r + size``."""
        key = -(m * 4 + size)
        got = self._tri.get(key)
        if got is None:
            r = np.repeat(np.arange(m - size), size + 1)
            k = r + np.tile(np.arange(size + 1), m - size)
            got = (r * m + k)[k < m]
            self._tri[key] = got
        return got

    # ------------------------------------------------------------ shortening
    def two_opt(self, t: np.ndarray) -> tuple[np.ndarray, bool]:
        """Best-improvement 2-opt until no reversal shortens the tour."""
        D = self.D
        changed = False
        while True:
            m = len(t) - 1
            if m < 3:
                return t, changed
            T = _sub(D, t, t)  # T[i, j] = D[t[i], t[j]]: one gather, then views
            L = np.diagonal(T, 1)
            X = T[:m, :m] + T[1:, 1:]
            X -= L[:, None]
            X -= L[None, :]
            X[self._mask(m)] = 0.0
            idx = int(np.argmin(X))
            if X.flat[idx] >= -EPS:
                return t, changed
            k, j = divmod(idx, m)
            t = t.copy()
            t[k + 1 : j + 1] = t[k + 1 : j + 1][::-1]
            changed = True

    def or_opt(self, t: np.ndarray) -> tuple[np.ndarray, bool]:
        """Apply the best move of a run of 1-3 targets (either way round), if it shortens."""
        D = self.D
        n = len(t)
        T = _sub(D, t, t)  # T[i, j] = D[t[i], t[j]]: one gather, then views
        TT = T if self.sym else T.T  # T[j, i] (T itself when D is symmetric: contiguous)
        Ledge = np.diagonal(T, 1)
        m = n - 1
        best: tuple[float, tuple[int, int, int, bool] | None] = (-EPS, None)
        for size in (1, 2, 3):
            if len(t) - 2 < size + 1:
                break
            idx = np.arange(1, len(t) - size)
            s0, s1 = t[idx], t[idx + size - 1]
            p, q = t[idx - 1], t[idx + size]
            gain = D[p, s0] + D[s1, q] - D[p, q]
            # [r, k]: the run idx[r] .. idx[r] + size - 1 between t[k] and t[k + 1]
            both = TT[1 : n - size, :m] + T[size : n - 1, 1:]  # forwards
            np.minimum(both, TT[size : n - 1, :m] + T[1 : n - size, 1:], out=both)
            both -= Ledge[None, :]
            both -= gain[:, None]
            both.flat[self._band(m, size)] = np.inf  # k in [idx - 1, idx + size - 1]
            j = int(np.argmin(both))
            if both.flat[j] < best[0]:
                r, k = divmod(j, m)
                i = int(idx[r])
                fwd = TT[1 + r, k] + T[size + r, 1 + k]
                rev = TT[size + r, k] + T[1 + r, 1 + k]
                reverse = bool(rev < fwd - EPS)
                best = (float(both.flat[j]), (i, size, k, reverse))
        if best[1] is None:
            return t, False
        i, size, k, reverse = best[1]
        seg = t[i : i + size]
        if reverse:
            seg = seg[::-1]
        rest = np.concatenate([t[:i], t[i + size :]])
        at = k + 1 if k < i - 1 else k - size + 1
        return np.concatenate([rest[:at], seg, rest[at:]]), True

    def shorten(self, t: np.ndarray) -> np.ndarray:
        if t.tobytes() in self._short:
            return t
        while True:
            t, _ = self.two_opt(t)
            t, moved = self.or_opt(t)
            if not moved:
                _remember(self._short, t)
                return t

    # ------------------------------------------------------------ insertion
    def insert(
        self,
        t: np.ndarray,
        power: float,
        *,
        banned: np.ndarray | None = None,
        noise: float = 0.0,
    ) -> np.ndarray:
        """Insert targets by ``prize / extra ** power`` (noisy when asked) while they fit."""
        if t.tobytes() in self._full:
            return t
        D, P = self.D, self.P
        cost = self.cost(t)
        free = np.ones(self.n, dtype=bool)
        free[t] = False
        free &= P > 0
        if banned is not None:
            free[banned] = False
        C = np.flatnonzero(free)
        if not C.size:
            return t
        # each candidate's first cheapest edge and its extra cost there, kept up to date
        # edge by edge (an insertion replaces one edge by two); the inserted candidates stay
        # in place, dead, so the living keep their order (the same ties and draws)
        k, d = _cheapest(D, t, C, self.sym)
        if banned is None and not (cost + d <= self.lim).any():
            _remember(self._full, t)
            return t
        PC = P[C]
        alive = np.ones(C.size, dtype=bool)
        left = C.size
        while left:
            ok = alive & (cost + d <= self.lim)
            if not ok.any():
                break
            score = PC / np.maximum(d, 1e-6) ** power
            if noise:
                score[alive] *= self.rng.uniform(1.0, 1.0 + noise, size=left)
            score[~ok] = -np.inf
            j = int(np.argmax(score))
            e = int(k[j])
            x = C[j]
            t = np.concatenate([t[: e + 1], C[j : j + 1], t[e + 1 :]])
            cost += float(d[j])
            alive[j] = False
            left -= 1
            if not left:
                break
            u, w = t[e], t[e + 2]  # edge e (u, w) became (u, x), (x, w)
            new0 = D[u, C] + D[C, x] - D[u, x]
            new1 = D[x, C] + D[C, w] - D[x, w]
            lost = (k == e) & alive  # their cheapest edge is gone: search the tour again
            later = k > e
            k[later] += 1
            mine = np.minimum(new0, new1)
            which = np.where(new0 <= new1, e, e + 1)
            # an earlier best keeps ties; a later one loses them to the new edges
            take = np.where(later, mine <= d, mine < d) & ~lost
            k = np.where(take, which, k)
            d = np.where(take, mine, d)
            if lost.any():
                li = np.flatnonzero(lost)
                k[li], d[li] = _cheapest(D, t, C[li], self.sym)
        return t

    # ------------------------------------------------------------ swap
    def swap(self, t: np.ndarray) -> tuple[np.ndarray, bool]:
        """Best 1-1 exchange: more prize (then less cost), or the same prize for less cost."""
        if t.tobytes() in self._noswap:
            return t, False
        t, moved = self._swap(t)
        if not moved:
            _remember(self._noswap, t)
        return t, moved

    def _swap(self, t: np.ndarray) -> tuple[np.ndarray, bool]:
        D, P = self.D, self.P
        m = len(t) - 1
        if m < 2:
            return t, False
        free = np.ones(self.n, dtype=bool)
        free[t] = False
        free &= P > 0
        C = np.flatnonzero(free)
        if not C.size:
            return t, False
        cost = self.cost(t)
        a, b = t[:-1], t[1:]
        TC = _sub(D, t, C)  # D[t[i], C[c]]
        CT = TC if self.sym else _sub(D, C, t).T  # D[C[c], t[i]]
        ins = TC[:-1] + CT[1:] - D[a, b][:, None]  # (m, u)
        pos = np.arange(1, m)  # positions of the targets
        x, p, q = t[pos], t[pos - 1], t[pos + 1]
        saving = D[p, x] + D[x, q] - D[p, q]  # (k,)
        # no insertion elsewhere costs less than the cheapest edge: a candidate whose
        # bound fits nowhere has no move that fits. First a coarse test by column minima
        # (with room for rounding), then the bound with the same rounding as ``delta``'s
        v0 = ins.min(axis=0)
        room = self.lim - cost + 1e-9 * (1.0 + abs(self.lim))
        X = TC[: m - 1] + CT[2:]
        X -= (D[p, q] + saving)[:, None]
        near = np.fmin.reduce(X, axis=0) <= room
        near |= v0 - saving.max() <= room
        cand = np.flatnonzero(near)
        if not cand.size:
            return t, False
        in_place = TC[: m - 1, cand] + CT[2:, cand] - D[p, q][:, None]
        low = np.minimum(in_place, v0[cand]) - saving[:, None]
        ok = (cost + low <= self.lim).any(axis=0)
        if not ok.any():
            return t, False
        keep = cand[ok]
        C, ins, in_place = C[keep], ins[:, keep], in_place[:, ok]
        top = min(3, m)
        order, vals = _smallest(ins, top)  # the best edges per candidate, in stable order
        # best insertion not on the two edges (r, r + 1) that touch the target of row r:
        # the best edge's value except in the (at most) two rows where that edge is one of them
        k = len(pos)
        best_other = np.broadcast_to(vals[0], (k, C.size)).copy()
        cols = np.arange(C.size)
        for rows in (order[0], order[0] - 1):
            inside = (rows >= 0) & (rows < k)
            r, c = rows[inside], cols[inside]
            got = np.full(r.size, np.inf)
            for rank in range(top - 1, 0, -1):
                e = order[rank][c]
                got = np.where((e != r) & (e != r + 1), vals[rank][c], got)
            best_other[r, c] = got
        use_place = in_place <= best_other
        delta = np.minimum(in_place, best_other) - saving[:, None]
        gain = P[C][None, :] - P[x][:, None]
        fits = cost + delta <= self.lim
        good = fits & ((gain > EPS) | ((gain > -EPS) & (delta < -EPS)))
        if not good.any():
            return t, False
        best_gain = np.max(np.where(good, gain, -np.inf))
        score = np.where(good & (gain >= best_gain - EPS), -delta, -np.inf)
        j = int(np.argmax(score))
        r, c = divmod(j, C.size)
        i, new = int(pos[r]), int(C[c])
        if use_place[r, c]:
            t = t.copy()
            t[i] = new
            return t, True
        rest = np.concatenate([t[:i], t[i + 1 :]])
        e = None
        for rr in range(top):
            cand = int(order[rr, c])
            if cand != i - 1 and cand != i:
                e = cand
                break
        assert e is not None
        at = e + 1 if e < i - 1 else e
        return np.concatenate([rest[:at], [new], rest[at:]]), True

    # ------------------------------------------------------------ local search
    def local(self, t: np.ndarray, power: float, noise: float = 0.0) -> np.ndarray:
        best = self.key(t)
        while True:
            t = self.shorten(t)
            t = self.insert(t, power, noise=noise)
            t = self.shorten(t)
            t = self.insert(t, power, noise=noise)
            while True:
                t, moved = self.swap(t)
                if not moved:
                    break
            k = self.key(t)
            if not _better(k, best) or self.stop():
                return t
            best = k

    def perturb(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rng = self.rng
        k = len(t) - 2
        if k < 1:
            return t, np.zeros(0, dtype=np.int64)
        size = int(rng.integers(1, max(2, min(k, max(3, k // 4)) + 1)))
        mode = int(rng.integers(0, 3))
        if mode == 0:  # a run of consecutive targets
            at = int(rng.integers(1, k - size + 2))
            drop = np.arange(at, at + size)
        elif mode == 1:  # random targets
            drop = 1 + rng.choice(k, size=size, replace=False)
        else:  # the targets that cost the most per prize (noisy)
            D, P = self.D, self.P
            pos = np.arange(1, k + 1)
            x, p, q = t[pos], t[pos - 1], t[pos + 1]
            saving = D[p, x] + D[x, q] - D[p, q]
            worth = P[x] / np.maximum(saving, 1e-6) * rng.uniform(0.5, 1.5, size=k)
            drop = pos[np.argsort(worth, kind="stable")[:size]]
        removed = t[drop]
        keep = np.ones(len(t), dtype=bool)
        keep[drop] = False
        return t[keep], removed


def _sub(D: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """``D[np.ix_(rows, cols)]``, by two takes (the same entries, about 3 x faster)."""
    return D.take(rows, axis=0).take(cols, axis=1)


def _remember(known: set[bytes], t: np.ndarray) -> None:
    """Add ``t`` to a set of known tours (emptied first once it holds ``_KNOWN``)."""
    if len(known) >= _KNOWN:
        known.clear()
    known.add(t.tobytes())


def _cheapest(
    D: np.ndarray, t: np.ndarray, C: np.ndarray, sym: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Each of ``C``'s first cheapest edge of tour ``t`` and the extra cost of it there.

    ``sym``: ``D`` is symmetric, so the rows of ``C`` hold both of its legs (one
    gather of contiguous rows, and the edges along them).
    """
    a, b = t[:-1], t[1:]
    if sym:
        R = _sub(D, C, t)  # R[c, i] = D[C[c], t[i]] = D[t[i], C[c]]
        ins = R[:, :-1] + R[:, 1:]
        ins -= D[a, b][None, :]
        k = np.argmin(ins, axis=1)
        return k, ins[np.arange(C.size), k]
    ins = D[a[:, None], C[None, :]] + D[C[None, :], b[:, None]] - D[a, b][:, None]
    k = np.argmin(ins, axis=0)
    return k, ins[k, np.arange(C.size)]


def _smallest(X: np.ndarray, top: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the ``top`` smallest entries of each column of ``X`` and their values.

    The order of a stable argsort (ties: the smaller row first), by ``top``
    argmin passes instead of a sort when every entry is finite.
    """
    if not np.isfinite(X).all():
        order = np.argsort(X, axis=0, kind="stable")[:top]
        return order, np.take_along_axis(X, order, axis=0)
    cols = np.arange(X.shape[1])
    W = X.copy()
    order = np.empty((top, X.shape[1]), dtype=np.int64)
    vals = np.empty((top, X.shape[1]))
    for r in range(top):
        e = np.argmin(W, axis=0)
        order[r], vals[r] = e, W[e, cols]
        W[e, cols] = np.inf
    return order, vals


def _never() -> bool:
    return False


def _better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """(value, cost): higher value, then lower cost."""
    return a[0] > b[0] + EPS or (abs(a[0] - b[0]) <= EPS and a[1] < b[1] - EPS)


def solve(
    D: np.ndarray,
    prize: np.ndarray,
    lim: float,
    *,
    starts: Sequence[Sequence[int]] = (),
    iterations: int = 1000,
    seed: int = 0,
    deviation: float = 0.02,
    restart: int = 200,
    temperature: float = 0.0,
    patience: int | None = None,
    stop: Callable[[], bool] | None = None,
    end: int = 0,
    work: float = math.inf,
) -> list[int]:
    """The best tour the iterated local search finds.

    Parameters
    ----------
    D
        ``(n, n)`` symmetric leg costs (index 0 = the base).
    prize
        ``(n,)`` prizes (``prize[0]`` is ignored).
    lim
        Most cost a tour may have.
    starts
        Feasible tours to start from (besides the empty tour ``[0, 0]``).
    iterations
        Perturbation rounds.
    seed
        Seed of the random draws.
    deviation
        Record-to-record acceptance: walk on from tours whose value is within
        this fraction of the best.
    restart
        Go back to the best tour after this many rounds without a new best.
    temperature
        If > 0, simulated-annealing acceptance instead of record-to-record:
        a worse tour is accepted with probability ``exp(-loss / T)``, ``T``
        falling from ``temperature`` times the mean prize to 1 % of it.
    patience
        Stop after this many rounds without a new best (default
        ``max(100, min(iterations, 15 * n))``); the search also stops once
        every prize is collected.
    stop
        Called between rounds (and local-search passes); once it returns True
        the search ends with the best tour so far (a deadline; ``None``: never).
    end
        The index the tour ends at (default 0: a closed tour); its prize is
        not counted (it is in every tour).
    work
        Stop once the rounds' summed squared tour length (what a round's
        2-opt and or-opt passes cost) exceeds this (default: no cap), so
        that long tours get fewer rounds.

    Returns
    -------
    list of int
        ``[0, ..., 0]`` (``[0, ..., end]``).

    Examples
    --------
    >>> D = np.array([[0, 2, 2, 9], [2, 0, 1, 9], [2, 1, 0, 9], [9, 9, 9, 0]], float)
    >>> solve(D, np.array([0.0, 1, 1, 5]), 18, iterations=5)
    [0, 3, 0]
    >>> solve(D, np.array([0.0, 1, 1, 5]), 6, iterations=5)
    [0, 2, 1, 0]
    >>> solve(D, np.array([0.0, 1, 1, 5]), 3, iterations=5, end=1)
    [0, 2, 1]
    """
    D = np.asarray(D, dtype=float)
    P = np.asarray(prize, dtype=float).copy()
    P[0] = 0.0
    P[end] = 0.0
    s = _Search(D, P, lim, seed, stop)
    rng = s.rng
    tours = [np.array([0, end], dtype=np.int64)]
    for st in starts:
        t = np.asarray(st, dtype=np.int64)
        if len(t) >= 2 and t[0] == 0 and t[-1] == end and s.cost(t) <= lim:
            tours.append(t)
    best, best_key = tours[0], s.key(tours[0])
    for t in tours:
        for power in (1.0, 2.0) if len(t) == 2 else (1.0,):
            u = s.local(t, power)
            k = s.key(u)
            if _better(k, best_key):
                best, best_key = u, k
    cur, cur_key = best, best_key
    stale = 0
    pos = P[P > 0]
    temp0 = temperature * float(pos.mean()) if pos.size else 0.0
    total = float(P[1:].sum())
    if patience is None:
        patience = max(100, min(iterations, 15 * len(P)))
    spent = 0.0
    for it in range(iterations):
        if best_key[0] >= total - EPS or len(cur) <= 2 or stale >= patience or s.stop():
            break  # everything collected, nothing to perturb, or no progress for long
        if spent > work:
            break
        spent += float(len(cur)) ** 2
        trial, removed = s.perturb(cur)
        power = float(POWERS[int(rng.integers(0, len(POWERS)))])
        noise = float(rng.choice((0.0, 0.2, 0.5)))
        trial = s.shorten(trial)
        trial = s.insert(trial, power, banned=removed, noise=noise)
        trial = s.local(trial, power, noise)
        k = s.key(trial)
        stale += 1
        if _better(k, best_key):
            best, best_key, stale = trial, k, 0
        if temp0 > 0:
            temp = temp0 * (0.01 ** (it / max(1, iterations)))
            drop = cur_key[0] - k[0]
            if drop <= EPS or rng.random() < np.exp(-drop / temp):
                cur, cur_key = trial, k
        elif k[0] >= best_key[0] * (1.0 - deviation) - EPS:
            cur, cur_key = trial, k
        if stale and stale % restart == 0:
            cur, cur_key = best, best_key
    return [int(v) for v in best]
