"""The native half of grasplab (Rust, PyO3): documents in as JSON text, result documents out as the
JSON text the command line prints, with numpy arrays for grids and time series. Use the typed
wrappers of the ``grasplab`` package; these signatures are what they call."""

from typing import Callable, Dict, Optional, Tuple

import numpy as np
import numpy.typing as npt

DEFAULT_SAMPLE_INTERVAL: float

class InvalidDocument(ValueError):
    """A document that failed validation; ``errors`` holds every (pointer, message), in the order
    the command line reports them, and ``str()`` is the command line's one-line message."""

    errors: list[tuple[str, str]]

class ComputationError(RuntimeError):
    """A valid document whose computation gave no result (the command line's exit status 1)."""

_Progress = Optional[Callable[[int, int], object]]

def simulate(
    doc: bytes, trajectory: bool = False, sample_interval: float = ...
) -> Tuple[str, Optional[Dict[str, npt.NDArray[np.float64]]]]: ...
def region(
    doc: bytes, progress: _Progress = None
) -> Tuple[
    str,
    Tuple[npt.NDArray[np.int8], npt.NDArray[np.float64], npt.NDArray[np.float64], Optional[npt.NDArray[np.float64]]],
]: ...
def search(doc: bytes, progress: _Progress = None) -> str: ...
def calibrate(doc: bytes, bench_csv: Optional[bytes] = None, progress: _Progress = None) -> str: ...
def design(doc: bytes, progress: _Progress = None) -> str: ...
