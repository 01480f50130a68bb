"""Team orienteering search on a distance matrix: the shared pool of ``plan_fleet``'s ``lookahead``.

The problem: ``m`` routes, route ``k`` a list ``[b_k, i1, ..., ij, e_k]`` of
matrix indices from its base ``b_k`` to its end ``e_k`` whose cost (the sum
of ``D`` over its legs) is at most ``lims[k]``; the targets of all routes are
distinct (a target in no route is in the *pool*) and never a base or an end;
the team's value is the sum of the prizes of the targets. ``D`` must be
symmetric (the shortest-path closure of an undirected graph). Routes are
compared by the key (value, −total cost).

:func:`solve_team` runs an iterated local search over the whole team:

* **local search** until the key stops improving: per route 2-opt and
  or-opt shortening (segments of 1–3 targets, either way round); moves
  between routes that shorten the team — *relocate* (a target to another
  route), *exchange* (two targets of two routes swap places) and *cross*
  (two routes exchange their tails, each keeping its own end); insertion from
  the shared pool into whichever route takes the target best
  (``prize / extra cost ** power``) while any fits; 1-1 swaps of a route's
  target for a pool target worth more.
* **perturbation**: a run of consecutive targets of one route, random targets
  of any route, or the targets that cost the most per prize go back to the
  pool; the repair inserts the others first, then them.
* **acceptance**: record-to-record (walk on from a team within ``deviation``
  of the best value), back to the best team after ``restart`` rounds without
  a new best; stop after ``patience`` rounds without one.

Ties go to the smallest route / position / index (``argmin`` takes the
first); every random draw comes from ``numpy.random.default_rng(seed)``, so
the same input gives the same routes.

:func:`team_walks` runs it on a graph: the shortest-path closure of the
valuable nodes that some vehicle can reach (dense undirected graphs, where a
leg is mostly one edge and collects nothing on the way), started from the
targets of the given walks, and turns the routes back into walks (a leg is a
shortest path). On grids :mod:`covplan._fleet_grid` runs it on the closure
of a candidate set instead.

May import: `_types`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import networkx as nx
import numpy as np
from scipy.sparse.csgraph import csgraph_from_dense, shortest_path

from covplan._types import Node

__all__ = ["solve_team", "start_routes", "team_walks"]

EPS = 1e-9
#: Exponents of the extra cost in the insertion score ``prize / extra ** power``.
POWERS = (0.5, 1.0, 1.5, 2.0, 3.0)


def _better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """(value, −cost): more value, then less cost."""
    return a[0] > b[0] + EPS or (abs(a[0] - b[0]) <= EPS and a[1] > b[1] + EPS)


class _Team:
    def __init__(self, D: np.ndarray, P: np.ndarray, lims: np.ndarray, cands: np.ndarray) -> None:
        self.D = D
        self.P = P
        self.lims = lims
        self.cands = cands  # the indices that may be targets

    # ------------------------------------------------------------ basics
    def cost(self, t: np.ndarray) -> float:
        return float(self.D[t[:-1], t[1:]].sum())

    def fits(self, k: int, c: float) -> bool:
        return c <= self.lims[k] * (1.0 + 1e-12)

    def key(self, routes: list[np.ndarray]) -> tuple[float, float]:
        value = float(sum(self.P[t[1:-1]].sum() for t in routes))
        return value, -float(sum(self.cost(t) for t in routes))

    def pool(self, routes: list[np.ndarray]) -> np.ndarray:
        used = np.zeros(len(self.P), dtype=bool)
        for t in routes:
            used[t[1:-1]] = True
        return self.cands[~used[self.cands]]

    # ------------------------------------------------------------ one route shorter
    def two_opt(self, t: np.ndarray) -> np.ndarray:
        D = self.D
        while len(t) >= 4:
            a, b = t[:-1], t[1:]
            delta = D[a[:, None], a[None, :]] + D[b[:, None], b[None, :]]
            delta -= D[a, b][:, None] + D[a, b][None, :]
            delta[np.tril_indices(len(a), 0)] = 0.0
            p, q = np.unravel_index(int(np.argmin(delta)), delta.shape)
            if delta[p, q] >= -EPS:
                break
            t = np.concatenate([t[: p + 1], t[p + 1 : q + 1][::-1], t[q + 1 :]])
        return t

    def or_opt(self, t: np.ndarray) -> np.ndarray:
        """Move a segment of 1-3 targets (either way round) where it costs less; best move first."""
        D = self.D
        while True:
            n = len(t) - 2
            best = (EPS, 0, 0, 0, False)
            a, b = t[:-1], t[1:]  # edge j = (t[j], t[j + 1])
            edge = D[a, b]
            for s in (1, 2, 3):
                if n < s:
                    break
                i = np.arange(1, n - s + 2)  # the segment t[i : i + s]
                first, last = t[i], t[i + s - 1]
                saving = D[t[i - 1], first] + D[last, t[i + s]] - D[t[i - 1], t[i + s]]
                fwd = D[a[None, :], first[:, None]] + D[last[:, None], b[None, :]] - edge[None, :]
                rev = D[a[None, :], last[:, None]] + D[first[:, None], b[None, :]] - edge[None, :]
                j = np.arange(len(a))[None, :]
                near = (j >= i[:, None] - 1) & (j <= i[:, None] + s - 1)  # edges at the segment
                extra = np.where(near, np.inf, np.minimum(fwd, rev))
                gain = saving[:, None] - extra
                r, c = np.unravel_index(int(np.argmax(gain)), gain.shape)
                if gain[r, c] > best[0]:
                    best = (float(gain[r, c]), int(i[r]), s, int(c), bool(rev[r, c] < fwd[r, c]))
            if best[0] <= EPS:
                return t
            _, i, s, j, flip = best
            piece = t[i : i + s][::-1] if flip else t[i : i + s]
            if j < i - 1:
                t = np.concatenate([t[: j + 1], piece, t[j + 1 : i], t[i + s :]])
            else:
                t = np.concatenate([t[:i], t[i + s : j + 1], piece, t[j + 1 :]])

    def shorten(self, t: np.ndarray) -> np.ndarray:
        while True:
            before = self.cost(t)
            t = self.or_opt(self.two_opt(t))
            if self.cost(t) >= before - EPS:
                return t

    # ------------------------------------------------------------ between routes
    def _removal(self, t: np.ndarray) -> np.ndarray:
        """Cost saved by removing each target of ``t`` (positions 1..n)."""
        D = self.D
        return D[t[:-2], t[1:-1]] + D[t[1:-1], t[2:]] - D[t[:-2], t[2:]]

    def relocate(self, routes: list[np.ndarray]) -> bool:
        """A target to another route where it costs less than it saves; the best such move."""
        D = self.D
        costs = [self.cost(t) for t in routes]
        best = (EPS, -1, -1, -1, -1)
        for a, ta in enumerate(routes):
            if len(ta) <= 2:
                continue
            save = self._removal(ta)
            for b, tb in enumerate(routes):
                if a == b:
                    continue
                u, v = tb[:-1], tb[1:]
                extra = D[u[:, None], ta[None, 1:-1]] + D[ta[None, 1:-1], v[:, None]]
                extra -= D[u, v][:, None]
                ok = costs[b] + extra <= self.lims[b] * (1.0 + 1e-12)
                gain = np.where(ok, save[None, :] - extra, -np.inf)
                p, i = np.unravel_index(int(np.argmax(gain)), gain.shape)
                if gain[p, i] > best[0] + EPS:
                    best = (float(gain[p, i]), a, int(i) + 1, b, int(p))
        if best[1] < 0:
            return False
        _, a, i, b, p = best
        x = routes[a][i]
        routes[a] = np.delete(routes[a], i)
        routes[b] = np.insert(routes[b], p + 1, x)
        return True

    def exchange(self, routes: list[np.ndarray]) -> bool:
        """Two targets of two routes swap places when both fit and the team is shorter."""
        D = self.D
        costs = [self.cost(t) for t in routes]
        best = (EPS, -1, -1, -1, -1)
        for a in range(len(routes)):
            ta = routes[a]
            if len(ta) <= 2:
                continue
            pa, xa, na = ta[:-2], ta[1:-1], ta[2:]
            for b in range(a + 1, len(routes)):
                tb = routes[b]
                if len(tb) <= 2:
                    continue
                pb, xb, nb = tb[:-2], tb[1:-1], tb[2:]
                # x of a (rows) replaced by y of b (columns), and y by x
                da = D[pa[:, None], xb[None, :]] + D[xb[None, :], na[:, None]]
                da -= (D[pa, xa] + D[xa, na])[:, None]
                db = D[pb[None, :], xa[:, None]] + D[xa[:, None], nb[None, :]]
                db -= (D[pb, xb] + D[xb, nb])[None, :]
                ok = (costs[a] + da <= self.lims[a] * (1.0 + 1e-12)) & (
                    costs[b] + db <= self.lims[b] * (1.0 + 1e-12)
                )
                gain = np.where(ok, -(da + db), -np.inf)
                i, j = np.unravel_index(int(np.argmax(gain)), gain.shape)
                if gain[i, j] > best[0] + EPS:
                    best = (float(gain[i, j]), a, int(i) + 1, b, int(j) + 1)
        if best[1] < 0:
            return False
        _, a, i, b, j = best
        ta, tb = routes[a].copy(), routes[b].copy()
        ta[i], tb[j] = routes[b][j], routes[a][i]
        routes[a], routes[b] = ta, tb
        return True

    def _cuts(self, t: np.ndarray) -> tuple[np.ndarray, ...]:
        """Per cut after position ``i`` (0..n): head cost and last, tail first, last and cost."""
        D = self.D
        pref = np.concatenate([[0.0], np.cumsum(D[t[:-1], t[1:]])])  # cost up to position i
        n = len(t) - 2
        i = np.arange(n + 1)
        last = n  # position of the last target (0 when none)
        tail_cost = np.where(i < last, pref[last] - pref[np.minimum(i + 1, last)], 0.0)
        first = t[np.minimum(i + 1, len(t) - 1)]
        return pref[i], t[i], first, t[max(last, 0)], tail_cost, i < last

    def cross(self, routes: list[np.ndarray]) -> bool:
        """Two routes exchange the tails of their target sequences: both fit, the team shorter."""
        D = self.D
        costs = [self.cost(t) for t in routes]
        best = (EPS, -1, -1, -1, -1)
        for a in range(len(routes)):
            ha, la, fa, za, ca, ma = self._cuts(routes[a])
            ea = routes[a][-1]
            for b in range(a + 1, len(routes)):
                hb, lb, fb, zb, cb, mb = self._cuts(routes[b])
                eb = routes[b][-1]
                # a' = head a (cut i) + tail b (cut j) + end a; b' likewise
                new_a = ha[:, None] + np.where(
                    mb[None, :],
                    D[la[:, None], fb[None, :]] + cb[None, :] + D[zb, ea],
                    D[la, ea][:, None],
                )
                new_b = hb[None, :] + np.where(
                    ma[:, None],
                    D[lb[None, :], fa[:, None]] + ca[:, None] + D[za, eb],
                    D[lb, eb][None, :],
                )
                ok = (new_a <= self.lims[a] * (1.0 + 1e-12)) & (
                    new_b <= self.lims[b] * (1.0 + 1e-12)
                )
                gain = np.where(ok, costs[a] + costs[b] - new_a - new_b, -np.inf)
                i, j = np.unravel_index(int(np.argmax(gain)), gain.shape)
                if gain[i, j] > best[0] + EPS:
                    best = (float(gain[i, j]), a, int(i), b, int(j))
        if best[1] < 0:
            return False
        _, a, i, b, j = best
        ta, tb = routes[a], routes[b]
        routes[a] = np.concatenate([ta[: i + 1], tb[j + 1 : -1], ta[-1:]])
        routes[b] = np.concatenate([tb[: j + 1], ta[i + 1 : -1], tb[-1:]])
        return True

    # ------------------------------------------------------------ more value
    def insert(
        self,
        routes: list[np.ndarray],
        power: float,
        banned: np.ndarray | None = None,
        noise: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> None:
        """Greedy insertion from the pool: the best ``prize / extra ** power`` over all routes."""
        D, P = self.D, self.P
        pool = self.pool(routes)
        if banned is not None and len(banned):
            pool = pool[~np.isin(pool, banned)]
        pool = pool[P[pool] > 0]
        costs = [self.cost(t) for t in routes]
        jitter = None
        if noise > 0 and rng is not None and len(pool):
            jitter = rng.uniform(1.0 - noise, 1.0 + noise, size=len(pool))
        while len(pool):
            best = (-np.inf, -1, -1, -1)
            for k, t in enumerate(routes):
                u, v = t[:-1], t[1:]
                extra = (
                    D[u[:, None], pool[None, :]] + D[pool[None, :], v[:, None]] - D[u, v][:, None]
                )
                ok = costs[k] + extra <= self.lims[k] * (1.0 + 1e-12)
                if not ok.any():
                    continue
                score = P[pool][None, :] / np.maximum(extra, 1e-6) ** power
                if jitter is not None:
                    score = score * jitter[None, :]
                score = np.where(ok, score, -np.inf)
                p, c = np.unravel_index(int(np.argmax(score)), score.shape)
                if score[p, c] > best[0] + EPS:
                    best = (float(score[p, c]), k, int(p), int(c))
            if best[1] < 0:
                return
            _, k, p, c = best
            routes[k] = np.insert(routes[k], p + 1, pool[c])
            costs[k] = self.cost(routes[k])
            pool = np.delete(pool, c)
            if jitter is not None:
                jitter = np.delete(jitter, c)

    def swap(self, routes: list[np.ndarray]) -> bool:
        """A route's target out, a pool target worth more in at the best place it fits."""
        D, P = self.D, self.P
        pool = self.pool(routes)
        pool = pool[P[pool] > 0]
        if not len(pool):
            return False
        best = ((EPS, 0.0), -1, -1, -1, -1)
        for k, t in enumerate(routes):
            n = len(t) - 2
            if n < 1:
                continue
            c0 = self.cost(t)
            save = self._removal(t)  # (n,)
            u, v = t[:-1], t[1:]
            E = D[u[:, None], pool[None, :]] + D[pool[None, :], v[:, None]] - D[u, v][:, None]
            i = np.arange(1, n + 1)
            j = np.arange(len(u))
            near = (j[None, :] == i[:, None] - 1) | (j[None, :] == i[:, None])  # (n, edges)
            other = np.where(near[:, :, None], np.inf, E[None, :, :]).min(axis=1)  # (n, pool)
            bridge = D[t[i - 1][:, None], pool[None, :]] + D[pool[None, :], t[i + 1][:, None]]
            bridge -= D[t[i - 1], t[i + 1]][:, None]
            place = np.where(
                bridge <= other,
                -1,
                np.argmin(np.where(near[:, :, None], np.inf, E[None, :, :]), axis=1),
            )
            new = c0 - save[:, None] + np.minimum(bridge, other)
            ok = new <= self.lims[k] * (1.0 + 1e-12)
            gain = np.where(ok, P[pool][None, :] - P[t[i]][:, None], -np.inf)
            top = float(gain.max())
            if top <= EPS:
                continue
            cost_at = np.where(gain >= top - EPS, new, np.inf)
            r, c = np.unravel_index(int(np.argmin(cost_at)), cost_at.shape)
            cand = (top, -float(new[r, c]))
            if cand[0] > best[0][0] + EPS or (
                abs(cand[0] - best[0][0]) <= EPS and cand[1] > best[0][1] + EPS
            ):
                best = (cand, k, int(i[r]), int(place[r, c]), int(c))
        if best[1] < 0:
            return False
        _, k, i, p, c = best
        t = routes[k]
        if p < 0:  # in its place
            t = t.copy()
            t[i] = pool[c]
        else:  # at edge p of the route (not next to i); then remove i
            t = np.insert(t, p + 1, pool[c])
            t = np.delete(t, i if p + 1 > i else i + 1)
        routes[k] = t
        return True

    # ------------------------------------------------------------ local search
    def local(
        self,
        routes: list[np.ndarray],
        power: float,
        banned: np.ndarray | None = None,
        noise: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> list[np.ndarray]:
        routes = [self.shorten(t) for t in routes]
        self.insert(routes, power, banned, noise, rng)
        best = self.key(routes)
        while True:
            moved = True
            while moved:  # shorten the team: frees cost for insertions
                moved = self.relocate(routes) or self.exchange(routes) or self.cross(routes)
                routes = [self.shorten(t) for t in routes]
            self.insert(routes, power)
            while self.swap(routes):
                routes = [self.shorten(t) for t in routes]
                self.insert(routes, power)
            k = self.key(routes)
            if not _better(k, best):
                return routes
            best = k

    def perturb(
        self, routes: list[np.ndarray], rng: np.random.Generator
    ) -> tuple[list[np.ndarray], np.ndarray]:
        total = sum(len(t) - 2 for t in routes)
        if total < 1:
            return routes, np.zeros(0, dtype=np.int64)
        mode = int(rng.integers(0, 3))
        out = [t.copy() for t in routes]
        removed: list[int] = []
        if mode == 0:  # a run of consecutive targets of one route
            nonempty = [k for k, t in enumerate(routes) if len(t) > 2]
            k = nonempty[int(rng.integers(0, len(nonempty)))]
            n = len(routes[k]) - 2
            size = int(rng.integers(1, max(2, min(n, max(3, n // 3)) + 1)))
            at = int(rng.integers(1, n - size + 2))
            removed = [int(x) for x in routes[k][at : at + size]]
            out[k] = np.concatenate([routes[k][:at], routes[k][at + size :]])
        else:
            size = int(rng.integers(1, max(2, min(total, max(3, total // 4)) + 1)))
            where = [(k, i) for k, t in enumerate(routes) for i in range(1, len(t) - 1)]
            if mode == 1:  # random targets of any route
                pick = rng.choice(len(where), size=size, replace=False)
            else:  # those that cost the most per prize (noisy)
                worth = []
                for t in routes:
                    if len(t) > 2:
                        worth.append(self.P[t[1:-1]] / np.maximum(self._removal(t), 1e-6))
                w = np.concatenate(worth) * rng.uniform(0.5, 1.5, size=total)
                pick = np.argsort(w, kind="stable")[:size]
            drop: dict[int, set[int]] = {}
            for p in pick:
                k, i = where[int(p)]
                drop.setdefault(k, set()).add(i)
            for k, pos in drop.items():
                removed += [int(routes[k][i]) for i in sorted(pos)]
                keep = np.ones(len(routes[k]), dtype=bool)
                keep[sorted(pos)] = False
                out[k] = routes[k][keep]
        return out, np.asarray(removed, dtype=np.int64)


def solve_team(
    D: np.ndarray,
    prize: np.ndarray,
    lims: Sequence[float],
    starts: Sequence[Sequence[int]],
    cands: Sequence[int],
    *,
    iterations: int = 1000,
    seed: int = 0,
    deviation: float = 0.02,
    restart: int = 60,
    patience: int = 400,
) -> list[list[int]]:
    """The best team of routes the iterated local search finds (module docstring).

    Parameters
    ----------
    D
        ``(n, n)`` symmetric leg costs.
    prize
        ``(n,)`` prizes of the targets.
    lims
        Per route, the most cost it may have.
    starts
        Per route, a feasible start ``[base, ..., end]`` (``[base, end]``
        for an empty one); the targets of different routes distinct.
    cands
        The indices that may be targets (no base or end among them).
    iterations, seed, deviation, restart, patience
        Perturbation rounds; the seed of their draws; record-to-record
        acceptance within ``deviation`` of the best value; back to the best
        team after ``restart`` rounds without a new best; stop after
        ``patience`` such rounds.

    Returns
    -------
    list of list of int
        The routes, in the order of ``starts``; never worse than the starts by
        (value, −total cost): the search walks from the empty team (the
        pool's greedy team), and the starts improved by the local search
        come back when they are better.

    Examples
    --------
    >>> D = np.array([[0, 1, 1, 2], [1, 0, 2, 1], [1, 2, 0, 1], [2, 1, 1, 0]], float)
    >>> solve_team(D, np.array([0.0, 5, 5, 0]), [2, 2], [[0, 0], [0, 0]], [1, 2])
    [[0, 1, 0], [0, 2, 0]]
    """
    D = np.asarray(D, dtype=float)
    P = np.asarray(prize, dtype=float)
    team = _Team(D, P, np.asarray(lims, dtype=float), np.asarray(sorted(cands), dtype=np.int64))
    rng = np.random.default_rng(seed)
    start = [np.asarray(t, dtype=np.int64) for t in starts]
    given, given_key = start, team.key(start)
    for power in (1.0, 2.0):  # the given team improved: a floor for the result
        got = team.local([t.copy() for t in start], power)
        if _better(team.key(got), given_key):
            given, given_key = got, team.key(got)
    best, best_key = None, (-np.inf, -np.inf)
    for power in (1.0, 2.0):  # the search walks on from the pool's greedy team from scratch
        got = team.local([t[[0, -1]] for t in start], power)
        if _better(team.key(got), best_key):
            best, best_key = got, team.key(got)
    assert best is not None
    cur = best
    stale = 0
    reachable = float(P[team.cands].sum())
    for _ in range(iterations):
        if stale >= patience or best_key[0] >= reachable - EPS:
            break
        trial, removed = team.perturb(cur, rng)
        power = float(POWERS[int(rng.integers(0, len(POWERS)))])
        noise = float(rng.choice((0.0, 0.2, 0.5)))
        trial = team.local(trial, power, banned=removed, noise=noise, rng=rng)
        k = team.key(trial)
        stale += 1
        if _better(k, best_key):
            best, best_key, stale = trial, k, 0
        if k[0] >= best_key[0] * (1.0 - deviation) - EPS:
            cur = trial
        if stale and stale % restart == 0:
            cur = best
    if _better(given_key, best_key):
        best = given
    return [[int(v) for v in t] for t in best]


def team_walks(
    G: nx.Graph,
    bases: Sequence[Node],
    ends: Sequence[Node],
    lims: Sequence[float],
    walks: Sequence[Sequence[Node]],
    *,
    seed: int = 0,
    iterations: int = 1000,
) -> list[list[Node]]:
    """Walks of the team search on an undirected ``G``, started from ``walks``' targets.

    Each route's targets are the valuable nodes (``importance > 0``, not a
    base or an end) of its start walk not seen earlier, in visiting order;
    each leg of a route becomes a shortest path (scipy's, on ``G``'s node
    order). Route ``k`` runs from ``bases[k]`` to ``ends[k]`` (the same node:
    a closed walk) within ``lims[k]``.

    Parameters
    ----------
    G
        Undirected graph with node ``importance`` and edge ``energy``.
    bases, ends, lims
        Per vehicle: where it takes off and lands, and its budget.
    walks
        Per vehicle, a valid walk to start from.
    seed, iterations
        Of :func:`solve_team`.

    Returns
    -------
    list of list
        One walk per vehicle, each from its base to its end within its budget.

    Examples
    --------
    >>> G = nx.Graph()
    >>> G.add_nodes_from([(0, {"importance": 0}), (1, {"importance": 5}), (2, {"importance": 5})])
    >>> G.add_edges_from([(0, 1, {"energy": 1}), (0, 2, {"energy": 1}), (1, 2, {"energy": 1})])
    >>> team_walks(G, [0, 0], [0, 0], [2, 2], [[0], [0]])
    [[0, 1, 0], [0, 2, 0]]
    """
    nodes = list(G)
    index = {v: i for i, v in enumerate(nodes)}
    n = len(nodes)
    W = np.full((n, n), np.inf)
    for u, v, e in G.edges(data="energy"):
        if u != v:
            i, j = index[u], index[v]
            W[i, j] = W[j, i] = min(W[i, j], float(e))
    dist, pred = shortest_path(
        csgraph_from_dense(W, null_value=np.inf), directed=False, return_predecessors=True
    )
    b = [index[v] for v in bases]
    e = [index[v] for v in ends]
    lim = np.asarray(lims, dtype=float)
    prize = np.array([float(G.nodes[v]["importance"]) for v in nodes])
    ok = prize > 0
    ok[b + e] = False
    reach = np.zeros(n, dtype=bool)
    for k in range(len(b)):
        reach |= dist[b[k]] + dist[:, e[k]] <= lim[k] * (1.0 + 1e-12)
    cands = np.flatnonzero(ok & reach)
    big = 2.0 * float(lim.max(initial=0.0)) + 1.0
    D = np.where(np.isfinite(dist), dist, big)
    starts = start_routes(walks, index, cands, b, e, D, lim)
    routes = solve_team(D, prize, lim, starts, cands, seed=seed, iterations=iterations)
    out = []
    for route in routes:
        walk = [route[0]]
        for x, y in itertools.pairwise(route):
            leg = []
            while y != x:
                leg.append(y)
                y = int(pred[x, y])
            walk += leg[::-1]
        out.append([nodes[i] for i in walk])
    return out


def start_routes(
    walks: Sequence[Sequence[Node]],
    index: dict[Node, int],
    cands: Sequence[int],
    b: Sequence[int],
    e: Sequence[int],
    D: np.ndarray,
    lim: np.ndarray,
) -> list[list[int]]:
    """The routes of :func:`solve_team` that start from ``walks``: their targets in visiting order.

    Route ``k`` is ``[b[k], ..., e[k]]`` with the candidates (matrix indices
    ``cands``) of walk ``k`` that no earlier walk holds (a node missing from
    ``index`` is not one); a route whose cost on ``D`` exceeds ``lim[k]``
    (rounding) starts empty, ``[b[k], e[k]]``, and gives its targets back.

    Examples
    --------
    >>> D = np.array([[0, 1, 1], [1, 0, 2], [1, 2, 0]], float)
    >>> start_routes([["a", "x", "a"], ["a", "x", "y", "a"]], {"a": 0, "x": 1, "y": 2},
    ...              [1, 2], [0, 0], [0, 0], D, np.array([2.0, 9.0]))
    [[0, 1, 0], [0, 2, 0]]
    """
    free = np.zeros(len(D), dtype=bool)
    free[list(cands)] = True
    starts = []
    for k, w in enumerate(walks):
        route = [b[k]]
        for v in w:
            i = index.get(v)
            if i is not None and free[i]:
                route.append(i)
                free[i] = False  # a target of this route only
        route.append(e[k])
        if float(D[route[:-1], route[1:]].sum()) > lim[k] * (1.0 + 1e-12):
            free[route[1:-1]] = True
            route = [b[k], e[k]]
        starts.append(route)
    return starts
