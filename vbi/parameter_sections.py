"""The sections of a parameter file, one frozen dataclass each (``bridge:``, ``traffic:``, ...).

Each section's ``from_dict`` checks its mapping with :mod:`vbi.validate` and raises
:class:`~vbi.errors.ParameterError` naming the key path, the value and what is allowed.
Checks that need several sections (sensor positions on the span, the time step against
the bridge's modes) belong to :class:`vbi.parameters.Parameters`, which holds one object
of each section; import the classes from :mod:`vbi.parameters`.

All quantities are SI; the key names carry the unit.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from . import validate as v
from .errors import ParameterError

ISO_CLASSES = ("A", "B", "C", "D", "E", "F", "G", "H")
# hermite: the cubic Hermitian functions of Eq. (7); interdependent: those of the
# Timoshenko element (consistent with its shear deformation)
CONTACT_SHAPE_FUNCTIONS = ("hermite", "interdependent")


def _section(cls, d: Any, path: str, optional: tuple[str, ...] = (), skip: tuple[str, ...] = ()):
    """Check that ``d`` is a mapping with the dataclass ``cls``'s fields as keys (those in
    ``optional`` may be absent, those in ``skip`` are not keys); returns ``d`` and the
    key-path function of the section."""
    keys = tuple(f.name for f in dataclasses.fields(cls) if f.name not in optional + skip)
    return v.mapping(path, d, keys, optional), (lambda k: v.join(path, k))


# --------------------------------------------------------------------------- objects
@dataclass(frozen=True)
class DamageZone:
    """A damaged stretch of the beam (one item of ``bridge.damage``).

    Attributes
    ----------
    from_m, to_m : float
        The zone, m from the left support (0 <= from_m < to_m <= L); every element whose
        centre lies in [from_m, to_m] is damaged.
    stiffness_factor : float
        Multiplier of E I and G A_s of those elements (0 < f <= 1; zones that overlap multiply).
    """
    from_m: float
    to_m: float
    stiffness_factor: float

    def holds(self, centres_m) -> "np.ndarray":
        """Which of the element centres ``centres_m`` (m) lie in [from_m, to_m] (bool array;
        a centre within 1e-9 m of an end counts as inside)."""
        import numpy as np
        c = np.asarray(centres_m, float)
        return (c >= self.from_m - 1e-9) & (c <= self.to_m + 1e-9)

    @classmethod
    def from_dict(cls, d: Any, length_m: float, n_elements: int, path: str) -> "DamageZone":
        """Validate one zone on a span ``length_m`` (m) of ``n_elements`` elements."""
        d, p = _section(cls, d, path)
        a = v.number(p("from_m"), d["from_m"], lo=0.0, hi=length_m, hi_open=True)
        b = v.number(p("to_m"), d["to_m"], lo=a, hi=length_m, lo_open=True)
        zone = cls(a, b, v.number(p("stiffness_factor"), d["stiffness_factor"], lo=0.0, hi=1.0, lo_open=True))
        le = length_m / n_elements
        if not zone.holds([(k + 0.5) * le for k in range(n_elements)]).any():
            v.fail(path, [a, b], f"a zone [from_m, to_m] that holds the centre of an element "
                                 f"(elements are {le:g} m long, centres at {le / 2:g} + k {le:g} m)")
        return zone


@dataclass(frozen=True)
class Bridge:
    """Simply supported Timoshenko beam (Table 1 of the paper; ``bridge:`` in the file).

    Attributes
    ----------
    length_m : float
        Span L, m (> 0).
    second_moment_m4 : float
        Second moment of area I, m^4 (> 0).
    area_m2 : float
        Cross-section area A, m^2 (> 0).
    youngs_modulus_pa : float
        Young's modulus E, Pa (> 0).
    density_kg_m3 : float
        Density rho, kg/m^3 (> 0).
    shear_area_m2 : float
        Shear area A_s, m^2 (> 0).
    poisson_ratio : float
        Poisson's ratio nu (-1 < nu < 0.5), for the shear modulus.
    rotary_inertia : bool
        Include the rotary inertia rho I in the element mass matrix.
    n_elements : int
        Number of beam elements (2 to 2000).
    damping_ratio : float
        Rayleigh damping ratio of the two ``damping_modes`` (0 <= zeta < 1).
    damping_modes : tuple of int
        The two bending modes (1-based, different) given ``damping_ratio``.
    contact_shape_functions : str
        ``"hermite"`` (the cubic functions of Eq. 7) or ``"interdependent"`` (the
        Timoshenko element's own); optional in the file, default ``"hermite"``.
    damage : tuple of DamageZone
        Zones of reduced stiffness (:func:`vbi.beam.stiffness_factors`); optional in the
        file, default none.
    """
    length_m: float
    second_moment_m4: float
    area_m2: float
    youngs_modulus_pa: float
    density_kg_m3: float
    shear_area_m2: float
    poisson_ratio: float
    rotary_inertia: bool
    n_elements: int
    damping_ratio: float
    damping_modes: tuple[int, int]
    contact_shape_functions: str = "hermite"
    damage: tuple[DamageZone, ...] = ()

    @property
    def shear_modulus_pa(self) -> float:
        """Shear modulus G = E / (2 (1 + nu)), Pa (isotropic material)."""
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def mass_per_length_kg_m(self) -> float:
        """Mass per unit length m = rho A, kg/m (Table 1)."""
        return self.density_kg_m3 * self.area_m2

    @property
    def element_length_m(self) -> float:
        """Element length l = L / n_elements, m."""
        return self.length_m / self.n_elements

    @classmethod
    def from_dict(cls, d: Any, path: str = "bridge") -> "Bridge":
        """Validate the ``bridge`` section (raises :class:`~vbi.errors.ParameterError`)."""
        # contact_shape_functions is optional: older files predate it (default Eq. 7)
        d, p = _section(cls, d, path, optional=("contact_shape_functions", "damage"))
        modes = v.pair(p("damping_modes"), d["damping_modes"], integer_items=True, lo=1, order="any",
                       what="a pair of mode numbers [i, j]")
        if modes[0] == modes[1]:
            v.fail(p("damping_modes"), d["damping_modes"], "a pair of two different mode numbers [i, j]")
        return cls(
            length_m=v.positive(p("length_m"), d["length_m"]),
            second_moment_m4=v.positive(p("second_moment_m4"), d["second_moment_m4"]),
            area_m2=v.positive(p("area_m2"), d["area_m2"]),
            youngs_modulus_pa=v.positive(p("youngs_modulus_pa"), d["youngs_modulus_pa"]),
            density_kg_m3=v.positive(p("density_kg_m3"), d["density_kg_m3"]),
            shear_area_m2=v.positive(p("shear_area_m2"), d["shear_area_m2"]),
            poisson_ratio=v.number(p("poisson_ratio"), d["poisson_ratio"], lo=-1.0, hi=0.5, lo_open=True,
                                   hi_open=True),
            rotary_inertia=v.boolean(p("rotary_inertia"), d["rotary_inertia"]),
            n_elements=v.integer(p("n_elements"), d["n_elements"], lo=2, hi=2000),
            damping_ratio=v.number(p("damping_ratio"), d["damping_ratio"], lo=0.0, hi=1.0, hi_open=True),
            damping_modes=(min(modes), max(modes)),
            contact_shape_functions=v.choice(p("contact_shape_functions"),
                                             d.get("contact_shape_functions", "hermite"), CONTACT_SHAPE_FUNCTIONS),
            damage=_damage(d, p),
        )


def _damage(d: Mapping, p) -> tuple[DamageZone, ...]:
    """The zones of ``bridge.damage`` (absent or null: none), on the checked span and mesh."""
    zones = d.get("damage") or []
    zp = p("damage")
    L = v.positive(p("length_m"), d["length_m"])
    ne = v.integer(p("n_elements"), d["n_elements"], lo=2, hi=2000)
    items = v.sequence(zp, zones, what="a list of zones {from_m, to_m, stiffness_factor}")
    return tuple(DamageZone.from_dict(z, L, ne, v.join(zp, i)) for i, z in enumerate(items))


@dataclass(frozen=True)
class Instrumented:
    """The instrumented vehicles parked on the bridge (Table 3): one sprung mass each.

    Attributes
    ----------
    positions_m : tuple of float
        Where each vehicle stands, m from the left support (0 < x < L; may be empty).
    body_mass_kg : float
        Sprung (body) mass m_v, kg (> 0).
    stiffness_n_m : float
        Suspension stiffness k_v, N/m (> 0).
    damping_n_s_m : float
        Suspension damping c_v, N s/m (>= 0).
    wheel_mass_kg : float
        Unsprung (wheel) mass m_w, kg (>= 0).
    """
    positions_m: tuple[float, ...]
    body_mass_kg: float
    stiffness_n_m: float
    damping_n_s_m: float
    wheel_mass_kg: float

    @classmethod
    def from_dict(cls, d: Any, path: str = "instrumented") -> "Instrumented":
        """Validate the ``instrumented`` section (positions on the span are checked by
        :class:`Parameters`, which knows L)."""
        d, p = _section(cls, d, path)
        return cls(
            positions_m=v.numbers(p("positions_m"), d["positions_m"],
                                  what="a list of positions along the bridge (m)"),
            body_mass_kg=v.positive(p("body_mass_kg"), d["body_mass_kg"]),
            stiffness_n_m=v.positive(p("stiffness_n_m"), d["stiffness_n_m"]),
            damping_n_s_m=v.number(p("damping_n_s_m"), d["damping_n_s_m"], lo=0.0),
            wheel_mass_kg=v.number(p("wheel_mass_kg"), d["wheel_mass_kg"], lo=0.0),
        )


@dataclass(frozen=True)
class VehicleClass:
    """One traffic class of Table 4: uniform bounds ``(lower, upper)`` of each property.

    Attributes
    ----------
    name : str
        The class's key in ``traffic.classes`` (e.g. ``car``).
    share : float
        Fraction of the vehicles in this class (0 to 1; the shares sum to 1).
    speed_m_s : (float, float)
        Bounds of the constant speed eta, m/s (> 0).
    body_mass_kg : (float, float)
        Bounds of the sprung mass m_v, kg (> 0).
    stiffness_n_m : (float, float)
        Bounds of the suspension stiffness k_v, N/m (> 0).
    damping_n_s_m : (float, float)
        Bounds of the suspension damping c_v, N s/m (>= 0).
    mutual_distance_m : (float, float)
        Bounds of the distance to the next vehicle at entry, m (> 0).
    wheel_mass_kg : float
        Wheel mass m_w of every vehicle of the class, kg (>= 0).
    """
    name: str
    share: float
    speed_m_s: tuple[float, float]
    body_mass_kg: tuple[float, float]
    stiffness_n_m: tuple[float, float]
    damping_n_s_m: tuple[float, float]
    mutual_distance_m: tuple[float, float]
    wheel_mass_kg: float

    @classmethod
    def from_dict(cls, name: str, d: Any, path: str) -> "VehicleClass":
        """Validate one entry of ``traffic.classes``."""
        d, p = _section(cls, d, path, skip=("name",))

        def bounds(key: str, lo_open: bool = True) -> tuple[float, float]:
            return v.pair(p(key), d[key], lo=0.0, lo_open=lo_open)

        return cls(
            name=name,
            share=v.number(p("share"), d["share"], lo=0.0, hi=1.0),
            wheel_mass_kg=v.number(p("wheel_mass_kg"), d["wheel_mass_kg"], lo=0.0),
            speed_m_s=bounds("speed_m_s"),
            body_mass_kg=bounds("body_mass_kg"),
            stiffness_n_m=bounds("stiffness_n_m"),
            damping_n_s_m=bounds("damping_n_s_m", lo_open=False),
            mutual_distance_m=bounds("mutual_distance_m"),
        )


@dataclass(frozen=True)
class TrafficSettings:
    """Random traffic (Table 4, Section 3.1).

    Attributes
    ----------
    n_vehicles : int
        Number of moving vehicles (0 to 10^7).
    classes : tuple of VehicleClass
        The classes, in file order (the order fixes the random draws).
    """
    n_vehicles: int
    classes: tuple[VehicleClass, ...]

    def class_names(self) -> tuple[str, ...]:
        """The class names, in file order."""
        return tuple(c.name for c in self.classes)

    @classmethod
    def from_dict(cls, d: Any, path: str = "traffic") -> "TrafficSettings":
        """Validate the ``traffic`` section; the shares must sum to 1 (within 1e-9)."""
        d, p = _section(cls, d, path)
        n = v.integer(p("n_vehicles"), d["n_vehicles"], lo=0, hi=10_000_000)
        cp = p("classes")
        what = "a non-empty mapping name -> class"
        cd = v.mapping(cp, d["classes"], strict=False, what=what)
        if not cd:
            v.fail(cp, cd, what)
        classes = tuple(VehicleClass.from_dict(str(k), c, v.join(cp, str(k))) for k, c in cd.items())
        total = sum(c.share for c in classes)
        if abs(total - 1.0) > 1e-9:
            v.fail(f"{cp}.*.share", [c.share for c in classes], f"shares that sum to 1 (they sum to {total:g})")
        return cls(n_vehicles=n, classes=classes)


@dataclass(frozen=True)
class Road:
    """Rigid road segments before (x < 0) and after (x > L) the bridge (Section 3.1).

    Attributes
    ----------
    approach_length_m : float
        Length of the approach segment, m (>= 0; ``null`` in the file: one span L).
    exit_length_m : float
        Length of the exit segment, m (>= 0; ``null``: one span L).
    """
    approach_length_m: float
    exit_length_m: float

    @classmethod
    def from_dict(cls, d: Any, bridge_length: float, path: str = "road") -> "Road":
        """Validate the ``road`` section; ``null`` lengths become ``bridge_length`` (m)."""
        d, p = _section(cls, d, path)
        lengths = [v.number(p(k), d[k], lo=0.0, none=True) for k in ("approach_length_m", "exit_length_m")]
        return cls(*(bridge_length if x is None else x for x in lengths))


@dataclass(frozen=True)
class RoughnessSettings:
    """ISO 8608 road profile (Eqs. 33-35).

    Attributes
    ----------
    iso_class : str
        ``"none"`` (a smooth road) or one of :data:`ISO_CLASSES` (case-insensitive in the file).
    n0_cycles_m : float
        Reference spatial frequency n0, cycles/m (> 0; ISO 8608: 0.1).
    n_min_cycles_m, n_max_cycles_m : float
        Band of spatial frequencies of the harmonics, cycles/m (0 < n_min < n_max).
    n_harmonics : int
        Number Q of cosines in Eq. 34 (1 to 10^6).
    grid_step_m : float
        Sampling step of the profile, m (> 0, at most 0.1 / n_max: ten samples per
        shortest wavelength).
    class_levels_m3 : Mapping[str, float]
        G_d(n0) of each ISO class, m^3/cycle (> 0); must include ``iso_class``.
    """
    iso_class: str          # "none" or one of ISO_CLASSES
    n0_cycles_m: float
    n_min_cycles_m: float
    n_max_cycles_m: float
    n_harmonics: int
    grid_step_m: float
    class_levels_m3: Mapping[str, float]

    @property
    def level_m3(self) -> float:
        """G_d(n0) of the chosen class, m^3/cycle (0 when there is no roughness)."""
        return 0.0 if self.iso_class == "none" else self.class_levels_m3[self.iso_class]

    @classmethod
    def from_dict(cls, d: Any, path: str = "roughness") -> "RoughnessSettings":
        """Validate the ``roughness`` section."""
        d, p = _section(cls, d, path)
        c = d["iso_class"]
        c = "none" if c is None or c is False else str(c)
        c = c if c == "none" else c.upper()
        if c != "none" and c not in ISO_CLASSES:
            v.fail(p("iso_class"), d["iso_class"], f"none or one of {', '.join(ISO_CLASSES)}")
        lp = p("class_levels_m3")
        lv = v.mapping(lp, d["class_levels_m3"], optional=ISO_CLASSES,
                       what="a mapping of ISO 8608 classes to G_d(n0) in m^3")
        levels = {str(k): v.positive(v.join(lp, str(k)), x) for k, x in lv.items()}
        if c != "none" and c not in levels:
            raise ParameterError(f"{v.join(lp, c)}: missing key (the level of {p('iso_class')} = {c})")
        nmin = v.positive(p("n_min_cycles_m"), d["n_min_cycles_m"])
        nmax = v.number(p("n_max_cycles_m"), d["n_max_cycles_m"], lo=nmin, lo_open=True)
        step = v.positive(p("grid_step_m"), d["grid_step_m"])
        if step > 0.1 / nmax:
            v.fail(p("grid_step_m"), step, f"a number <= 0.1 / n_max_cycles_m = {0.1 / nmax:.4g} "
                                           "(ten samples per shortest wavelength)")
        return cls(
            iso_class=c,
            n0_cycles_m=v.positive(p("n0_cycles_m"), d["n0_cycles_m"]),
            n_min_cycles_m=nmin, n_max_cycles_m=nmax,
            n_harmonics=v.integer(p("n_harmonics"), d["n_harmonics"], lo=1, hi=1_000_000),
            grid_step_m=step,
            class_levels_m3=levels,
        )


@dataclass(frozen=True)
class Integration:
    """Generalized-alpha time integration (Section 3.1).

    Attributes
    ----------
    dt_s : float
        Time step, s (> 0); also the sampling interval of the record.
    alpha_m, alpha_f : float
        The scheme's parameters (alpha_m <= alpha_f <= 1/2, alpha_m >= -1: unconditionally
        stable; the paper's 0.5/0.5 is the trapezoidal rule).
    duration_s : float or None
        Simulated time, s (> 0); None: until the last vehicle has left the exit segment.
    gravity_m_s2 : float
        Gravitational acceleration g, m/s^2 (>= 0).
    modes_of_interest : int
        Number of bending modes ``dt_s`` must resolve (1 to 100).
    min_steps_per_period : int
        Time steps per period required of the highest mode of interest (>= 2).
    """
    dt_s: float
    alpha_m: float
    alpha_f: float
    duration_s: float | None
    gravity_m_s2: float
    modes_of_interest: int
    min_steps_per_period: int

    @property
    def gamma(self) -> float:
        """gamma = 1/2 - alpha_m + alpha_f (second-order accuracy)."""
        return 0.5 - self.alpha_m + self.alpha_f

    @property
    def beta(self) -> float:
        """beta = (1 - alpha_m + alpha_f)^2 / 4 (unconditional stability)."""
        return 0.25 * (1.0 - self.alpha_m + self.alpha_f) ** 2

    @classmethod
    def from_dict(cls, d: Any, path: str = "integration") -> "Integration":
        """Validate the ``integration`` section."""
        d, p = _section(cls, d, path)
        am = v.number(p("alpha_m"), d["alpha_m"], lo=-1.0, hi=0.5)
        af = v.number(p("alpha_f"), d["alpha_f"], lo=0.0, hi=0.5)
        if am > af:
            v.fail(p("alpha_m"), am, f"a number <= alpha_f = {v.show(af)} "
                                     "(unconditional stability needs alpha_m <= alpha_f <= 1/2)")
        return cls(
            dt_s=v.positive(p("dt_s"), d["dt_s"]),
            alpha_m=am, alpha_f=af,
            duration_s=v.positive(p("duration_s"), d["duration_s"], none=True),
            gravity_m_s2=v.number(p("gravity_m_s2"), d["gravity_m_s2"], lo=0.0),
            modes_of_interest=v.integer(p("modes_of_interest"), d["modes_of_interest"], lo=1, hi=100),
            min_steps_per_period=v.integer(p("min_steps_per_period"), d["min_steps_per_period"], lo=2),
        )


@dataclass(frozen=True)
class RecordSettings:
    """What a run records besides the instrumented vehicles.

    Attributes
    ----------
    bridge_x_m : tuple of float or None
        Bridge points whose displacement and acceleration are recorded, m (0 <= x <= L);
        None: the positions of the instrumented vehicles.
    """
    bridge_x_m: tuple[float, ...] | None

    @classmethod
    def from_dict(cls, d: Any, path: str = "record") -> "RecordSettings":
        """Validate the ``record`` section."""
        d, p = _section(cls, d, path)
        x = d["bridge_x_m"]
        return cls(None if x is None else v.numbers(p("bridge_x_m"), x, what="null or a list of positions (m)"))


@dataclass(frozen=True)
class DriveBy:
    """The instrumented vehicle driving across the bridge (``drive_by:``, optional; absent or
    null: no drive-by).  Each crossing is one vehicle with the ``instrumented`` section's
    body mass, suspension and wheel mass, on the road from the start of the approach.

    Attributes
    ----------
    speed_m_s : float
        Constant speed, m/s (0 < v <= 60).
    entry_times_s : tuple of float
        Time each crossing starts at the start of the approach road, s (>= 0, at least one,
        ascending).
    """
    speed_m_s: float
    entry_times_s: tuple[float, ...]

    @classmethod
    def from_dict(cls, d: Any, path: str = "drive_by") -> "DriveBy":
        """Validate the ``drive_by`` section."""
        d, p = _section(cls, d, path)
        t = v.numbers(p("entry_times_s"), d["entry_times_s"], min_length=1, lo=0.0,
                      what="a non-empty list of times (s)")
        if any(b < a for a, b in zip(t, t[1:])):
            v.fail(p("entry_times_s"), list(t), "ascending times (s)")
        return cls(speed_m_s=v.number(p("speed_m_s"), d["speed_m_s"], lo=0.0, hi=60.0, lo_open=True),
                   entry_times_s=t)
