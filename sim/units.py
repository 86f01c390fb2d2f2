"""JSBSim speaks feet, knots and pounds; everything else in coopsoar is SI. These are the only conversions."""
FT = 0.3048                 # m per ft
KT = 0.514444               # m/s per knot
FPS = FT                    # m/s per ft/s


def m_to_ft(metres: float) -> float:
    return metres / FT


def mps_to_fps(speed: float) -> float:
    return speed / FPS
