"""grasplab from Python: the simulator in-process, and a client of the grasplab service.

In-process, each function takes the same document as the command line (a dict, or JSON text) and
returns a typed result whose ``.json`` is what ``grasplab <command>`` prints::

    import grasplab
    r = grasplab.simulate({
        "object": {"shape": "disc", "radius": 0.01},
        "fingers": {"radius": 0.005},
        "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 0.785398163},
        "initial_pose": {"x": 0.009, "y": 0.01, "theta": 0.0},
    })
    r.outcome, r.time                  # ('grasped', 8.0)

An invalid document raises :class:`InvalidDocument`, whose ``errors`` are the (pointer, message)
pairs the command line reports. The computation runs with the GIL released, and Ctrl-C stops it
(``KeyboardInterrupt``) at its next batch. :class:`Client` talks to ``grasplab serve``.
"""

from __future__ import annotations

import csv
import io
import json
import os
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

from . import _native
from ._native import ComputationError, InvalidDocument
from ._results import (
    LETTERS,
    OUTCOMES,
    CalibrationResult,
    DesignResult,
    Pose,
    RegionResult,
    SearchResult,
    SimulationResult,
    Trajectory,
)
from .client import ApiError, Client, Job, JobFailed

__all__ = [
    "simulate",
    "region",
    "search",
    "calibrate",
    "design",
    "outcomes_csv",
    "InvalidDocument",
    "ComputationError",
    "SimulationResult",
    "Trajectory",
    "RegionResult",
    "SearchResult",
    "CalibrationResult",
    "DesignResult",
    "Pose",
    "OUTCOMES",
    "LETTERS",
    "Client",
    "Job",
    "ApiError",
    "JobFailed",
]

#: A document: a mapping (serialised as JSON) or JSON text (str or bytes), as a file would hold it.
Document = Union[Mapping[str, Any], str, bytes]
#: Called as ``progress(done, total)`` while a computation runs (on the calling thread).
Progress = Callable[[int, int], Any]
#: Bench outcomes: a CSV file's path, or rows as mappings with x, y, success (and optionally theta,
#: fingertip, notes) or as tuples (x, y, success) or (x, y, theta, success).
Bench = Union[str, "os.PathLike[str]", Iterable[Union[Mapping[str, Any], Sequence[Any]]]]


def _text(doc: Document) -> bytes:
    if isinstance(doc, bytes):
        return doc
    if isinstance(doc, str):
        return doc.encode()
    if isinstance(doc, Mapping):
        # NaN and infinities are written as the invalid JSON tokens they are, so the document's own
        # validation reports them at their pointer, as it would for a file.
        return json.dumps(doc).encode()
    raise TypeError(f"a document is a dict or JSON text, not {type(doc).__name__}")


def simulate(doc: Document, *, trajectory: bool = False, sample_interval: Optional[float] = None) -> SimulationResult:
    """Simulates one grasp of a Scenario (docs/formats/scenario.md).

    With ``trajectory``, the result holds every sample ``sample_interval`` s apart (default
    ``0.01``; steps and contact events are always included) as ``SimulationResult.trajectory``, and
    its document holds ``trajectory`` as ``grasplab simulate --trajectory`` prints it.
    """
    interval = _native.DEFAULT_SAMPLE_INTERVAL if sample_interval is None else sample_interval
    text, arrays = _native.simulate(_text(doc), trajectory, interval)
    traj = None
    if arrays is not None:
        contacts = [p["contacts"] for p in json.loads(text)["trajectory"]]
        traj = Trajectory(t=arrays["t"], pose=arrays["pose"], fingers=arrays["fingers"], contacts=contacts)
    return SimulationResult(json=text, trajectory=traj)


def region(doc: Document, *, progress: Optional[Progress] = None) -> RegionResult:
    """Maps the permissible initial pose error region R_g of a RegionSpec (docs/formats/region.md),
    with its R_a check; ``progress(done, total)`` counts lattice points."""
    text, (codes, x, y, theta) = _native.region(_text(doc), progress)
    return RegionResult(json=text, codes=codes, x=x, y=y, theta=theta)


def search(doc: Document, *, progress: Optional[Progress] = None) -> SearchResult:
    """Finds the fastest strategy whose R_g contains R_a, for a SearchSpec (docs/formats/search.md);
    ``progress(done, total)`` counts trials of ``max_trials``."""
    return SearchResult(json=_native.search(_text(doc), progress))


def calibrate(doc: Document, *, bench: Optional[Bench] = None, progress: Optional[Progress] = None) -> CalibrationResult:
    """Fits the fingertip friction (or the document's parameter) to bench trials, for a
    CalibrationSpec (docs/formats/calibration.md).

    ``bench``, when given, replaces the document's ``bench``: a CSV file's path (columns x, y,
    success and optionally theta, fingertip, notes), as ``grasplab calibrate --bench FILE.csv``, or
    the rows themselves. Raises :class:`ComputationError` when no trial can be compared.
    """
    return CalibrationResult(json=_native.calibrate(_text(doc), _bench_csv(bench), progress))


def design(doc: Document, *, progress: Optional[Progress] = None) -> DesignResult:
    """Chooses one hand for a family of parts, certified, for a DesignSpec (docs/formats/design.md);
    ``progress(done, total)`` counts (hand, part) pairs settled."""
    return DesignResult(json=_native.design(_text(doc), progress))


def _bench_csv(bench: Optional[Bench]) -> Optional[bytes]:
    """Bench outcomes as the CSV text the command line reads (None when not given)."""
    if bench is None:
        return None
    if isinstance(bench, (str, os.PathLike)):
        with open(bench, "rb") as f:
            return f.read()
    return outcomes_csv(bench).encode()


def outcomes_csv(rows: Iterable[Union[Mapping[str, Any], Sequence[Any]]]) -> str:
    """Bench outcomes as CSV with the columns x, y, theta, success, fingertip, notes.

    A row is a mapping with x, y, success (and optionally theta, fingertip, notes) or a tuple
    (x, y, success) or (x, y, theta, success). Numbers are written with ``repr`` (exact)."""
    columns = ["x", "y", "theta", "success", "fingertip", "notes"]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for k, row in enumerate(rows):
        if isinstance(row, Mapping):
            unknown = set(row) - set(columns)
            if unknown:
                raise ValueError(f"bench row {k}: unknown fields {sorted(unknown)}")
            values = {c: row.get(c) for c in columns}
        else:
            items = list(row)
            if len(items) == 3:
                values = {"x": items[0], "y": items[1], "success": items[2]}
            elif len(items) == 4:
                values = {"x": items[0], "y": items[1], "theta": items[2], "success": items[3]}
            else:
                raise ValueError(f"bench row {k}: expected (x, y, success) or (x, y, theta, success)")
        writer.writerow([_cell(values.get(c)) for c in columns])
    return out.getvalue()


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)
