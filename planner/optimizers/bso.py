"""The brain-storm operators GBSO and GBSO-CR share: fitness-based grouping, the per-variable
donor, and the shrinking step.

Fitness-based grouping (El-Abd's GBSO): the population sorted best-first by the epsilon
comparison is dealt to the ``m`` groups like cards, rank ``r`` to group ``r mod m``, so good and
bad ideas spread evenly; a group's centre is its best member (rank ``g``).

The donor is built one variable at a time (the paper's Table 1), every (individual, variable)
pair with its own random choices, all drawn as (NP, D) arrays at once:

- with ``p_one_cluster``: one group, picked with probability proportional to its size (Shi's
  BSO; the groups are equal for NP = 25, m = 5), then its centre (``p_one_center``) or a random
  member;
- otherwise two distinct groups ``r1 != r2`` and ``r = rand``; then the centres' blend
  ``r c1 + (1 - r) c2`` (``p_two_centers``), or the members' blend.  Table 1 prints the members'
  blend as ``group{r1}(r3, j) + (1 - r) group{r2}(r4, j)``, dropping the ``r x`` of the first
  term; that is not a convex combination (it can leave the box by a factor up to 2) and breaks
  the symmetry with the centres' line above it, so ``r group{r1}(r3, j) + (1 - r) group{r2}(r4, j)``
  is used.  ``r3 != r4`` holds because the members come from different groups.
"""

from __future__ import annotations

import math

import numba
import numpy as np


def fitness_groups(order: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """For a best-first ``order`` of NP individuals: group sizes (m,) and the table ``members``
    with ``members[g, k]`` the population index of the k-th best member of group g (or -1)."""
    return _deal(np.asarray(order, dtype=np.intp), min(m, len(order)))


@numba.njit(cache=True)
def _deal(order, m):
    n = len(order)
    sizes = np.zeros(m, np.intp)
    members = np.full((m, (n + m - 1) // m), -1, np.intp)
    for rank in range(n):  # rank r to group r mod m, as its (r // m)-th best member
        members[rank % m, rank // m] = order[rank]
        sizes[rank % m] += 1
    return sizes, members


def bso_donors(
    X: np.ndarray,
    order: np.ndarray,
    rng: np.random.Generator,
    m: int = 5,
    p_one_cluster: float = 0.8,
    p_one_center: float = 0.4,
    p_two_centers: float = 0.5,
) -> np.ndarray:
    """The per-variable donors (NP, D) of Table 1.

    Both branches are written as one blend ``r * X[a] + (1 - r) * X[b]`` (``r = 1`` for one
    cluster), and each (individual, variable) element takes a single branch, so the two branches
    share their uniform draws: one (7, NP, D) draw serves the whole generation.
    """
    n, d = X.shape
    sizes, members = fitness_groups(order, m)
    u = rng.random((7, n, d))
    return _donor_kernel(X, sizes, members, u, p_one_cluster, p_one_center, p_two_centers)


@numba.njit(cache=True)
def _donor_kernel(X, sizes, members, u, p_one_cluster, p_one_center, p_two_centers):
    n, d = X.shape
    m = len(sizes)
    out = np.empty((n, d))
    for i in range(n):
        for j in range(d):
            one = m < 2 or u[0, i, j] < p_one_cluster
            centre = u[2, i, j] < (p_one_center if one else p_two_centers)
            # one cluster: the group of a random rank (size-proportional); two: r1 uniform
            ga = int(u[1, i, j] * n) % m if one else int(u[1, i, j] * m)
            ka = 0 if centre else int(u[3, i, j] * sizes[ga])
            a = X[members[ga, ka], j]
            if one:
                out[i, j] = a
                continue
            gb = (ga + 1 + int(u[4, i, j] * (m - 1))) % m  # r2 != r1, uniform over the others
            kb = 0 if centre else int(u[5, i, j] * sizes[gb])
            r = u[6, i, j]
            out[i, j] = r * a + (1 - r) * X[members[gb, kb], j]
    return out


def step_size(fes: int, max_fe: int) -> float:
    """``exp(1 - MaxFE / (MaxFE - FE + 1))``: about 1 at the start, about 0 at the end.

    The paper writes it in iterations; with a budget in FEs the iteration count of the last
    generation is not known in advance, so FEs are used (as in El-Abd's GBSO)."""
    return math.exp(1.0 - max_fe / (max_fe - fes + 1.0))
