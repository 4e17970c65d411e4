"""The dynamic (torque) model's criterion along the path (issue 19): what a user who
identifies with τ = Y(q, q̇, q̈) β gets from a design.

The torque base regressor Y (:func:`~excite.model.regressor.torque_regressor`, the base
columns) is stacked along the **continuous** path of the chain of quintics of section 5
(eq. 28) with its durations held (:mod:`excite.experiment.held`), sampled at a design
rate by the midpoint rule (:func:`~excite.experiment.held.sampled_states`). Each joint row
is weighted by √Δt / σ_j, Δt the time a sample stands for and σ_j joint j's torque noise,
so that

    A = [√Δt_s Σ⁻¹ Y(s)]_s,    F = AᵀA → ∫ Yᵀ Σ⁻² Y dt

is the information of a least squares at unit noise density as the rate rises: a longer
experiment carries more information. Three criteria of A (``kind``):

* ``"logdet"``: f = det(F)^(-1/b), the inverse geometric mean of F's eigenvalues:
  D-optimality, free of the parameters' units (a scaling of the columns multiplies it by
  a constant) and positive, as the optimiser's log f needs;
* ``"cond"``: f = Cond(A D) (eq. 16), D = diag(1 / ‖A_k‖) the columns scaled to unit
  norm: unscaled, the big proximal joints' columns dominate and the distal ones are left
  poor;
* ``"error"``: f = √tr(F⁻¹) / ‖β‖, β the robot's own base parameters (its URDF's, the
  prior a design has): the expected relative error ‖β̂ - β‖ / ‖β‖ of the least squares on
  torques with noise σ_j, logged at 1 Hz (at a rate ρ it is f / √ρ), A-optimality.

Gradient, exact. ∂f/∂A = G (N n, b) gives ∂f/∂Y(s) row by row, and a row's derivative in
the state is that of a torque: Σ_k G_ik ∂Y_ik/∂q = ∂/∂q [Y(q, q̇, q̈) g_i]_i, the inverse
dynamics of joint i for the inertial parameters g_i (the base columns scattered into the
10n standard ones). Pinocchio's ``computeRNEADerivatives`` for those parameters gives it:
n + 1 passes per sample, on a copy of the model whose inertias are set to g_i. Any g_i
is accepted (τ is linear in the parameters): a mass of 2 kg is added at every joint
frame's origin so that no mass is zero (an inertia is stored with its centre of mass),
after g_i is scaled to at most 1 in size, and that point mass's derivatives (one pass) are
subtracted. The chain rule through the held quintics (:func:`~excite.experiment.held.to_points`)
brings the gradient to the points.

With ``durations=None`` the path is that of the time-optimal durations of section 5,
and the gradient goes through them too: ∂f/∂u_f (the states move with u_f at a fixed
share, and √Δt with √u_f; the count of samples per segment is held) times the implicit
derivatives of :func:`~excite.motion.quintic.duration_gradient`, exact on each smooth
piece (the durations have cusps where the active limit switches).

With ``relative=True`` the noise is a share of each joint's smooth peak torque along the
path (as the benchmarks draw it): σ_j = noise_j P_j, differentiated too. Measured on a UR5
(r = 36, energy design at 60 s and random points, 2 % of the peaks, 20 draws), f / √1000
at 50 Hz with σ from each design's own peaks predicts the median error of the dynamic
model's identification at 1 kHz within 2-15 %. Left for later: rotor-inertia columns.
Noise on q is not in the criterion: through the filter and differentiators ``identify``
uses it is mostly the bias of the noise in q̈ (second order in σ_q, and growing with the
cutoff), which :func:`~excite.experiment.precision.expected_dynamic_error` predicts for a
finished design but which has no gradient here.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from ..errors import OptionError
from ..identification.terms import TERMS
from ..model.base import BaseParameters
from ..model.criteria import condition_number
from ..model.limits import Limits
from ..model.observation import in_base
from ..model.regressor import torque_regressor
from ..model.robot import PIN_TO_PAPER, Robot
from ..motion.quintic import segment_durations
from .feasibility import add_through_durations
from .held import HeldStates, sampled_states, to_points
from .precision import TORQUE_SHARE

__all__ = [
    "DESIGN_RATE",
    "FRICTION_TERMS",
    "KINDS",
    "MODELS",
    "TorqueCriterion",
    "torque_condition",
]

#: The friction terms whose columns the criterion can have (``identify``'s ``friction``).
FRICTION_TERMS = TERMS[:3]
#: The criteria of the torque regressor (the module's docstring).
KINDS = ("logdet", "cond", "error")

#: The identification models a design can be made for: ``"both"`` weighs the energy
#: model's criterion and the torque criterion (equal at the warm start).
MODELS = ("energy", "dynamic", "both")
#: The default design rate (Hz). On energy designs of a UR5 (140 s) and an xArm7 (146 s),
#: 5 Hz puts log det within 3.4e-5 and 3.1e-5 of its value at 200 Hz, and Cond within
#: 2.5e-4 and 6.1e-4 (2 Hz: 8.8e-5 and 1.4e-2).
DESIGN_RATE = 5.0

#: The power p of the smooth peak P_j = (Σ_s w_s |τ_sj|^p)^(1/p) of a joint's torques
#: that ``relative=True`` scales its noise by (P_j ≤ the peak, closer as p grows).
PEAK_POWER = 16.0

#: A joint whose peak torque is below this share of the largest joint's has none (its
#: noise cannot be relative to it).
_IDLE = 1e-9

#: The samples whose RNEA-derivative passes are held at once in the gradient (a block of
#: 256 is 2 MB on a 7-joint arm).
_PASS_BLOCK = 256

#: The mass (kg) added at every joint frame's origin while the gradient's parameters are
#: set (they are first scaled to at most 1 in size, so every mass is at least 1 kg).
_OFFSET_MASS = 2.0


@dataclass(frozen=True, eq=False)
class TorqueCriterion:
    """The dynamic model's criterion on the held path (see the module's docstring).

    A term of the signature of :class:`~excite.experiment.problem.ExcitationProblem`'s
    ``held`` penalties: ``(q, q̇, limits) -> (weight × f, ∂/∂q, ∂/∂q̇)`` for the chain.

    Attributes
    ----------
    robot, base
        The robot and its base parameters (the columns of Y).
    durations
        (k-1,) the durations u_f (s) held for the chain's k-1 segments, positive; or None:
        the time-optimal durations of section 5, differentiated through.
    rate
        The design rate (Hz) the path is sampled at, positive.
    noise
        (n,) the torque noise σ_j of each joint (N m), positive.
    kind
        ``"logdet"``, ``"cond"`` or ``"error"``.
    weight
        The factor on f.
    relative
        Whether ``noise`` is relative: σ_j = noise_j P_j, P_j the smooth peak of joint j's
        torques along the path (a log's noise read as a share of each joint's peak, as
        ``Measurements.with_noise(relative=True)`` draws it); differentiated too.
    per_second
        Whether the information is that of one second of the path: F / T, T = Σ u_f (A
        divided by √T; differentiated too). The criterion then measures how well the
        path excites per second, whatever its length: ``"error"`` is the expected error
        times √T, the yardstick of designs of different durations (repeating a path
        does not change it), ``"logdet"`` is multiplied by T, ``"cond"`` does not change.
    terms
        Friction terms the identification will have beside the base parameters
        (``identify``'s ``friction``: :data:`FRICTION_TERMS`): a column per joint each,
        q̇_j (viscous), sign(q̇_j) (Coulomb) or 1 (offset), on joint j's rows. They compete
        with the base parameters for the information: ``"error"`` is then that of β
        alone, its marginal covariance (F⁻¹)_ββ with the terms as nuisance parameters;
        log det and Cond take every column. Coulomb's and the offset's columns have no
        gradient (a sign, a constant: exact but where a sample's velocity crosses zero).
        Rotor inertias are not offered: a first vertical axis's is ZZR1's column
        (``identify`` regroups it), which would make F singular.
    """

    robot: Robot
    base: BaseParameters
    durations: np.ndarray | None
    rate: float
    noise: np.ndarray
    kind: str = "logdet"
    weight: float = 1.0
    relative: bool = False
    per_second: bool = False
    terms: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        unknown = sorted(set(self.terms) - set(FRICTION_TERMS))
        if unknown:
            raise OptionError(f"terms: unknown {unknown}; accepted: {FRICTION_TERMS}",
                              argument="terms")  # fmt: skip
        object.__setattr__(self, "terms", tuple(t for t in FRICTION_TERMS if t in self.terms))
        if self.kind not in KINDS:
            raise OptionError(f"kind: unknown {self.kind!r}; accepted: {KINDS}", argument="kind")
        if not (np.isfinite(self.rate) and self.rate > 0):
            raise OptionError(f"rate: expected a positive design rate (Hz), got {self.rate!r}",
                              argument="rate")  # fmt: skip
        noise = np.asarray(self.noise, dtype=float)
        if noise.shape != (self.robot.n,) or not (np.isfinite(noise).all() and (noise > 0).all()):
            raise OptionError(f"noise: expected {self.robot.n} positive torque noises (N m), "
                              f"got {self.noise!r}", argument="noise")  # fmt: skip
        object.__setattr__(self, "noise", noise)

    def matrix(self, q: np.ndarray, qd: np.ndarray, limits: Limits | None = None) -> np.ndarray:
        """A (N n, b): the weighted torque base regressor of the chain (k, n) (time-optimal
        within ``limits``, default the robot's, when ``durations`` is None)."""
        durations = self._durations(q, qd, self.robot.limits if limits is None else limits)
        return dataclasses.replace(self, durations=durations)._matrix(q, qd)[0]

    def value(self, q: np.ndarray, qd: np.ndarray, limits: Limits | None = None) -> float:
        """weight × f for the chain (k, n), without its gradient (no RNEA derivatives)."""
        a = self.matrix(q, qd, limits)
        return self.weight * self._value_and_gradient(a)[0]

    def _durations(self, q: np.ndarray, qd: np.ndarray, limits: Limits) -> np.ndarray:
        if self.durations is not None:
            return self.durations
        return segment_durations(q[:-1], q[1:], qd[:-1], qd[1:], limits.qd_max, limits.qdd_max)

    def __call__(
        self, q: np.ndarray, qd: np.ndarray, limits: Limits | None = None
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """weight × f for the chain (k, n) of points and velocities, with ∂/∂q and ∂/∂q̇:
        on the held durations, or (``durations`` None) on the time-optimal durations within
        ``limits`` (section 5), differentiated through them
        (:func:`~excite.motion.quintic.duration_gradient`)."""
        if self.durations is not None:
            value, g_q, g_qd, _ = self.evaluate(q, qd)
            return value, g_q, g_qd
        limits = self.robot.limits if limits is None else limits
        durations = self._durations(q, qd, limits)
        value, g_q, g_qd, g_u = dataclasses.replace(self, durations=durations).evaluate(q, qd)
        add_through_durations(g_q, g_qd, g_u, q, qd, durations, limits)
        return value, g_q, g_qd

    def evaluate(
        self, q: np.ndarray, qd: np.ndarray
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """weight × f on the held durations, with ∂/∂q, ∂/∂q̇ (k, n) and ∂/∂u_f (k-1,),
        the samples' count per segment held (their shares and Δt = u_f / m_f follow u_f)."""
        if self.durations is None:
            raise OptionError("durations: evaluate needs held durations", argument="durations")
        a, states, scale, dt, peaks = self._matrix(q, qd)
        value, g_a = self._value_and_gradient(a)
        n, count = self.robot.n, len(states.q)
        g_all = (g_a * scale).reshape(count, n, -1)  # ∂f/∂Y, per sample, σ held
        g_y, g_terms = g_all[:, :, : self.base.count], g_all[:, :, self.base.count :]
        g_rotor = np.zeros((count, n))
        g_weights = np.zeros(count)  # ∂f/∂w_s of the peaks' weights w_s = Δt_s / T
        if self.relative:  # σ_j = noise_j P_j: through the torques τ = Y β + Ia q̈
            assert peaks is not None
            peak, d_tau, d_weight = peaks
            sigma = self.noise * peak
            g_sigma = -(g_a * a).reshape(count, n, -1).sum(axis=(0, 2)) / sigma
            g_tau = g_sigma * self.noise * d_tau
            g_y = g_y + g_tau[:, :, None] * self.base.values(self.robot)[None, None, :]
            g_rotor = g_tau * self.robot.rotor_inertias
            g_weights = (g_sigma * self.noise * d_weight).sum(axis=1)
        g_pos, g_vel, g_acc = self._through_dynamics(states, g_y)
        g_acc = g_acc + g_rotor
        if self.terms:  # a term's column on joint j's rows: q̇_j's for the viscous one
            joints = np.arange(n)
            on_joint = g_terms.reshape(count, n, len(self.terms), n)[:, joints, :, joints]
            if "viscous" in self.terms:  # on_joint: (n, count, terms)
                g_vel = g_vel + on_joint[:, :, self.terms.index("viscous")].T
        g_q, g_qd = to_points(states, g_pos, g_vel, g_acc, len(q))
        # u_f moves the states (eq. 28 at a fixed share) and the weights √Δt ∝ √u_f
        _, p5_1, p5_2, a_, _, a_2, b_, _, b_2 = states.basis
        u, segment = states.durations, states.segment
        step, va, vb = q[segment + 1] - q[segment], qd[segment], qd[segment + 1]
        moved = (g_pos * (va * a_ + vb * b_) - g_vel * step * p5_1 / u**2
                 - g_acc * (2.0 * step * p5_2 / u**3 + (va * a_2 + vb * b_2) / u**2))  # fmt: skip
        weights = (g_a * a).reshape(count, -1).sum(axis=1) * 0.5 / u[:, 0]
        # w_s = Δt_s / T: ∂w_s/∂u_f = [s in f] Δt_s / (u_f T) - Δt_s / T²
        total = dt.sum()
        weights = weights + g_weights * dt / (u[:, 0] * total)
        g_u = np.bincount(segment, moved.sum(axis=1) + weights, minlength=len(q) - 1)
        g_u = g_u - float(np.sum(g_weights * dt)) / total**2
        if self.per_second:  # A ∝ 1/√T
            g_u = g_u - 0.5 * float(np.sum(g_a * a)) / total
        return self.weight * value, self.weight * g_q, self.weight * g_qd, self.weight * g_u

    def _matrix(
        self, q: np.ndarray, qd: np.ndarray
    ) -> tuple[np.ndarray, HeldStates, np.ndarray, np.ndarray, tuple[np.ndarray, ...] | None]:
        """A, the states, each row's weight √Δt / σ_j, each sample's Δt and, with relative
        noise, the torques' smooth peaks and their derivatives (:meth:`_peaks`)."""
        assert self.durations is not None
        durations = np.asarray(self.durations, dtype=float)
        if durations.shape != (len(q) - 1,) or not (np.isfinite(durations).all()
                                                    and (durations > 0).all()):  # fmt: skip
            raise OptionError(f"durations: expected {len(q) - 1} positive, finite segment "
                              f"durations (s) for a chain of {len(q)} points, got "
                              f"{self.durations!r}", argument="durations")  # fmt: skip
        states, dt = sampled_states(q, qd, durations, self.rate)
        y = in_base(self.base, torque_regressor(self.robot, states.q, states.qd, states.qdd))
        sigma, peaks = self.noise, None
        if self.relative:
            peaks = self._peaks(y, states, dt)
            sigma = sigma * peaks[0]
        if self.terms:
            y = np.hstack([y, self._term_columns(states)])
        scale = (np.sqrt(dt)[:, None] / sigma[None, :]).reshape(-1, 1)
        if self.per_second:
            scale = scale / np.sqrt(dt.sum())
        return y * scale, states, scale, dt, peaks

    def _peaks(
        self, y: np.ndarray, states: HeldStates, dt: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The smooth peaks P_j (n,) of the torques τ along the path, ∂P_j/∂τ_sj and
        ∂P_j/∂w_s (N, n) each: P_j = (Σ_s w_s |τ_sj|^p)^(1/p), w_s = Δt_s / T,
        p = :data:`PEAK_POWER`."""
        n, count = self.robot.n, len(states.q)
        beta = self.base.values(self.robot)
        tau = y.reshape(count, n, -1) @ beta + self.robot.rotor_inertias * states.qdd
        w = (dt / dt.sum())[:, None]
        size = np.abs(tau).max(axis=0)  # scaled for range: |τ| / max ≤ 1
        idle = ~(size > _IDLE * size.max())
        if idle.any():
            still = [self.robot.joint_names[j] for j in np.flatnonzero(idle)]
            raise OptionError(f"relative: joints {still} have no torque along the path, so "
                              "no noise relative to it; give absolute noise (relative=False)",
                              argument="relative")  # fmt: skip
        ratio = np.abs(tau) / size
        mean = np.sum(w * ratio**PEAK_POWER, axis=0)
        peak = size * mean ** (1.0 / PEAK_POWER)
        d_tau = w * ratio ** (PEAK_POWER - 1) * np.sign(tau) * mean ** (1.0 / PEAK_POWER - 1.0)
        d_weight = size * ratio**PEAK_POWER * mean ** (1.0 / PEAK_POWER - 1.0) / PEAK_POWER
        return peak, d_tau, d_weight

    def _term_columns(self, states: HeldStates) -> np.ndarray:
        """The terms' columns (N n, len(terms) n): joint j's value on its own rows."""
        count, n = states.qd.shape
        values = {"viscous": states.qd, "coulomb": np.sign(states.qd),
                  "offset": np.ones_like(states.qd)}  # fmt: skip
        columns = np.zeros((count, n, len(self.terms), n))
        joints = np.arange(n)
        for t, term in enumerate(self.terms):
            columns[:, joints, t, joints] = values[term]  # (count, n): the indices adjacent
        return columns.reshape(count * n, -1)

    def _value_and_gradient(self, a: np.ndarray) -> tuple[float, np.ndarray]:
        """f(A) and ∂f/∂A."""
        b = a.shape[1]
        if self.kind == "logdet":
            r = scipy.linalg.qr(a, mode="r")[0][:b]
            diagonal = np.abs(np.diag(r))
            if diagonal.min() <= 0.0:
                return np.inf, np.zeros_like(a)
            value = float(np.exp(-2.0 * np.sum(np.log(diagonal)) / b))  # det(F)^(-1/b)
            # ∂(log det AᵀA)/∂A = 2 A (AᵀA)⁻¹ = 2 A R⁻¹ R⁻ᵀ, and ∂f = -f/b ∂(log det)
            inverse = scipy.linalg.solve_triangular(r, np.eye(b))
            return value, (-2.0 * value / b) * (a @ inverse) @ inverse.T
        if self.kind == "error":
            r = scipy.linalg.qr(a, mode="r")[0][:b]
            if np.abs(np.diag(r)).min() <= 0.0:
                return np.inf, np.zeros_like(a)
            inverse = scipy.linalg.solve_triangular(r, np.eye(b))
            covariance = inverse @ inverse.T  # F⁻¹
            size = float(np.linalg.norm(self.base.values(self.robot)))
            own = slice(0, self.base.count)  # β's block; the terms are nuisance parameters
            root = float(np.sqrt(np.trace(covariance[own, own])))
            # ∂tr(E F⁻¹)/∂A = -2 A F⁻¹ E F⁻¹, E selecting β
            return root / size, -(a @ covariance[:, own] @ covariance[own]) / (root * size)
        norms = np.linalg.norm(a, axis=0)
        scaled = a / norms
        u, sigma, vt = scipy.linalg.svd(scaled, full_matrices=False)
        value = float(sigma[0] / sigma[-1])
        # ∂Cond/∂B from dσ = uᵀ dB v; then through B = A D, D = diag(1/‖A_k‖)
        g_b = np.outer(u[:, 0], vt[0]) / sigma[-1] - value * np.outer(u[:, -1], vt[-1]) / sigma[-1]
        g_a = g_b / norms - a * (np.sum(g_b * a, axis=0) / norms**3)
        return value, g_a

    def _through_dynamics(
        self, states: HeldStates, g_y: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Σ_ik ∂f/∂Y_ik ∂Y_ik/∂(q, q̇, q̈) at every sample: one inverse-dynamics
        derivative per joint row, for the parameters of that row (the module's docstring).
        τ_i depends on the inertias of the bodies joint i carries only (its subtree), so a
        row's pass sets those and leaves the others as they are; the point masses' pass
        runs on a second copy that holds them throughout (no reset at every sample: the
        Panda's dynamic design, same path, 40.1 -> 37.5 s in this function)."""
        n, model = self.robot.n, self.robot.model.copy()  # its inertias are set below
        data = model.createData()
        masses = self.robot.model.copy()  # the point masses alone, set once
        masses_data = masses.createData()
        count = len(states.q)
        # each row's parameters, scaled to at most 1, scattered into the 10n standard ones
        # (Pinocchio's order), as (sample, row, body, 10) with the 2 kg offset
        size = np.abs(g_y).max(axis=2)
        scaled = g_y / np.where(size > 0.0, size, 1.0)[:, :, None]
        where = 10 * (np.arange(10 * n) // 10) + PIN_TO_PAPER[np.arange(10 * n) % 10]
        flat = np.zeros((count, n, 10 * n))
        flat[:, :, where[list(self.base.indices)]] = scaled
        blocks = flat.reshape(count, n, n, 10)
        blocks[:, :, :, 0] += _OFFSET_MASS
        carried = [[int(j) - 1 for j in sorted(model.subtrees[i + 1])] for i in range(n)]
        reference = pin.Inertia.FromDynamicParameters(np.r_[_OFFSET_MASS, np.zeros(9)])
        for body in range(n):
            masses.inertias[body + 1] = reference
        offsets = np.zeros((count, 3, n, n))  # the point masses' ∂τ/∂q, ∂τ/∂q̇ and M
        rows = np.empty((4, count, n, n))  # a row's ∂τ_i/∂q, ∂τ_i/∂q̇, M[i, :] and M[:, i]
        # each row's whole pass (∂τ/∂q, ∂τ/∂q̇, M), copied at once for _PASS_BLOCK samples at
        # a time (one copy, not four; the block bounds the memory: n² times the rows')
        passes = np.empty((min(count, _PASS_BLOCK), n, 3, n, n))
        configurations = self.robot.configuration(states.q)
        # the model's own vector (a reference) and the constructor, looked up once: their
        # lookups were half the time the inertias took (Panda: 59 -> 41 ms a call). A
        # pass returns the data's own matrices, overwritten by the next: read at once.
        inertias, from_parameters = model.inertias, pin.Inertia.FromDynamicParameters
        derivatives = pin.computeRNEADerivatives
        moving = [[i for i, some in enumerate(row) if some] for row in (size > 0.0).tolist()]
        for first in range(0, count, _PASS_BLOCK):
            last = min(first + _PASS_BLOCK, count)
            passes[:] = 0.0  # a row that does not move has none
            for s in range(first, last):
                config, vel, acc = configurations[s], states.qd[s], states.qdd[s]
                offsets[s] = derivatives(masses, masses_data, config, vel, acc)
                sample, out = blocks[s], passes[s - first]
                for i in moving[s]:
                    row = sample[i]
                    for body in carried[i]:
                        inertias[body + 1] = from_parameters(row[body])
                    out[i] = derivatives(model, data, config, vel, acc)
            block = passes[: last - first]
            for k in range(3):  # row i of pass i, as (sample, i, column)
                rows[k, first:last] = np.diagonal(block[:, :, k], 0, 1, 2).transpose(0, 2, 1)
            rows[3, first:last] = np.diagonal(block[:, :, 2], 0, 1, 3).transpose(0, 2, 1)
        offsets = offsets.transpose(1, 0, 2, 3)
        # Pinocchio fills M's upper triangle: row i is M[i, j] for j ≥ i, M[j, i] for j < i
        upper = np.triu(np.ones((n, n), dtype=bool))
        offsets[2] = np.where(upper, offsets[2], offsets[2].transpose(0, 2, 1))
        rows[2] = np.where(upper, rows[2], rows[3])
        total = np.einsum("ksij,si->ksj", rows[:3] - offsets, size)
        return total[0], total[1], total[2]


def torque_condition(
    robot: Robot, base: BaseParameters, q: np.ndarray, qd: np.ndarray, durations: np.ndarray
) -> tuple[float, np.ndarray]:
    """A record's ``torque_cond`` for the chain (k, n) on its (k-1,) durations: Cond of the
    weighted torque base regressor A with columns scaled to unit norm, at
    :data:`DESIGN_RATE`, each joint's noise :data:`~excite.experiment.precision.TORQUE_SHARE`
    of its smooth peak; and A itself."""
    yardstick = TorqueCriterion(robot, base, durations, DESIGN_RATE,
                                np.full(robot.n, TORQUE_SHARE), relative=True)  # fmt: skip
    a = yardstick.matrix(q, qd)
    return condition_number(a / np.linalg.norm(a, axis=0)), a
