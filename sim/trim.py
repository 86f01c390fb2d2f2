"""Glider trim of our own: JSBSim's simple trim needs thrust and fails for every glider.

Unknowns: angle of attack, flight-path angle and elevator; residuals: the body accelerations udot, wdot and the
pitch acceleration qdot, evaluated by JSBSim itself after run_ic() at each guess (scipy's fsolve). For a banked
turn the coordinated turn rates are set in the initial condition too; the lateral controls are left to the
autopilot (the residual roll and yaw accelerations are small and reported).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import fsolve

from sim.jsbsim_io import Airframe, InitialState


@dataclass(frozen=True)
class Trim:
    alpha_deg: float
    gamma_deg: float
    elevator: float            # elevator command, [-1, 1]
    residual: float            # largest |udot|, |wdot| (ft/s^2) or |qdot| (rad/s^2) left
    converged: bool


def _residuals(airframe: Airframe, state: InitialState, x) -> np.ndarray:
    alpha, gamma, elevator = x
    airframe.set_controls(0.0, 0.0, elevator)
    airframe.start(replace(state, gamma_deg=gamma), alpha_deg=alpha)
    airframe.run()                     # one step: the accelerations of this state, controls applied
    airframe.start(replace(state, gamma_deg=gamma), alpha_deg=alpha)
    udot, wdot, qdot = airframe.accelerations()
    return np.array([udot, wdot, 10.0 * qdot])


def trim_glider(airframe: Airframe, state: InitialState, guess=(4.0, -3.0, 0.0)) -> Trim:
    """Trim the loaded aircraft at ``state``'s airspeed and bank; leaves it at the trimmed state."""
    x, _, ok, _ = fsolve(lambda x: _residuals(airframe, state, x), np.array(guess, dtype=float), full_output=True,
                         xtol=1e-10)
    residual = float(np.abs(_residuals(airframe, state, x)).max())
    return Trim(float(x[0]), float(x[1]), float(x[2]), residual, bool(ok == 1 and residual < 1e-3))
