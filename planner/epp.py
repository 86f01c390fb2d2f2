"""Energy-preserving paths (thesis chapter 3): each glider's VSP sequence becomes a chain of PH quintics of least
total arc length under a curvature bound.

The optimisation variables are the preimage coefficients w0, w1, w2 (u and v of the thesis) of every leg:

* the start heading (3.4.3) fixes the direction of the first leg's w0, leaving its magnitude free (likewise the
  last leg's w2 when the scenario gives a goal heading);
* at an interest point the next leg's w0 *is* the previous leg's w2 (hodograph continuity, 3.4.5, built into the
  variables) and curvature continuity (3.4.6) is reached by a quadratic-penalty continuation, then checked: a
  jump above 0.1 % of kappa_max is reported; after a thermal the next w0 is free;
* each leg ends at its waypoint (3.4.2) by construction: given w0 and w2 the end-point condition is a quadratic
  in w1 (the Hermite formula), so w1 is computed, not searched for;
* |kappa| <= kappa_max (3.4.4) is imposed at dense samples with a margin, and then *certified* on the whole curve
  by Bernstein-coefficient bounds (``curvature_bound``); a leg that fails is retried with more samples and more
  margin, and is finally reported with the violated constraint and its size, never as good.

The objective (3.4.7) and the constraints are smooth in the variables and get analytic gradients; SLSQP
starts from the Hermite interpolants. Gliders share no constraint, so each glider is optimised on its own, which
gives the same optimum as one joint problem and scales linearly with the team; likewise a long route splits at its
thermals into independent programmes (``optimise_route``).
"""
from __future__ import annotations

import cmath
import math
import time
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize

from planner.aircraft import load_polar
from planner.conversions import compass_to_complex
from planner.flight_mechanics import kappa_max, turn_sink_coefficient
from planner.ph import bernstein
from planner.ph.quintic import PHQuintic, curvature_bound, hermite
from planner.routes import GliderRoute, Leg, RoutePlan, Violation

END_POINT_TOL_M = 0.01
CONTINUITY_TOL = 1e-3            # curvature jump allowed at an interest point, relative to kappa_max
#: least parametric speed allowed, as a fraction of the chord (the mean speed of a straight leg)
SIGMA_MIN_FRACTION = 0.05
#: box on the scaled variables (|w|^2 ~ 5 x scaled chord <= 5 for a straight leg): keeps SLSQP from running away
VARIABLE_BOUND = 6.0
BENDING_SAMPLES = 33             # Simpson's rule for the turn-aware cost's bending energy (odd)
PENALTY_WEIGHTS = (1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4, 1e5)
#: (samples per leg, curvature margin) tried in turn until a route is certified, each from the least bad route so
#: far (a warm start), then from the Hermite start
ATTEMPTS = ((16, 0.01), (48, 0.03), (128, 0.08))
SPLIT_LEGS = 8                   # a longer route is split at its thermals (``optimise_route``)
#: a leg longer than its chord plus this many full turns at its curvature bound is a runaway local minimum
RUNAWAY_TURNS = 2.0
#: the Hermite start's end tangents scaled by these, in turn, when a route ran away (``optimise_window``)
RESTART_STRETCHES = (0.5, 2.0, 0.25, 4.0)


@dataclass(frozen=True)
class RouteProblem:
    """One glider's chain: points[0] = start, points[-1] = goal; smooth[j] says point j+1 is an interest point.

    Leg j ends at points[j + 1] and the next leg starts there, unless ``exits[j]`` gives another place (a
    climb that drifted with the wind ends downwind of where it began). ``leg_kappa`` bounds each leg's
    curvature (default: ``kappa_max`` for all); ``leg_weights`` weigh each leg's cost (its predicted height loss
    per metre, relative to the mean: default 1); ``airspeeds`` are kept on the legs for the flight."""

    ids: tuple[str, ...]
    points: tuple[complex, ...]
    smooth: tuple[bool, ...]
    start_heading: complex | None        # None: free (a window of a route that starts after a thermal)
    goal_heading: complex | None
    kappa_max: float
    turn_cost_m2: float = 0.0       # c of the turn-aware cost L + c * integral of kappa^2 ds (0: the thesis's L)
    exits: tuple[complex | None, ...] | None = None
    leg_kappa: tuple[float, ...] | None = None
    leg_weights: tuple[float, ...] | None = None
    airspeeds: tuple[float, ...] | None = None

    @property
    def n_legs(self) -> int:
        return len(self.points) - 1

    @property
    def starts(self) -> np.ndarray:
        exits = self.exits or (None,) * (self.n_legs - 1)
        return np.array([self.points[0]] + [e if e is not None else p for e, p in zip(exits, self.points[1:-1])])

    @property
    def ends(self) -> np.ndarray:
        return np.array(self.points[1:])

    @property
    def kappa_limits(self) -> np.ndarray:
        return np.array(self.leg_kappa if self.leg_kappa is not None else [self.kappa_max] * self.n_legs)


class _Layout:
    """Maps the real variable vector x to every leg's end coefficients: (w0, w2) = (C @ x).reshape(n_legs, 2).

    w1 is not a variable: given w0 and w2 the end-point condition (3.4.2) is a quadratic in w1 (the Hermite
    formula), so every iterate ends exactly at its waypoints and the program keeps only the constraints that
    matter. The branch of the square root is the one of the Hermite start, followed continuously.
    """

    def __init__(self, problem: RouteProblem):
        rows: list[dict[int, complex]] = []
        n = 0

        def free() -> dict[int, complex]:
            nonlocal n
            n += 2
            return {n - 2: 1.0, n - 1: 1j}

        def along(direction: complex) -> dict[int, complex]:
            nonlocal n
            n += 1
            return {n - 1: cmath.sqrt(direction)}

        for j in range(problem.n_legs):
            if j == 0:
                w0 = free() if problem.start_heading is None else along(problem.start_heading)
            elif problem.smooth[j - 1]:
                w0 = rows[-1]                         # 3.4.5: w0 of this leg is w2 of the last
            else:
                w0 = free()
            last = j == problem.n_legs - 1
            w2 = along(problem.goal_heading) if last and problem.goal_heading is not None else free()
            rows += [w0, w2]
        self.n = n
        self.C = np.zeros((len(rows), n), dtype=complex)
        for r, coefficients in enumerate(rows):
            for i, c in coefficients.items():
                self.C[r, i] = c

    def ends(self, x: np.ndarray) -> np.ndarray:
        return (self.C @ x).reshape(-1, 2)

    def real_gradient(self, g: np.ndarray) -> np.ndarray:
        """Gradient in x of real functions whose complex gradients (d/dRe w + i d/dIm w) in (w0, w2) are g's rows."""
        return np.real(np.conj(g.reshape(g.shape[0], -1)) @ self.C)


def _middle(ends: np.ndarray, chords: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """w1 of every leg from its w0, w2 and chord (Hermite end-point condition), with dw1/dw0 and dw1/dw2."""
    w0, w2 = ends.T
    z = 120 * chords - 15 * (w0 * w0 + w2 * w2) + 10 * w0 * w2
    root = np.sqrt(z)
    root = np.where(np.real(root * np.conj(reference)) >= 0, root, -root)
    safe = np.where(np.abs(root) > 1e-300, root, 1e-300)
    w1 = -0.75 * (w0 + w2) + 0.25 * root
    d_w0 = -0.75 + 0.25 * (-30 * w0 + 10 * w2) / (2 * safe)
    d_w2 = -0.75 + 0.25 * (-30 * w2 + 10 * w0) / (2 * safe)
    return w1, np.stack([d_w0, d_w2], axis=1)


def _fold(g: np.ndarray, dw1: np.ndarray) -> np.ndarray:
    """Complex gradients in (w0, w1, w2) -> in (w0, w2), w1 depending holomorphically on both (chain rule)."""
    return np.stack([g[..., 0] + np.conj(dw1[..., 0]) * g[..., 1], g[..., 2] + np.conj(dw1[..., 1]) * g[..., 1]],
                    axis=-1)


def _length_gradient(W: np.ndarray) -> np.ndarray:
    """Complex gradient of each leg's arc length in (w0, w1, w2)."""
    w0, w1, w2 = W.T
    return np.stack([(2 * w0 + w1 + w2 / 3) / 5, (w0 + 4 * w1 / 3 + w2) / 5, (w0 / 3 + w1 + 2 * w2) / 5], axis=1)


def _arc_lengths(W: np.ndarray) -> np.ndarray:
    w0, w1, w2 = W.T
    return (abs(w0) ** 2 + np.real(w0 * np.conj(w1)) + (2 * abs(w1) ** 2 + np.real(w0 * np.conj(w2))) / 3
            + np.real(w1 * np.conj(w2)) + abs(w2) ** 2) / 5


class _Program:
    """The nonlinear program of one glider (or of one window of its route, ``optimise_route``), in units scaled by
    a length L so that the numbers stay near 1 (``scale``: L, by default the longest chord; ``start``: the Hermite
    start's coefficients, by default computed here)."""

    def __init__(self, problem: RouteProblem, samples: int, margin: float, scale: float | None = None,
                 start: np.ndarray | None = None):
        self.problem, self.layout = problem, _Layout(problem)
        tq = np.linspace(0.0, 1.0, BENDING_SAMPLES)
        self.Bq, self.dBq = bernstein.basis(2, tq), bernstein.derivative_basis(2, tq)
        self.wq = np.full(BENDING_SAMPLES, 2.0)
        self.wq[1::2], self.wq[[0, -1]] = 4.0, 1.0
        self.wq /= 3.0 * (BENDING_SAMPLES - 1)                   # Simpson's rule on [0, 1]
        chords = problem.ends - problem.starts
        self.scale = _scale(problem) if scale is None else scale
        self.bend_weight = problem.turn_cost_m2 / self.scale ** 2
        self.weights = None if problem.leg_weights is None else np.array(problem.leg_weights)
        self.chords = chords / self.scale
        self.kappa = problem.kappa_limits * self.scale * (1.0 - margin)
        self.sigma_min = SIGMA_MIN_FRACTION * np.abs(self.chords)
        t = np.linspace(0.0, 1.0, samples)
        self.B, self.dB = bernstein.basis(2, t), bernstein.derivative_basis(2, t)
        self.smooth_joints = [j for j in range(problem.n_legs - 1) if problem.smooth[j]]
        self._cache: tuple = (None, None)
        self.x0, self.reference = self._hermite_start(start)

    def coefficients(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(W, dw1): every leg's (w0, w1, w2) and the derivatives of w1 in (w0, w2); the optimiser asks for the
        same x several times in a row (objective, constraints, gradients), so the last answer is kept."""
        key = x.tobytes()
        if self._cache[0] != key:
            ends = self.layout.ends(x)
            w1, dw1 = _middle(ends, self.chords, self.reference)
            self._cache = (key, (np.stack([ends[:, 0], w1, ends[:, 1]], axis=1), dw1))
        return self._cache[1]

    def bending(self, x) -> float:
        """Integral of kappa^2 ds over all legs (scaled units): 4 N^2 / sigma^3 dt, by Simpson's rule."""
        sigma2, numerator, _, _ = self._curvature_terms(self.coefficients(x)[0], self.Bq, self.dBq)
        per_leg = 4 * numerator ** 2 / sigma2 ** 1.5 @ self.wq
        return float(np.sum(per_leg if self.weights is None else per_leg * self.weights))

    def bending_jac(self, x):
        W, dw1 = self.coefficients(x)
        sigma2, numerator, g_sigma2, g_numerator = self._curvature_terms(W, self.Bq, self.dBq)
        d_numerator = (8 * numerator / sigma2 ** 1.5 * self.wq)[..., None]
        d_sigma2 = (-6 * numerator ** 2 / sigma2 ** 2.5 * self.wq)[..., None]
        g = np.sum(d_numerator * g_numerator + d_sigma2 * g_sigma2, axis=1)        # (legs, 3)
        return self.layout.real_gradient(_fold(self._weighted(g), dw1).reshape(1, -1))[0]

    def _weighted(self, per_leg: np.ndarray) -> np.ndarray:
        """Per-leg gradient rows, each times its leg's weight."""
        return per_leg if self.weights is None else per_leg * self.weights[:, None]

    def objective(self, x) -> float:
        """The cost (3.4.7): total arc length, plus c * bending energy under the turn-aware energy model."""
        value = self.length(x)
        return value + self.bend_weight * self.bending(x) if self.bend_weight else value

    def objective_jac(self, x):
        gradient = self.length_jac(x)
        return gradient + self.bend_weight * self.bending_jac(x) if self.bend_weight else gradient

    def penalised(self, weight: float):
        """Objective and gradient of cost + weight * sum(continuity^2), the continuation towards (3.4.6)."""
        def value(x):
            return self.objective(x) + weight * float(np.sum(self.continuity(x) ** 2))

        def gradient(x):
            return self.objective_jac(x) + 2 * weight * self.continuity(x) @ np.atleast_2d(self.continuity_jac(x))
        return value, gradient

    def curvature_jump(self, x) -> float:
        """Largest curvature jump at an interest point, in 1/m: 4 |continuity| / |w2|^4, unscaled."""
        if not self.smooth_joints:
            return 0.0
        W, _ = self.coefficients(x)
        j = np.array(self.smooth_joints, dtype=int)
        return float(np.max(4 * np.abs(self.continuity(x)) / np.abs(W[j, 2]) ** 4) / self.scale)

    def length(self, x):
        lengths = _arc_lengths(self.coefficients(x)[0])
        return float((lengths if self.weights is None else lengths * self.weights).sum())

    def length_jac(self, x):
        W, dw1 = self.coefficients(x)
        return self.layout.real_gradient(_fold(self._weighted(_length_gradient(W)), dw1).reshape(1, -1))[0]

    def continuity(self, x):
        W, _ = self.coefficients(x)
        j = np.array(self.smooth_joints, dtype=int)
        return np.imag(np.conj(W[j, 2]) * (W[j, 1] + W[j + 1, 1]))           # 3.4.6

    def continuity_jac(self, x):
        W, dw1 = self.coefficients(x)
        g = np.zeros((len(self.smooth_joints), len(W), 3), dtype=complex)
        for row, j in enumerate(self.smooth_joints):
            g[row, j, 2] = -1j * (W[j, 1] + W[j + 1, 1])
            g[row, j, 1] += 1j * W[j, 2]
            g[row, j + 1, 1] += 1j * W[j, 2]
        return self.layout.real_gradient(_fold(g, dw1[None]))

    def curvature(self, x):
        """kappa sigma^2 - 2N >= 0 and kappa sigma^2 + 2N >= 0 at every sample of every leg (over kappa), and
        sigma >= sigma_min: both sides of the first two vanish at a cusp (w = 0), which the third excludes."""
        sigma2, numerator, _, _ = self._curvature_terms(self.coefficients(x)[0], self.B, self.dB)
        k = self.kappa[:, None]
        return np.concatenate([((k * sigma2 - 2 * numerator) / k).ravel(), ((k * sigma2 + 2 * numerator) / k).ravel(),
                               (k * (np.sqrt(sigma2) - self.sigma_min[:, None]) / k).ravel()])

    def curvature_jac(self, x):
        W, dw1 = self.coefficients(x)
        n_legs, samples = len(W), self.B.shape[0]
        _, _, g_sigma2, g_numerator = self._curvature_terms(W, self.B, self.dB)
        sigma = np.abs(W @ self.B.T)[..., None] ** 2
        C = self.layout.C.reshape(n_legs, 2, -1)                 # each leg's rows of C: the Jacobian is blockwise
        blocks = []
        k = self.kappa[:, None, None]
        for term in (k * g_sigma2 - 2 * g_numerator, k * g_sigma2 + 2 * g_numerator,
                     k * g_sigma2 / (2 * sigma)):                     # d sigma = d(sigma^2) / 2 sigma
            folded = _fold(term, dw1[:, None, :])                                  # (legs, samples, 2)
            blocks.append(np.real(np.einsum("lsk,lkn->lsn", np.conj(folded), C)).reshape(n_legs * samples, -1))
        return np.vstack(blocks) / np.tile(np.repeat(self.kappa, samples), 3)[:, None]

    @staticmethod
    def _curvature_terms(W, B, dB):
        """sigma^2 and N = Im(conj(w) w') at the samples of the bases B, dB, with their complex gradients."""
        w = W @ B.T                      # (legs, samples)
        dw = W @ dB.T
        sigma = np.abs(w) ** 2
        numerator = np.imag(np.conj(w) * dw)
        g_sigma2 = 4 * sigma[..., None] * B[None] * w[..., None]                      # d(sigma^2)
        g_numerator = -1j * (B[None] * dw[..., None] - dB[None] * w[..., None])       # d(Im(conj(w) w'))
        return sigma ** 2, numerator, g_sigma2, g_numerator

    def curvature_constraint(self) -> dict:
        return {"type": "ineq", "fun": self.curvature, "jac": self.curvature_jac}

    def _hermite_start(self, W: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Hermite interpolants through the points with chord-based tangents, folded into the variables; the
        square-root branch of each leg's w1 is taken from them."""
        W = _hermite_start(self.problem, self.scale) if W is None else W
        C = self.layout.C
        target = W[:, [0, 2]].ravel()
        x0 = np.linalg.lstsq(np.vstack([C.real, C.imag]), np.concatenate([target.real, target.imag]), rcond=None)[0]
        return x0, 4 * (W[:, 1] + 0.75 * (W[:, 0] + W[:, 2]))

    def curves(self, x) -> list[PHQuintic]:
        W = self.coefficients(x)[0] * math.sqrt(self.scale)
        starts = self.problem.starts
        return [PHQuintic(complex(starts[j]), *W[j]) for j in range(self.problem.n_legs)]


def _tangents(problem: RouteProblem) -> tuple[list[complex], list[complex]]:
    """End derivatives (d0, d1) of every leg for the Hermite start: headings at start and goal, the mean of the
    chord directions at interest points (shared by both legs), the chord directions at thermals."""
    chords = problem.ends - problem.starts
    unit = chords / np.maximum(np.abs(chords), 1e-9)
    # a leg shorter than a half turn at the bound gets room to turn: tangents of at least pi / kappa_max
    length = np.maximum(np.abs(chords), math.pi / problem.kappa_limits)
    d0 = [complex(chords[0] if problem.start_heading is None else length[0] * problem.start_heading)]
    d1 = []
    for j in range(1, problem.n_legs):
        if problem.smooth[j - 1]:
            direction = unit[j - 1] + unit[j]
            direction = direction / abs(direction) if abs(direction) > 1e-9 else unit[j]
            shared = complex(math.sqrt(length[j - 1] * length[j]) * direction)
            d1.append(shared)
            d0.append(shared)
        else:
            d1.append(complex(chords[j - 1]))
            d0.append(complex(chords[j]))
    end = problem.goal_heading if problem.goal_heading is not None else unit[-1]
    d1.append(complex(length[-1] * end))
    return d0, d1


def _hermite_start(problem: RouteProblem, scale: float, stretch: float = 1.0) -> np.ndarray:
    """Every leg's PH Hermite interpolant (w0, w1, w2) in the programme's scale, its end tangents ``_tangents``'s
    times ``stretch``."""
    d0, d1 = _tangents(problem)
    starts, ends = problem.starts / scale, problem.ends / scale
    W = []
    for j in range(problem.n_legs):
        curve = hermite(complex(starts[j]), stretch * d0[j] / scale, complex(ends[j]), stretch * d1[j] / scale)
        w = np.array([curve.w0, curve.w1, curve.w2])
        if j > 0 and problem.smooth[j - 1] and abs(w[0] + W[-1][2]) < abs(w[0] - W[-1][2]):
            w = -w                           # same curve; matches the sign of the shared coefficient
        W.append(w)
    return np.array(W)


def _violations(problem: RouteProblem, curves: list[PHQuintic]) -> list[tuple[float, list[Violation]]]:
    """Certified max |kappa| and the violated constraints of every leg."""
    limits = problem.kappa_limits
    out = []
    for j, curve in enumerate(curves):
        found, limit = [], float(limits[j])
        _, upper = curvature_bound(curve, kappa_max=limit)
        if upper > limit * (1 + 1e-9):
            found.append(Violation("curvature", upper, limit))
        miss = abs(complex(curve.control_points()[-1]) - problem.points[j + 1])
        if miss > END_POINT_TOL_M:
            found.append(Violation("end_point", miss, END_POINT_TOL_M))
        if j + 1 < len(curves) and problem.smooth[j]:
            jump = abs(float(curve.curvature(1.0)[0]) - float(curves[j + 1].curvature(0.0)[0]))
            if jump > CONTINUITY_TOL * limit:
                found.append(Violation("curvature_continuity", jump, CONTINUITY_TOL * limit))
        out.append((upper, found))
    return out


def _solve(program: _Program, x0: np.ndarray) -> tuple[np.ndarray, int, str]:
    """Least length under the sampled curvature bound, then a quadratic-penalty continuation that drives the
    curvature jumps at interest points (3.4.6) to zero. (SLSQP with 3.4.6 as an equality from the start stalls in
    poor local minima on the section 3.5 scenarios; the continuation reaches shorter routes in fewer iterations.)"""
    options = {"maxiter": 400, "ftol": 1e-12}
    bounds = [(-VARIABLE_BOUND, VARIABLE_BOUND)] * program.layout.n
    result = minimize(program.objective, x0, jac=program.objective_jac, constraints=[program.curvature_constraint()],
                      method="SLSQP", bounds=bounds, options=options)
    x, iterations = result.x, int(result.nit)
    for weight in PENALTY_WEIGHTS if program.smooth_joints else ():
        if program.curvature_jump(x) <= CONTINUITY_TOL * float(program.problem.kappa_limits.min()):
            break
        value, gradient = program.penalised(weight)
        result = minimize(value, x, jac=gradient, constraints=[program.curvature_constraint()], method="SLSQP",
                          bounds=bounds, options=options)
        iterations += int(result.nit)
        if not _acceptable(program, result.x, program.objective(x)):
            break                             # a diverged stage: keep the last good point
        x = result.x
    return x, iterations, str(result.message)


def _polish(program: _Program, x0: np.ndarray) -> tuple[np.ndarray, int, str]:
    """From a warm start that is nearly a route (an earlier attempt's, continuous at its interest points): the
    last stage of the continuation only, under this attempt's denser samples and margin."""
    value, gradient = program.penalised(PENALTY_WEIGHTS[-1]) if program.smooth_joints else (program.objective,
                                                                                               program.objective_jac)
    result = minimize(value, x0, jac=gradient, constraints=[program.curvature_constraint()], method="SLSQP",
                      bounds=[(-VARIABLE_BOUND, VARIABLE_BOUND)] * program.layout.n,
                      options={"maxiter": 400, "ftol": 1e-12})
    return result.x, int(result.nit), str(result.message)


def _acceptable(program: _Program, x: np.ndarray, reference_length: float) -> bool:
    """A continuation step is kept only if it respects the sampled bound and did not run away in length."""
    cost = program.objective(x)
    return bool(np.isfinite(cost) and cost <= 1.5 * reference_length and program.curvature(x).min() >= -1e-6)


def optimise_route(problem: RouteProblem, glider_id: str = "") -> GliderRoute:
    """Least-cost PH route of one glider (3.4.7 s.t. 3.4.2-3.4.6); see the module docstring.

    A route of up to SPLIT_LEGS legs is one programme. A longer one splits exactly at its thermals: after a thermal
    the next leg's w0 is free and no continuity is required there, while the cost and every constraint belong to one
    leg or one interest-point joint, so the parts between thermals are independent programmes with the same optimum
    as the whole (a part's time grows about with the square of its legs, measured on survey-100: the parts are much
    faster). Every part is solved in the route's scale from the route's Hermite start. A shorter route whose one
    programme ends uncertified is tried split as well (the same optimum from other starts: a loop in one part, a leg
    start out of the centre's drift in wind, no longer drags the others into a poor local minimum), and the less bad
    of the two is kept."""
    parts = _windows(problem)
    if problem.n_legs > SPLIT_LEGS:
        return _split(problem, parts, glider_id)
    whole = optimise_window(problem, glider_id)
    if len(parts) == 1 or _route_badness(whole) == 0.0:
        return whole
    split = _split(problem, parts, glider_id)
    return split if _route_badness(split) < _route_badness(whole) else whole


def _split(problem: RouteProblem, parts: list[tuple[int, int]], glider_id: str) -> GliderRoute:
    scale = _scale(problem)
    W = _hermite_start(problem, scale)
    routes = [optimise_window(_window(problem, a, b), glider_id, scale, W[a:b]) for a, b in parts]
    messages = list(dict.fromkeys(route.message for route in routes))
    return GliderRoute(glider_id, tuple(leg for route in routes for leg in route.legs),
                       sum(route.iterations for route in routes), "; ".join(messages))


def _route_badness(route: GliderRoute) -> float:
    return _badness([(leg.max_curvature, list(leg.violations)) for leg in route.legs])


def _scale(problem: RouteProblem) -> float:
    """The length unit of a route's programme: its longest chord (at least 1 m)."""
    return max(float(np.abs(problem.ends - problem.starts).max()), 1.0)


def _windows(problem: RouteProblem) -> list[tuple[int, int]]:
    """The legs [a, b) between consecutive thermals (the route's non-smooth joints)."""
    cuts = [j + 1 for j in range(problem.n_legs - 1) if not problem.smooth[j]]
    edges = [0, *cuts, problem.n_legs]
    return list(zip(edges[:-1], edges[1:]))


def _window(problem: RouteProblem, a: int, b: int) -> RouteProblem:
    """Legs a..b-1 of a route as a route of their own: it starts where leg a starts (a thermal's exit, for
    a > 0) with a free heading, and ends at point b with a free heading unless b is the goal."""
    def part(values):
        return None if values is None else tuple(values[a:b])

    return replace(problem, ids=problem.ids[a:b + 1], points=(complex(problem.starts[a]),) + problem.points[a + 1:b + 1],
                   smooth=problem.smooth[a:b - 1], start_heading=problem.start_heading if a == 0 else None,
                   goal_heading=problem.goal_heading if b == problem.n_legs else None,
                   exits=None if problem.exits is None else problem.exits[a:b - 1], leg_kappa=part(problem.leg_kappa),
                   leg_weights=part(problem.leg_weights), airspeeds=part(problem.airspeeds))


def optimise_window(problem: RouteProblem, glider_id: str = "", scale: float | None = None,
                    start: np.ndarray | None = None) -> GliderRoute:
    """Least-cost PH chain of a route without thermals (or of one window of a route).

    Each attempt of ATTEMPTS (more samples, more margin) starts from the least bad route so far (a warm start:
    it is close to certified, so few iterations finish it) and then from the Hermite interpolants (``start``,
    when given); the first certified route wins, else the least bad. A certified route that ran away (a leg far
    longer than its chord and a few turns: SLSQP's local minimum from a start heading away from the leg, seen at
    25 km for a 2 km glide, and 2.8 km at a heading 0.01 degrees off) is optimised again from Hermite starts with
    longer and shorter end tangents, until one is certified and sane; the shortest certified is kept. (An
    uncertified route is left as it is: it is reported infeasible, and the planner's verdict on it stands.)"""
    route = _optimised_from(problem, glider_id, scale, start)
    if _route_badness(route) > 0.0 or not _ran_away(problem, route):
        return route
    scale = _scale(problem) if scale is None else scale
    tries = [route]
    for stretch in RESTART_STRETCHES:
        tries.append(_optimised_from(problem, glider_id, scale, _hermite_start(problem, scale, stretch)))
        if _route_badness(tries[-1]) == 0.0 and not _ran_away(problem, tries[-1]):
            break
    best = min(tries, key=lambda r: (_route_badness(r), r.arc_length_m))     # the first is certified
    return replace(best, iterations=sum(r.iterations for r in tries))


def _ran_away(problem: RouteProblem, route: GliderRoute) -> bool:
    chords = np.abs(problem.ends - problem.starts)
    return any(leg.curve.arc_length() > chord + RUNAWAY_TURNS * 2 * math.pi / kappa
               for leg, chord, kappa in zip(route.legs, chords, problem.kappa_limits))


def _optimised_from(problem: RouteProblem, glider_id: str, scale: float | None, start: np.ndarray | None) -> GliderRoute:
    """ATTEMPTS from one start (``optimise_window``)."""
    iterations, best = 0, None
    for samples, margin in ATTEMPTS:
        program = _Program(problem, samples, margin, scale, start)
        for warm, x0 in ([(True, best[0])] if best is not None else []) + [(False, program.x0)]:
            x, nit, message = _polish(program, x0) if warm else _solve(program, x0)
            iterations += nit
            curves = program.curves(x)
            checked = _violations(problem, curves)
            candidate = (x, curves, checked, message)
            if best is None or _badness(checked) < _badness(best[2]):
                best = candidate
            if _badness(checked) == 0.0:
                return _route(problem, glider_id, best, iterations)
    return _route(problem, glider_id, best, iterations)


def _badness(checked) -> float:
    """Sum of the relative sizes of all violations (0 for a certified route)."""
    return sum(v.value / v.limit - 1.0 if math.isfinite(v.value) else math.inf
               for _, found in checked for v in found)


def _route(problem: RouteProblem, glider_id: str, best, iterations: int) -> GliderRoute:
    _, curves, checked, message = best
    chords = np.abs(problem.ends - problem.starts)
    airspeeds = problem.airspeeds or (None,) * problem.n_legs
    legs = tuple(Leg(problem.ids[j], problem.ids[j + 1], curve, float(chords[j]), upper, tuple(found), airspeeds[j])
                 for j, (curve, (upper, found)) in enumerate(zip(curves, checked)))
    return GliderRoute(glider_id, legs, iterations, message)


def route_problems(scenario, vsp_plan, forecast=None, heights: dict | None = None) -> list[RouteProblem]:
    """The chain of points of every glider of a VSP plan (``planner.vsp.problem.VisitPlan``).

    Under the physical model (``forecast``, a ``planner.prediction.Forecast``, with the planned height at each
    waypoint) a thermal is entered over its drifted centre at the entry height and left over the drifted centre
    at the exit height; each leg gets its airspeed, its curvature bound at its largest ground speed, and a cost
    weight proportional to its height loss per metre."""
    limit = kappa_max(scenario.planner.bank_limit_deg, scenario.planner.cruise_speed_mps)
    turn_cost = 0.0
    if scenario.planner.energy_model != "thesis":
        turn_cost = turn_sink_coefficient(load_polar(scenario.aircraft), scenario.planner.cruise_speed_mps)
    waypoints, n_ip = scenario.waypoints, len(scenario.interest_points)
    out = []
    for glider, seq in zip(scenario.gliders, vsp_plan.sequences):
        ids = (glider.id,) + tuple(waypoints[j].id for j in seq) + ("goal",)
        points = (complex(*glider.start),) + tuple(complex(*waypoints[j].at) for j in seq) + (complex(*glider.goal),)
        goal_heading = None if glider.goal_heading_deg is None else compass_to_complex(glider.goal_heading_deg)
        problem = RouteProblem(ids, points, tuple(j < n_ip for j in seq), compass_to_complex(glider.heading_deg),
                               goal_heading, limit, turn_cost)
        out.append(problem if forecast is None else _in_the_air(problem, forecast, heights, seq, n_ip, waypoints))
    return out


def _in_the_air(problem: RouteProblem, forecast, heights: dict, seq, n_ip: int, waypoints) -> RouteProblem:
    """The route problem with the thermals where the forecast air puts them, and each leg's flight."""
    points, exits = list(problem.points), []
    for k, j in enumerate(seq):
        if j < n_ip:
            exits.append(None)
            continue
        thermal = waypoints[j].id
        points[k + 1] = forecast.centre(thermal, heights[thermal])
        exits.append(complex(*forecast.climb(thermal, heights[thermal]).exit_at))
    chain = replace(problem, points=tuple(points), exits=tuple(exits))
    starts, ends = chain.starts, chain.ends
    airspeeds = tuple(forecast.airspeed(complex(a), complex(b)) for a, b in zip(starts, ends))
    kappas = tuple(forecast.kappa_max(v) for v in airspeeds)
    losses = np.array([forecast.loss_per_metre(complex(a), complex(b), v) for a, b, v in zip(starts, ends, airspeeds)])
    weights = tuple(losses / losses.mean()) if np.all(np.isfinite(losses)) and losses.mean() > 0 else None
    return replace(chain, kappa_max=min(kappas), leg_kappa=kappas, leg_weights=weights, airspeeds=airspeeds)


def plan_routes(scenario, vsp_plan, forecast=None, heights: dict | None = None, known: dict | None = None) -> RoutePlan:
    """EPP for every glider of a feasible VSP plan (see ``route_problems`` for the physical model). ``known``:
    routes already optimised, by their problem; the new ones are added to it (a planner that plans the team
    again, with some chains unchanged, optimises only the chains that changed)."""
    started = time.perf_counter()
    problems = route_problems(scenario, vsp_plan, forecast, heights)
    known = {} if known is None else known
    for p, g in zip(problems, scenario.gliders):
        if p not in known:
            known[p] = optimise_route(p, g.id)
    routes = tuple(known[p] for p in problems)
    return RoutePlan(routes, min(p.kappa_max for p in problems) if problems else 0.0, time.perf_counter() - started,
                     scenario.planner.energy_model)
