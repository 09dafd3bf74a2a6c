"""The load-term protocol and :class:`Load`, a sum of terms.

A load term carries, in one place, everything eqopt needs about one kind of load:

* its continuum components ``f_n(alpha, sigma)``, ``f_t(alpha, sigma)`` per unit arc length
  (paper eqs. 2-3: ``dalpha/ds = f_n / T``, ``dT/ds = f_t``; positive like gravity);
* its share of the theory: :meth:`LoadTerm.cos_poly`, the coefficients of ``f_n`` as a
  polynomial in ``c = cos(alpha)`` on the branches ``c >= 0`` and ``c <= 0`` when such a
  closed form exists (the theory then solves for the critical roots exactly), else None
  (the theory finds them numerically);
* its discrete lumping on links of material length ``l`` (``d_j = r_{j+1} - r_j``):
  dead terms give link weights :meth:`LoadTerm.link_weights`, position-dependent ("live")
  terms a force per link shared half/half by the two end nodes, written once as the
  expression :attr:`LoadTerm.link_force` (:mod:`eqopt.loads.expression`), from which
  :meth:`LoadTerm.link_forces` (numpy), its derivative :meth:`LoadTerm.link_jacobian`
  (forward-mode AD) and :meth:`LoadTerm.casadi_link_forces` (CasADi) are evaluated;
  conservative live terms also an energy (:meth:`LoadTerm.energy`, :meth:`LoadTerm.casadi_energy`);
* flags (dead, conservative, slope-only), describe / repr pieces; its identity (letter, name,
  TOML key, ``Load`` keyword, sweep parameter) is registered in :mod:`eqopt.loads.registry`.

:class:`eqopt.discrete.LoadModel` is the discretisation of a Load's terms.  Adding a load
kind means writing one subclass of :class:`LoadTerm` (in its own module, inside or outside
the package) and its tests.
"""

from __future__ import annotations

import numbers
from abc import ABC, abstractmethod
from dataclasses import dataclass, replace
from typing import Callable, ClassVar

import numpy as np

from . import expression
from .registry import LETTERS, LoadKind, check_real, get_load_kind, kind_by_keyword, register_load_kind

__all__ = ["LoadTerm", "ClassicalTerm", "Load", "LOAD_KINDS", "check_real"]

#: The letters of the registered load kinds (the paper's "g", "p", "w", "h", then any registered later):
#: a live view of :mod:`eqopt.loads.registry`.
LOAD_KINDS = LETTERS


def cos_abs_cos(alpha) -> np.ndarray:
    """cos(a) |cos(a)|: the normal shape of the loads per unit horizontal projection (bridge, wind)."""
    c = np.cos(alpha)
    return c * np.abs(c)


def abs_cos_poly(k: float):
    """cos_poly data of k cos(a)|cos(a)|: +k c^2 for c >= 0, -k c^2 for c <= 0."""
    return (0.0, 0.0, k), (0.0, 0.0, -k)


def total_intensity(terms, kind: str) -> float:
    """The total intensity of the classical ``kind`` over ``terms`` (0 if absent)."""
    return float(sum(t.intensity for t in terms if t.kind == kind))


class LoadTerm(ABC):
    """One additive load term, ``intensity`` times a fixed shape.

    Subclasses are frozen dataclasses with a float field ``intensity`` (positive like
    gravity) and set the class attributes below.  Terms with equal :meth:`merge_key` are
    merged in a :class:`Load` by adding intensities.
    """

    kind: ClassVar[str]             # "g", "p", "w", "h" for the classical loads
    toml_key: ClassVar[str | None]  # key in a scene file's [load] table (None: not writable)
    display_rank: ClassVar[int]     # position in a Load (describe/repr order)
    lump_rank: ClassVar[int]        # order in which live link forces are summed
    is_dead: ClassVar[bool]         # position independent (a fixed vertical weight)
    is_conservative: ClassVar[bool]
    is_slope_only: ClassVar[bool] = True
    #: the link force depends on where the links are, not only on their vectors (snow's shadow and drift):
    #: such terms give ``link_forces_at(nodes, l)``, ``link_jacobian_at`` and ``casadi_link_forces_at``
    positional: ClassVar[bool] = False
    #: live terms: the lumped link force, written once as ``link_force(q, dx, dy, l, xp) -> (fx, fy)``
    #: (a staticmethod; see :mod:`eqopt.loads.expression`); None for dead terms and terms that override
    #: link_forces / link_jacobian / casadi_link_forces themselves
    link_force: ClassVar[Callable | None] = None
    intensity: float

    # ---- identity and algebra ------------------------------------------
    def merge_key(self):
        """Terms with equal keys add their intensities (default: one per kind)."""
        return (self.kind,)

    @abstractmethod
    def scaled(self, k: float) -> "LoadTerm":
        """This term with intensity multiplied by ``k``."""

    @property
    def is_zero(self) -> bool:
        return self.intensity == 0.0

    def scale(self) -> float:
        """A characteristic intensity (|intensity| for the classical terms)."""
        return abs(self.intensity)

    def mirrored(self) -> "LoadTerm":
        """The term seen from the other support (arc length reversed); slope-only terms are unchanged."""
        return self

    @abstractmethod
    def describe(self) -> str:
        """A short text for |intensity| times the shape, e.g. ``h=0.8``."""

    # ---- continuum ------------------------------------------------------
    @abstractmethod
    def f_n(self, alpha: np.ndarray, sigma=None) -> np.ndarray:
        """Normal component per unit arc length at slope alpha (and sigma = s/L)."""

    @abstractmethod
    def f_t(self, alpha: np.ndarray, sigma=None) -> np.ndarray:
        """Tangential component per unit arc length."""

    def cos_poly(self) -> tuple[tuple[float, float, float], tuple[float, float, float]] | None:
        """``((a0, a1, a2) for c >= 0, (a0, a1, a2) for c <= 0)`` with f_n = a0 + a1 c + a2 c^2, or None."""
        return None

    def density(self, sigma: np.ndarray) -> np.ndarray:
        """Dead terms: weight per unit arc length at sigma = s/L."""
        raise TypeError(f"{type(self).__name__} is not a dead load")

    # ---- discrete ------------------------------------------------------
    def link_weights(self, link_length: float, sigma: np.ndarray) -> np.ndarray:
        """Dead terms: the weight W_j of every link (N,), sigma the N+1 node values of s/L."""
        raise TypeError(f"{type(self).__name__} is not a dead load")

    def link_forces(self, d: np.ndarray, link_length: float) -> np.ndarray:
        """Live terms: the force (N, 2) on every link from its vector d_j (half goes to each end node)."""
        if self.link_force is None:
            raise TypeError(f"{type(self).__name__} is a dead load: use link_weights")
        return expression.evaluate(self.link_force, self.intensity, d, link_length)

    def link_factor(self) -> complex | None:
        """Live terms whose link force is a fixed rotation-scaling of the link vector: the complex c with
        ``fx + i fy = c (dx + i dy)`` (the bead step folds it into the springs), else None."""
        return None

    def link_jacobian(self, d: np.ndarray, link_length: float) -> np.ndarray:
        """Live terms: d(link force)/d(d_j), shape (N, 2, 2) [component, d-component]."""
        if self.link_force is None:
            raise TypeError(f"{type(self).__name__} is a dead load: it has no Jacobian")
        return expression.jacobian(self.link_force, self.intensity, d, link_length)

    def casadi_link_forces(self, dx, dy, link_length: float):
        """Live terms: (fx, fy) CasADi columns of the same expression as :meth:`link_forces`."""
        if self.link_force is None:
            raise TypeError(f"{type(self).__name__} is a dead load: use link_weights")
        return expression.casadi_forces(self.link_force, self.intensity, dx, dy, link_length)

    def energy(self, nodes: np.ndarray, link_length: float) -> float:
        """Conservative live terms: potential energy of the lumped forces."""
        raise TypeError(f"{type(self).__name__} has no discrete energy")

    def parameters(self) -> list[float]:
        """Numeric values that :meth:`casadi_energy` reads from its parameter slice."""
        return [self.intensity]

    def casadi_energy(self, xv, yv, link_length: float, p):
        """Conservative live terms: :meth:`energy` in CasADi, the values taken from the symbols ``p``."""
        raise TypeError(f"{type(self).__name__} has no discrete energy")

    def keep_at_zero(self) -> bool:
        """A term kept in a Load at intensity 0 because it carries a shape (a snow drift) that a later
        ``with_intensity`` (a sweep from 0) must keep; by default zero terms are dropped."""
        return False

    def structure_key(self):
        """What a compiled symbolic structure depends on (kind, not value)."""
        return self.merge_key()

    # ---- files ---------------------------------------------------------
    def toml_value(self):
        """The value written under :attr:`toml_key` (ValueError if the term cannot be written)."""
        if self.toml_key is None:
            raise ValueError(f"a {type(self).__name__} cannot be written to a scene file")
        return self.intensity

    @classmethod
    def from_toml_value(cls, value, field: str) -> "LoadTerm":
        """Inverse of :meth:`toml_value`; ``field`` names the key in errors."""
        return cls(check_real(field, value))


class ClassicalTerm(LoadTerm):
    """A term ``Factory(intensity)`` with a letter (g, p, w, h, ...), validated, described as ``kind=|value|``.

    The class statement declares and registers the kind (:mod:`eqopt.loads.registry`)::

        class DeckTerm(ClassicalTerm, kind="q", name="deck", factory="Deck", toml_key="deck", ranks=(6, 4),
                       dead=False, conservative=False, parameter="q"):

    ``kind`` is the letter (also the ``Load(q=...)`` keyword unless ``keyword=`` says otherwise);
    ``parameter`` (optional, with ``description``) makes it a sweep / trace parameter and a CLI choice.
    """

    factory: ClassVar[str]  # the public constructor's name, for repr

    def __init_subclass__(cls, *, kind: str, name: str, factory: str, toml_key: str | None, ranks: tuple[int, int],
                          dead: bool, conservative: bool, keyword: str | None = None, parameter: str | None = None,
                          description: str | None = None, with_gravity: bool = False,
                          linear_in_intensity: bool = False, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.kind, cls.factory, cls.toml_key = kind, factory, toml_key
        cls.display_rank, cls.lump_rank = ranks
        cls.is_dead, cls.is_conservative = dead, conservative
        register_load_kind(LoadKind(kind, name, cls, letter=kind, toml_key=toml_key, keyword=keyword or kind,
                                    parameter=parameter, description=description, with_gravity=with_gravity,
                                    linear_in_intensity=linear_in_intensity))

    def __post_init__(self):
        object.__setattr__(self, "intensity",
                           check_real(f"load.{self.kind} ({get_load_kind(self.kind).name})", self.intensity))

    def scaled(self, k: float) -> "ClassicalTerm":
        return type(self)(k * self.intensity)

    def describe(self) -> str:
        return f"{self.kind}={abs(self.intensity):g}"

    def __repr__(self) -> str:
        return f"{self.factory}({self.intensity:g})"


def _merge(terms) -> tuple[LoadTerm, ...]:
    """Merge like terms (in order of appearance), drop zero ones, sort by display rank (stable)."""
    merged: dict = {}
    for t in terms:
        if not isinstance(t, LoadTerm):
            raise ValueError(f"load terms must be LoadTerm objects, got {t!r}")
        key = t.merge_key()
        if key in merged:
            prev = merged[key]
            merged[key] = replace(prev, intensity=prev.intensity + t.intensity)
        else:
            merged[key] = t
    out = [t for t in merged.values() if t.intensity != 0.0 or t.keep_at_zero()]
    return tuple(sorted(out, key=lambda t: t.display_rank))


#: "not given" for Load's keyword intensities (None is a bad value, not a missing one)
_UNSET = object()


def _rebuild(terms) -> "Load":
    return Load(terms=terms)


@dataclass(frozen=True, init=False, eq=False, repr=False)
class Load:
    """A sum of load terms (see :mod:`eqopt.loads`), combined with ``+``, ``-``, scalar ``*`` and ``/``.

    Build loads with :func:`Gravity`, :func:`Bridge`, :func:`Wind`, :func:`Pressure`,
    :func:`Weight` and :func:`SlopeLoad`.  ``Load(g, p, w, h, weights, terms=...)`` also
    works: the keyword intensities *set* that classical kind's total intensity on top of
    ``terms`` (so ``dataclasses.replace(load, h=0.5)`` changes the pressure only), and
    ``weights`` (a tuple of ``(coefficient, WeightProfile)``) replaces the weight terms.  Every
    registered kind's keyword works the same way (``Load(q=0.3)`` for a kind registered with
    keyword ``q``; :mod:`eqopt.loads.registry`).
    """

    terms: tuple

    def __init__(self, g=_UNSET, p=_UNSET, w=_UNSET, h=_UNSET, weights=_UNSET, *, terms=(), **more):
        terms = list(terms)
        given = {"g": g, "p": p, "w": w, "h": h, "weights": weights, **more}  # the positional order of old
        for keyword, value in given.items():
            if value is _UNSET:
                continue
            kind = kind_by_keyword(keyword)
            if kind is None:
                raise TypeError(f"Load() got an unexpected keyword argument {keyword!r} (no registered load kind "
                                f"has that keyword)")
            terms = [t for t in terms if t.kind != kind.kind] + kind.terms(value)
        object.__setattr__(self, "terms", _merge(terms))

    def __reduce__(self):
        return (_rebuild, (self.terms,))

    # ---- algebra -------------------------------------------------------
    def __add__(self, other: "Load") -> "Load":
        if not isinstance(other, Load):
            return NotImplemented
        return Load(terms=self.terms + other.terms)

    def __neg__(self) -> "Load":
        return -1.0 * self

    def __sub__(self, other: "Load") -> "Load":
        if not isinstance(other, Load):
            return NotImplemented
        return self + (-other)

    def __mul__(self, k) -> "Load":
        if isinstance(k, bool) or not isinstance(k, numbers.Real):
            return NotImplemented
        k = check_real("load scale factor", k)
        return Load(terms=tuple(t.scaled(k) for t in self.terms))

    __rmul__ = __mul__

    def __truediv__(self, k) -> "Load":
        k = check_real("load divisor", k)
        if k == 0.0:
            raise ZeroDivisionError("load divided by zero")
        return self * (1.0 / k)

    def __eq__(self, other) -> bool:
        return isinstance(other, Load) and self.terms == other.terms

    def __hash__(self) -> int:
        return hash(self.terms)

    # ---- intensities ---------------------------------------------------
    def intensity(self, kind: str) -> float:
        """Total intensity of a kind with a letter ("g", "p", "w", "h", or a registered one); 0 if absent."""
        if kind not in LOAD_KINDS:
            raise ValueError(f"kind must be one of {LOAD_KINDS}, got {kind!r}")
        return total_intensity(self.terms, get_load_kind(kind).kind)

    def with_intensity(self, kind: str, value: float) -> "Load":
        """This load with the total intensity of ``kind`` set to ``value`` (other terms kept)."""
        if kind not in LOAD_KINDS:
            raise ValueError(f"kind must be one of {LOAD_KINDS}, got {kind!r}")
        registered = get_load_kind(kind)
        own = [t for t in self.terms if t.kind == registered.kind]
        if len(own) == 1 and hasattr(own[0], "__dataclass_fields__"):
            # one term of the kind: keep its shape (snow's shedding and drift), set its intensity
            return Load(terms=tuple(t for t in self.terms if t is not own[0])
                        + (replace(own[0], intensity=check_real(f"load.{kind} ({registered.name})", value)),))
        # otherwise the kind's term at that value (the term's own constructor: a kind's Load(keyword=...) may
        # check more, e.g. snow's sign, which a continuation's derivative at s = 0 must not meet)
        return Load(terms=tuple(t for t in self.terms if t.kind != registered.kind)
                    + (registered.term(check_real(f"load.{kind} ({registered.name})", value)),))

    def dead_part(self) -> "Load":
        """The position-independent terms only (gravity and weight)."""
        return Load(terms=tuple(t for t in self.terms if t.is_dead))

    def ramped(self, t: float) -> "Load":
        """The position-dependent terms scaled by ``t``, the dead ones unchanged (a load continuation)."""
        t = check_real("ramp factor", t)
        return Load(terms=tuple(term if term.is_dead else term.scaled(t) for term in self.terms))

    def mirrored(self) -> "Load":
        """The load seen from the other support (arc-length dependence reversed)."""
        return Load(terms=tuple(t.mirrored() for t in self.terms))

    # ---- flags ---------------------------------------------------------
    @property
    def is_conservative(self) -> bool:
        """True when every term derives from a potential (gravity, weight, pressure; SlopeLoad with a potential)."""
        return all(t.is_conservative for t in self.terms)

    @property
    def is_slope_only(self) -> bool:
        """True when f_n and f_t depend on the slope alone (no arc-length weight terms)."""
        return all(t.is_slope_only for t in self.terms)

    @property
    def is_dead(self) -> bool:
        """True for position-independent vertical loads (gravity and weight only)."""
        return all(t.is_dead for t in self.terms)

    @property
    def sigma_kinks(self) -> tuple[float, ...]:
        """Sorted sigma = s/L in (0, 1) where the load is not smooth along the string (the inner samples of
        array weight profiles): solvers of the continuum equations put element or step boundaries there."""
        out = {k for t in self.terms if getattr(t, "profile", None) is not None for k in t.profile.kinks()}
        return tuple(sorted(out))

    @property
    def is_zero(self) -> bool:
        """True when every term vanishes (array weight profiles identically zero count as zero)."""
        return all(t.is_zero for t in self.terms)

    @property
    def scale(self) -> float:
        """A characteristic intensity: the largest term scale (|g|, |p|, |w|, |h|, max |weight|, ...)."""
        return max((t.scale() for t in self.terms), default=0.0)

    def cos_poly(self):
        """Sum of the terms' :meth:`LoadTerm.cos_poly` data, or None if any term has none."""
        plus, minus = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for t in self.terms:
            data = t.cos_poly()
            if data is None:
                return None
            for acc, coefs in ((plus, data[0]), (minus, data[1])):
                for i, v in enumerate(coefs):
                    acc[i] += v
        return tuple(plus), tuple(minus)

    # ---- continuum components -----------------------------------------
    def weight_density(self, sigma) -> np.ndarray:
        """Total dead weight per unit arc length g(sigma), sigma = s/L."""
        sigma = np.asarray(sigma, dtype=float)
        out = np.zeros(sigma.shape, dtype=float)
        for t in self.terms:
            if t.is_dead:
                out = out + t.density(sigma)
        return out

    def f_n(self, alpha, sigma=None) -> np.ndarray:
        """Normal load component per unit arc length (positive like gravity), vectorised.

        ``sigma`` (s/L) is needed only when the load has non-uniform weight terms.
        """
        alpha = np.asarray(alpha, dtype=float)
        out = np.zeros(alpha.shape)
        for t in self.terms:
            out = out + t.f_n(alpha, sigma)
        return out

    def f_t(self, alpha, sigma=None) -> np.ndarray:
        """Tangential load component per unit arc length, dT/ds = f_t, vectorised."""
        alpha = np.asarray(alpha, dtype=float)
        out = np.zeros(alpha.shape)
        for t in self.terms:
            out = out + t.f_t(alpha, sigma)
        return out

    # ---- text ----------------------------------------------------------
    def describe(self) -> str:
        """A short human-readable form such as ``g=1 - h=0.8``."""
        if not self.terms:
            return "zero load"
        first = self.terms[0]
        out = ("-" if first.intensity < 0 else "") + first.describe()
        for t in self.terms[1:]:
            out += f" {'-' if t.intensity < 0 else '+'} {t.describe()}"
        return out

    def __repr__(self) -> str:
        return " + ".join(repr(t) for t in self.terms) if self.terms else "Load()"
