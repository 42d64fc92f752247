"""The epsilon-level comparison (the paper's equation 9) and its epsilon schedule (equation 10).

Equation 9 is Takahama and Sakai's comparison; the paper's first case reads ``lambda <= 0`` but
the epsilon level only makes sense as ``lambda <= eps``, which is what is implemented.

Equation 10 is a hybrid (see ../shared/notes/algorithms.md): Fan et al.'s IEpsilon branch
``(1 + tau) * phi_max`` when the feasible share ``r_k >= beta``, their reset to 0 at ``Tc``, and
Takahama's ``(1 - FEs/Tc)^cp`` factor -- applied, as the paper writes it, to ``eps(k-1)`` rather
than to ``eps(0)``, so that the factors compound from generation to generation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np


def _better(fa, va, fb, vb, eps):
    if (va <= eps and vb <= eps) or va == vb:
        return fa < fb
    return va < vb


better_one = numba.njit(cache=True)(_better)
eps_better = numba.vectorize(["b1(f8, f8, f8, f8, f8)"], cache=True)(_better)
eps_better.__doc__ = """``a <_eps b`` elementwise (a ufunc): by cost when both violations are within
eps or equal, else by violation.  ``better_one`` is the same rule for compiled loops."""


def eps_order(f: np.ndarray, v: np.ndarray, eps: float) -> np.ndarray:
    """Indices sorting a population best-first under ``<_eps``.

    Violations within eps count as 0, then ties break on cost; this total order agrees with
    :func:`eps_better` on every pair.
    """
    return np.lexsort((f, np.where(v <= eps, 0.0, v)))


def eps_best(f: np.ndarray, v: np.ndarray, eps: float) -> int:
    """Index of the best individual under ``<_eps`` (with eps = 0: Deb's feasibility rules)."""
    key = np.where(v <= eps, 0.0, v)
    candidates = np.flatnonzero(key == key.min())
    return int(candidates[np.argmin(f[candidates])])


@dataclass(frozen=True)
class EpsilonSchedule:
    """Parameters of equation 10.

    - ``rho``: eps(0) is "the top rho-th overall constraint violation" of the initial population,
      read as a percentage counted from the top, i.e. from the largest violation: the
      ``ceil(rho * NP)``-th largest (for NP = 25 and rho = 25 %, the 7th largest, i.e. the 19th
      smallest).  So the worst quarter of the initial population starts outside the eps level and
      three quarters inside, compared by cost.  Read from the other end (the 7th smallest, as in
      Takahama's theta-th best), only 7 random paths start inside eps, the first generations
      become a search for feasibility alone, and the population settles on a route before cost
      has had any say.  With GBSO-CR's other defaults unchanged, over seeds 0-99 on paper-table3,
      that reading gave 1058 +- 73 (24 runs on worse routes), this one 1021 +- 5 (none).
    - ``beta`` (0.8): feasible share above which eps is raised to ``(1 + tau) * phi_max``.
    - ``tc`` (0.8 of the budget, Fan et al.): FEs after which eps = 0.
    - ``cp`` (2, the PPS/IEpsilon value): exponent of the decay factor.  Because the factor
      multiplies ``eps(k-1)``, it compounds: after k generations of P ideas eps has shrunk by
      about ``exp(-cp * P * k^2 / (2 Tc))`` (e^-4 after 50 generations of 25).  cp = 0.5 was
      measured too and made no difference beyond noise, so the sources' value is kept.
    - ``tau`` (0.1, Fan et al.): margin above the largest violation ``phi_max`` of the population.
    """

    rho: float = 0.25
    beta: float = 0.8
    tc: float = 0.8
    cp: float = 2.0
    tau: float = 0.1

    def initial(self, violations: np.ndarray) -> float:
        ranked = np.sort(violations)[::-1]  # largest first
        index = max(int(np.ceil(self.rho * len(ranked))) - 1, 0)
        return float(ranked[index])

    def update(self, eps: float, violations: np.ndarray, fes: int, max_fe: int) -> float:
        tc = self.tc * max_fe
        if fes >= tc:
            return 0.0
        if np.count_nonzero(violations == 0) / len(violations) >= self.beta:
            return float((1 + self.tau) * violations.max())
        return float(eps * (1 - fes / tc) ** self.cp)


DEFAULT_SCHEDULE = EpsilonSchedule()
