"""The flown tracks of a run as one numpy archive (``tracks.npz``): per glider, every recorded field."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.flight import GliderFlight


def write_tracks(flights: list[GliderFlight], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"{f.id}/{name}": values for f in flights for name, values in f.records.items()}
    np.savez_compressed(path, **arrays)
    return path


def read_tracks(path: str | Path) -> dict[str, dict[str, np.ndarray]]:
    tracks: dict[str, dict[str, np.ndarray]] = {}
    with np.load(path) as archive:
        for key in archive.files:
            glider, name = key.split("/", 1)
            tracks.setdefault(glider, {})[name] = archive[key]
    return tracks
