"""Real robots' logs for tests and benchmarks: where they are, and the fit / held-out split.

The logs are not part of excite (their licences differ, e.g. GPL-3.0 for the Panda
log of Gaz et al. 2019): they are read from a data folder, found in this order: the
path given, the environment variable ``EXCITE_DATA``, ``../shared/data`` relative to
the working directory (a clone's root, where CI has ``../shared`` beside it), then
relative to the source tree. Missing data is not an error: callers skip.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .measurements import Measurements

__all__ = ["PANDA_LOG", "data_folder", "split", "time_slice"]

#: The Panda log of Gaz et al. (2019), inside the data folder.
PANDA_LOG = Path("panda_gaz2019") / "log.csv"

#: The share of the log fitted; the rest is held out.
FIT_SHARE = 0.6


def data_folder(path: str | os.PathLike[str] | None = None) -> Path | None:
    """The folder of real logs, or None when none is found."""
    candidates = []
    if path is not None:
        candidates.append(Path(path))
    if os.environ.get("EXCITE_DATA"):
        candidates.append(Path(os.environ["EXCITE_DATA"]))
    candidates.append(Path.cwd().parent / "shared" / "data")
    candidates.append(Path(__file__).resolve().parents[3] / "shared" / "data")
    for folder in candidates:
        if folder.is_dir():
            return folder
    return None


def time_slice(log: Measurements, start: float, stop: float) -> Measurements:
    """The samples with start <= t < stop (the log's own clock)."""
    return log.select((log.t >= start) & (log.t < stop))


def split(log: Measurements, *, first: bool = True) -> tuple[Measurements, Measurements]:
    """(fit, held out): the first 60 % and the last 40 % (``first``), or the last 60 %
    and the first 40 %."""
    t0, t1 = float(log.t[0]), float(log.t[-1])
    if first:
        cut = t0 + FIT_SHARE * (t1 - t0)
        return time_slice(log, t0, cut), time_slice(log, cut, np.inf)
    cut = t1 - FIT_SHARE * (t1 - t0)
    return time_slice(log, cut, np.inf), time_slice(log, t0, cut)
