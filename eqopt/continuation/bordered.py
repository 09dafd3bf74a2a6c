"""The equations of pseudo-arclength continuation: a one-parameter family of active-set systems.

:class:`Family` holds the scene along one parameter (``scene_at``'s load ratio against gravity, or
L/x0) in FIXED scaled units (lengths by x0, loads by |g| for a load ratio, by the base scene's load
scale for L/x0), so that the unknowns of :class:`~eqopt.solvers.newton.ActiveSystem` - interior
nodes, active multipliers - mean the same at every parameter value (``DiscreteProblem.from_scene``
with ``load_unit`` fixed; by default it scales by the load scale of each scene, which changes with
the parameter).  ``pairs`` are the self-contact node pairs of the constraint set (rows after the
links and obstacles): the tracer grows them along the branch (:meth:`Family.with_pairs`).

:class:`Bordered` is the system Newton solves on a branch: the active-set equations ``R(z, lam) = 0``
bordered by the pseudo-arclength equation ``w t . (u - u_pred) = 0`` (``u = (z, lam)``), with the
Newton matrix ``[[J, dR/dlam], [w t^T]]``.  ``J`` is the Newton matrix of ``ActiveSystem``;
``dR/dlam`` is the exact ``R(z, 1) - R(z, 0)`` for a load ratio whose kind declares its forces linear in
the intensity (``LoadKind.linear_in_intensity``: R is then affine in lam), else a central finite
difference of the residual in the parameter (O(delta^2) for L/x0).  Along a load ratio the constraint
set is built once (it depends on N, l, the obstacles, the user rows and the pairs, not on the load) and
each new value only rescales the parameter's load term (:meth:`Family.at`).  It has the interface of
``ActiveSystem`` that :func:`~eqopt.solvers.newton.iterate` uses, so the corrector is the project's
damped Newton.  :func:`tangent` gives the unit tangent of the branch and the sign of the bordered
determinant (which changes sign at a simple branch point, not at a fold).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..cache import BoundedCache
from ..constraints import ConstraintSet, normalise_pairs
from ..scene import Scene
from ..solvers.base import DiscreteProblem
from ..solvers.newton import ActiveSystem
from ..solvers.newton.linalg import lu_determinant_sign
from ..discrete import LoadModel
from ..loads.registry import parameter_kind, parameter_sense
from .sweeps import scene_at

__all__ = ["Family", "Bordered", "tangent", "null_tangent", "null_vector", "family_sense", "FD_STEP", "START_SINGULAR_RTOL"]

#: relative finite-difference step of dR/dlam (central difference: truncation O(h^2) ~ 1e-12 for L/x0,
#: round-off ~ eps / h ~ 1e-10 relative; the load ratios are linear in lam, so only round-off remains)
FD_STEP = 1e-6
_CACHE = 16
#: active-set systems kept per family (LRU): a Newton iterate's residual and Jacobian share one, and the linear
#: dR/dlam's two systems at lam = 0 and 1 are re-used at every Jacobian of the same active set
_SYSTEMS = 32


class _RescaledProblem(DiscreteProblem):
    """A :class:`DiscreteProblem` of a family along a load ratio whose ``scene`` (the scene at its value, what
    ``scene_at`` gives) is made when first read: Newton's iterates only need the scaled model."""

    def __getattr__(self, name):
        if name != "scene":
            raise AttributeError(name)
        scene = scene_at(*self.__dict__["_scene_args"])
        object.__setattr__(self, "scene", scene)
        return scene


def _rescaled(ref: DiscreteProblem, model: LoadModel, scene_args: tuple) -> DiscreteProblem:
    """``ref`` with another load model and its scene made lazily from ``scene_at(*scene_args)``."""
    prob = object.__new__(_RescaledProblem)
    fields = {k: v for k, v in ref.__dict__.items() if k != "scene"}
    prob.__dict__.update(fields, model=model, _scene_args=scene_args)
    return prob


class Family:
    """The scene along ``parameter`` in fixed scaled units (see the module docstring)."""

    def __init__(self, scene: Scene, parameter: str, pairs: np.ndarray | None = None):
        self.scene, self.parameter = scene, parameter
        if parameter == "L":
            self.q = scene.load.scale
        else:
            self.q = abs(scene.load.intensity("g"))
            if self.q == 0.0:
                raise ValueError(f"scene.load.g is 0: a load-ratio trace over {parameter}/g needs gravity")
        self.pairs = normalise_pairs(pairs)
        self._cache = BoundedCache(_CACHE, "family: (problem, constraints) by value")
        self._systems = BoundedCache(_SYSTEMS, "family: active-set systems by (value, active set)")
        kind = None if parameter == "L" else parameter_kind(parameter)
        #: dR/dlam is R(1) - R(0): a load ratio whose kind's forces are linear in its intensity
        self.linear = bool(kind is not None and kind.linear_in_intensity)
        self._ref = None    # a load ratio's (problem at lam = 1, constraint set, index of the parameter's term)

    def at(self, value: float) -> tuple[DiscreteProblem, ConstraintSet]:
        """The scaled problem and constraint set at one parameter value (small LRU cache)."""
        key = float(value)
        return self._cache.get_or_build(key, lambda: self._build(key))

    def _build(self, value: float) -> tuple[DiscreteProblem, ConstraintSet]:
        """What ``DiscreteProblem.from_scene`` and ``ConstraintSet.build`` give at ``value``, the same numbers.

        Along a load ratio only the parameter's term changes: the problem at lam = 1 is built once, and at
        another value its model gets that term with the intensity a fresh build computes, ``(sense lam g) / q``
        (same operations, same order); the link weights (dead terms only) and the constraint set are shared.
        A parameter term that is dead (it would change the link weights) or not a dataclass is rebuilt."""
        if self.parameter == "L":
            prob = DiscreteProblem.from_scene(scene_at(self.scene, self.parameter, value), load_unit=self.q)
            return prob, ConstraintSet.build(prob, self.pairs)
        if self._ref is None:
            prob = DiscreteProblem.from_scene(scene_at(self.scene, self.parameter, 1.0), load_unit=self.q)
            letter = parameter_kind(self.parameter).letter
            own = [k for k, t in enumerate(prob.model.terms) if t.kind == letter]
            fast = len(own) == 1 and not prob.model.terms[own[0]].is_dead and \
                hasattr(prob.model.terms[own[0]], "__dataclass_fields__")
            self._ref = (prob, ConstraintSet.build(prob, self.pairs), own[0] if fast else None)
        ref, cons, k = self._ref
        if k is None:
            return DiscreteProblem.from_scene(scene_at(self.scene, self.parameter, value), load_unit=self.q), cons
        g = self.scene.load.intensity("g")
        terms = list(ref.model.terms)
        terms[k] = replace(terms[k], intensity=parameter_sense(self.parameter) * value * g / self.q)
        model = LoadModel(terms, ref.model.segments, ref.model.link_length, ref.model.link_weight)
        return _rescaled(ref, model, (self.scene, self.parameter, value)), cons

    def with_pairs(self, pairs, active: np.ndarray) -> tuple["Family", np.ndarray]:
        """(the family with ``pairs`` added to its self-contact rows, ``active`` mapped onto its rows).

        The added rows are inactive.  Pair rows are stored in lexicographic order after the links and
        obstacles, so the active rows keep their relative order: a state's unknowns ``u`` (links, active
        pairs, active obstacles, each block in row order) mean the same in both families."""
        new_pairs = normalise_pairs(np.concatenate([self.pairs, np.asarray(pairs, int).reshape(-1, 2)]))
        fam = Family(self.scene, self.parameter, new_pairs)
        if len(new_pairs) == len(self.pairs):
            return self, active
        s = active.size - len(self.pairs)          # the first pair row (links and obstacles come first)
        act = np.zeros(s + len(new_pairs), dtype=bool)
        act[:s] = active[:s]
        base = self.scene.segments + 1
        on = self.pairs[active[s:]]
        act[s + np.searchsorted(new_pairs[:, 0] * base + new_pairs[:, 1], on[:, 0] * base + on[:, 1])] = True
        return fam, act

    def system(self, value: float, active: np.ndarray) -> ActiveSystem:
        """The active-set system at one parameter value (small LRU cache by value and active set)."""
        act = np.asarray(active, dtype=bool)
        return self._systems.get_or_build((float(value), act.tobytes()),
                                          lambda: ActiveSystem(*self.at(value), act.copy()))

    def d_residual(self, z: np.ndarray, value: float, active: np.ndarray) -> np.ndarray:
        """dR/dlam at (z, lam): R(z, 1) - R(z, 0) where R is affine in lam (:attr:`linear`), else a central
        difference (see :data:`FD_STEP`)."""
        if self.linear:
            return self.system(1.0, active).residual(z) - self.system(0.0, active).residual(z)
        return self.central_difference(z, value, active)

    def central_difference(self, z: np.ndarray, value: float, active: np.ndarray) -> np.ndarray:
        """dR/dlam at (z, lam) by a central difference (see :data:`FD_STEP`)."""
        h = FD_STEP * max(1.0, abs(value))
        return (self.system(value + h, active).residual(z) - self.system(value - h, active).residual(z)) / (2 * h)


class Bordered:
    """Active-set equations plus the pseudo-arclength equation, for :func:`~eqopt.solvers.newton.iterate`.

    Unknowns ``u = (z, lam)``; ``pred`` the predicted point, ``t`` the unit tangent of the last point,
    ``w`` the weights of the arclength norm (``sum w_i du_i^2``; 1 for lam).
    """

    def __init__(self, family: Family, active: np.ndarray, pred: np.ndarray, t: np.ndarray, w: np.ndarray):
        self.family, self.active = family, np.asarray(active, dtype=bool)
        base = family.system(pred[-1], self.active)
        self.base = base
        self.p, self.N, self.l, self.load_ref, self.nx = base.p, base.N, base.l, base.load_ref, base.nx
        self.size = base.size + 1
        self.pred, self.t, self.w = pred, t, w

    def residual(self, u: np.ndarray) -> np.ndarray:
        sysm = self.family.system(u[-1], self.active)
        return np.append(sysm.residual(u[:-1]), np.dot(self.w * self.t, u - self.pred))

    def jacobian(self, u: np.ndarray):
        return bordered_jacobian(self.family, self.active, u, self.w * self.t)

    def band_order(self):
        return None  # the border row is dense: sparse LU

    def max_multiplier(self, u: np.ndarray) -> float:
        return self.base.max_multiplier(u[:-1])


def bordered_jacobian(family: Family, active: np.ndarray, u: np.ndarray, row: np.ndarray):
    """COO triplets of ``[[J, dR/dlam], [row]]`` at ``u = (z, lam)``."""
    z, lam = u[:-1], u[-1]
    r, c, v = family.system(lam, active).jacobian(z)
    n = z.size
    col = family.d_residual(z, lam, active)
    rows = np.concatenate([r, np.arange(n), np.full(n + 1, n)])
    cols = np.concatenate([c, np.full(n, n), np.arange(n + 1)])
    return rows, cols, np.concatenate([v, col, row])


def tangent(family: Family, active: np.ndarray, u: np.ndarray, t_prev: np.ndarray, w: np.ndarray
            ) -> tuple[np.ndarray, int]:
    """Unit tangent (weighted norm, ``t . w t_prev > 0``) at ``u`` and the sign of the bordered determinant.

    Solves ``[[J, dR/dlam], [w t_prev^T]] t = e_last``; the sign of that determinant equals the sign
    of ``det [[J, dR/dlam], [t^T]]`` (its last row differs by a row-space part, which does not change
    the determinant, and a positive multiple of ``t``).  Raises ``RuntimeError`` when it is singular.
    """
    rows, cols, vals = bordered_jacobian(family, active, u, w * t_prev)
    A = sp.csc_matrix((vals, (rows, cols)), shape=(u.size, u.size))
    lu = spla.splu(A)
    rhs = np.zeros(u.size)
    rhs[-1] = 1.0
    t = lu.solve(rhs)
    if not np.all(np.isfinite(t)):
        raise RuntimeError("bordered matrix is singular")
    t /= np.sqrt(np.sum(w * t * t))
    return t, lu_determinant_sign(lu)


def weights(size: int) -> np.ndarray:
    """Arclength weights: the state components share weight 1 (w = 1/n each), the parameter has 1."""
    w = np.full(size, 1.0 / max(size - 1, 1))
    w[-1] = 1.0
    return w


#: the Jacobian at fixed parameter counts as singular at a trace's start when its null vector estimate v
#: (inverse iteration) has |J v| below this times |J| |v| (max norms); round-off there is ~1e-14, a regular
#: state's smallest singular value is O(l) relative
START_SINGULAR_RTOL = 1e-9


def null_vector(family: Family, u: np.ndarray, active: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Null vector of J (size of z) at a nearly singular state by inverse iteration from a seeded start;
    ``fallback`` where J is exactly singular."""
    sysm = family.system(u[-1], active)
    r, c, v = sysm.jacobian(u[:-1])
    J = sp.csc_matrix((v, (r, c)), shape=(sysm.size,) * 2)
    x = np.random.default_rng(0).standard_normal(sysm.size)
    try:
        lu = spla.splu(J)
        for _ in range(4):
            x = lu.solve(x)
            x /= np.max(np.abs(x))
    except RuntimeError:  # exactly singular: the fallback is as good a guess as any
        x = np.array(fallback, dtype=float)
    return x


def null_tangent(family: Family, u: np.ndarray, active: np.ndarray, w: np.ndarray) -> np.ndarray | None:
    """The first tangent of a trace whose start has a singular Jacobian at fixed parameter (a state on a
    family at one parameter value, or at a fold): the null vector (v, 0), whatever the parameter column does
    - where that column lies in J's range the bordered matrix is singular too and its solution is round-off
    (the BLAS kernel decided the branch) - oriented by :func:`family_sense`.  None at a regular start."""
    sysm = family.system(u[-1], active)
    v = null_vector(family, u, active, np.zeros(sysm.size))
    r, c, vals = sysm.jacobian(u[:-1])
    J = sp.csc_matrix((vals, (r, c)), shape=(sysm.size,) * 2)
    scale = np.max(np.abs(v)) if np.all(np.isfinite(v)) else 0.0
    if scale == 0.0 or np.max(np.abs(J @ v)) > START_SINGULAR_RTOL * np.max(np.abs(vals)) * scale:
        return None
    t = np.append(v, 0.0)
    t /= np.sqrt(np.sum(w * t * t))
    return -t if family_sense(t, sysm.nx) < 0 else t


def family_sense(t: np.ndarray, nx: int) -> float:
    """The sense of a tangent along a family at fixed parameter, by a physical rule instead of round-off:
    positive when the string's mean height rises along ``t`` (``t[:nx]``: the interior nodes' moves); for a
    mode that keeps the mean height, when its mean abscissa grows."""
    m = t[:nx].reshape(-1, 2)
    dy, dx = float(np.sum(m[:, 1])), float(np.sum(m[:, 0]))
    return dy if abs(dy) > 1e-6 * float(np.sum(np.abs(m))) else dx
