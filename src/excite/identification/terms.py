"""Joint terms beyond the rigid bodies: friction, torque offsets and rotor inertias.

Each term adds one unknown per joint j, linear in both identification models:

============  ======  ===========================  ==================================
term          name    torque model, joint j's row  energy model, one window
============  ======  ===========================  ==================================
viscous       FVj     q̇_j                          ∫ q̇_j² dt
coulomb       FSj     s(q̇_j)                       ∫ q̇_j s(q̇_j) dt
offset        FOj     1                            Δq_j  (∫ q̇_j dt)
armature      IAj     q̈_j                          Δ(q̇_j² / 2)
stribeck      FBj     s(q̇_j) e^-(q̇_j/v_s)²         ∫ q̇_j s(q̇_j) e^-(q̇_j/v_s)² dt
============  ======  ===========================  ==================================

with s(v) = tanh(v / v_c), smooth Coulomb friction (v_c from :func:`coulomb_scales`,
``identify``'s default), or sign(v) (0.2's, ``coulomb_share=0``; the energy column is
then ∫ |q̇_j| dt). The Stribeck term (``friction=(..., "stribeck")``, not a default) is
the breakaway bump F_B = F_static - F_Coulomb >= 0, linear once its velocity v_s is
fixed: ``STRIBECK_SHARE`` of each axis's peak velocity, the best of a grid of 2-20 % on the
TX40 log. Measured there, it is no default: unconstrained, the held-out RMSE goes from
2.09 to 2.01 N m but with every F_B < 0 (-0.13 on motors 1-2: friction that rises below
v_s, not a breakaway); the physical fit keeps F_B >= 0, finds 0 and 2.09 N m; the
Panda's figures move by ±0.02 points. Asymmetric Coulomb friction (F+ for q̇ > 0, F- for
q̇ < 0, F+ (1 + s)/2 - F- (1 - s)/2) is exactly (F+ + F-)/2 s + (F+ - F-)/2: the Coulomb
and offset columns together, ``identify``'s default, already fit it.

(Gautier & Khalil 1988b for friction; the offset is a constant torque, e.g. a torque
sensor's bias or an unmodelled constant load; the armature Ia_j is the rotor inertia
reflected through the gear, kinetic energy ½ Ia_j q̇_j²). Offsets and armatures are
functions of the state in the energy model, and may be combinations of the base
parameters: the armature of a first vertical axis moves h exactly as ZZR1 does, and
an offset on a vertical prismatic joint as its mass does. :func:`regrouping` finds
them numerically (as the base parameters are found, on random states) and they are
regrouped like the base parameters: not identified on their own, their coefficient
added to the base parameters they move with (``Identification.regrouped``).

With a transmission (:mod:`excite.identification.transmission`, q_motor = R q) the terms
act on the **motor** axes, where the rotors and their friction are: term g of motor m,
on the motor's own velocity u_m = (R q̇)_m, reaches the joints as Rᵀ e_m g(u_m), and its
energy column is the table's with u_m for q̇_j (named FVm1, IAm6, ...). The columns
below take ``axes`` = R for that (None: the joints' own axes, R = I).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import OptionError
from ..model._sampling import random_states
from ..model.base import BaseParameters
from ..model.observation import base_rows
from ..model.robot import Robot

__all__ = [
    "PREFIX",
    "STRIBECK_SHARE",
    "TERMS",
    "TermAxes",
    "as_terms",
    "coulomb_scales",
    "regrouping",
    "term_axes",
    "term_names",
]

#: The terms, in the order their columns follow the base parameters'.
TERMS = ("viscous", "coulomb", "offset", "armature", "stribeck")
#: Name prefix of each term's unknowns (FV1, FS1, FO1, IA1, ...).
PREFIX = {"viscous": "FV", "coulomb": "FS", "offset": "FO", "armature": "IA", "stribeck": "FB"}
#: Terms that a physical fit keeps >= 0 (an offset has either sign).
NONNEGATIVE = ("viscous", "coulomb", "armature", "stribeck")
#: Terms that are functions of the state (may regroup with the base parameters).
STATE_TERMS = ("offset", "armature")

#: Random state pairs the regrouping is decided on, and the relative residual below
#: which a term's column is a combination of the base parameters' columns.
_PAIRS = 200
_DEPENDENT_RTOL = 1e-8

#: The Stribeck term's velocity v_s, as a share of each axis's peak velocity on the log.
STRIBECK_SHARE = 0.2

#: A term column: (term, joint index).
Column = tuple[str, int]


def as_terms(
    friction: bool | str | Sequence[str] | None, armature: bool = False
) -> tuple[str, ...]:
    """The terms of ``identify(friction=..., armature=...)``, in ``TERMS`` order.

    ``friction=True`` is ``("viscous", "coulomb")`` (excite 0.1's meaning); False or
    None is none; a name or names of ``TERMS`` pick them; ``armature=True`` adds
    ``"armature"``.
    """
    if friction is None or friction is False:
        chosen: set[str] = set()
    elif friction is True:
        chosen = {"viscous", "coulomb"}
    else:
        names = [friction] if isinstance(friction, str) else friction
        try:
            chosen = set(names)
        except TypeError:
            raise OptionError(
                f"friction: expected True, False or term names from {TERMS}, got {friction!r}",
                argument="friction",
            ) from None
        unknown = sorted(str(name) for name in chosen - set(TERMS))
        if unknown:
            raise OptionError(
                f"friction: unknown terms {unknown}; accepted: "
                f"{tuple(t for t in TERMS if t != 'armature')} (and armature=True)",
                argument="friction",
            )
    if not isinstance(armature, bool):
        raise OptionError(f"armature: expected True or False, got {armature!r}",
                          argument="armature")  # fmt: skip
    if armature:
        chosen.add("armature")
    return tuple(term for term in TERMS if term in chosen)


def term_names(columns: Sequence[Column], motor: bool = False) -> list[str]:
    """``FV1``, ``IA3``, ... for (term, joint) columns; ``FVm1``, ... on motor axes."""
    side = "m" if motor else ""
    return [f"{PREFIX[term]}{side}{joint + 1}" for term, joint in columns]


@dataclass(frozen=True, eq=False)
class TermAxes:
    """The axes the terms act on, and how Coulomb friction switches on them.

    Attributes
    ----------
    matrix
        (n, n): row m is axis m's direction in joint velocities, u = matrix @ q̇ (a
        transmission's R: the motors); None, the joints' own (R = I).
    coulomb
        (n,) velocity scales v_c of smooth Coulomb friction, F_s tanh(u / v_c) on each
        axis (:func:`coulomb_scales`); None, or 0 on an axis: F_s sign(u).
    stribeck
        (n,) velocities v_s of the Stribeck bump on each axis, or None (no such term).
    """

    matrix: np.ndarray | None = None
    coulomb: np.ndarray | None = None
    stribeck: np.ndarray | None = None

    def project(self, values: np.ndarray) -> np.ndarray:
        """(N, n) joint values (q, q̇, q̈) on the axes: ``values @ matrixᵀ``."""
        return values if self.matrix is None else values @ self.matrix.T

    def switch(self, u: np.ndarray, axis: int) -> np.ndarray:
        """Coulomb's factor on ``axis`` at axis velocities u: tanh(u / v_c) or sign(u)."""
        scale = 0.0 if self.coulomb is None else float(self.coulomb[axis])
        return np.tanh(u / scale) if scale > 0 else np.sign(u)

    def bump(self, u: np.ndarray, axis: int) -> np.ndarray:
        """The Stribeck term's factor on ``axis``: s(u) e^-(u / v_s)²."""
        if self.stribeck is None:
            raise OptionError("stribeck: no velocity scale (TermAxes.stribeck)",
                              argument="friction")  # fmt: skip
        return self.switch(u, axis) * np.exp(-((u / float(self.stribeck[axis])) ** 2))


def on_axes(values: np.ndarray, axes: TermAxes | None) -> np.ndarray:
    """(N, n) joint values on the terms' axes (the joints' own for None)."""
    return values if axes is None else axes.project(values)


def coulomb_scales(qd: np.ndarray, axes: TermAxes | None, share: float) -> np.ndarray | None:
    """v_c of each axis: ``share`` of its peak |u| over the (N, n) joint velocities of
    the fitted log (None for share 0: sign(u)). Measured on the real logs (``python -m
    excite.benchmarks real``): on the TX40, whose motion rests 46 % of its held-out
    part where the filtered velocity jitters about zero and sign(u) jumps by 2 F_s,
    1 % of the peak (0.3-3 % alike) takes the held-out RMSE from 3.13 to 2.09 N m; on
    the Panda, which hardly rests, it changes the held-out error by < 0.02 points."""
    if (
        isinstance(share, bool)
        or not isinstance(share, (int, float, np.number))
        or not (0 <= share < 1)
    ):
        raise OptionError(
            f"coulomb_share: expected a share of the peak velocity in [0, 1), got {share!r}",
            argument="coulomb_share",
        )
    if share == 0:
        return None
    return float(share) * np.abs(on_axes(qd, axes)).max(axis=0)


def term_axes(
    qd: np.ndarray, matrix: np.ndarray | None, terms: Sequence[str], coulomb_share: float
) -> TermAxes:
    """The terms' axes for a fit on a log of (N, n) joint velocities ``qd``: a
    transmission's ``matrix`` (or None), the Coulomb scales when Coulomb or Stribeck
    terms are fitted (:func:`coulomb_scales`, which checks the share in any case), and the
    Stribeck velocities (``STRIBECK_SHARE`` of each axis's peak)."""
    axes = TermAxes(matrix)
    scales = coulomb_scales(qd, axes, coulomb_share)
    bumps = STRIBECK_SHARE * np.abs(axes.project(qd)).max(axis=0)
    return TermAxes(matrix, scales if {"coulomb", "stribeck"} & set(terms) else None,
                    bumps if "stribeck" in terms else None)  # fmt: skip


def regrouping(
    robot: Robot,
    base: BaseParameters,
    terms: Sequence[str],
    *,
    seed: int = 0,
    axes: TermAxes | None = None,
) -> tuple[list[Column], dict[str, dict[str, float]]]:
    """The term columns identified on their own, and those regrouped with the base
    parameters: ``{"IA1": {"ZZR1": 1.0}}`` means that IA1 moves h exactly as ZZR1 does,
    so the identified ZZR1 is ZZR1 + 1.0 IA1.

    Decided on differences of h between random state pairs within the limits, by least
    squares of each state term's column (q_j, q̇_j²/2) on the base columns: a relative
    residual below 1e-8 is a combination. ``axes``: the terms' axes (module docstring).
    """
    rng = np.random.default_rng([seed, 11])
    q, qd = random_states(robot.limits, 2 * _PAIRS, rng)
    h = base_rows(robot, base, q, qd)
    dh = h[_PAIRS:] - h[:_PAIRS]
    columns: list[Column] = []
    regrouped: dict[str, dict[str, float]] = {}
    for term in terms:
        for joint in range(robot.n):
            if term not in STATE_TERMS:
                columns.append((term, joint))
                continue
            value = on_axes(q, axes) if term == "offset" else 0.5 * on_axes(qd, axes) ** 2
            dv = value[_PAIRS:, joint] - value[:_PAIRS, joint]
            c, *_ = np.linalg.lstsq(dh, dv, rcond=None)
            if np.linalg.norm(dh @ c - dv) <= _DEPENDENT_RTOL * np.linalg.norm(dv):
                name = term_names([(term, joint)], axes is not None and axes.matrix is not None)[0]
                regrouped[name] = {
                    base.names[i]: float(round(c[i], 12)) for i in np.flatnonzero(np.abs(c) > 1e-9)
                }
            else:
                columns.append((term, joint))
    return columns, regrouped


def as_columns(friction: bool | Sequence[Column], n: int) -> list[Column]:
    """Term columns: ``True`` is viscous then Coulomb friction on every joint (0.1's
    columns), ``False`` none, else the (term, joint) pairs given."""
    if friction is True:
        return [(term, j) for term in ("viscous", "coulomb") for j in range(n)]
    if friction is False:
        return []
    return [(str(term), int(joint)) for term, joint in friction]


def torque_columns(
    columns: Sequence[Column], qd: np.ndarray, qdd: np.ndarray, axes: TermAxes | None = None
) -> np.ndarray:
    """The torque model's term columns at (N, n) states, sample-major rows (N n, k);
    on ``axes`` (module docstring), axis m's column is Rᵀ e_m g(u_m) on each sample."""
    count, n = qd.shape
    axes = TermAxes() if axes is None else axes
    u, a = axes.project(qd), axes.project(qdd)
    out = np.zeros((count, n, len(columns)))
    for i, (term, j) in enumerate(columns):
        if term == "viscous":
            value = u[:, j]
        elif term == "coulomb":
            value = axes.switch(u[:, j], j)
        elif term == "offset":
            value = np.ones(count)
        elif term == "stribeck":
            value = axes.bump(u[:, j], j)
        else:
            value = a[:, j]
        if axes.matrix is None:
            out[:, j, i] = value
        else:
            out[:, :, i] = value[:, None] * axes.matrix[j][None, :]
    return out.reshape(count * n, len(columns))


def energy_integrands(
    columns: Sequence[Column], qd: np.ndarray, axes: TermAxes | None = None
) -> np.ndarray:
    """The integrands of the energy model's path terms at (N, n) joint velocities, (N, k):
    the terms' power g(u) u (viscous u², Coulomb |u| or u tanh(u / v_c)); the state
    terms' columns are zero here (see :func:`energy_states`)."""
    axes = TermAxes() if axes is None else axes
    u = axes.project(qd)
    out = np.zeros((qd.shape[0], len(columns)))
    for i, (term, j) in enumerate(columns):
        if term == "viscous":
            out[:, i] = u[:, j] ** 2
        elif term == "coulomb":
            out[:, i] = u[:, j] * axes.switch(u[:, j], j)
        elif term == "stribeck":
            out[:, i] = u[:, j] * axes.bump(u[:, j], j)
    return out


def energy_states(columns: Sequence[Column], q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The state terms' values at (m, n) states, (m, k): q_j (offset), q̇_j²/2
    (armature); the energy model's row is their difference over the window."""
    out = np.zeros((q.shape[0], len(columns)))
    for i, (term, j) in enumerate(columns):
        if term == "offset":
            out[:, i] = q[:, j]
        elif term == "armature":
            out[:, i] = 0.5 * qd[:, j] ** 2
    return out


def term_torques(
    terms: dict[str, np.ndarray], qd: np.ndarray, qdd: np.ndarray, axes: np.ndarray | None = None
) -> np.ndarray:
    """The joint torques of known terms ``{"FV": (n,), "FS": ..., "FO": ..., "IA": ...}``
    (Coulomb's sign(u): a simulated robot's), on the joints or on the axes of a
    transmission's matrix ``axes`` (then per motor, reaching the joints through Rᵀ)."""
    u = qd if axes is None else qd @ axes.T
    a = qdd if axes is None else qdd @ axes.T
    zero = np.zeros(qd.shape[1])
    own = (
        terms.get("FV", zero) * u
        + terms.get("FS", zero) * np.sign(u)
        + terms.get("FO", zero)
        + terms.get("IA", zero) * a
    )
    return own if axes is None else own @ axes
