"""Axisymmetric membrane scenes: cutting pattern, supports, loads (validated at construction).

Geometry and units
------------------
The membrane is a surface of revolution about the z axis (z up, gravity along -z).  Its
meridian is described by the *material* arc length ``s`` in ``[0, L]`` of the cutting pattern,
measured from the first end (node 0) to the second (node N).  Each material point carries the
radius ``R0(s)`` of its material circle in the pattern: the circle can shorten by wrinkling
(current radius ``r(s) <= R0(s)``) but not stretch; the meridian can go slack but not stretch.

Lengths are in the user's length unit [m]; ``pressure``, ``weight`` and ``snow`` are forces per
area [N/m^2]; stress resultants come out per length [N/m]; total meridian forces in [N].

Orientation: the inside of the membrane (where ``pressure > 0`` pushes from) is on the *right*
of the meridian when it is walked from node 0 to node N in the (r, z) half-plane, i.e. node 0
is the top end.  A dome is written from its top pole (node 0) to its rim (node N).

Loads (all may act together, with any signs):

* ``pressure``  p: internal over-pressure; its work is p * V with V the enclosed volume
  (closed along the axis and by horizontal discs through the ends that are not poles).
* ``weight``    w: self-weight per unit *material* (pattern) area; wrinkling gathers material
  but keeps its mass, so the weight of a band is w * (pattern area of the band).
* ``snow``      q: weight per unit *horizontal projected* area of the shape it landed on
  (the shape under the other loads, see :func:`eqopt.membrane.solve`); after landing it is a
  dead load carried by the material it landed on.

Supports (one per end): :class:`Pole` (the end is on the axis), :class:`Clamped` (the rim circle
is held at a given radius and height), :class:`Free` (a free rim) and :class:`Seam` (the end is
sewn to the mirror image of this sheet in the plane ``z = z0``, e.g. the Mylar balloon: by
symmetry the seam stays in that plane and moves freely in r; reported volumes and heights are
those of both sheets).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Optional, Union

import numpy as np

from ..constraints.validation import number

__all__ = ["Pattern", "Pole", "Clamped", "Free", "Seam", "Support", "Membrane"]


def _finite(owner: str, name: str, value, *, positive: bool = False, nonneg: bool = False) -> float:
    """``float(value)`` or a ValueError naming ``owner.name`` and the value."""
    return number(f"{owner}.{name}", value, positive=positive, nonneg=nonneg)


# ----------------------------------------------------------------------------------------------- pattern
@dataclass(frozen=True)
class Pattern:
    """A cutting pattern: meridian length ``length`` and material circle radius ``radius(s)``.

    ``radius`` maps an array of material arc lengths in ``[0, length]`` to radii (>= 0).  Use the
    constructors :meth:`disc`, :meth:`sphere`, :meth:`spherical_cap`, :meth:`capsule` or any
    vectorised callable.  Validated on a fine grid at construction (and again at the nodes of every
    solve): a negative, NaN or infinite radius is a ValueError.
    """

    length: float
    radius: Callable[[np.ndarray], np.ndarray]
    name: str = "custom"
    #: grid on which the radius is validated at construction
    check_points: int = field(default=2001, repr=False)

    def __post_init__(self):
        L = _finite("Pattern", "length", self.length, positive=True)
        object.__setattr__(self, "length", L)
        if not callable(self.radius):
            raise ValueError(f"Pattern.radius must be callable, got {self.radius!r}")
        self.radii(np.linspace(0.0, L, int(self.check_points)))

    def radii(self, s) -> np.ndarray:
        """R0 at the material arc lengths ``s`` (validated: finite and >= 0)."""
        s = np.asarray(s, dtype=float)
        R = np.asarray(self.radius(s), dtype=float)
        if R.shape != s.shape:
            R = np.broadcast_to(R, s.shape).astype(float)
        bad = ~np.isfinite(R)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ValueError(f"Pattern.radius ({self.name}) is not finite at s = {s.flat[k]:.6g}: R0 = {R.flat[k]!r}")
        neg = R < 0
        if neg.any():
            k = int(np.flatnonzero(neg)[0])
            raise ValueError(f"Pattern.radius ({self.name}) is negative at s = {s.flat[k]:.6g}: "
                             f"R0 = {R.flat[k]:.6g} (a material circle radius must be >= 0)")
        return R

    # the shape the pattern has as a surface of revolution with every circle and the meridian taut
    def design_profile(self, s, sub: int = 64) -> np.ndarray:
        """z of the pattern's own surface of revolution at the nodes ``s`` (r = R0, z = 0 at s = 0, walking
        down): z(s) = -int_0^s sqrt(1 - R0'^2), by the midpoint rule on ``sub`` sub-intervals per node
        interval; where |R0'| > 1 (circles growing faster than the meridian: the pattern cannot lie taut)
        the meridian is taken flat there."""
        s = np.asarray(s, dtype=float)
        f = np.linspace(0.0, 1.0, sub + 1)
        fine = (s[:-1, None] + np.diff(s)[:, None] * f[None, :])            # (N, sub+1)
        Rf = self.radii(fine)
        dR, dsf = np.diff(Rf, axis=1), np.diff(fine, axis=1)
        dz = np.sqrt(np.maximum(dsf ** 2 - dR ** 2, 0.0)).sum(axis=1)
        return -np.concatenate([[0.0], np.cumsum(dz)])

    def chords(self, s) -> np.ndarray:
        """Material length of each link between the nodes ``s``: the chord of the pattern's own surface of
        revolution (:meth:`design_profile`), never more than the arc length.  A link is a straight chord,
        so giving it the arc length would make a taut gore turn too steeply where its circles are taut too
        (at a pole of spherical gores: an O(1) error in the first links' resultants at every N); with the
        chord the taut pattern is reproduced at its nodes exactly.  For a flat disc or a cylinder the chord
        is the arc."""
        s = np.asarray(s, dtype=float)
        R, z = self.radii(s), self.design_profile(s)
        return np.minimum(np.hypot(np.diff(R), np.diff(z)), np.diff(s))

    def design_shape(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(r, z) at nodes ``s`` of the pattern's own surface of revolution (used as the solver's start)."""
        return self.radii(s).copy(), self.design_profile(s)

    @classmethod
    def disc(cls, a: float) -> "Pattern":
        """A flat disc of radius ``a`` cut from the centre (node 0) to the rim: R0(s) = s."""
        a = _finite("Pattern.disc", "a", a, positive=True)
        return cls(a, lambda s: np.asarray(s, dtype=float), name=f"disc(a={a:g})")

    @classmethod
    def annulus(cls, inner: float, outer: float) -> "Pattern":
        """A flat annulus from radius ``inner`` (node 0) to ``outer``: R0(s) = inner + s."""
        a = _finite("Pattern.annulus", "inner", inner, nonneg=True)
        b = _finite("Pattern.annulus", "outer", outer, positive=True)
        if not b > a:
            raise ValueError(f"Pattern.annulus: outer ({b:g}) must exceed inner ({a:g})")
        return cls(b - a, lambda s: a + np.asarray(s, dtype=float), name=f"annulus({a:g}, {b:g})")

    @classmethod
    def sphere(cls, R: float) -> "Pattern":
        """Spherical gores from pole to pole: R0(s) = R sin(s / R), s in [0, pi R]."""
        R = _finite("Pattern.sphere", "R", R, positive=True)
        return cls(math.pi * R, lambda s: np.abs(R * np.sin(np.asarray(s, dtype=float) / R)),
                   name=f"sphere(R={R:g})")

    @classmethod
    def spherical_cap(cls, R: float, angle: float) -> "Pattern":
        """Spherical gores from the pole to the polar angle ``angle`` (rad): R0 = R sin(s / R)."""
        R = _finite("Pattern.spherical_cap", "R", R, positive=True)
        th = _finite("Pattern.spherical_cap", "angle", angle, positive=True)
        if th > math.pi:
            raise ValueError(f"Pattern.spherical_cap.angle must be <= pi, got {th!r}")
        return cls(R * th, lambda s: np.abs(R * np.sin(np.asarray(s, dtype=float) / R)),
                   name=f"spherical_cap(R={R:g}, angle={th:g})")

    @classmethod
    def sewn(cls, top: "Pattern", bottom: "Pattern") -> "Pattern":
        """Two sheets sewn at their rims, as one pole-to-pole pattern: ``top`` from its centre (node 0) to its rim,
        then ``bottom`` from its rim back to its centre (``bottom`` is given centre to rim, like ``top``).  The rims
        must be the same circle (R0 equal to 1e-9): the seam is the node-free material circle s = top.length."""
        for nm, p in (("top", top), ("bottom", bottom)):
            if not isinstance(p, Pattern):
                raise ValueError(f"Pattern.sewn.{nm} must be a Pattern, got {p!r}")
        Lt, Lb = top.length, bottom.length
        rt, rb = float(top.radii(np.array([Lt]))[0]), float(bottom.radii(np.array([Lb]))[0])
        if abs(rt - rb) > 1e-9 * max(rt, rb, 1e-300):
            raise ValueError(f"Pattern.sewn: the rims differ (top R0 = {rt:g}, bottom R0 = {rb:g}); "
                             "sheets are sewn along one circle")

        def radius(x):
            x = np.asarray(x, dtype=float)
            return np.where(x <= Lt, top.radii(np.clip(x, 0.0, Lt)), bottom.radii(np.clip(Lt + Lb - x, 0.0, Lb)))

        return cls(Lt + Lb, radius, name=f"sewn({top.name}, {bottom.name})")

    @classmethod
    def capsule(cls, R: float, length: float) -> "Pattern":
        """A cylinder of radius ``R`` and length ``length`` closed by hemispherical gore caps (pole to pole)."""
        R = _finite("Pattern.capsule", "R", R, positive=True)
        H = _finite("Pattern.capsule", "length", length, positive=True)
        q = 0.5 * math.pi * R

        def radius(s):
            s = np.asarray(s, dtype=float)
            top = R * np.sin(np.clip(s, 0.0, q) / R)
            bot = R * np.sin(np.clip(2 * q + H - s, 0.0, q) / R)
            return np.where(s <= q, top, np.where(s >= q + H, bot, R))

        return cls(2 * q + H, radius, name=f"capsule(R={R:g}, length={H:g})")


# ----------------------------------------------------------------------------------------------- supports
@dataclass(frozen=True)
class Pole:
    """The end lies on the axis (r = 0); its height is free unless ``z`` is given."""

    z: Optional[float] = None

    def __post_init__(self):
        if self.z is not None:
            object.__setattr__(self, "z", _finite("Pole", "z", self.z))


@dataclass(frozen=True)
class Clamped:
    """The rim circle is held at radius ``r`` and height ``z`` (r must not exceed the pattern's R0 there)."""

    r: float
    z: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "r", _finite("Clamped", "r", self.r, nonneg=True))
        object.__setattr__(self, "z", _finite("Clamped", "z", self.z))


@dataclass(frozen=True)
class Free:
    """A free rim: no force on it (natural boundary condition: meridian tension 0 there)."""


@dataclass(frozen=True)
class Seam:
    """Sewn to the mirror image of this sheet in the plane z = ``z``: the seam stays in that plane, r free."""

    z: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "z", _finite("Seam", "z", self.z))


Support = Union[Pole, Clamped, Free, Seam]
_SUPPORTS = (Pole, Clamped, Free, Seam)


# ----------------------------------------------------------------------------------------------- scene
@dataclass(frozen=True)
class Membrane:
    """An axisymmetric membrane scene.  All fields are validated here, before any solve.

    ``start`` supports node 0 (s = 0, the top), ``end`` node N (s = pattern.length).
    Loads: ``pressure`` (internal over-pressure, > 0 inflates), ``weight`` (self-weight per pattern
    area, > 0 downwards), ``snow`` (per horizontal projected area of the landing shape, > 0 downwards).
    ``ground``: a rigid frictionless floor z >= ground for every node (a collapsed dome lies on it).
    """

    pattern: Pattern
    start: Support = field(default_factory=Pole)
    end: Support = field(default_factory=Seam)
    pressure: float = 0.0
    weight: float = 0.0
    snow: float = 0.0
    name: str = "membrane"
    #: height of a rigid, frictionless floor: no node goes below it (None: no floor)
    ground: Optional[float] = None

    def __post_init__(self):
        if not isinstance(self.pattern, Pattern):
            raise ValueError(f"Membrane.pattern must be an eqopt.membrane.Pattern, got {self.pattern!r}")
        for nm in ("start", "end"):
            sup = getattr(self, nm)
            if not isinstance(sup, _SUPPORTS):
                raise ValueError(f"Membrane.{nm} must be Pole, Clamped, Free or Seam, got {sup!r}")
        for nm in ("pressure", "weight", "snow"):
            object.__setattr__(self, nm, _finite("Membrane", nm, getattr(self, nm)))
        if self.ground is not None:
            object.__setattr__(self, "ground", _finite("Membrane", "ground", self.ground))
            for nm in ("start", "end"):
                sup = getattr(self, nm)
                zs = getattr(sup, "z", None)
                if zs is not None and zs < self.ground:
                    raise ValueError(f"Membrane.{nm}: the support at z = {zs:g} is below the ground z = {self.ground:g}")
        L = self.pattern.length
        R_ends = self.pattern.radii(np.array([0.0, L]))
        for nm, sup, R0 in (("start", self.start, R_ends[0]), ("end", self.end, R_ends[1])):
            if isinstance(sup, Clamped) and sup.r > R0 * (1 + 1e-12) + 1e-15:
                raise ValueError(f"Membrane.{nm}: the clamped rim radius r = {sup.r:g} is outside the pattern "
                                 f"(its material circle there has R0 = {R0:g}; a circle cannot stretch)")
        if isinstance(self.start, Seam) and isinstance(self.end, Seam):
            raise ValueError("Membrane: both ends are seams; give one sheet from a pole or rim to its seam")
        fixes_z = [isinstance(s, (Clamped, Seam)) or (isinstance(s, Pole) and s.z is not None)
                   for s in (self.start, self.end)]
        if not any(fixes_z):
            raise ValueError("Membrane: no support fixes the height (give Pole(z=...), Clamped or Seam at one end)")
        if self.pressure != 0.0 and any(isinstance(s, Free) for s in (self.start, self.end)):
            raise ValueError(f"Membrane.pressure = {self.pressure:g} needs a closed volume, but a free rim leaves it "
                             "open (clamp the rim, close it with a pole, or set pressure = 0)")
        # both ends at given points: the meridian must be able to reach
        pts = [self._fixed_point(s) for s in (self.start, self.end)]
        if pts[0] is not None and pts[1] is not None:
            gap = math.hypot(pts[1][0] - pts[0][0], pts[1][1] - pts[0][1])
            if gap > L * (1 + 1e-12):
                raise ValueError(f"Membrane: the supports are {gap:g} apart but the meridian is only {L:g} long")

    @staticmethod
    def _fixed_point(sup):
        if isinstance(sup, Clamped):
            return (sup.r, sup.z)
        if isinstance(sup, Pole) and sup.z is not None:
            return (0.0, sup.z)
        return None

    @property
    def mirrored(self) -> bool:
        """True when one end is a :class:`Seam` (reported volume/height are of both sheets)."""
        return isinstance(self.start, Seam) or isinstance(self.end, Seam)

    def replace(self, **kw) -> "Membrane":
        import dataclasses
        return dataclasses.replace(self, **kw)

    # ------------------------------------------------------------------ named scenes
    @classmethod
    def mylar_balloon(cls, a: float = 1.0, pressure: float = 1.0) -> "Membrane":
        """Two flat discs of radius ``a`` sewn at their rims and inflated: one sheet, pole to seam (z = 0)."""
        return cls(Pattern.disc(a), Pole(), Seam(0.0), pressure=pressure, name="mylar_balloon")

    @classmethod
    def capsule(cls, R: float = 1.0, length: float = 4.0, pressure: float = 1.0) -> "Membrane":
        """A cylinder with hemispherical caps, pole (z = 0) to pole, inflated."""
        return cls(Pattern.capsule(R, length), Pole(0.0), Pole(), pressure=pressure, name="capsule")

    @classmethod
    def sewn(cls, top: Pattern, bottom: Pattern, pressure: float = 1.0, **kw) -> "Membrane":
        """Two different sheets sewn at their rims (:meth:`Pattern.sewn`), top pole at z = 0, inflated."""
        return cls(Pattern.sewn(top, bottom), Pole(0.0), Pole(), pressure=pressure, name=kw.pop("name", "sewn"), **kw)

    @classmethod
    def sphere(cls, R: float = 1.0, pressure: float = 1.0) -> "Membrane":
        """Spherical gores, pole (z = 0) to pole, inflated."""
        return cls(Pattern.sphere(R), Pole(0.0), Pole(), pressure=pressure, name="sphere")
