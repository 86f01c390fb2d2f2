"""Compiled core of the large-neighbourhood search (``planner.vsp.lns``): moves on routes with thermals.

Everything here works on two tuples of arrays, so that numba compiles it once (``cache=True``):

* the problem ``P = (dist, from_start, to_goal, start_goal, energy, delta, units, legs)``; ``delta`` is per
  glider, shape (n_v, n_wp), ``legs`` every leg cost of each glider in one table (see ``leg``), and no leg cost
  is assumed symmetric (every cost is read in the direction flown);
* a solution ``S = (seq, length, owner, arrive, budget, slack, cost)``: glider g flies ``seq[g, :length[g]]``;
  ``arrive[g, k]`` is the distance flown on reaching position k (k = length is the goal), ``budget[g, k]`` the
  energy available there (the range plus the Delta of the thermals before k) and ``slack[g, k]`` the least
  ``budget - arrive`` from k to the goal. With these, inserting or removing a waypoint is checked in O(1): it
  changes the distance of every later point by the same amount and their budget by the waypoint's Delta.

Every route change is re-evaluated exactly (``refresh``, the additions in the order of ``VspProblem.route_length``)
and undone when that says infeasible, so a float rounding in an O(1) check can never let an infeasible route
through. The random numbers come from numba's generator, seeded by ``seed``: a run is a pure function of the
problem, the seed and the number of iterations.
"""
from __future__ import annotations

import numpy as np
from numba import njit

IMPROVE = 1e-9     # a cost change smaller than this is no improvement (no cycling on rounding)


@njit(cache=True)
def seed(value):
    np.random.seed(value)


@njit(cache=True, inline='always')
def leg(P, g, a, b):
    """Cost of flying a -> b for glider g; -1 stands for its start (as a) or its goal (as b): ``P[7]`` holds every
    leg of glider g in one (n + 1) x (n + 1) table whose last row is the start and last column the goal, so that
    -1 indexes them directly (a branch-free lookup: 25 times faster than choosing among four tables)."""
    return P[7][g, a, b]


@njit(cache=True)
def refresh(P, S, g):
    """Recompute glider g's arrays and cost exactly; True when its route is feasible."""
    energy, delta = P[4], P[5]
    seq, length, arrive, budget, slack, cost = S[0], S[1], S[3], S[4], S[5], S[6]
    travelled, available, last = 0.0, energy[g], -1
    m = length[g]
    for k in range(m):
        j = seq[g, k]
        travelled += leg(P, g, last, j)
        arrive[g, k] = travelled
        budget[g, k] = available
        available += delta[g, j]
        last = j
    travelled += leg(P, g, last, -1)
    arrive[g, m], budget[g, m] = travelled, available
    least = np.inf
    for k in range(m, -1, -1):
        least = min(least, budget[g, k] - arrive[g, k])
        slack[g, k] = least
    cost[g] = travelled
    return least >= 0.0


@njit(cache=True)
def evaluate(P, g, order, m):
    """(cost, feasible) of glider g flying order[:m], without touching any solution."""
    energy, delta = P[4], P[5]
    travelled, available, last, ok = 0.0, energy[g], -1, True
    for k in range(m):
        j = order[k]
        travelled += leg(P, g, last, j)
        ok = ok and travelled <= available
        available += delta[g, j]
        last = j
    travelled += leg(P, g, last, -1)
    return travelled, ok and travelled <= available


@njit(cache=True, inline='always')
def neighbours(P, S, g, p):
    """The points before and after position p of route g (-1: start or goal)."""
    seq, length = S[0], S[1]
    before = seq[g, p - 1] if p > 0 else -1
    after = seq[g, p] if p < length[g] else -1
    return before, after


@njit(cache=True)
def insertion(P, S, g, j):
    """Cheapest feasible position of waypoint j in route g: (position, added cost), or (-1, inf)."""
    delta = P[5]
    arrive, budget, slack, length = S[3], S[4], S[5], S[1]
    best_p, best_add = -1, np.inf
    for p in range(length[g] + 1):
        before, after = neighbours(P, S, g, p)
        into = leg(P, g, before, j)
        add = into + leg(P, g, j, after) - leg(P, g, before, after)
        reached = (arrive[g, p - 1] if p > 0 else 0.0) + into
        if add < best_add and reached <= budget[g, p] and add - delta[g, j] <= slack[g, p]:
            best_p, best_add = p, add
    return best_p, best_add


@njit(cache=True)
def removal_saving(P, S, g, p):
    """Cost saved by removing position p of route g, or -inf when the rest of the route would be infeasible."""
    delta = P[5]
    seq, slack = S[0], S[5]
    j = seq[g, p]
    before = seq[g, p - 1] if p > 0 else -1
    after = seq[g, p + 1] if p + 1 < S[1][g] else -1
    saving = leg(P, g, before, j) + leg(P, g, j, after) - leg(P, g, before, after)
    if slack[g, p + 1] + saving - delta[g, j] < 0.0:
        return -np.inf
    return saving


@njit(cache=True)
def insert(P, S, g, p, j):
    seq, length, owner = S[0], S[1], S[2]
    for k in range(length[g], p, -1):
        seq[g, k] = seq[g, k - 1]
    seq[g, p] = j
    length[g] += 1
    owner[j] = g
    return refresh(P, S, g)


@njit(cache=True)
def remove(P, S, g, p):
    seq, length, owner = S[0], S[1], S[2]
    owner[seq[g, p]] = -1
    for k in range(p, length[g] - 1):
        seq[g, k] = seq[g, k + 1]
    length[g] -= 1
    return refresh(P, S, g)


@njit(cache=True)
def position(S, g, j):
    seq, length = S[0], S[1]
    for k in range(length[g]):
        if seq[g, k] == j:
            return k
    return -1


@njit(cache=True)
def try_remove(P, S, j):
    """Remove waypoint j from its route if the route stays feasible; True when removed."""
    g = S[2][j]
    p = position(S, g, j)
    if removal_saving(P, S, g, p) == -np.inf:
        return False
    if remove(P, S, g, p):
        return True
    insert(P, S, g, p, j)
    return False


# --- repair -------------------------------------------------------------------------------------------------

@njit(cache=True)
def fill_column(P, S, g, cand, pos, add):
    """Best insertion of every free interest point into route g (the cache of ``repair``)."""
    units, owner = P[6], S[2]
    for j in range(len(units)):
        if owner[j] < 0 and units[j] > 0 and cand[j]:
            pos[j, g], add[j, g] = insertion(P, S, g, j)


@njit(cache=True)
def insert_points(P, S, noise, cand, greed):
    """Greedy insertion of free interest points by score / (added cost)^greed, perturbed by ``noise``: greed 1 is
    score per distance, 0 the highest score first (which finds one valuable point in place of two cheap ones)."""
    units, owner = P[6], S[2]
    n, n_v = len(units), len(S[1])
    pos = np.full((n, n_v), -1, dtype=np.int64)
    add = np.full((n, n_v), np.inf)
    for g in range(n_v):
        fill_column(P, S, g, cand, pos, add)
    inserted = 0
    while True:
        best_j, best_g, best_value = -1, -1, -1.0
        for j in range(n):
            if owner[j] >= 0 or units[j] == 0 or not cand[j]:
                continue
            g = np.argmin(add[j])
            if pos[j, g] < 0:
                continue
            value = units[j] / max(add[j, g], 1e-9) ** greed * (1.0 + noise * (2.0 * np.random.random() - 1.0))
            if value > best_value:
                best_j, best_g, best_value = j, g, value
        if best_j < 0:
            return inserted
        if insert(P, S, best_g, pos[best_j, best_g], best_j):
            inserted += 1
        else:                                     # rounding made the O(1) check wrong: undo, never retry
            remove(P, S, best_g, position(S, best_g, best_j))
            cand[best_j] = False
        fill_column(P, S, best_g, cand, pos, add)


@njit(cache=True)
def best_thermal(P, S, used):
    """The free thermal insertion that adds the most net range (Delta - added cost > 0): (g, p, t) or -1s."""
    delta, units, owner = P[5], P[6], S[2]
    best = (-1, -1, -1)
    best_gain = 0.0
    for t in range(len(units)):
        if owner[t] >= 0 or units[t] > 0 or used[t]:
            continue
        for g in range(len(S[1])):
            p, add = insertion(P, S, g, t)
            if p >= 0 and delta[g, t] - add > best_gain:
                best, best_gain = (g, p, t), delta[g, t] - add
    return best


@njit(cache=True)
def repair(P, S, noise, thermal_tries, greed):
    """Insert interest points greedily; when none fits, add thermals (up to ``thermal_tries`` in a chain, since
    one may not be enough) and keep them only if they let a point in."""
    n = len(P[6])
    cand = np.ones(n, dtype=np.bool_)
    used = np.zeros(n, dtype=np.bool_)
    inserted = insert_points(P, S, noise, cand, greed)
    pending = np.full(thermal_tries, -1, dtype=np.int64)
    n_pending = 0
    for _ in range(thermal_tries):
        g, p, t = best_thermal(P, S, used)
        if t < 0:
            break
        used[t] = True
        if not insert(P, S, g, p, t):
            remove(P, S, g, p)
            continue
        pending[n_pending] = t
        n_pending += 1
        gained = insert_points(P, S, noise, cand, greed)
        if gained > 0:
            n_pending = 0
        inserted += gained
    for k in range(n_pending - 1, -1, -1):
        try_remove(P, S, pending[k])
    return inserted


@njit(cache=True)
def add_random_thermals(P, S, count):
    """Insert up to ``count`` random free thermals at their cheapest feasible places: the range they add may let
    the repair reach points no single greedy thermal would (the useless ones are dropped afterwards)."""
    units, owner = P[6], S[2]
    free = np.nonzero((owner < 0) & (units == 0))[0]
    np.random.shuffle(free)
    for t in free[:count]:
        best_g, best_p, best_add = -1, -1, np.inf
        for g in range(len(S[1])):
            p, add = insertion(P, S, g, t)
            if p >= 0 and add < best_add:
                best_g, best_p, best_add = g, p, add
        if best_g >= 0 and not insert(P, S, best_g, best_p, t):
            remove(P, S, best_g, best_p)


@njit(cache=True)
def drop_useless_thermals(P, S):
    """Remove every thermal whose removal keeps its route feasible and shortens it."""
    units, seq, length = P[6], S[0], S[1]
    for g in range(len(length)):
        p = 0
        while p < length[g]:
            j = seq[g, p]
            if units[j] == 0 and removal_saving(P, S, g, p) > IMPROVE:
                if remove(P, S, g, p):
                    continue
                insert(P, S, g, p, j)
            p += 1


# --- local search (cost only; the score is kept) -------------------------------------------------------------

@njit(cache=True)
def apply_order(P, S, g, order, m):
    """Replace route g by order[:m] if that is feasible (exactly); True when replaced."""
    seq, length = S[0], S[1]
    old = seq[g, :length[g]].copy()
    seq[g, :m] = order[:m]
    length[g] = m
    if refresh(P, S, g):
        return True
    seq[g, :len(old)] = old
    length[g] = len(old)
    refresh(P, S, g)
    return False


@njit(cache=True)
def two_opt(P, S, g):
    """One pass of segment reversals that shorten the route (costs read in the flown direction); True if any."""
    seq, length = S[0], S[1]
    dist = P[0]
    improved = False
    m = length[g]
    for i in range(m - 1):
        before = seq[g, i - 1] if i > 0 else -1
        forward, backward = 0.0, 0.0
        for k in range(i + 1, m):
            a, b = seq[g, k - 1], seq[g, k]
            forward += dist[a, b]
            backward += dist[b, a]
            after = seq[g, k + 1] if k + 1 < m else -1
            old = leg(P, g, before, seq[g, i]) + forward + leg(P, g, b, after)
            new = leg(P, g, before, b) + backward + leg(P, g, seq[g, i], after)
            if new < old - IMPROVE:
                order = seq[g, :m].copy()
                order[i:k + 1] = order[i:k + 1][::-1].copy()
                if apply_order(P, S, g, order, m):
                    improved = True
                    break
    return improved


@njit(cache=True)
def or_opt(P, S, g):
    """One pass of moves of a segment of 1-3 points elsewhere in its route that shorten it; True if any."""
    seq, length = S[0], S[1]
    improved = False
    m = length[g]
    for size in range(1, 4):
        for i in range(m - size + 1):
            first, last = seq[g, i], seq[g, i + size - 1]
            before = seq[g, i - 1] if i > 0 else -1
            after = seq[g, i + size] if i + size < m else -1
            saved = leg(P, g, before, first) + leg(P, g, last, after) - leg(P, g, before, after)
            for q in range(m - size + 1):          # gap q of the route without the segment
                if q == i:
                    continue
                u = -1 if q == 0 else seq[g, q - 1] if q - 1 < i else seq[g, q - 1 + size]
                v = -1 if q == m - size else seq[g, q] if q < i else seq[g, q + size]
                added = leg(P, g, u, first) + leg(P, g, last, v) - leg(P, g, u, v)
                if added < saved - IMPROVE:
                    rest = np.concatenate((seq[g, :i], seq[g, i + size:m]))
                    order = np.concatenate((rest[:q], seq[g, i:i + size], rest[q:]))
                    if apply_order(P, S, g, order, m):
                        improved = True
                        break
    return improved


@njit(cache=True)
def relocate(P, S):
    """Move one waypoint to another glider's route when that shortens the total; first improvement."""
    seq, length = S[0], S[1]
    n_v = len(length)
    for a in range(n_v):
        for p in range(length[a]):
            j = seq[a, p]
            saving = removal_saving(P, S, a, p)
            if saving == -np.inf:
                continue
            for b in range(n_v):
                if b == a:
                    continue
                q, added = insertion(P, S, b, j)
                if q >= 0 and added < saving - IMPROVE:
                    if not remove(P, S, a, p):
                        insert(P, S, a, p, j)
                        continue
                    if insert(P, S, b, q, j):
                        return True
                    remove(P, S, b, q)
                    insert(P, S, a, p, j)
    return False


@njit(cache=True)
def swap_between(P, S):
    """Exchange two waypoints of two gliders when that shortens the total; first improvement."""
    seq, length = S[0], S[1]
    n_v = len(length)
    for a in range(n_v):
        for b in range(a + 1, n_v):
            for p in range(length[a]):
                u = seq[a, p]
                ua = seq[a, p - 1] if p > 0 else -1
                ub = seq[a, p + 1] if p + 1 < length[a] else -1
                for q in range(length[b]):
                    v = seq[b, q]
                    va = seq[b, q - 1] if q > 0 else -1
                    vb = seq[b, q + 1] if q + 1 < length[b] else -1
                    change = (leg(P, a, ua, v) + leg(P, a, v, ub) - leg(P, a, ua, u) - leg(P, a, u, ub)
                              + leg(P, b, va, u) + leg(P, b, u, vb) - leg(P, b, va, v) - leg(P, b, v, vb))
                    if change < -IMPROVE and swap_if_feasible(P, S, a, p, b, q):
                        return True
    return False


@njit(cache=True)
def swap_if_feasible(P, S, a, p, b, q):
    """Exchange position p of route a with position q of route b if both stay feasible and the total shrinks."""
    seq, owner, cost = S[0], S[2], S[6]
    u, v = seq[a, p], seq[b, q]
    before = cost[a] + cost[b]
    seq[a, p], seq[b, q] = v, u
    owner[u], owner[v] = b, a
    if refresh(P, S, a) & refresh(P, S, b) and cost[a] + cost[b] < before - IMPROVE:
        return True
    seq[a, p], seq[b, q] = u, v
    owner[u], owner[v] = a, b
    refresh(P, S, a)
    refresh(P, S, b)
    return False


@njit(cache=True)
def tail_cost(P, S, b, k, a):
    """Distance of route b's points from position k on, flown by glider a to its own goal (excluding the leg
    into position k)."""
    seq, length, arrive, to_goal = S[0], S[1], S[3], P[2]
    m = length[b]
    if k == m:
        return 0.0
    last = seq[b, m - 1]
    return arrive[b, m] - to_goal[b, last] - arrive[b, k] + to_goal[a, last]


@njit(cache=True)
def cross_tails(P, S):
    """2-opt*: glider a keeps its first i points and flies b's tail from k on, and the other way round (the whole
    routes trade places when i = k = 0); first improvement of the total distance."""
    seq, length, arrive, cost = S[0], S[1], S[3], S[6]
    n_v = len(length)
    for a in range(n_v):
        for b in range(a + 1, n_v):
            ma, mb = length[a], length[b]
            for i in range(ma + 1):
                head_a = arrive[a, i - 1] if i > 0 else 0.0
                last_a = seq[a, i - 1] if i > 0 else -1
                first_a = seq[a, i] if i < ma else -1
                for k in range(mb + 1):
                    head_b = arrive[b, k - 1] if k > 0 else 0.0
                    last_b = seq[b, k - 1] if k > 0 else -1
                    first_b = seq[b, k] if k < mb else -1
                    new_a = head_a + leg(P, a, last_a, first_b) + tail_cost(P, S, b, k, a)
                    new_b = head_b + leg(P, b, last_b, first_a) + tail_cost(P, S, a, i, b)
                    if new_a + new_b < cost[a] + cost[b] - IMPROVE and trade_tails(P, S, a, i, b, k):
                        return True
    return False


@njit(cache=True)
def trade_tails(P, S, a, i, b, k):
    """Apply the 2-opt* move of ``cross_tails`` if both new routes are feasible."""
    seq, length, owner = S[0], S[1], S[2]
    route_a = np.concatenate((seq[a, :i], seq[b, k:length[b]]))
    route_b = np.concatenate((seq[b, :k], seq[a, i:length[a]]))
    if not (evaluate(P, a, route_a, len(route_a))[1] and evaluate(P, b, route_b, len(route_b))[1]):
        return False
    seq[a, :len(route_a)], length[a] = route_a, len(route_a)
    seq[b, :len(route_b)], length[b] = route_b, len(route_b)
    owner[route_a] = a
    owner[route_b] = b
    refresh(P, S, a)
    refresh(P, S, b)
    return True


@njit(cache=True)
def next_permutation(perm):
    """Advance perm to the next permutation in lexicographic order; False after the last one."""
    i = len(perm) - 2
    while i >= 0 and perm[i] >= perm[i + 1]:
        i -= 1
    if i < 0:
        return False
    k = len(perm) - 1
    while perm[k] <= perm[i]:
        k -= 1
    perm[i], perm[k] = perm[k], perm[i]
    perm[i + 1:] = perm[i + 1:][::-1].copy()
    return True


@njit(cache=True)
def permute_routes(P, S):
    """Give the routes to the gliders in the best feasible way (all n_v! ways, for 3 to 6 gliders; two gliders
    are covered by ``cross_tails``): gliders differ in start, goal and range, so a route may suit another."""
    seq, length, owner = S[0], S[1], S[2]
    n_v = len(length)
    if n_v < 3 or n_v > 6:
        return False
    cost = np.empty((n_v, n_v))
    feasible = np.empty((n_v, n_v), dtype=np.bool_)
    for r in range(n_v):
        for g in range(n_v):
            cost[r, g], feasible[r, g] = evaluate(P, g, seq[r, :length[r]], length[r])
    perm = np.arange(n_v)
    best = perm.copy()
    best_total = S[6].sum() - IMPROVE
    while next_permutation(perm):
        total, ok = 0.0, True
        for g in range(n_v):
            total += cost[perm[g], g]
            ok = ok and feasible[perm[g], g]
        if ok and total < best_total:
            best, best_total = perm.copy(), total
    if (best == np.arange(n_v)).all():
        return False
    routes, sizes = seq.copy(), length.copy()
    for g in range(n_v):
        length[g] = sizes[best[g]]
        seq[g, :length[g]] = routes[best[g], :length[g]]
        owner[seq[g, :length[g]]] = g
        refresh(P, S, g)
    return True


@njit(cache=True)
def exchange_free(P, S):
    """Put a free waypoint in a visited one's place when that scores more, or scores the same for less distance
    (a thermal for another thermal, say); first improvement."""
    delta, units = P[5], P[6]
    seq, length, owner, arrive, budget, slack = S[0], S[1], S[2], S[3], S[4], S[5]
    improved = False
    for g in range(len(length)):
        m = length[g]
        for p in range(m):
            j = seq[g, p]
            before = seq[g, p - 1] if p > 0 else -1
            after = seq[g, p + 1] if p + 1 < m else -1
            here = leg(P, g, before, j) + leg(P, g, j, after)
            reached = arrive[g, p - 1] if p > 0 else 0.0
            for t in range(len(units)):
                if owner[t] >= 0 or units[t] < units[j]:
                    continue
                into = leg(P, g, before, t)
                change = into + leg(P, g, t, after) - here
                if units[t] == units[j] and change >= -IMPROVE:
                    continue
                if reached + into > budget[g, p] or change - delta[g, t] + delta[g, j] > slack[g, p + 1]:
                    continue
                seq[g, p] = t
                if refresh(P, S, g):
                    owner[j], owner[t] = -1, g
                    improved = True
                    j = t
                    here = leg(P, g, before, j) + leg(P, g, j, after)
                else:
                    seq[g, p] = j
                    refresh(P, S, g)
    return improved


@njit(cache=True)
def local_search(P, S):
    """Shorten routes until no move helps; the score never falls. Each route is first made 2-opt and or-opt
    optimal; then the first inter-route move that helps (relocate, swap, 2-opt*, route permutation, exchange with
    a free waypoint) is made, and only the routes it changed are optimised again."""
    n_v = len(S[1])
    dirty = np.ones(n_v, dtype=np.bool_)
    for _ in range(200):
        for g in range(n_v):
            if dirty[g]:
                while two_opt(P, S, g) | or_opt(P, S, g):
                    pass
        cost, length = S[6].copy(), S[1].copy()
        if not (relocate(P, S) or swap_between(P, S) or cross_tails(P, S) or permute_routes(P, S)
                or exchange_free(P, S)):
            return
        dirty = (S[6] != cost) | (S[1] != length)


# --- destroy -------------------------------------------------------------------------------------------------

@njit(cache=True)
def visited(S):
    return np.nonzero(S[2] >= 0)[0]


@njit(cache=True)
def remove_all(P, S, nodes):
    """Remove these waypoints where feasible; a thermal still needed is tried again after the others left."""
    failed = np.zeros(len(nodes), dtype=np.bool_)
    for i, j in enumerate(nodes):
        failed[i] = not try_remove(P, S, j)
    for i, j in enumerate(nodes):
        if failed[i]:
            try_remove(P, S, j)


@njit(cache=True)
def destroy_random(P, S, count):
    nodes = visited(S)
    np.random.shuffle(nodes)
    remove_all(P, S, nodes[:count])


@njit(cache=True)
def destroy_worst(P, S, count):
    """Remove the points that save the most distance per unit of score (thermals: per their Delta)."""
    units, delta = P[6], P[5]
    nodes = visited(S)
    ratio = np.empty(len(nodes))
    for i, j in enumerate(nodes):
        g = S[2][j]
        saving = removal_saving(P, S, g, position(S, g, j))
        worth = units[j] if units[j] > 0 else delta[g, j]
        ratio[i] = -saving / max(worth, 1e-9) * (0.7 + 0.6 * np.random.random())
    remove_all(P, S, nodes[np.argsort(ratio)[:count]])


@njit(cache=True)
def destroy_related(P, S, count):
    """Remove the visited points nearest a random point (visited or not): room for a cluster to change hands."""
    dist = P[0]
    nodes = visited(S)
    centre = np.random.randint(len(P[6]))
    closeness = np.empty(len(nodes))
    for i, j in enumerate(nodes):
        closeness[i] = dist[centre, j] + dist[j, centre]
    remove_all(P, S, nodes[np.argsort(closeness)[:count]])


@njit(cache=True)
def destroy_route(P, S):
    """Empty one glider's route as far as feasibility allows."""
    seq, length = S[0], S[1]
    g = np.random.randint(len(length))
    remove_all(P, S, seq[g, :length[g]].copy()[::-1])


@njit(cache=True)
def trade_two_routes(P, S, count):
    """Two random gliders trade routes when both stay feasible (a start for moves no single exchange reaches),
    then a few random points go."""
    seq, length, owner = S[0], S[1], S[2]
    a, b = np.random.randint(len(length)), np.random.randint(len(length))
    if a != b:
        route_a, route_b = seq[a, :length[a]].copy(), seq[b, :length[b]].copy()
        if evaluate(P, a, route_b, len(route_b))[1] and evaluate(P, b, route_a, len(route_a))[1]:
            seq[a, :len(route_b)], length[a] = route_b, len(route_b)
            seq[b, :len(route_a)], length[b] = route_a, len(route_a)
            owner[route_b], owner[route_a] = a, b
            refresh(P, S, a)
            refresh(P, S, b)
    destroy_random(P, S, count)


@njit(cache=True)
def destroy(P, S, operator, count):
    if operator == 0:
        destroy_random(P, S, count)
    elif operator == 1:
        destroy_worst(P, S, count)
    elif operator == 2:
        destroy_related(P, S, count)
    elif operator == 3:
        destroy_route(P, S)
    else:
        trade_two_routes(P, S, count)


# --- the search ----------------------------------------------------------------------------------------------

@njit(cache=True)
def totals(P, S):
    units = P[6]
    score = 0
    for j in visited(S):
        score += units[j]
    return score, S[6].sum()


@njit(cache=True)
def better(score_a, cost_a, score_b, cost_b):
    return score_a > score_b or (score_a == score_b and cost_a < cost_b - IMPROVE)


@njit(cache=True)
def copy_into(dst, src):
    dst[0][...] = src[0]
    dst[1][...] = src[1]
    dst[2][...] = src[2]
    dst[3][...] = src[3]
    dst[4][...] = src[4]
    dst[5][...] = src[5]
    dst[6][...] = src[6]


@njit(cache=True)
def improve(P, S):
    """Shorten, then insert what now fits: the common tail of every iteration (after its repair) and of the start."""
    local_search(P, S)
    repair(P, S, 0.0, 3, 1.0)
    drop_useless_thermals(P, S)


@njit(cache=True)
def harvest(S, R, filled):
    """Copy every route of S into the route buffer ``R = (seq, length, glider, cost)`` from row ``filled`` on
    (the pool of ``planner.vsp.lns`` recombines them); returns the rows filled."""
    seq, length, cost = S[0], S[1], S[6]
    for g in range(len(length)):
        R[0][filled, :length[g]] = seq[g, :length[g]]
        R[1][filled], R[2][filled], R[3][filled] = length[g], g, cost[g]
        filled += 1
    return filled


@njit(cache=True)
def adopt(P, current, best, seq, length):
    """Make the routes ``seq[g, :length[g]]`` (disjoint and feasible) the current plan, improve it, and keep it as
    the best when it is better; True then."""
    owner = current[2]
    owner[:] = -1
    for g in range(len(length)):
        current[0][g, :length[g]] = seq[g, :length[g]]
        current[1][g] = length[g]
        owner[seq[g, :length[g]]] = g
        refresh(P, current, g)
    improve(P, current)
    score, cost = totals(P, current)
    best_score, best_cost = totals(P, best)
    if better(score, cost, best_score, best_cost):
        copy_into(best, current)
        return True
    return False


@njit(cache=True)
def iterate(P, current, best, trial, iterations, temperature, reset_after, since_best, R):
    """Run ``iterations`` destroy-repair steps with simulated-annealing acceptance.

    A worse plan is accepted with probability exp(-loss / temperature), where the loss counts the score lost in
    points of the top score plus the distance added in mean legs of the current plan (so a plan one average leg
    longer is as unwelcome as one losing a top point). After ``reset_after`` steps without a new best the search
    restarts from the best. The routes of every trial that scores at most one top point less than the best go
    to the buffer R (``harvest``). Returns (the number of steps without a new best, whether the best changed,
    the rows of R filled).
    """
    units = P[6]
    top = max(units.max(), 1)
    cur_score, cur_cost = totals(P, current)
    best_score, best_cost = totals(P, best)
    found, filled = False, 0
    for _ in range(iterations):
        copy_into(trial, current)
        n_visited = len(visited(trial))
        count = 1 + np.random.randint(max(2, min(n_visited, 3 + n_visited // 6)))
        roll = np.random.random()
        operator = 0 if roll < 0.3 else 1 if roll < 0.55 else 2 if roll < 0.85 else 3 if roll < 0.9 else 4
        destroy(P, trial, operator, count)
        if np.random.random() < 0.3:
            add_random_thermals(P, trial, 1 + np.random.randint(2))
        draw = np.random.random()
        greed = 1.0 if draw < 0.7 else 0.5 if draw < 0.85 else 0.0
        repair(P, trial, 0.3 * np.random.random(), 3, greed)
        improve(P, trial)
        score, cost = totals(P, trial)
        if score + top >= best_score:           # the routes of plans near the best: few, and the ones that combine
            filled = harvest(trial, R, filled)
        accept = not better(cur_score, cur_cost, score, cost)
        if not accept:
            mean_leg = max(cur_cost / (len(visited(current)) + len(current[1])), 1e-9)
            loss = (cur_score - score) / top + max(cost - cur_cost, 0.0) / mean_leg
            accept = np.random.random() < np.exp(-loss / temperature)
        if accept:
            copy_into(current, trial)
            cur_score, cur_cost = score, cost
        if better(score, cost, best_score, best_cost):
            copy_into(best, trial)
            best_score, best_cost = score, cost
            since_best, found = 0, True
        else:
            since_best += 1
            if since_best % reset_after == 0:
                copy_into(current, best)
                cur_score, cur_cost = best_score, best_cost
    return since_best, found, filled
