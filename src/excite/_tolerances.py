"""Every numerical tolerance of excite, named once with its reason (private).

Limits
------
A trajectory is built within its limits exactly, up to rounding; it is *checked*
against them with a looser slack, so that rounding is never reported as a violation
and a genuine violation always is:

* ``PEAK_SLACK`` (relative, 1e-14): the time-optimal duration of a segment is bisected
  on the exact peak-to-limit ratio, and a ratio up to ``1 + PEAK_SLACK`` counts as
  feasible. A few ulps: a peak that sits at its limit for a whole range of durations
  (an end velocity equal to ``qd_max``) rounds to either side of 1.
* ``LIMIT_RTOL`` (relative, 1e-9): every check that a point, a segment or a sampled
  trajectory is within the limits allows this much: of the limit for velocities,
  accelerations and torques, of the joint's range for positions. The extrema it is
  compared with come from polynomial roots accurate to ~1e-12 and from a duration
  bisected to ``DURATION_RTOL``; 1e-9 stands well above that rounding and well below
  anything physical (a nanoradian).

Durations
---------
* ``DURATION_RTOL`` (relative, 1e-12): the bisection on a segment's duration stops at
  this width; time-optimal to ~1e-12 relative, far below any controller's clock.

Roots in [0, 1] (the extrema of quintics, eq. 24-28)
----------------------------------------------------
* ``ZERO_COEFFICIENT`` (relative, 1e-13): a leading coefficient below this share of
  the largest is rounding residue of a cancellation (the polynomials are sums of
  products of terms of order 1 to 100, each rounded to ~1e-16) and lowers the
  effective degree; kept, it would make the companion matrix ill-conditioned and
  spoil the other roots.
* ``REAL_ROOT_IMAG`` (relative, 1e-6): an eigenvalue whose imaginary part is below
  this share of its real part (at least 1) is a real root. A double root (a peak that
  just touches a limit) splits under rounding into a pair with imaginary parts of
  ~sqrt(eps) = 1.5e-8; accepting a spurious near-real root costs one more candidate,
  never a wrong answer, since every candidate is checked against the exact peaks.
* ``ROOT_WINDOW`` (absolute in s, 1e-7): roots this far outside [0, 1] are kept and
  clipped, as an extremum at an end point (s = 0 or 1) may land just outside by
  rounding; the end points are candidates anyway.
* ``NEWTON_STEPS`` (3): companion eigenvalues of simple roots carry errors up to
  ~1e-10; Newton's quadratic convergence brings them to rounding in two steps and the
  third absorbs the worst-conditioned ones. Multiple roots converge only linearly, but
  an extremum's value errs by the square of its root's error, so ~1e-8 in s is
  ~1e-16 in value.

Condition numbers
-----------------
* ``RANK_EPS`` (machine epsilon): a matrix is numerically rank-deficient when its
  smallest singular value (or |rbb|) is at most max(r, b) · ``RANK_EPS`` times the
  largest: LAPACK's rule, at which the singular values carry no digit.
* ``SMOOTH_FLOOR`` (relative, 1e-12): the smooth scaling S_τ works on log|W_ij| with
  |W_ij| floored at this share of max|W|, so that an exact zero gives a large but
  finite value (S itself is then inf).

Segment durations (excite.motion.quintic)
----------------------------------
* ``BRACKET_RTOL`` (relative, 1e-7): the first bracket tried around a candidate
  duration; the candidates come from roots polished far better than that, so the
  crossing lies inside it unless rounding put the candidate on the wrong side.
* ``BETA_FLOOR`` (1e-12): where β(s) = 30 s²(1 - s)² is below this, near the ends of a
  segment, the velocity does not depend on the duration and gives no candidate (the
  end-point candidates cover it).
* ``LOWEST_RATE`` (relative, 1e-9): without a feasible candidate, the bisection's slow
  end is this share of the lowest candidate rate 1/u_f, a duration so long that only end
  velocities beyond q̇_M keep it infeasible.

Clocks
------
* ``CLOCK_RTOL`` (relative to the span, 1e-9): a time this close to either end of a
  trajectory or a log counts as inside it; window times are sums of durations plus a
  shift, rounded to ~1e-15 relative, while a genuine miss is a whole sample away. A
  sample within this share of the shortest sampling step from a window's bound is on
  the bound, not inside the window.
* ``UNIFORM_CLOCK_RTOL`` (relative, 1e-6): a log whose steps all agree to this share is
  uniformly sampled (a controller's clock written in decimal: rounding of ~1e-12 at
  most), and gets the Savitzky-Golay differentiator; a jittery clock does not.

URDF
----
* ``AXIS_SQUARE`` (the smallest normal double, 2.2e-308): a moving joint's axis whose
  squared norm is below this (or not finite) is refused. Pinocchio normalises an axis
  by dividing it by the square root of that squared norm: below the smallest normal
  number the square loses its digits or vanishes (an axis of 1e-170 is kept
  unnormalised, 1e-160 comes out of norm 1.0000056), above the largest it overflows
  (1e200 comes out zero). Any other axis is normalised to rounding, as URDF intends.

Physical consistency
--------------------
* ``PSD_RTOL`` (relative, 1e-12): an inertia about the centre of mass whose smallest
  eigenvalue is above ``-PSD_RTOL`` times its largest entry (at least 1) is positive
  semidefinite; the solver's output of a consistent body rounds to ~1e-15 below 0.
* ``CONSISTENT_GAP`` (relative, 1e-4): an estimate is physically consistent when the
  closest consistent base parameters lie within this share of its norm; the
  semidefinite solver (CLARABEL) converges to ~1e-8 in the squared objective, a
  distance of ~1e-4 where the closest point is not unique (a rotor inertia regrouped
  into ZZ: measured 2e-5 on the paper robot's exactly consistent estimate).

Reports
-------
* ``NEGLIGIBLE_RTOL`` (relative, 1e-9): a parameter value below this share of the
  largest is zero to rounding (URDF inertials are rounded to ~1e-16 relative, and
  regrouping coefficients multiply that by at most ~1e3); its relative error is not
  defined and is reported as NaN.

Excitation
----------
* ``INERT_RTOL`` (relative, 1e-10): a joint is inert (has no effect on W) when moving
  it changes the energy rows h by less than this share of their size: rounding
  (~1e-15) on one side, and on the other the smallest genuine effect of a joint on a
  real arm (above 1e-6).
* ``FD_STEP_Q`` (rad or m, 1e-5): central-difference step of the kinetic-energy
  regressor in q; truncation (~step²) and rounding (~eps / step) errors are both
  ~1e-11 relative there.
"""

from __future__ import annotations

import numpy as np

RANK_EPS = float(np.finfo(float).eps)
SMOOTH_FLOOR = 1e-12
BRACKET_RTOL = 1e-7
BETA_FLOOR = 1e-12
LOWEST_RATE = 1e-9
PEAK_SLACK = 1e-14
LIMIT_RTOL = 1e-9
DURATION_RTOL = 1e-12
ZERO_COEFFICIENT = 1e-13
REAL_ROOT_IMAG = 1e-6
ROOT_WINDOW = 1e-7
NEWTON_STEPS = 3
CLOCK_RTOL = 1e-9
UNIFORM_CLOCK_RTOL = 1e-6
AXIS_SQUARE = float(np.finfo(float).tiny)
PSD_RTOL = 1e-12
CONSISTENT_GAP = 1e-4
NEGLIGIBLE_RTOL = 1e-9
INERT_RTOL = 1e-10
FD_STEP_Q = 1e-5
