"""What ``soar fly`` writes beside its recordings, in one call for the pipeline: the IGC files and the Foxglove
layout (``DIR/igc/<glider>.igc``, ``DIR/foxglove-layout.json``)."""
from __future__ import annotations

from pathlib import Path

from soar.formats.foxglove import write_layout
from soar.formats.igc import DEFAULT_DATE, write_run_igc

LAYOUT_NAME = "foxglove-layout.json"


def write_flight_files(out_dir, scenario, document: dict, tracks: dict, origin_elevation_m: float = 0.0,
                       date=DEFAULT_DATE) -> list[Path]:
    """Write the run's IGC files and Foxglove layout; returns the paths written (for the "wrote ..." lines).

    ``tracks`` maps glider id to its records (``sim.tracks.read_tracks(DIR / "tracks.npz")`` or the flights'
    ``records``); ``document`` is the plan (for the IGC task declarations).
    """
    paths = write_run_igc(out_dir, scenario, document, tracks, origin_elevation_m, date)
    paths.append(write_layout(Path(out_dir) / LAYOUT_NAME, list(tracks)))
    return paths
