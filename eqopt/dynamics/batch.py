"""K bead runs of one scene integrated in lockstep: one (K, N+1, 2) state, each numpy call serving every run.

At the sizes discover relaxes (N = 50 - 100) a bead step is numpy call overhead (~30 small array operations),
not arithmetic, so K independent runs of one scene (:class:`~eqopt.dynamics.model.BeadState` each: same string,
loads and options; their own positions, velocities, time step and neighbour list) cost little more than one
when stepped together.  :class:`BeadBatch` does exactly the floating-point operations of
:meth:`BeadState.step <eqopt.dynamics.model.BeadState.step>` on every run - the same per-run time step and its
adjustment, the same damping factor (``math.exp``), the spring, load, repulsion and obstacle forces in the same
order, each run's neighbour list rebuilt when that run's beads have moved half the skin, and the repulsion
summed per bead in the run's own pair order - so each run's trajectory is its unbatched trajectory to the last
bit.  Runs can be handed back to their :class:`BeadState` (:meth:`BeadBatch.sync`, e.g. for the settling rule's
linearisation or a kick off a saddle), taken from it again (:meth:`BeadBatch.load`) and dropped when finished
(:meth:`BeadBatch.keep`).  Runs need not start at the same step: a run carried on from an earlier batch joins new
ones (its step count a multiple of ``dt_adjust_every`` ahead of theirs, so that every run adjusts its time step at
its own every ``dt_adjust_every``-th step, as alone).  The run loop (settling rule, monitors) is the caller's: see
:func:`eqopt.discovery.relaxation.relax_many`.
"""

from __future__ import annotations

import math

import numpy as np

from .model import BeadState
from .options import DynamicsError
from .repulsion import scatter_indices

__all__ = ["BeadBatch"]


class BeadBatch:
    """Runs ``states`` (BeadStates of one scene and one options object) stepped together.

    ``X``, ``V``, ``A``: (K, N+1, 2) positions, velocities, accelerations (non-dimensional); ``t``, ``dt``: (K,)
    each run's time and time step; ``taken``: the steps the batch has taken (lockstep), run ``k`` at step
    :meth:`steps_of` (k) = its start's step + ``taken``; ``steps``: the runs' common step (where they started at
    one).  ``blown``: run index -> (message, positions, time, steps) for runs whose neighbour search met
    non-finite positions (where it did, :meth:`BeadState.step` raises; here the run goes on without repulsion,
    and the caller ends it and clears the entry)."""

    def __init__(self, states: list[BeadState]):
        if not states:
            raise DynamicsError("states", states, "must hold at least one BeadState")
        s0 = states[0]
        for s in states[1:]:
            if s.scene is not s0.scene or s.opt is not s0.opt:
                raise DynamicsError("states", s, "a batch's runs share one scene and one options object")
            if (s.steps - s0.steps) % s0.opt.dt_adjust_every:
                raise DynamicsError("states", s.steps, f"a batch's runs start at steps a multiple of dt_adjust_every "
                                    f"({s0.opt.dt_adjust_every}) apart (the first at {s0.steps})")
        self.states = list(states)
        self.s0 = s0
        self.X = np.ascontiguousarray(np.stack([s.X for s in states]), dtype=np.float64)
        self.V = np.stack([s.V for s in states])
        self.A = np.stack([s.A for s in states])
        self.t = np.array([s.t for s in states], dtype=float)
        self.dt = np.array([s.dt for s in states], dtype=float)
        self.first = np.array([s.steps for s in states], dtype=np.int64)   # each run's step at the batch's start
        self.taken = 0
        self.blown: dict[int, tuple] = {}
        self._coefs = False      # the damping factors and half steps of dt computed
        self._hA = None          # h A of the last step (its second half-kick is the next one's first)
        self._lists_changed = True
        self._Zref = np.zeros((len(states), self.X.shape[1]), dtype=np.complex128)
        for k, s in enumerate(states):
            if s._rep.X_ref is not None:
                self._Zref[k] = s._rep._Z_ref
        self._solo = False
        if len(states) == 1:
            self._go_solo()

    def _go_solo(self) -> None:
        """One run left: it steps as its own BeadState (the same operations without the batch's bookkeeping,
        measured 1.2x faster at N = 100), the batch's arrays views of the state's."""
        s = self.states[0]
        s.X, s.V, s.A = self.X[0].copy(), self.V[0].copy(), self.A[0].copy()
        s.t, s.dt, s.steps = float(self.t[0]), float(self.dt[0]), self.steps_of(0)
        self._solo = True
        self._view()

    def _view(self) -> None:
        s = self.states[0]
        self.X, self.V, self.A = s.X[None], s.V[None], s.A[None]
        self.t[0], self.dt[0], self.taken = s.t, s.dt, s.steps - int(self.first[0])

    @property
    def size(self) -> int:
        return len(self.states)

    def steps_of(self, k: int) -> int:
        """The steps run ``k`` has taken (from its own start, across the batches it ran in)."""
        return int(self.first[k]) + self.taken

    @property
    def steps(self) -> int:
        """The runs' common step count; a DynamicsError where they started at different steps (:meth:`steps_of`)."""
        if np.any(self.first != self.first[0]):
            raise DynamicsError("steps", self.first.tolist(), "the runs are at different steps: use steps_of(k)")
        return self.steps_of(0)

    # ---- runs in and out ---------------------------------------------------
    def sync(self, k: int) -> BeadState:
        """Run ``k``'s BeadState with the batch's positions, velocities, accelerations, time and step of it."""
        s = self.states[k]
        if not self._solo:
            s.X, s.V, s.A = self.X[k].copy(), self.V[k].copy(), self.A[k].copy()
            s.t, s.dt, s.steps = float(self.t[k]), float(self.dt[k]), self.steps_of(k)
        return s

    def load(self, k: int) -> None:
        """Take run ``k``'s state back from its BeadState (after the caller moved it, e.g. a kick)."""
        s = self.states[k]
        if self._solo:
            self._view()
            return
        self.X[k], self.V[k], self.A[k] = s.X, s.V, s.A
        self.t[k], self.dt[k] = s.t, s.dt
        self._hA = None
        self._coefs = False
        self._Zref[k] = s._rep._Z_ref if s._rep.X_ref is not None else 0.0
        self._lists_changed = True

    def keep(self, mask) -> None:
        """Keep the runs where ``mask`` is true (in order), drop the others."""
        mask = np.asarray(mask, dtype=bool)
        self.states = [s for s, m in zip(self.states, mask) if m]
        self.X, self.V, self.A = self.X[mask], self.V[mask], self.A[mask]
        self.t, self.dt, self._Zref = self.t[mask], self.dt[mask], self._Zref[mask]
        self.first = self.first[mask]
        self._hA = None if self._hA is None else self._hA[mask]
        self._coefs = False
        self._lists_changed = True
        if len(self.states) == 1 and not self._solo:
            self._go_solo()

    def nodes(self, k: int) -> np.ndarray:
        return self.X[k] * self.s0.x0

    def max_velocity(self) -> np.ndarray:
        """Each run's largest velocity component (as :meth:`BeadState.max_velocity`)."""
        return np.abs(self.V).max(axis=(1, 2))

    # ---- forces --------------------------------------------------------------
    def forces(self, X: np.ndarray) -> np.ndarray:
        """:meth:`BeadState.forces` of every run at X (K, N+1, 2), the same operations in the same order."""
        s = self.s0
        F = s._chain_forces(X)
        if s.loads.is_positional:
            F += np.stack([s.loads.forces(Xk) for Xk in X])
        if s.repulsive:
            self._repulsion(X, X.view(np.complex128)[..., 0], F)
        if s.obstacles:
            for k, st in enumerate(self.states):
                st._obstacles(X[k], F[k])
        return F

    def _repulsion(self, X: np.ndarray, Z: np.ndarray, F: np.ndarray) -> None:
        rep0 = self.s0._rep
        far = np.abs(Z - self._Zref).max(axis=1) > rep0._half_skin
        if far.any() or self._lists_changed:
            for k, s in enumerate(self.states):
                if s._rep.X_ref is None or far[k]:
                    self._build(k, s._rep, X[k])
            self._combine()
        if not self._I.size:
            return
        rep0.push(Z.reshape(-1), self._I, self._J, self._scatter, F)

    def _build(self, k: int, rep, Xk: np.ndarray) -> None:
        try:
            rep.build(Xk)
        except ValueError as exc:   # the neighbour search met non-finite positions: the run diverged
            self.blown.setdefault(k, (str(exc), Xk.copy(), float(self.t[k]), self.steps_of(k)))
            rep.set_pairs(np.zeros((0, 2), dtype=int))
            rep.X_ref = Xk.copy()
            rep._Z_ref = rep.X_ref.view(np.complex128)[:, 0]
        self._Zref[k] = rep._Z_ref

    def _combine(self) -> None:
        """The runs' neighbour lists as one, indices offset into the flattened (K (N+1)) beads, run by run: each
        bead's pushes are summed in its own run's pair order."""
        n = self.X.shape[1]
        reps = [s._rep for s in self.states]
        self._I = np.concatenate([r._i + k * n for k, r in enumerate(reps)])
        self._J = np.concatenate([r._j + k * n for k, r in enumerate(reps)])
        self._scatter = scatter_indices(self._I, self._J)
        self._lists_changed = False

    def _accel(self, X: np.ndarray) -> np.ndarray:
        A = self.forces(X)
        A /= self.s0.mass
        A[:, ::A.shape[1] - 1] = 0.0   # the fixed end beads
        return A

    # ---- integration -----------------------------------------------------------
    def step(self) -> None:
        """One damped velocity-Verlet step of every run (:meth:`BeadState.step`, run by run)."""
        if self._solo:
            st = self.states[0]
            try:
                st.step()
            except ValueError as exc:   # as in _build: the neighbour search met non-finite positions
                self.blown.setdefault(0, (str(exc), st.X.copy(), st.t, st.steps))
                st._rep.set_pairs(np.zeros((0, 2), dtype=int))
                st.t, st.steps = st.t + st.dt, st.steps + 1
            self._view()
            return
        s = self.s0
        opt = s.opt
        if not self._coefs:
            self._c = np.array([math.exp(-0.5 * opt.damping * dt) for dt in self.dt])[:, None, None]
            self._h = (0.5 * self.dt)[:, None, None]
            self._dtv = self.dt[:, None, None]
            self._hA = None
            self._coefs = True
        V = self.V
        V *= self._c
        V += self._hA if self._hA is not None else self._h * self.A
        self.X += self._dtv * V
        self.A = self._accel(self.X)
        hA = self._h * self.A
        V += hA
        V *= self._c
        self._hA = hA
        self.t += self.dt
        self.taken += 1
        if self.steps_of(0) % opt.dt_adjust_every == 0:   # every run's (their starts a multiple of it apart)
            vmax = self.max_velocity()
            reach = opt.max_displacement * s.l
            with np.errstate(divide="ignore", invalid="ignore"):
                limit = np.where(vmax > 0.0, reach / np.where(vmax > 0.0, vmax, 1.0), math.inf)
            dt = np.minimum(s.dt_stable, limit)
            if not np.array_equal(dt, self.dt):
                self.dt = dt
                self._coefs = False
