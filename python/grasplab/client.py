"""A small client of the grasplab service (``grasplab serve``), on httpx.

Jobs (docs/formats/jobs.md): submit a region, search, calibration or design document, wait for it
with progress, fetch its result and a search's trials page by page, cancel it. Bench work: upload
outcomes checked against a region (``POST /api/verifications``, from a list or a CSV file), and the
ask/tell loop of a bench search (``proposal`` and ``bench_trial``). Every error answer of the API
(``application/problem+json``) is raised as :class:`ApiError`.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import httpx

#: The job kinds and the collection of each under /api.
KINDS: Dict[str, str] = {
    "region": "regions",
    "search": "searches",
    "calibration": "calibrations",
    "design": "designs",
}
#: Job statuses after which a job changes no more.
FINISHED = ("completed", "failed", "cancelled")


class ApiError(Exception):
    """An error answer of the API: its HTTP ``status``, ``title``, ``detail`` and, for invalid
    input (422), ``errors`` as (pointer, message) pairs, the pointers into the request body."""

    def __init__(self, status: int, title: str, detail: str, errors: List[Tuple[str, str]], body: Any = None):
        super().__init__(f"{status} {title}: {detail}" if detail else f"{status} {title}")
        self.status = status
        self.title = title
        self.detail = detail
        self.errors = errors
        self.body = body

    @classmethod
    def from_response(cls, response: httpx.Response) -> "ApiError":
        try:
            body = response.json()
        except ValueError:
            body = None
        if isinstance(body, dict):
            errors = [(e.get("pointer", ""), e.get("message", "")) for e in body.get("errors") or []]
            return cls(
                int(body.get("status", response.status_code)),
                str(body.get("title", response.reason_phrase)),
                str(body.get("detail", "")),
                errors,
                body,
            )
        return cls(response.status_code, response.reason_phrase, response.text.strip(), [], body)


class JobFailed(Exception):
    """A job that ended ``failed`` or ``cancelled`` while it was waited for; ``job`` is its document."""

    def __init__(self, job: Dict[str, Any]):
        reason = job.get("error") or job["status"]
        super().__init__(f"job {job['id']} {job['status']}: {reason}")
        self.job = job


#: Called as ``progress(job)`` with the job's document each time it is polled.
JobProgress = Callable[[Dict[str, Any]], Any]
Outcome = Union[Mapping[str, Any], Sequence[Any]]


def print_progress(job: Dict[str, Any]) -> None:
    """A progress line on stderr: ``search 3f2a…: running 12/80 trials, 4400 simulations``."""
    p = job.get("progress") or {}
    done, total = p.get("done", 0), p.get("total", 0)
    print(
        f"\r{job['id'][:8]}: {job['status']} {done}/{total}, {p.get('simulations', 0)} simulations",
        end="\n" if job["status"] in FINISHED else "",
        file=sys.stderr,
        flush=True,
    )


@dataclass(frozen=True)
class Job:
    """A job of the service: its kind (``region``, ``search``, ``calibration``, ``design``) and id."""

    client: "Client"
    kind: str
    id: str

    @property
    def path(self) -> str:
        return f"/api/{KINDS[self.kind]}/{self.id}"

    def get(self) -> Dict[str, Any]:
        """The job's document: status, progress, result (once completed), spec..."""
        return self.client._request("GET", self.path).json()

    def status(self) -> str:
        return self.get()["status"]

    def wait(
        self,
        progress: Union[JobProgress, bool, None] = None,
        *,
        poll: float = 0.5,
        timeout: Optional[float] = None,
    ) -> Dict[str, Any]:
        """Waits until the job has finished and returns its ``result``.

        ``progress`` is called with the job's document at every poll (``True``: a line on stderr).
        Raises :class:`JobFailed` when the job fails or is cancelled, ``TimeoutError`` after
        ``timeout`` seconds. A bench search never finishes by itself: it waits at each proposal
        (see :meth:`proposal`).
        """
        report = print_progress if progress is True else (progress or None)
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            job = self.get()
            if report:
                report(job)
            if job["status"] == "completed":
                return job["result"]
            if job["status"] in FINISHED:
                raise JobFailed(job)
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"job {self.id} still {job['status']} after {timeout} s")
            time.sleep(poll)

    def result(self) -> Optional[Dict[str, Any]]:
        """The result once completed, else None."""
        return self.get()["result"]

    def cancel(self) -> Dict[str, Any]:
        """Cancels the job (``POST …/cancel``); stored trials stay. Returns the answer."""
        return self.client._request("POST", f"{self.path}/cancel").json()

    # Searches.

    def trials(self, offset: int = 0, limit: int = 100, *, feasible: Optional[bool] = None) -> Dict[str, Any]:
        """One page of a search's trials, in trial order: ``{"items", "total", "offset", "limit"}``."""
        params: Dict[str, Any] = {"offset": offset, "limit": limit}
        if feasible is not None:
            params["feasible"] = "true" if feasible else "false"
        return self.client._request("GET", f"{self.path}/trials", params=params).json()

    def iter_trials(self, page: int = 500, *, feasible: Optional[bool] = None) -> Iterator[Dict[str, Any]]:
        """Every trial of a search, fetched ``page`` at a time."""
        offset = 0
        while True:
            p = self.trials(offset, page, feasible=feasible)
            yield from p["items"]
            offset += len(p["items"])
            if not p["items"] or offset >= p["total"]:
                return

    def proposal(self) -> Optional[Dict[str, Any]]:
        """The trial a bench search waits for: ``{"trial_index", "strategy", "params", "time",
        "points"}``, or None when it waits for none (it is still planning, or it has finished)."""
        try:
            return self.client._request("GET", f"{self.path}/proposal").json()
        except ApiError as e:
            if e.status == 404:
                return None
            raise

    def bench_trial(self, trial_index: int, outcomes: Iterable[Outcome]) -> Dict[str, Any]:
        """Answers a bench search's proposal with the grasps tried: every proposed point up to and
        including the first failure, each as a mapping with x, y, success (theta too for an R_a with
        orientation) or a tuple (x, y, success) / (x, y, theta, success). Returns the stored trial."""
        body = {"trial_index": trial_index, "outcomes": [_outcome(o) for o in outcomes]}
        return self.client._request("POST", f"{self.path}/bench-trials", json=body).json()


class Client:
    """A client of ``grasplab serve`` at ``url`` (``http://host:port``), with an API token for
    writes (``grasplab token create``). Use it as a context manager, or call :meth:`close`."""

    def __init__(self, url: str, token: Optional[str] = None, *, timeout: float = 30.0, **httpx_options: Any):
        headers = {"Accept": "application/json"}
        if token:
            headers["Authorization"] = f"Bearer {token}"
        self._http = httpx.Client(base_url=url.rstrip("/"), headers=headers, timeout=timeout, **httpx_options)

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _request(self, method: str, path: str, **kwargs: Any) -> httpx.Response:
        response = self._http.request(method, path, **kwargs)
        if response.status_code >= 400:
            raise ApiError.from_response(response)
        return response

    # Jobs.

    def submit(
        self,
        kind: str,
        doc: Mapping[str, Any],
        *,
        name: Optional[str] = None,
        idempotency_key: Optional[str] = None,
        **fields: Any,
    ) -> Job:
        """Submits a job of ``kind`` (``region``, ``search``, ``calibration`` or ``design``) for the
        document ``doc``; ``name`` and further fields (a search's ``oracle="bench"``) are added to
        the body. With ``idempotency_key`` a retry gives the same job."""
        if kind not in KINDS:
            raise ValueError(f"unknown job kind {kind!r}; expected one of {', '.join(KINDS)}")
        body = dict(doc)
        if name is not None:
            body["name"] = name
        body.update(fields)
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else {}
        accepted = self._request("POST", f"/api/{KINDS[kind]}", json=body, headers=headers).json()
        return Job(self, kind, accepted["id"])

    def region(self, doc: Mapping[str, Any], **fields: Any) -> Job:
        """Submits a RegionSpec."""
        return self.submit("region", doc, **fields)

    def search(self, doc: Mapping[str, Any], *, oracle: Optional[str] = None, **fields: Any) -> Job:
        """Submits a SearchSpec; ``oracle="bench"`` makes it wait for bench outcomes at each trial."""
        if oracle is not None:
            fields["oracle"] = oracle
        return self.submit("search", doc, **fields)

    def calibration(self, doc: Mapping[str, Any], **fields: Any) -> Job:
        """Submits a CalibrationSpec (or a fit of stored verifications)."""
        return self.submit("calibration", doc, **fields)

    def design(self, doc: Mapping[str, Any], **fields: Any) -> Job:
        """Submits a DesignSpec."""
        return self.submit("design", doc, **fields)

    def job(self, kind: str, id: str) -> Job:
        """A job by kind and id (nothing is fetched until asked)."""
        if kind not in KINDS:
            raise ValueError(f"unknown job kind {kind!r}; expected one of {', '.join(KINDS)}")
        return Job(self, kind, id)

    def jobs(self, kind: str, *, status: Optional[str] = None, offset: int = 0, limit: int = 50) -> Dict[str, Any]:
        """One page of the jobs of ``kind``, newest first."""
        params: Dict[str, Any] = {"offset": offset, "limit": limit}
        if status:
            params["status"] = status
        return self._request("GET", f"/api/{KINDS[kind]}", params=params).json()

    # Bench outcomes.

    def upload_outcomes(
        self,
        region_id: str,
        outcomes: Union[Iterable[Outcome], str, "os.PathLike[str]"],
        *,
        name: Optional[str] = None,
    ) -> Dict[str, Any]:
        """Uploads physical grasps to check against a completed region job (``POST
        /api/verifications``): a CSV file's path (sent as ``text/csv``), or the outcomes as mappings
        with x, y, success and optionally theta, fingertip, notes, or tuples (x, y, success) /
        (x, y, theta, success). Returns the verification with its agreement."""
        if isinstance(outcomes, (str, os.PathLike)):
            with open(outcomes, "rb") as f:
                content = f.read()
            params = {"region_id": region_id}
            if name is not None:
                params["name"] = name
            return self._request(
                "POST", "/api/verifications", params=params, content=content, headers={"Content-Type": "text/csv"}
            ).json()
        body: Dict[str, Any] = {"region_id": region_id, "outcomes": [_outcome(o) for o in outcomes]}
        if name is not None:
            body["name"] = name
        return self._request("POST", "/api/verifications", json=body).json()

    def verification(self, id: str) -> Dict[str, Any]:
        """A stored verification with its checked outcomes."""
        return self._request("GET", f"/api/verifications/{id}").json()


def _outcome(o: Outcome) -> Dict[str, Any]:
    """One outcome as the API's JSON: a mapping is sent as given (the server validates it)."""
    if isinstance(o, Mapping):
        return dict(o)
    items = list(o)
    if len(items) == 3:
        return {"x": items[0], "y": items[1], "success": bool(items[2])}
    if len(items) == 4:
        return {"x": items[0], "y": items[1], "theta": items[2], "success": bool(items[3])}
    raise ValueError("an outcome is a mapping or a tuple (x, y, success) or (x, y, theta, success)")
