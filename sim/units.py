"""JSBSim speaks feet (and knots and pounds); everything else in coopsoar is SI. These are the only conversions."""
FT = 0.3048                 # m per ft
FPS = FT                    # m/s per ft/s
FT2 = FT * FT               # m^2 per ft^2
LBF = 4.448222              # N per pound-force
SLUG_FT3 = 515.379          # kg/m^3 per slug/ft^3


def m_to_ft(metres: float) -> float:
    return metres / FT


def mps_to_fps(speed: float) -> float:
    return speed / FPS
