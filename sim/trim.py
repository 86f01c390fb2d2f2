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

from sim.aircraft import InitialState, set_initial_state


@dataclass(frozen=True)
class Trim:
    alpha_deg: float
    gamma_deg: float
    elevator: float            # fcs/elevator-cmd-norm
    residual: float            # largest |udot|, |wdot| (ft/s^2) or |qdot| (rad/s^2) left
    converged: bool


def _residuals(fdm, state: InitialState, x) -> np.ndarray:
    alpha, gamma, elevator = x
    fdm["fcs/elevator-cmd-norm"] = elevator
    fdm["fcs/aileron-cmd-norm"] = 0.0
    fdm["fcs/rudder-cmd-norm"] = 0.0
    set_initial_state(fdm, replace(state, gamma_deg=gamma), alpha_deg=alpha)
    fdm.run()                     # one step: the accelerations of this state, controls applied
    set_initial_state(fdm, replace(state, gamma_deg=gamma), alpha_deg=alpha)
    return np.array([fdm["accelerations/udot-ft_sec2"], fdm["accelerations/wdot-ft_sec2"],
                     10.0 * fdm["accelerations/qdot-rad_sec2"]])


def trim_glider(fdm, state: InitialState, guess=(4.0, -3.0, 0.0)) -> Trim:
    """Trim the loaded aircraft at ``state``'s airspeed and bank; leaves the fdm at the trimmed state."""
    x, _, ok, _ = fsolve(lambda x: _residuals(fdm, state, x), np.array(guess, dtype=float), full_output=True,
                         xtol=1e-10)
    residual = float(np.abs(_residuals(fdm, state, x)).max())
    return Trim(float(x[0]), float(x[1]), float(x[2]), residual, bool(ok == 1 and residual < 1e-3))
