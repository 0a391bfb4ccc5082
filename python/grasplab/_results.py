"""Typed views of grasplab's result documents.

Each result keeps the document exactly as ``grasplab <command>`` prints it (``.json``, the text, and
``.to_dict()``, a fresh copy of the parsed document) and gives its main fields as attributes, with the
grids and time series as numpy arrays. Field meanings and units are those of docs/formats/ (SI units:
metres, seconds, radians).
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

#: Outcome names by code, as in ``RegionResult.codes``: 0 grasped, 1 escaped, 2 interference,
#: 3 jammed, 4 timeout.
OUTCOMES: Tuple[str, ...] = ("grasped", "escaped", "interference", "jammed", "timeout")
#: The one-letter codes of a RegionResult's ``rows``, in the order of :data:`OUTCOMES`.
LETTERS = "GEIJT"

FieldIssue = Tuple[str, str]


def _issues(doc: Dict[str, Any]) -> List[FieldIssue]:
    return [(w["pointer"], w["message"]) for w in doc.get("warnings", [])]


@dataclass(frozen=True)
class Pose:
    """A planar pose: position (m) and orientation (rad, counter-clockwise)."""

    x: float
    y: float
    theta: float


@dataclass(frozen=True, eq=False)
class _Result:
    json: str = field(repr=False)
    """The result document as the command line prints it (without the trailing newline)."""

    def to_dict(self) -> Dict[str, Any]:
        """The result document as a plain dict (a fresh copy on each call)."""
        return copy.deepcopy(self._doc)

    @property
    def _doc(self) -> Dict[str, Any]:
        cached = self.__dict__.get("_parsed")
        if cached is None:
            cached = json.loads(self.json)
            object.__setattr__(self, "_parsed", cached)
        return cached

    @property
    def warnings(self) -> List[FieldIssue]:
        """Valid but implausible values of the document, as (pointer, message)."""
        return _issues(self._doc)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated grasp over time: ``t`` (n,) in s, ``pose`` (n, 3) as x, y, theta of the object
    frame, ``fingers`` (n, fingers, 2) the finger centres (m), and ``contacts``, per sample the list
    of contact dicts (finger, point, normal, force, tangent_force, mode, friction)."""

    t: np.ndarray
    pose: np.ndarray
    fingers: np.ndarray
    contacts: List[List[Dict[str, Any]]] = field(repr=False)


@dataclass(frozen=True, eq=False)
class SimulationResult(_Result):
    """What one grasp simulation did (docs/formats/simulation-result.md)."""

    trajectory: Optional[Trajectory] = None

    @property
    def outcome(self) -> str:
        """``grasped``, ``escaped``, ``interference``, ``jammed`` or ``timeout``."""
        return self._doc["outcome"]

    @property
    def success(self) -> bool:
        """Whether the planned grasp was reached."""
        return self._doc["success"]

    @property
    def time(self) -> float:
        """When the hand reached its final configuration or stopped (s)."""
        return self._doc["time"]

    @property
    def final_pose(self) -> Pose:
        """The object frame's final pose."""
        p = self._doc["final_pose"]
        return Pose(p["x"], p["y"], p["theta"])

    @property
    def steps(self) -> int:
        """Accepted integration steps."""
        return self._doc["steps"]

    @property
    def wedged(self) -> bool:
        """Whether the fingers' friction cones locked the object, as a certificate proves."""
        return self._doc["wedged"]

    @property
    def unproved_wedge(self) -> bool:
        """A jam with no consistent contact mode that no certificate proved a wedge."""
        return self._doc["unproved_wedge"]


@dataclass(frozen=True, eq=False)
class RegionResult(_Result):
    """The permissible initial pose error region R_g on a lattice (docs/formats/region.md).

    ``codes[k, i]`` (or ``codes[m, k, i]`` over orientations) is the outcome code of the cell at
    ``x[i]``, ``y[k]`` (and ``theta[m]``), the code indexing :data:`OUTCOMES`; it says what
    ``rows[k][i]`` (``layers[m][k][i]``) says by letter.
    """

    codes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.int8))
    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    theta: Optional[np.ndarray] = None

    @property
    def permissible_mask(self) -> np.ndarray:
        """True where the grasp succeeds: R_g as a boolean array shaped as ``codes``."""
        return self.codes == 0

    @property
    def permissible(self) -> int:
        """Permissible lattice points."""
        return self._doc["permissible"]

    @property
    def total(self) -> int:
        """Lattice points."""
        return self._doc["total"]

    @property
    def area(self) -> Optional[float]:
        """Permissible points × step² (m², planar lattices; None over orientations)."""
        return self._doc.get("area")

    @property
    def volume(self) -> Optional[float]:
        """Permissible points × step² × theta_step (m²·rad; None on planar lattices)."""
        return self._doc.get("volume")

    @property
    def ra_covered(self) -> Optional[bool]:
        """Whether R_a ⊆ R_g on R_a's lattice points (None without R_a)."""
        return self._doc["ra_covered"]

    @property
    def rows(self) -> Optional[List[str]]:
        """Outcome letters per row (planar lattices)."""
        return self._doc.get("rows")

    @property
    def layers(self) -> Optional[List[List[str]]]:
        """One ``rows`` list per orientation (lattices over orientations)."""
        return self._doc.get("layers")


@dataclass(frozen=True, eq=False)
class SearchResult(_Result):
    """The fastest strategy whose R_g contains R_a, and the trials that found it
    (docs/formats/search.md)."""

    @property
    def method(self) -> str:
        """The search method (``active``, ``exhaustive``, ``random``...)."""
        return self._doc["method"]

    @property
    def optimum(self) -> Optional[Dict[str, Any]]:
        """``{"params", "time", "robustness"}`` of the optimum, or None when no strategy is feasible."""
        return copy.deepcopy(self._doc["optimum"])

    @property
    def params(self) -> Optional[Dict[str, float]]:
        """The optimum's parameters by name, or None."""
        o = self._doc["optimum"]
        return dict(o["params"]) if o else None

    @property
    def time(self) -> Optional[float]:
        """The optimum's cycle time T (s), or None."""
        o = self._doc["optimum"]
        return o["time"] if o else None

    @property
    def trials(self) -> List[Dict[str, Any]]:
        """Every trial in order (docs/formats/search.md, "Trials")."""
        return copy.deepcopy(self._doc["trials"])

    @property
    def evaluations(self) -> int:
        """Grasp simulations run."""
        return self._doc["evaluations"]

    @property
    def certified(self) -> bool:
        """Whether no untried strategy can beat the optimum."""
        return self._doc["certified"]


@dataclass(frozen=True, eq=False)
class CalibrationResult(_Result):
    """A model parameter fitted to bench trials (docs/formats/calibration.md)."""

    @property
    def parameters(self) -> Dict[str, Any]:
        """The estimate, by parameter name."""
        return copy.deepcopy(self._doc["parameters"])

    @property
    def confidence(self) -> Dict[str, Any]:
        """The confidence set by profile likelihood."""
        return copy.deepcopy(self._doc["confidence"])

    @property
    def trials(self) -> int:
        """Bench trials given."""
        return self._doc["trials"]

    @property
    def simulations(self) -> int:
        """Grasp simulations run."""
        return self._doc["simulations"]


@dataclass(frozen=True, eq=False)
class DesignResult(_Result):
    """One hand for a family of parts, certified (docs/formats/design.md)."""

    @property
    def best(self) -> Optional[Dict[str, Any]]:
        """The best hand and its total cycle time, or None when no candidate serves every part."""
        return copy.deepcopy(self._doc["best"])

    @property
    def candidates(self) -> List[Dict[str, Any]]:
        """Every candidate hand, with what was found for it."""
        return copy.deepcopy(self._doc["candidates"])

    @property
    def evaluations(self) -> int:
        """Grasp simulations run."""
        return self._doc["evaluations"]

    @property
    def certified(self) -> bool:
        """Whether the best hand's total was certified."""
        return self._doc["certified"]
