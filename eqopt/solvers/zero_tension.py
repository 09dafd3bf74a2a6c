"""The zero-tension (H = 0) states of weight against bridge load, constructed directly.

For a load of weight plus bridge load the lumped link loads are vertical, ``f_j = (0, -W_j - q |dx_j|)``
(``q < 0`` for a bridge load pushing up: ``Gravity(g) - Bridge(p)``), so every node balances its
horizontal forces iff the horizontal tension ``H = T_j cos a_j`` is the same in every link.  With
``H = 0`` every link is either **vertical** (tension free) or carries **no tension**.  The discrete
states with H = 0 are then, exactly:

* vertical *strands* hanging from the supports (m_L and m_R links; a strand link's tension is the
  weight below it, less half the bridge load of the first zero-tension link);
* between them a chain of n zero-tension links (taut or slack: a slack link is shorter than l and
  carries T = 0 too), each node of which balances iff its two half link loads cancel:
  ``|dx_{j-1}| + |dx_j| = (W_{j-1} + W_j) / (-q)``.  For uniform weight and ``rho = W / (-q l)``
  (= g/p for gravity against bridge load) the horizontal projections alternate ``u l, (2 rho - u) l``:
  one free parameter u, fixed by the span ``sum sign_j |dx_j| = x0`` (links may fold back, dx < 0);
* the strand's bottom tension ``W - |q| |dx_1| / 2 >= 0`` (automatic: ``|dx_1| <= 2 rho l``).

Counting: N - V free angles + V strand tensions + s slack lengths against N - 1 vertical nodal balances
and 2 closure conditions, so the all-taut closure (s = 0) is over-determined by one, and with s slack
links the states form a family of dimension s - 1.  :func:`zero_tension_states` builds such states
with **two slack links** at the bottom of a downward V (the continuum's strands + V at +-theta_p,
cos theta_p = g/p, whose legs have ``|dx| = rho l`` on average): a one-parameter family (the bottom
node slides vertically, the two slack links trading their lengths), i.e. the discrete model is
``degenerate`` there.  Each state is an exact equilibrium up to round-off; the back-end hands it to the
active-set Newton and the independent check like every other start (nothing here is an answer).

Where no fold-free chain fits (the span condition is an integer condition on n for u in its band
``(max(0, 2 rho - 1), min(1, 2 rho))``), chains with up to ZERO_TENSION.max_folds folded links are
tried; states that cross themselves or bring nodes closer than the self-contact distance are left to
the caller to reject.  The states exist only for ``x0 / L <~ rho < 1`` (1 < p/g < L/x0 for g - p).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import settings as cfg

__all__ = ["ZeroTensionState", "zero_tension_applicable", "zero_tension_states"]


@dataclass(frozen=True)
class ZeroTensionState:
    """A constructed H = 0 state: nodes (N+1, 2), tensions (N,), the slack links, strands and folds."""

    nodes: np.ndarray
    tension: np.ndarray
    slack: tuple[int, ...]
    strands: tuple[int, int]
    folds: tuple[int, ...]
    u: float                # the alternating horizontal projection of the odd chain links (link lengths)

    def describe(self) -> str:
        return (f"zero-tension V (H = 0) with strands of {self.strands[0]} + {self.strands[1]} vertical links, "
                f"{len(self.slack)} slack links {list(self.slack)}, {len(self.folds)} folded link(s), "
                f"chain projections alternating {self.u:.4g} / other (link lengths)")


def _bridge_intensity(problem) -> float | None:
    """The summed bridge intensity q (scaled) when the live load is bridge load only, else None."""
    from ..loads.bridge import BridgeTerm
    live = [t for t in problem.model.terms if not t.is_dead]
    if not live or any(type(t) is not BridgeTerm for t in live):
        return None
    return float(sum(t.intensity for t in live))


def zero_tension_applicable(problem, contact_pairs=None) -> str | None:
    """None when the H = 0 construction applies (weight + bridge load pushing up, no obstacle, no
    contact row, uniform link weight), else why not."""
    q = _bridge_intensity(problem)
    if q is None:
        return "the live load is not bridge load alone"
    if q >= 0.0:
        return "the bridge load does not push up (no zero-tension link can balance its weight)"
    if problem.obstacles:
        return "obstacles"
    if contact_pairs is not None and np.size(contact_pairs):
        return "self-contact pairs"
    W = np.asarray(problem.model.link_weight, dtype=float)
    if problem.N < 3 or not np.all(W > 0.0) or not np.allclose(W, W[0], rtol=1e-12, atol=0.0):
        return "needs N >= 3 links of uniform positive weight"
    return None


def _chains(N: int, X0: float, rho: float, max_folds: int):
    """(n, u, folds_u, folds_v) of the chains whose signed projections span X0 (link lengths), best
    first: fewest folds, then u closest to rho (the continuum's legs), then n."""
    S = cfg.ZERO_TENSION
    lo = max(0.0, 2.0 * rho - 1.0) + S.band_margin
    hi = min(1.0, 2.0 * rho) - S.band_margin
    out = []
    for n in range(2, N + 1):
        nu, nv = (n + 1) // 2, n // 2            # links 0, 2, ... carry u; 1, 3, ... carry 2 rho - u
        for fu in range(0, min(max_folds, nu) + 1):
            for fv in range(0, min(max_folds - fu, nv) + 1):
                A, B = nu - 2 * fu, nv - 2 * fv  # signed counts
                if A == B:
                    # the span does not depend on u: it fits only when 2 rho B = X0 (then u is free too:
                    # the straight legs u = rho of the continuum V)
                    if abs(X0 - 2.0 * rho * B) <= S.exact_fit_rtol * X0:
                        out.append((fu + fv, 0.0, n, rho, fu, fv))
                    continue
                u = (X0 - 2.0 * rho * B) / (A - B)
                if lo < u < hi:
                    out.append((fu + fv, abs(u - rho), n, u, fu, fv))
    out.sort()
    return [(n, u, fu, fv) for _, _, n, u, fu, fv in out]


def _build(problem, n: int, u: float, fu: int, fv: int, rho: float, W: float, q: float):
    """The state of one chain: strands, a downward V with two slack links at its bottom, folds in the legs."""
    N, l = problem.N, problem.l
    Y0 = (problem.end[1] - problem.start[1]) / l
    X = np.where(np.arange(n) % 2 == 0, u, 2.0 * rho - u)
    h = np.sqrt(np.maximum(1.0 - X * X, 0.0))
    M = N - n
    # strand lengths: the middle chain's rise D = Y0 + m_L - m_R as small as the parity allows
    mL = int(np.clip(round(0.5 * (M - Y0)), 0, M))
    mR = M - mL
    D = Y0 + mL - mR
    # downward V: links before k go down, from k on up; links k-1 and k are slack (the family)
    # R(k) = D minus the taut links' rise when links < k go down, links >= k up, k-1 and k slack
    ks = np.arange(1, n)
    c = np.concatenate([[0.0], np.cumsum(h)])            # c[j] = sum of h[:j]
    down = c[ks - 1]                                     # links 0 .. k-2
    up = c[n] - c[ks + 1]                                # links k+1 .. n-1
    R = D - (up - down)
    room = h[ks - 1] + h[ks]
    with np.errstate(divide="ignore", invalid="ignore"):
        fill = np.where(room > 0.0, np.abs(R) / room, np.inf)
    if not np.any(fill < cfg.ZERO_TENSION.slack_fill):
        return None
    i = int(np.argmin(fill))
    k, R = int(ks[i]), float(R[i])
    sgn = np.where(np.arange(n) < k, -1.0, 1.0)
    dy = sgn * h
    dy[k - 1] = R * h[k - 1] / (h[k - 1] + h[k])
    dy[k] = R * h[k] / (h[k - 1] + h[k])
    dx = X.copy()
    # folds: links of the right parity spread over the legs, away from the ends and the bottom
    folds = []
    for parity, count in ((0, fu), (1, fv)):
        if not count:
            continue
        cand = [j for j in range(2, n - 2) if j % 2 == parity and abs(j - k) > 2 and abs(j - (k - 1)) > 2]
        if len(cand) < count:
            return None
        pick = [cand[int(round((i + 0.5) * len(cand) / count - 0.5))] for i in range(count)]
        folds += pick
    if len(set(folds)) != fu + fv:
        return None
    dx[folds] = -dx[folds]
    steps = np.vstack([np.tile([0.0, -1.0], (mL, 1)), np.column_stack([dx, dy]), np.tile([0.0, 1.0], (mR, 1))])
    r = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)]) * l + problem.start
    r[-1] = problem.end
    # tensions: zero in the chain; strands carry the weight below, less half the first chain link's bridge load
    T = np.zeros(N)
    # bottom node: T = W/2 + W/2 + q |dx| l / 2 (the strand's half weight and the chain link's half load)
    bottom_L = W + 0.5 * q * abs(dx[0]) * l
    bottom_R = W + 0.5 * q * abs(dx[-1]) * l
    for i in range(mL):
        T[mL - 1 - i] = bottom_L + i * W
    for i in range(mR):
        T[N - mR + i] = bottom_R + i * W
    slack = (mL + k - 1, mL + k)
    return ZeroTensionState(r, np.maximum(T, 0.0), slack, (mL, mR), tuple(mL + j for j in sorted(folds)), float(u))


def zero_tension_states(problem, limit: int | None = None) -> list[ZeroTensionState]:
    """Up to ``limit`` (ZERO_TENSION.candidates) constructed H = 0 states, best first (see the module
    docstring); [] where the construction does not apply or no chain spans the supports."""
    if zero_tension_applicable(problem) is not None:
        return []
    S = cfg.ZERO_TENSION
    limit = S.candidates if limit is None else limit
    l = problem.l
    W = float(problem.model.link_weight[0])
    q = _bridge_intensity(problem)
    rho = W / (-q * l)
    if not 0.0 < rho < 1.0:
        return []
    X0 = (problem.end[0] - problem.start[0]) / l
    # the widest fold-free chain of N links spans rho (N - 1) + min(1, 2 rho) link lengths (folds only
    # shorten it): outside 1 < p/g <~ L/x0 nothing to build, at no cost
    if X0 <= 0.0 or X0 >= rho * (problem.N - 1) + min(1.0, 2.0 * rho):
        return []
    out = []
    for n, u, fu, fv in _chains(problem.N, X0, rho, S.max_folds):
        st = _build(problem, n, u, fu, fv, rho, W, q)
        if st is not None:
            out.append(st)
            if len(out) >= limit:
                break
    return out
