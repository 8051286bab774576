"""Records of every road class of a seed from two simulations, by linearity in the roughness.

The coupled system of Eqs. (18)-(32) is linear with matrices that depend on time only (the
vehicles' positions follow from their entry times and speeds, not from the response), and the
roughness enters the forcing, the parked vehicles' static equilibrium and the entering
vehicles' initial states linearly (Eqs. 12, 32).  The profiles of one seed differ between
classes by a factor only: :func:`vbi.roughness.harmonics` draws the same phases whatever the
class, and the amplitudes scale with ``sqrt(G_d(n0))`` (Eq. 35).  So the record of class X is

    x_X = x_0 + k_X (x_A - x_0),        k_X = sqrt(G_d,X(n0) / G_d,A(n0))

with ``x_0`` the smooth road's record (gravity and traffic alone) and ``x_A`` class A's: two
simulations give all the classes of a seed (``k = 2, 4`` for B and C of Table 5).  The
derived records equal direct simulations to round-off (~1e-10 of the largest value after the
paper's 706,503 steps; ``tests/test_superposition.py``), which is what any change of the
arithmetic does to them; they are the same bits every time, since both simulations are.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .errors import ParameterError
from .record import Record

#: The class whose simulation, with the smooth road's, spans the others.
REFERENCE_CLASS = "A"
#: The record's channels that are linear in the roughness (positions and metadata are shared).
CHANNELS = ("vehicle_acc", "bridge_acc", "bridge_disp", "driveby_acc")


def derivable(params) -> bool:
    """True if the record of ``params`` is derived (:func:`combine`) rather than simulated:
    a rough road of a class other than :data:`REFERENCE_CLASS`, whose level is known."""
    r = params.roughness
    return r.iso_class not in ("none", REFERENCE_CLASS) and REFERENCE_CLASS in r.class_levels_m3


def basis(params):
    """The two parameter sets whose records span the classes of ``params``: the smooth road
    (``iso_class = "none"``) and :data:`REFERENCE_CLASS`, everything else equal."""
    from .parameters import override
    return (override(params, roughness__iso_class="none"),
            override(params, roughness__iso_class=REFERENCE_CLASS))


def terms(params) -> list[tuple]:
    """The simulated parameter sets the record of ``params`` is made of, with their
    coefficients: ``[(class A, k), (smooth road, 1 - k)]`` for a derived class (the record is
    ``k x_A + (1 - k) x_0``), else ``[(params, 1.0)]``."""
    if not derivable(params):
        return [(params, 1.0)]
    smooth, reference = basis(params)
    k = scale(params)
    return [(reference, k), (smooth, 1.0 - k)]


def scale(params) -> float:
    """``k = sqrt(G_d(n0) / G_d,A(n0))`` of the class of ``params`` (1 for class A, 0 smooth)."""
    r = params.roughness
    return math.sqrt(r.level_m3 / r.class_levels_m3[REFERENCE_CLASS])


def combine(smooth: Record, reference: Record, params) -> Record:
    """The record of ``params``: ``x_0 + k (x_A - x_0)`` channel by channel (module docstring).

    Parameters
    ----------
    smooth, reference : Record
        The records of :func:`basis` ``(params)``: same seed, samples and channels.
    params : Parameters
        The parameter set of the derived record (its class gives ``k``, :func:`scale`).

    Returns
    -------
    Record
        With ``params`` as its parameter set; positions, seed and version of ``reference``.
    """
    from . import __version__
    from .parameters import to_json
    if smooth.seed != reference.seed or smooth.seed != params.seed:
        raise ParameterError(f"superposition: the records' seeds {smooth.seed} and {reference.seed} must both "
                             f"be the parameter set's seed {params.seed}")
    out = {}
    for name in CHANNELS:
        a, b = getattr(smooth, name), getattr(reference, name)
        if (a is None) != (b is None) or (a is not None and a.shape != b.shape):
            raise ParameterError(f"superposition: {name} has shape {getattr(a, 'shape', None)} in the smooth "
                                 f"road's record and {getattr(b, 'shape', None)} in class "
                                 f"{REFERENCE_CLASS}'s: must be equal")
        out[name] = None if a is None else _affine(a, b, scale(params))
    return dataclasses.replace(reference, params=to_json(params, __version__), **out)


def _affine(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """``a + k (b - a)``, in one temporary."""
    out = np.subtract(b, a)
    out *= k
    out += a
    return out


def deviation(params, duration_s: float = 60.0) -> float:
    """Largest difference between the derived (:func:`combine`) and the directly simulated
    record of ``params`` over its first ``duration_s`` seconds, relative to each channel
    array's largest value: the round-off of the superposition (0 for class A or a smooth road)."""
    from .simulation import simulate
    if not derivable(params):
        return 0.0
    smooth, reference = (simulate(p, duration_s=duration_s, progress=False) for p in basis(params))
    derived, direct = combine(smooth, reference, params), simulate(params, duration_s=duration_s, progress=False)
    return max(float(np.abs(getattr(derived, n) - getattr(direct, n)).max() / np.abs(getattr(direct, n)).max())
               for n in CHANNELS if getattr(direct, n) is not None and getattr(direct, n).size)
