"""Pictures of plans, one function per picture, in the thesis's style: starts as circles, goals as crosses,
thermals as diamonds, interest points as squares, one colour per glider; landing fields as triangles in the
circle of their radius."""
from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from planner import GliderVisits, Plan, Scenario  # noqa: E402
from planner.ph import bernstein  # noqa: E402

COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def save(fig, path: str | Path) -> Path:
    """Write a figure as PNG (creating its folder) and free it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def png_bytes(fig, dpi: int = 100) -> bytes:
    """A figure as PNG bytes (for pages that embed their pictures), and free it."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buffer.getvalue()


def _straight_route(scenario: Scenario, visits: GliderVisits) -> np.ndarray:
    places = {w.id: w.at for w in scenario.waypoints}
    glider = scenario.glider(visits.id)
    return np.array([glider.start] + [places[i] for i in visits.waypoints] + [glider.goal])


def _draw_markers(ax, scenario: Scenario) -> None:
    ip = np.array([p.at for p in scenario.interest_points]).reshape(-1, 2)
    th = np.array([t.at for t in scenario.thermals]).reshape(-1, 2)
    ax.scatter(ip[:, 0], ip[:, 1], marker="s", s=80, facecolors="none", edgecolors="tab:blue", label="interest point")
    ax.scatter(th[:, 0], th[:, 1], marker="D", s=80, facecolors="none", edgecolors="tab:cyan", label="thermal")
    for w in scenario.waypoints:
        ax.annotate(w.id, w.at, textcoords="offset points", xytext=(6, 6), fontsize=8)
    draw_landing_fields(ax, scenario)


def draw_landing_fields(ax, scenario: Scenario) -> None:
    """Each landing field as a triangle in the circle of its radius (a landing within it is a landing there),
    labelled with its id."""
    for k, f in enumerate(scenario.landing_fields):
        ax.scatter(*f.at, marker="^", s=80, facecolors="none", edgecolors="tab:green",
                   label="landing field" if k == 0 else None)
        ax.add_patch(plt.Circle(f.at, f.radius_m, fill=False, ls="--", lw=0.9, color="tab:green"))
        ax.annotate(f.id, f.at, textcoords="offset points", xytext=(6, -12), fontsize=8, color="tab:green")


def draw_plan(scenario: Scenario, plan: Plan, path: str | Path, control_polygons: bool = False) -> Path:
    """Draw a plan: PH routes when it has them, straight legs otherwise."""
    fig, ax = plt.subplots(figsize=(9, 7))
    _draw_markers(ax, scenario)
    t = np.linspace(0.0, 1.0, 200)
    for k, visits in enumerate(plan.visits.gliders):
        colour = COLOURS[k % len(COLOURS)]
        glider = scenario.glider(visits.id)
        ax.scatter(*glider.start, marker="o", s=90, color=colour)
        ax.scatter(*glider.goal, marker="x", s=90, color=colour)
        ax.plot(*_straight_route(scenario, visits).T, ls=":", lw=0.8, color=colour)
        for leg in plan.route(glider.id).legs if plan.routes is not None else ():
            cp = leg.curve.control_points()
            curve = bernstein.evaluate(cp, t)
            ax.plot(curve.real, curve.imag, color=colour, lw=1.6 if leg.feasible else 3.0,
                    ls="-" if leg.feasible else "--")
            if control_polygons:
                ax.plot(cp.real, cp.imag, "o--", ms=3, lw=0.6, color=colour, alpha=0.6)
        ax.plot([], [], color=colour, label=f"{glider.id}")
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title(f"{plan.scenario}: {'PH routes' if plan.routes is not None else 'visitation sequences'}")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    return save(fig, path)


def draw_field(scenario: Scenario, field, height_m: float, path: str | Path) -> Path:
    """Updraft map at one height (with the drifted thermal centres) and the radial profile of each thermal."""
    places = np.array([w.at for w in scenario.waypoints] + [g.start for g in scenario.gliders]
                      + [g.goal for g in scenario.gliders]).reshape(-1, 2)
    lo, hi = places.min(axis=0) - 500.0, places.max(axis=0) + 500.0
    xs, ys = np.linspace(lo[0], hi[0], 400), np.linspace(lo[1], hi[1], 400)
    X, Y = np.meshgrid(xs, ys)
    W = field.updraft(X, Y, np.full_like(X, height_m))
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1.3, 1]})
    limit = max(float(np.abs(W).max()), 0.1)
    image = a.pcolormesh(X, Y, W, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto")
    fig.colorbar(image, ax=a, label="updraft [m/s]")
    _draw_markers(a, scenario)
    for t in field.thermals:
        c = field.centre(t.id, height_m)
        a.plot(*c, "k+", ms=10)
    a.set_aspect("equal")
    a.set_title(f"{scenario.name}: updraft at {height_m:.0f} m")
    a.set_xlabel("x east [m]")
    a.set_ylabel("y north [m]")
    r = np.linspace(0.0, 400.0, 400)
    for t in field.thermals:
        c = field.centre(t.id, height_m)
        b.plot(r, field.updraft(c[0] + r, np.full_like(r, c[1]), np.full_like(r, height_m)), label=t.id)
    b.axhline(0.0, color="grey", lw=0.8)
    b.set_xlabel("distance from centre [m]")
    b.set_ylabel("updraft [m/s]")
    b.set_title("radial profiles")
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    return save(fig, path)


def draw_polar(document: dict, path: str | Path) -> Path:
    straight = document["straight"]
    v = [p["speed_mps"] for p in straight]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5))
    a.plot(v, [-p["sink_mps"] for p in straight], "o-", label="straight")
    for t in document["turn"]:
        a.plot(t["speed_mps"], -t["sink_mps"], "s", label=f"{t['bank_deg']:.0f} deg bank (R {t['radius_m']:.0f} m)")
    a.axvline(document["best_glide_speed_mps"], ls=":", color="grey")
    a.set_xlabel("true airspeed [m/s]")
    a.set_ylabel("climb rate [m/s] (negative: sink)")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    b.plot(v, [p["glide_ratio"] for p in straight], "o-")
    b.set_xlabel("true airspeed [m/s]")
    b.set_ylabel("glide ratio L/D")
    b.set_title(f"best L/D {document['best_glide_ratio']:.1f} at {document['best_glide_speed_mps']:.1f} m/s")
    b.grid(alpha=0.3)
    fig.suptitle(f"{document['aircraft']} glide polar (JSBSim, {document['measured']['height_m']:.0f} m)")
    return save(fig, path)
