"""The thermal field at one point: ``point_updraft`` lives in :mod:`planner.air` with the model it compiles
(import it as ``planner.point_updraft``)."""
from planner.air import point_updraft

__all__ = ["point_updraft"]
