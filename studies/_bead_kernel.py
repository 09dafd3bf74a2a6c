"""The numba kernel of :mod:`studies.proto_compiled_bead_step` (a study's prototype, not part of eqopt).

A compiled form of :meth:`eqopt.dynamics.model.BeadState.step` for the loads of the tent scenes (gravity as a
dead nodal weight, pressure folded into the springs as the complex factor ``P``, at most one wind term evaluated
from the link vectors) and the repulsion over a neighbour list, ``nsteps`` steps a call.  The floating-point
operations are BeadState's, one element at a time instead of one array at a time:

* springs: ``a = 2kl / |dz|``, ``b1 = (2k + Re P - a) + i Im P``, ``b2 = (2k - Re P - a) - i Im P``, the
  complex products written out (``re = br dx - bi dy``, ``im = br dy + bi dx``), bead j gets ``u_j - v_{j-1}``,
  then the dead weight, then half of each wind link force to the link's first node and *then* to its second
  (numpy's two ``+=`` passes, kept as two loops so each sum is taken in numpy's order);
* repulsion: per listed pair ``mag = (r ** -6.0 - rc^-6)``, clipped at 0 (NaN kept, as ``np.maximum``),
  ``* strength / r``, the push ``d mag`` summed into a zeroed buffer over the pairs' j ends in pair order,
  then over their i ends (``np.bincount``'s order), the buffer then added to the forces;
* the step: ``V *= c``, ``V += h A``, ``X += dt V``, forces, ``A = F / m`` (ends 0), ``V += h A``, ``V *= c``,
  the damping factor ``exp(-0.5 gamma dt)`` recomputed when dt changes, dt re-limited every
  ``dt_adjust_every`` steps from ``max |V|``.

numpy 2.x evaluates two of these with its own SIMD kernels on this (AVX-512) CPU, and the kernel copies them
(checked bit for bit on 1e5 random arguments): a complex product is ``re = fma(ar, br, -(ai bi))``,
``im = fma(ar, bi, ai br)`` (:func:`fma`, LLVM's fused multiply-add), and ``abs(x + iy)`` is
``sqrt(fma(s/L, s/L, 1)) L`` with ``L = max(|x|, |y|)``, ``s = min`` (:func:`cabs`; glibc's ``hypot``
differs from it in ~35 % of the last bits).  Where it cannot follow numpy: ``r ** -6`` is glibc's ``pow``
here, numpy's is its SVML power kernel, which differs in the last bit for ~5 % of arguments - the one
remaining source of differences (the repulsion of beads in contact).  ``exp`` is glibc's in both.  Without
fastmath LLVM contracts nothing else into FMAs.

The neighbour list is not built here: when some bead has moved more than half the skin since the list's build
(the rebuild rule of :meth:`eqopt.dynamics.repulsion.Repulsion.add`), the kernel returns after the step's drift
and the caller rebuilds the list with the library's own :class:`~eqopt.dynamics.repulsion.Repulsion` (the
same k-d tree, the same pair order), then resumes the step (``resume``).
"""

import math

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.core.extending import intrinsic

# indices into the float parameter vector ``par``
(DT_STABLE, DAMPING, MAX_MOVE, MASS, TWO_KL, S1, S2, P_IM, RC_6, STRENGTH, HALF_SKIN, WIND_C, FAR_RC2, FAR_HS2,
 NEAR_HS2) = range(15)
# indices into the float state ``st`` and the integer state ``ist`` of a run
T, DT, C, C_DT = range(4)
STEPS, EVERY, HAS_WIND, REPULSIVE = range(4)
N_PAR = 15
#: squared distances this far (relative) beyond a threshold are beyond it however either side rounds: the pair's
#: push is exactly zero (numpy adds a zero), the bead has moved more than half the skin; only pairs and beads
#: closer than this to a threshold take the exact |dz| (a compiled-loop shortcut that changes no result)
MARGIN = 1e-9


@intrinsic
def fma(typingctx, a, b, c):
    """a * b + c rounded once (llvm.fma.f64), as numpy's SIMD complex product does."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)
    return sig, codegen


@nb.njit(cache=True)
def cabs(x, y):
    """numpy's SIMD ``abs`` of the complex number x + iy (finite arguments)."""
    a = abs(x)
    b = abs(y)
    big = a if a > b else b
    if big == 0.0:
        return 0.0
    r = (b if a > b else a) / big
    return math.sqrt(fma(r, r, 1.0)) * big


@nb.njit(cache=True)
def forces(X, F, acc, W, H, fdead, pi, pj, npairs, par, has_wind):
    """BeadState.forces at X into F (springs, pressure, dead weight, wind, repulsion over the listed pairs)."""
    n = X.shape[0]
    two_kl, s1, s2, pim = par[TWO_KL], par[S1], par[S2], par[P_IM]
    nim = -pim
    vr_prev = 0.0
    vi_prev = 0.0
    for j in range(n):
        if j < n - 1:
            dx = X[j + 1, 0] - X[j, 0]
            dy = X[j + 1, 1] - X[j, 1]
            a = two_kl / cabs(dx, dy)
            b1r = s1 - a
            b2r = s2 - a
            ur = fma(b1r, dx, -(pim * dy))
            ui = fma(b1r, dy, pim * dx)
            vr = fma(b2r, dx, -(nim * dy))
            vi = fma(b2r, dy, nim * dx)
        else:
            ur = 0.0
            ui = 0.0
            vr = 0.0
            vi = 0.0
        F[j, 0] = (ur - vr_prev) + fdead[j, 0]
        F[j, 1] = (ui - vi_prev) + fdead[j, 1]
        vr_prev = vr
        vi_prev = vi
    if has_wind:
        cw = par[WIND_C]   # q / l^2 of WindTerm.link_force, taken in Python as numpy takes it
        for j in range(n - 1):
            dx = X[j + 1, 0] - X[j, 0]
            dy = X[j + 1, 1] - X[j, 1]
            k = cw * dx * abs(dx)
            H[j, 0] = 0.5 * (k * dy)
            H[j, 1] = 0.5 * (-(k * dx))
        for j in range(n - 1):
            F[j, 0] += H[j, 0]
            F[j, 1] += H[j, 1]
        for j in range(n - 1):
            F[j + 1, 0] += H[j, 0]
            F[j + 1, 1] += H[j, 1]
    if npairs > 0:
        rc_6, strength = par[RC_6], par[STRENGTH]
        for b in range(n):
            acc[b, 0] = 0.0
            acc[b, 1] = 0.0
        far2 = par[FAR_RC2]
        for p in range(npairs):
            i = pi[p]
            j = pj[p]
            dx = X[j, 0] - X[i, 0]
            dy = X[j, 1] - X[i, 1]
            if dx * dx + dy * dy > far2:   # beyond the contact distance: numpy's push is a zero
                W[p, 0] = 0.0
                W[p, 1] = 0.0
                continue
            r = cabs(dx, dy)
            mag = r ** -6.0
            mag -= rc_6
            if mag < 0.0:
                mag = 0.0
            mag *= strength
            mag /= r
            W[p, 0] = dx * mag
            W[p, 1] = dy * mag
            acc[j, 0] += W[p, 0]
            acc[j, 1] += W[p, 1]
        for p in range(npairs):
            i = pi[p]
            acc[i, 0] += -W[p, 0]
            acc[i, 1] += -W[p, 1]
        for b in range(n):
            F[b, 0] += acc[b, 0]
            F[b, 1] += acc[b, 1]


@nb.njit(cache=True)
def advance(X, V, A, F, acc, W, H, Xref, fdead, pi, pj, npairs, par, st, ist, nsteps, resume):
    """``nsteps`` BeadState steps of one run; returns the steps completed.  Fewer when the neighbour list must
    be rebuilt: the run then stands after the drift of its next step, ``resume`` = True finishes it."""
    n = X.shape[0]
    t, dt, c, c_dt = st[T], st[DT], st[C], st[C_DT]
    steps, every, has_wind, repulsive = ist[STEPS], ist[EVERY], ist[HAS_WIND] != 0, ist[REPULSIVE] != 0
    mass, damping = par[MASS], par[DAMPING]
    done = 0
    while done < nsteps:
        h = 0.5 * dt
        if not (resume and done == 0):
            if c_dt != dt:
                c = math.exp(-0.5 * damping * dt)
                c_dt = dt
            for b in range(n):
                for m in range(2):
                    v = V[b, m] * c
                    v += h * A[b, m]
                    V[b, m] = v
                    X[b, m] += dt * v
            if repulsive:
                far = False
                hs, far2, near2 = par[HALF_SKIN], par[FAR_HS2], par[NEAR_HS2]
                for b in range(n):
                    ex = X[b, 0] - Xref[b, 0]
                    ey = X[b, 1] - Xref[b, 1]
                    e2 = ex * ex + ey * ey
                    if e2 > far2 or (e2 >= near2 and cabs(ex, ey) > hs):
                        far = True
                        break
                if far:
                    break
        forces(X, F, acc, W, H, fdead, pi, pj, npairs if repulsive else 0, par, has_wind)
        for b in range(n):
            for m in range(2):
                A[b, m] = F[b, m] / mass
        A[0, 0] = A[0, 1] = A[n - 1, 0] = A[n - 1, 1] = 0.0
        for b in range(n):
            for m in range(2):
                v = V[b, m] + h * A[b, m]
                V[b, m] = v * c
        t += dt
        steps += 1
        done += 1
        if steps % every == 0:
            vmax = 0.0
            for b in range(n):
                for m in range(2):
                    a = abs(V[b, m])
                    if a > vmax or a != a:
                        vmax = a
            limit = par[MAX_MOVE] / vmax if vmax > 0.0 else math.inf
            dt = limit if limit < par[DT_STABLE] else par[DT_STABLE]
    st[T], st[DT], st[C], st[C_DT] = t, dt, c, c_dt
    ist[STEPS] = steps
    return done


@nb.njit(cache=True)
def advance_many(X, V, A, F, acc, W, H, Xref, fdead, PI, PJ, NP, par, ST, IST, todo, resume, done):
    """:func:`advance` of each run k (arrays stacked along axis 0) for ``todo[k]`` steps, into ``done[k]``."""
    for k in range(X.shape[0]):
        if todo[k] > 0:
            done[k] = advance(X[k], V[k], A[k], F[k], acc[k], W[k], H[k], Xref[k], fdead, PI[k], PJ[k], NP[k],
                              par, ST[k], IST[k], todo[k], resume[k])
        else:
            done[k] = 0


def parameters(state) -> np.ndarray:
    """The float parameters of a BeadState's step (its own attributes, so the same numbers)."""
    opt = state.opt
    par = np.zeros(N_PAR)
    par[DT_STABLE], par[DAMPING], par[MAX_MOVE], par[MASS] = (state.dt_stable, opt.damping,
                                                              opt.max_displacement * state.l, state.mass)
    par[TWO_KL], par[S1], par[S2], par[P_IM] = (state._2kl, state._2k + state._P.real, state._2k - state._P.real,
                                                state._P.imag)
    rep = state._rep
    par[RC_6], par[STRENGTH], par[HALF_SKIN] = rep._rc_6, rep.strength, rep._half_skin
    par[FAR_RC2] = rep.rc ** 2 * (1.0 + MARGIN)
    par[FAR_HS2], par[NEAR_HS2] = rep._half_skin ** 2 * (1.0 + MARGIN), rep._half_skin ** 2 * (1.0 - MARGIN)
    if state._live:
        (term,) = state._live   # one wind term: the tent's g - w (pressure is in P)
        if type(term).__name__ != "WindTerm":
            raise NotImplementedError(f"the prototype kernel has no {type(term).__name__}")
        par[WIND_C] = term.intensity / state.loads.link_length ** 2
    return par


def supported(state) -> str | None:
    """Why the kernel cannot step ``state`` (None: it can)."""
    if state.loads.is_positional:
        return "positional loads (snow's shadow / drift)"
    if state.obstacles:
        return "obstacles"
    if len(state._live) > 1 or any(type(t).__name__ != "WindTerm" for t in state._live):
        return "live loads other than one wind term: " + ", ".join(type(t).__name__ for t in state._live)
    return None
