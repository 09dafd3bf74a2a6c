"""Snow: ``Snow(s, shedding=None, drift=None, shadow=True)``, s per unit horizontal length, vertical, downward.

Snow falls vertically and lies per horizontal projection.  On a bare string without shedding it is the
bridge load acting downward: link j carries the vertical load ``s |dx_j|`` (half to each end node), and the
continuum components are ``f_n = s c|c|``, ``f_t = s |c| sin a`` (c = cos a), exactly those of
:func:`~eqopt.loads.Bridge`.  Three options change it, each a factor on link j's load:

* **shedding** (:class:`Shedding`): the shape coefficient mu at the link's slope angle
  ``beta = atan(|dy|/|dx|)`` (0 to 90 degrees), EN 1991-1-3:2003, Table 5.2 / Figure 5.1 (monopitch and
  pitched roofs, snow not prevented from sliding off), applied *locally*, link by link::

      mu1(beta) = 0.8                      for 0 <= beta <= 30 deg
                = 0.8 (60 - beta) / 30     for 30 < beta < 60 deg
                = 0                        for beta >= 60 deg

  (``Shedding(start, stop, mu0)``: the breakpoints and the plateau; the default is EN's.)  EN gives mu1 for
  the whole pitch of a plane roof; using it as a function of the local slope of a curved roof is a
  modelling choice made here (EN's own rule for a curved roof is the cylindrical coefficient mu3 of
  §5.3.5, :func:`mu3_cylindrical`; ``docs/snow.md`` compares the two on one roof).  The factor multiplies the
  ground-snow intensity given as ``s``: ``s`` is then the characteristic ground value ``s_k`` (times the
  exposure and thermal coefficients) and the roof carries ``mu s``.  Without shedding the factor is 1 (``s`` is
  the snow on the roof itself).
* **drift** (:class:`Drift`): a non-uniform intensity ``s phi(xi)``, ``phi`` piecewise linear in the
  fraction ``xi = (x - x_left) / (x_right - x_left)`` of the span between the supports (constant beyond the
  end samples), evaluated at the link's midpoint; ``phi >= 0``.  Written in xi, the profile does not depend
  on the units or on the solvers' scaling of lengths, and :meth:`SnowTerm.mirrored` is ``phi(1 - xi)``.
* **shadow** (default on): only the parts of the string seen from above get snow.  Each link's horizontal
  projection is sampled at ``SHADOW_SAMPLES`` points (the midpoints of equal sub-intervals); a sample is
  shadowed when any *other* link of the string crosses its vertical at a greater height; the link gets the
  exposed fraction of its samples (:func:`exposure`).  On a string that is a graph over x (every link
  advancing in x) nothing is shadowed and the load is the bridge load; on a curled string or a double
  strand the lower parts get none.

Shadowing makes the load non-local (link j's load depends on the whole string) and non-smooth (the exposed
fraction is piecewise constant in the configuration, jumping when a sample's cover changes).  How the solvers
treat it: the exposure is evaluated from the current configuration at every force evaluation and is *frozen*
in the derivative (its derivative is zero almost everywhere, so the Jacobian of the frozen-mask load is the
exact Jacobian away from the jumps): each Newton iteration is a step of a fixed-point iteration on the
mask, and a converged Newton solve has a mask consistent with its own state.  The force balance then holds
exactly with that mask (the independent check re-evaluates it).  Where the mask flips between iterates
(a sample exactly at a shadow edge) Newton may stall; the solver then reports its failure.  The IPOPT
least-squares fallback and the continuum method cannot evaluate a mask: the continuum method refuses
terms that depend on positions, and shooting skips them (the recursion sees one link at a time).

Terms that depend on positions (shadow or drift) declare ``positional``; :class:`eqopt.discrete.LoadModel`
evaluates them on the nodes (:meth:`SnowTerm.link_forces_at`, :meth:`SnowTerm.link_jacobian_at`).  Without
shadow and drift the term is the one link-force expression like every other kind (:attr:`link_force`).

The snow is a *follower of the current projection* like the bridge load: at every state the load is what a
snowfall of total depth s would leave on that state.  Real snow that fell on earlier states stays on the
material where it landed; that history-dependent load is not modelled (see ``docs/snow.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from . import expression
from .base import ClassicalTerm, Load, check_real
from .registry import get_load_kind, register_load_kind

__all__ = ["Shedding", "Drift", "SnowTerm", "Snow", "mu1", "mu3_cylindrical", "exposure", "SHADOW_SAMPLES",
           "EN_MU1", "EN_START", "EN_STOP"]

#: EN 1991-1-3 Table 5.2: mu1 = 0.8 up to 30 degrees, falling linearly to 0 at 60 degrees
EN_MU1, EN_START, EN_STOP = 0.8, 30.0, 60.0
#: samples per link of the shadow test: the exposed fraction is resolved to 1/4 of a link (the load's error
#: at a shadow edge is then at most l/8 of projection per edge, below the O(l) of the lumping itself)
SHADOW_SAMPLES = 4


def _degrees(label: str, value) -> float:
    v = check_real(label, value)
    if not 0.0 <= v <= 90.0:
        raise ValueError(f"{label} must be an angle in degrees between 0 and 90, got {v!r}")
    return v


@dataclass(frozen=True)
class Shedding:
    """Local slope shedding: mu(beta) = mu0 up to ``start`` degrees, linearly to 0 at ``stop``, 0 beyond."""

    start: float = EN_START
    stop: float = EN_STOP
    mu0: float = EN_MU1

    def __post_init__(self):
        start = _degrees("snow.shedding.start", self.start)
        stop = _degrees("snow.shedding.stop", self.stop)
        if not start < stop:
            raise ValueError(f"snow.shedding: the angles must increase, start < stop, got start = {start!r}, "
                             f"stop = {stop!r} degrees")
        mu0 = check_real("snow.shedding.mu0", self.mu0)
        if not mu0 > 0.0:
            raise ValueError(f"snow.shedding.mu0 must be positive, got {mu0!r}")
        for name, v in (("start", start), ("stop", stop), ("mu0", mu0)):
            object.__setattr__(self, name, v)

    def mu(self, beta_degrees) -> np.ndarray:
        """The coefficient at slope angles ``beta`` (degrees, 0..90)."""
        b = np.asarray(beta_degrees, dtype=float)
        return self.mu0 * np.clip((self.stop - b) / (self.stop - self.start), 0.0, 1.0)

    def as_list(self) -> list[float]:
        return [self.start, self.stop, self.mu0]


def mu1(beta_degrees) -> np.ndarray:
    """EN 1991-1-3 Table 5.2's pitched-roof coefficient mu1 at slope angles ``beta`` (degrees)."""
    return Shedding().mu(beta_degrees)


def mu3_cylindrical(rise: float, width: float) -> float:
    """EN 1991-1-3 §5.3.5, eq. (5.5): a cylindrical roof's drifted coefficient mu3 = 0.2 + 10 h/b, at most 2.0
    (``rise`` h, ``width`` b; mu3 = 0 where the roof slope exceeds 60 degrees, Figure 5.5)."""
    h, b = check_real("rise", rise), check_real("width", width)
    if not (h >= 0.0 and b > 0.0):
        raise ValueError(f"mu3_cylindrical needs rise >= 0 and width > 0, got rise = {h!r}, width = {b!r}")
    return min(0.2 + 10.0 * h / b, 2.0)


@dataclass(frozen=True)
class Drift:
    """A non-uniform snow factor phi(xi) >= 0, piecewise linear through ``(xi_k, phi_k)``, xi the span fraction."""

    xi: tuple
    phi: tuple

    def __post_init__(self):
        xi = tuple(check_real(f"snow.drift xi[{k}]", v) for k, v in enumerate(np.ravel(self.xi).tolist()))
        phi = tuple(check_real(f"snow.drift phi[{k}]", v) for k, v in enumerate(np.ravel(self.phi).tolist()))
        if len(xi) != len(phi) or len(xi) < 2:
            raise ValueError(f"snow.drift needs at least two (xi, phi) samples of equal count, got {len(xi)} xi "
                             f"and {len(phi)} phi")
        if any(b <= a for a, b in zip(xi, xi[1:])):
            raise ValueError(f"snow.drift: xi must increase strictly, got {list(xi)}")
        bad = [(k, v) for k, v in enumerate(phi) if v < 0.0]
        if bad:
            k, v = bad[0]
            raise ValueError(f"snow.drift: the profile must be non-negative (snow cannot pull up), got phi[{k}] = "
                             f"{v!r} at xi = {xi[k]!r}")
        object.__setattr__(self, "xi", xi)
        object.__setattr__(self, "phi", phi)

    @staticmethod
    def make(value, label: str = "snow.drift") -> "Drift":
        """A Drift, or one from ``[[xi, phi], ...]`` samples (a scene file's form)."""
        if isinstance(value, Drift):
            return value
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{label} must be a list of [xi, phi] pairs, got {value!r}") from None
        if a.ndim != 2 or a.shape[1] != 2:
            raise ValueError(f"{label} must be a list of [xi, phi] pairs, got {value!r}")
        return Drift(tuple(a[:, 0]), tuple(a[:, 1]))

    @staticmethod
    def linear(windward: float, leeward: float) -> "Drift":
        """phi rising linearly from ``windward`` at the left support to ``leeward`` at the right one."""
        return Drift((0.0, 1.0), (windward, leeward))

    def __call__(self, xi) -> np.ndarray:
        return np.interp(np.asarray(xi, dtype=float), self.xi, self.phi)

    def slope(self, xi) -> np.ndarray:
        """d phi / d xi (piecewise constant; 0 beyond the end samples)."""
        xi = np.asarray(xi, dtype=float)
        x, p = np.asarray(self.xi), np.asarray(self.phi)
        k = np.clip(np.searchsorted(x, xi, side="right") - 1, 0, len(x) - 2)
        s = (p[k + 1] - p[k]) / (x[k + 1] - x[k])
        return np.where((xi < x[0]) | (xi > x[-1]), 0.0, s)

    def mirrored(self) -> "Drift":
        return Drift(tuple(1.0 - v for v in reversed(self.xi)), tuple(reversed(self.phi)))

    def as_list(self) -> list:
        return [[a, b] for a, b in zip(self.xi, self.phi)]


def exposure(nodes: np.ndarray, samples: int = SHADOW_SAMPLES) -> np.ndarray:
    """The exposed fraction (N,) of every link's horizontal projection: a sample point of link j is shadowed
    when another link crosses its vertical above it (see the module docstring)."""
    r = np.asarray(nodes, dtype=float)
    a, b = r[:-1], r[1:]
    n = a.shape[0]
    t = (np.arange(samples) + 0.5) / samples
    px = a[:, None, 0] + t[None, :] * (b[:, None, 0] - a[:, None, 0])      # (n, K)
    py = a[:, None, 1] + t[None, :] * (b[:, None, 1] - a[:, None, 1])
    lo, hi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])   # (n,) every link's projection
    dx = b[:, 0] - a[:, 0]
    X = px.reshape(-1)[:, None]                                          # (n K, 1) against (1, n) links
    inside = (X > lo[None, :]) & (X < hi[None, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(inside, (X - a[None, :, 0]) / np.where(dx == 0.0, 1.0, dx)[None, :], 0.0)
    yi = a[None, :, 1] + u * (b[None, :, 1] - a[None, :, 1])
    above = inside & (yi > py.reshape(-1)[:, None])
    own = np.repeat(np.arange(n), samples)
    above[np.arange(n * samples), own] = False
    covered = above.any(axis=1).reshape(n, samples)
    return 1.0 - covered.mean(axis=1)


class _SnowForce:
    """The link force ``(0, -q mu(beta) |dx|)`` of snow with shedding, as a link-force expression (picklable)."""

    def __init__(self, shedding: Shedding | None):
        self.shedding = shedding

    def __call__(self, q, dx, dy, l, xp):
        if self.shedding is None:
            return 0.0, -(q * xp.abs(dx))
        sh = self.shedding
        beta = xp.atan2(xp.abs(dy), xp.abs(dx)) * (180.0 / math.pi)
        ramp = (sh.stop - beta) / (sh.stop - sh.start)
        mu = sh.mu0 * xp.where(beta <= sh.start, 1.0 + 0.0 * beta, xp.where(beta >= sh.stop, 0.0 * beta, ramp))
        return 0.0, -(q * mu * xp.abs(dx))


def _shed_factor(shedding, alpha) -> np.ndarray:
    if shedding is None:
        return np.ones(np.shape(alpha))
    beta = np.degrees(np.arccos(np.clip(np.abs(np.cos(alpha)), 0.0, 1.0)))
    return shedding.mu(beta)


@dataclass(frozen=True, repr=False)
class SnowTerm(ClassicalTerm, kind="s", name="snow", factory="Snow", toml_key="snow", ranks=(5, 3),
               dead=False, conservative=False, parameter="s", linear_in_intensity=True,
               description="snow / gravity, s/g (snow acting downward, with gravity)", with_gravity=True):
    """Snow ``intensity`` per unit horizontal length (downward, >= 0) with optional shedding, drift, shadow."""

    intensity: float
    shedding: Shedding | None = None
    drift: Drift | None = None
    shadow: bool = True

    def __post_init__(self):
        # no sign check here: the continuation differentiates in s by central differences, also at s = 0;
        # the user's entries (Snow, Load(s=...), scene files, subtracting snow) are checked (_non_negative)
        super().__post_init__()
        if self.shedding is not None and not isinstance(self.shedding, Shedding):
            raise ValueError(f"snow.shedding must be a Shedding (or None), got {self.shedding!r}")
        if self.drift is not None and not isinstance(self.drift, Drift):
            object.__setattr__(self, "drift", Drift.make(self.drift))
        if not isinstance(self.shadow, bool):
            raise ValueError(f"snow.shadow must be true or false, got {self.shadow!r}")

    # ---- identity -------------------------------------------------------
    def merge_key(self):
        return (self.kind, self.shedding, self.drift, self.shadow)

    def keep_at_zero(self) -> bool:
        return self.shedding is not None or self.drift is not None or not self.shadow

    def scaled(self, k: float) -> "SnowTerm":
        return replace(self, intensity=_non_negative(k * self.intensity, "load.s (snow) after scaling"))

    def mirrored(self) -> "SnowTerm":
        return self if self.drift is None else replace(self, drift=self.drift.mirrored())

    @property
    def positional(self) -> bool:
        """The load depends on where the links are (shadowing, drift), not on their directions alone."""
        return self.shadow or self.drift is not None

    @property
    def is_slope_only(self) -> bool:
        return self.drift is None

    def describe(self) -> str:
        extra = [w for w, on in (("shed", self.shedding is not None), ("drift", self.drift is not None)) if on]
        return f"s={abs(self.intensity):g}" + (f" ({', '.join(extra)})" if extra else "")

    def __repr__(self) -> str:
        args = [f"{self.intensity:g}"]
        if self.shedding is not None:
            args.append(f"shedding={self.shedding!r}")
        if self.drift is not None:
            args.append(f"drift={self.drift!r}")
        if not self.shadow:
            args.append("shadow=False")
        return f"Snow({', '.join(args)})"

    # ---- continuum --------------------------------------------------------
    def f_n(self, alpha, sigma=None):
        c = np.cos(alpha)
        return self.intensity * _shed_factor(self.shedding, alpha) * self._drift_at(sigma) * c * np.abs(c)

    def f_t(self, alpha, sigma=None):
        return (self.intensity * _shed_factor(self.shedding, alpha) * self._drift_at(sigma)
                * np.abs(np.cos(alpha)) * np.sin(alpha))

    def _drift_at(self, sigma):
        # the continuum forms take s/L, not x: with drift they use xi ~ s/L, exact only where x/x0 = s/L; they
        # serve start guesses (eqopt.solvers.starts); the theory and the continuum method refuse a drift
        if self.drift is None:
            return 1.0
        return self.drift(0.5 if sigma is None else sigma)

    def cos_poly(self):
        if self.shedding is not None or self.drift is not None:
            return None
        return (0.0, 0.0, self.intensity), (0.0, 0.0, -self.intensity)

    # ---- discrete ---------------------------------------------------------
    @property
    def link_force(self):
        return _SnowForce(self.shedding)

    def factors(self, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(k_j, dk_j/dxi_j): every link's factor exposure x phi(xi_mid) and phi's slope part (N,) each."""
        r = np.asarray(nodes, dtype=float)
        k = exposure(r) if self.shadow else np.ones(r.shape[0] - 1)
        if self.drift is None:
            return k, np.zeros_like(k)
        span = r[-1, 0] - r[0, 0]
        if not span > 0.0:
            raise ValueError(f"snow.drift is given over the span between the supports, but the right support is "
                             f"not to the right of the left one (x0 = {span!r})")
        xi = (0.5 * (r[:-1, 0] + r[1:, 0]) - r[0, 0]) / span
        return k * self.drift(xi), k * self.drift.slope(xi) / span

    def link_forces_at(self, nodes: np.ndarray, link_length: float) -> np.ndarray:
        r = np.asarray(nodes, dtype=float)
        k, _ = self.factors(r)
        return expression.evaluate(self.link_force, self.intensity * k, np.diff(r, axis=0), link_length)

    def link_jacobian_at(self, nodes: np.ndarray, link_length: float) -> tuple[np.ndarray, np.ndarray]:
        """(J_d, J_x): d(link force)/d(d_j) (N, 2, 2) and d(link force)/d(x_mid_j) (N, 2) (exposure frozen)."""
        r = np.asarray(nodes, dtype=float)
        d = np.diff(r, axis=0)
        k, dk = self.factors(r)
        Jd = expression.jacobian(self.link_force, self.intensity * k, d, link_length)
        Jx = expression.evaluate(self.link_force, self.intensity * dk, d, link_length)
        return Jd, Jx

    def casadi_link_forces_at(self, X, link_length: float):
        """CasADi form: the drift factor exactly; the shadow cannot be written symbolically and is left out
        (the answer of a solver using this form is accepted only by the independent check with the shadow)."""
        import casadi as ca
        dx = X[1:, 0] - X[:-1, 0]
        dy = X[1:, 1] - X[:-1, 1]
        q = self.intensity
        if self.drift is not None:
            xi = (0.5 * (X[1:, 0] + X[:-1, 0]) - X[0, 0]) / (X[-1, 0] - X[0, 0])
            phi = 0 * xi + self.drift.phi[0]
            x, p = self.drift.xi, self.drift.phi
            for k in range(len(x) - 1):
                s = (p[k + 1] - p[k]) / (x[k + 1] - x[k])
                phi = phi + s * (ca.fmin(ca.fmax(xi, x[k]), x[k + 1]) - x[k])
            q = q * phi
        return expression.casadi_forces(self.link_force, q, dx, dy, link_length)

    # ---- files --------------------------------------------------------------
    def toml_value(self):
        if self.shedding is None and self.drift is None and self.shadow:
            return self.intensity
        out = {"intensity": self.intensity}
        if self.shedding is not None:
            out["shedding"] = self.shedding.as_list()
        if self.drift is not None:
            out["drift"] = self.drift.as_list()
        if not self.shadow:
            out["shadow"] = False
        return out

    @classmethod
    def from_toml_value(cls, value, field: str) -> "SnowTerm":
        if not isinstance(value, dict):
            return cls(_non_negative(check_real(field, value), field))
        known = {"intensity", "shedding", "drift", "shadow"}
        for key in value:
            if key not in known:
                raise ValueError(f"{field}.{key}: unknown key; known keys are {sorted(known)}")
        if "intensity" not in value:
            raise ValueError(f"{field}.intensity is required in a snow table")
        sh = value.get("shedding")
        if sh is not None:
            if sh is True:
                sh = Shedding()
            elif isinstance(sh, (list, tuple)) and len(sh) in (2, 3):
                sh = Shedding(*sh)
            else:
                raise ValueError(f"{field}.shedding must be true or [start, stop] or [start, stop, mu0] degrees, "
                                 f"got {sh!r}")
        drift = Drift.make(value["drift"], f"{field}.drift") if value.get("drift") is not None else None
        return cls(_non_negative(check_real(f"{field}.intensity", value["intensity"]), f"{field}.intensity"), sh, drift,
                   value.get("shadow", True))


def _non_negative(value: float, label: str) -> float:
    if value < 0.0:
        raise ValueError(f"{label} must be >= 0 (snow presses down; it cannot pull up), got {value!r}")
    return value


register_load_kind(replace(get_load_kind("s"), from_keyword=lambda v: [
    SnowTerm(_non_negative(check_real("load.s (snow)", v), "load.s (snow)"))]))


def Snow(s: float, shedding: Shedding | bool | None = None, drift=None, shadow: bool = True) -> Load:
    """Snow s per unit horizontal length, downward; ``shedding=True`` for EN 1991-1-3's mu1, ``drift`` a
    :class:`Drift` (or ``[[xi, phi], ...]``), ``shadow`` whether parts under other parts get none."""
    if shedding is True:
        shedding = Shedding()
    elif shedding is False:
        shedding = None
    s = _non_negative(check_real("load.s (snow)", s), "load.s (snow)")
    return Load(terms=(SnowTerm(s, shedding, Drift.make(drift) if drift is not None else None, shadow),))
