"""grasplab.Client against a real `grasplab serve` on a fresh SQLite file (see conftest.py)."""

from __future__ import annotations

import json

import pytest

import grasplab
from test_inprocess import SEARCH, region_spec


@pytest.fixture
def client(server):
    base, token = server
    with grasplab.Client(base, token) as c:
        yield c


def test_a_region_job_gives_the_in_process_result(client):
    spec = region_spec()
    polled = []
    job = client.region(spec, name="pytest region")
    result = job.wait(progress=polled.append, poll=0.1)
    assert result == grasplab.region(spec).to_dict()
    assert polled[-1]["status"] == "completed"
    assert polled[-1]["progress"]["done"] == polled[-1]["progress"]["total"] == result["total"]


def test_an_invalid_document_is_an_api_error_with_the_in_process_pointers(client):
    doc = {"object": {"shape": "disc", "radius": -1}, "fingers": {"radius": 0.005},
           "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 0.785398163},
           "grid": {"x": [-0.01, 0.01], "y": [-0.01, 0.01], "step": 0.002}}
    with pytest.raises(grasplab.ApiError) as api:
        client.region(doc)
    with pytest.raises(grasplab.InvalidDocument) as local:
        grasplab.region(doc)
    assert api.value.status == 422 and api.value.title == "Unprocessable Entity"
    assert api.value.errors == local.value.errors
    assert api.value.detail == str(local.value)


def test_writes_without_a_token_are_refused(server):
    base, _ = server
    with grasplab.Client(base) as anonymous:
        with pytest.raises(grasplab.ApiError) as e:
            anonymous.region(region_spec())
    assert e.value.status == 401


def test_a_search_jobs_trials_page_through_to_the_results_trials(client):
    job = client.search(SEARCH)
    result = job.wait(poll=0.1)
    paged = list(job.iter_trials(page=1))
    assert len(paged) == len(result["trials"]) == job.trials(0, 100)["total"]
    assert [t["params"] for t in paged] == [t["params"] for t in result["trials"]]
    assert result["optimum"]["params"] == {"l_dot": -0.003}


def test_a_cancelled_job_raises_job_failed_when_waited_for(client):
    # 251,001 lattice points: seconds of work, so the cancel arrives while it runs.
    job = client.region(region_spec(step=0.0002, half=0.05))
    job.cancel()
    with pytest.raises(grasplab.JobFailed) as e:
        job.wait(poll=0.1, timeout=60)
    assert e.value.job["status"] == "cancelled"


def test_bench_outcomes_upload_from_a_list_and_from_a_csv_file_alike(client, tmp_path):
    spec = region_spec()
    job = client.region(spec)
    result = job.wait(poll=0.1)
    # Outcomes as the simulation predicts them on four cells, one of them failing.
    g = result["grid"]
    cells = [(0, 0), (g["nx"] // 2, g["ny"] // 2), (g["nx"] // 2 + 1, g["ny"] // 2), (g["nx"] - 1, g["ny"] // 2)]
    rows = [(g["x0"] + i * g["step"], g["y0"] + k * g["step"], result["rows"][k][i] == "G") for i, k in cells]
    from_list = client.upload_outcomes(job.id, rows, name="list")
    csv_path = tmp_path / "bench.csv"
    csv_path.write_text("x,y,success\n" + "".join(f"{x!r},{y!r},{str(s).lower()}\n" for x, y, s in rows))
    from_csv = client.upload_outcomes(job.id, csv_path, name="csv")
    strip = lambda v: {k: v[k] for k in v if k not in ("id", "name", "created_at")}
    assert strip(from_list) == strip(from_csv)
    assert json.dumps(from_list).count("true") >= 1


def test_a_bench_row_the_api_refuses_names_its_pointer(client):
    job = client.region(region_spec())
    job.wait(poll=0.1)
    with pytest.raises(grasplab.ApiError) as e:
        client.upload_outcomes(job.id, [{"x": 0.0, "y": "north", "success": True}])
    assert e.value.status == 422
    assert e.value.errors and e.value.errors[0][0].startswith("/outcomes/0")


def test_a_bench_search_is_driven_by_proposals_answered_with_grasps(client):
    """The loop of docs/python.md: ask for a trial, try it on the "robot" (here the simulator), answer."""
    spec = {k: v for k, v in SEARCH.items()}
    job = client.search(spec, oracle="bench")
    scenario = {k: spec[k] for k in ("object", "fingers")}
    answered = 0
    for _ in range(200):
        status = job.get()["status"]
        if status == "completed":
            break
        proposal = job.proposal()
        if proposal is None:
            import time

            time.sleep(0.05)
            continue
        outcomes = []
        for point in proposal["points"]:
            motion = {**spec["motion"], **proposal["params"]}
            pose = {"x": point[0], "y": point[1], "theta": point[2] if len(point) > 2 else 0.0}
            ok = grasplab.simulate({**scenario, "motion": motion, "initial_pose": pose}).success
            outcomes.append((point[0], point[1], ok))
            if not ok:
                break
        trial = job.bench_trial(proposal["trial_index"], outcomes)
        assert trial["oracle"] == "bench"
        answered += 1
    result = job.wait(poll=0.1, timeout=60)
    # The bench answered as the simulator would, so the bench search finds the simulated optimum.
    assert answered >= 1
    assert result["optimum"]["params"] == grasplab.search(SEARCH).params
