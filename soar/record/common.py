"""What both recorders draw and say alike: the planned route in 3D, the thermal cylinders, the event text, and
the plan's prediction along the route."""
from __future__ import annotations

import numpy as np

from planner import GliderRoute, Plan, PlanEnergyModel, Scenario, Thermal, start_height_m
from planner.ph import bernstein
from sim.records import HeldProgress

CYLINDER_TOP_M = 2000.0          # thermals drawn up to their top, but no higher than this
CYLINDER_RADIUS_M = 60.0


def thermal_cylinder(thermal: Thermal) -> tuple[float, float]:
    """(height, radius) of the cylinder that stands for a thermal in the 3D views."""
    return min(thermal.top_m, CYLINDER_TOP_M), CYLINDER_RADIUS_M


def field_circle(field, points: int = 48) -> np.ndarray:
    """The circle of a landing field's radius, closed, as (x, y) rows: a landing within it is a landing there."""
    a = np.linspace(0.0, 2 * np.pi, points + 1)
    return np.c_[field.at[0] + field.radius_m * np.cos(a), field.at[1] + field.radius_m * np.sin(a)]


def event_text(event: dict) -> str:
    """An event's fields but its time and type, as ``key=value`` pairs (floats to two decimals)."""
    return ", ".join(f"{k}={v:.2f}" if isinstance(v, float) else f"{k}={v}"
                     for k, v in event.items() if k not in ("t", "type"))


def planned_route_3d(route: GliderRoute, model: PlanEnergyModel, start_height: float, per_leg: int = 25):
    """The planned route sampled along its legs as (x, y, planned height, s), the height as the plan predicts."""
    rows, s = [], 0.0
    for leg in route.legs:
        u = np.linspace(0.0, 1.0, per_leg)
        for z, here in zip(bernstein.evaluate(leg.curve.control_points(), u), s + leg.arc_length_m * u):
            rows.append((z.real, z.imag, start_height - model.predicted_loss_at(here), here))
        s += leg.arc_length_m
    return np.array(rows)


class PlannedHeight:
    """The plan's predicted height at each glider's progress point (held through circling)."""

    def __init__(self, scenario: Scenario, plan: Plan):
        self.models = {r.id: PlanEnergyModel(scenario, r) for r in plan.routes.gliders}
        self.start = {g.id: start_height_m(scenario, g) for g in scenario.gliders}
        self.progress = HeldProgress()

    def at(self, glider: str, s_m: float) -> tuple[float, float]:
        """(s held, predicted loss there)."""
        s = self.progress.update(glider, s_m)
        return s, self.models[glider].predicted_loss_at(s)


def route_samples(route) -> list[tuple[complex, float]]:
    """Points along a route with the height its prediction gives there (0 without a prediction)."""
    u, rows, s = np.linspace(0.0, 1.0, 25), [], 0.0
    profile = route.prediction.profile if route.prediction is not None else None
    for leg in route.legs:
        for z, at in zip(bernstein.evaluate(leg.curve.control_points(), u), s + leg.arc_length_m * u):
            rows.append((complex(z), float(np.interp(at, *profile)) if profile is not None else 0.0))
        s += leg.arc_length_m
    return rows
