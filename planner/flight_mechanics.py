"""Flight-mechanics relations shared by the planner and the simulator: the one definition of g, of the
coordinated turn (bank, curvature, radius) and of the turning-sink factor of a parabolic drag polar."""
from __future__ import annotations

import math

G = 9.80665                          # standard gravity, m/s^2
DEFAULT_BANK_LIMIT_DEG = 30.0        # planning bank limit and thermalling bank when an aircraft gives none


def kappa_max(bank_limit_deg: float, speed_mps: float) -> float:
    """Curvature of a coordinated turn at the bank limit and this speed: g tan(phi) / v^2 (thesis eq. 3.2.9)."""
    return G * math.tan(math.radians(bank_limit_deg)) / speed_mps ** 2


def circling_radius(speed_mps: float, bank_deg: float) -> float:
    """Radius of a coordinated turn: v^2 / (g tan(phi))."""
    return speed_mps ** 2 / (G * math.tan(math.radians(bank_deg)))


def thermalling_radius(speed_mps: float, wind_mps: float, bank_deg: float, max_bank_deg: float) -> float:
    """Radius of the thermalling circle (the planner predicts the climb on it, the autopilot flies it): the
    circling bank's radius at the airspeed, widened where the wind needs it, so that the largest speed relative
    to the thermal's centre, airspeed + wind, still turns within the largest bank allowed on the circle."""
    return max(circling_radius(speed_mps, bank_deg), circling_radius(speed_mps + wind_mps, max_bank_deg))


def turn_sink_coefficient(polar: dict, speed_mps: float) -> float:
    """c in sink(kappa) / sink(0) = 1 + c kappa^2 for the polar's parabolic drag model at airspeed V.

    In a coordinated turn at bank phi the lift is W / cos(phi), so with CL0 = CL* (V*/V)^2 the level-flight lift
    coefficient (CL* = sqrt(cd0 / k) at the best-glide speed V*), the sink is V (cd0 / CL0 + k CL0 / cos^2 phi),
    and 1 / cos^2 phi = 1 + (V^2 kappa / g)^2. Hence c = k CL0 / (cd0 / CL0 + k CL0) * (V^2 / g)^2; c times the
    bending energy (integral of kappa^2 ds) is the height a route's turns cost, in straight-glide metres."""
    cd0, k = polar["cd0"], polar["k"]
    cl0 = (cd0 / k) ** 0.5 * (polar["best_glide_speed_mps"] / speed_mps) ** 2
    return k * cl0 / (cd0 / cl0 + k * cl0) * (speed_mps ** 2 / G) ** 2
