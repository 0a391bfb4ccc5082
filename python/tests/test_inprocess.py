"""The in-process functions against the command line: the same documents give the same bytes."""

from __future__ import annotations

import json
import os
import signal
import threading

import numpy as np
import pytest

import grasplab
from conftest import run_cli

DISC = {"shape": "disc", "radius": 0.01}
CHUCK = {"kind": "chuck", "fingers": 3, "l0": 0.03, "l_dot": -0.001875, "theta_dot": 0.785398163}


def region_spec(step: float = 0.002, half: float = 0.03) -> dict:
    """A Fig. 9-like region: wide enough that the outer cells interfere or escape."""
    return {
        "object": DISC,
        "fingers": {"radius": 0.005},
        "motion": CHUCK,
        "grid": {"x": [-half, half], "y": [-half, half], "step": step},
        "ra": {"shape": "disc", "center": [0.0, 0.0], "radius": 0.004},
    }


SEARCH = {
    "object": DISC,
    "fingers": {"radius": 0.005},
    "motion": {"kind": "chuck", "fingers": 3, "l0": 0.03, "theta_dot": 0.785398163},
    "ra": {"shape": "disc", "center": [0.0, 0.0], "radius": 0.002},
    "grid_step": 0.001,
    "space": {"l_dot": {"min": -0.003, "max": -0.001, "step": 0.001}},
    "method": "exhaustive",
}


# Fig. 4: frictionless tips centre the disc offset by (9, 10) mm and grasp it; tips with friction,
# turning with the chuck, drag it and jam.
@pytest.mark.parametrize("name, outcome", [("fig4-disc.json", "grasped"), ("fig4-disc-normal-tips.json", "jammed")])
def test_the_fig4_simulation_prints_what_the_command_line_prints(grasplab_bin, examples, name, outcome):
    path = examples / name
    cli = run_cli(grasplab_bin, "simulate", str(path))
    assert cli.returncode == 0, cli.stderr
    r = grasplab.simulate(path.read_text())
    assert r.json + "\n" == cli.stdout
    assert r.outcome == outcome and r.success == (outcome == "grasped")
    if r.success:
        assert abs(r.final_pose.x) < 1e-4 and abs(r.final_pose.y) < 1e-4
    # The plain tips' jam is a wedge its certificate proves.
    assert (r.wedged, r.unproved_wedge) == (outcome == "jammed", False)
    assert grasplab.simulate(json.loads(path.read_text())).json == r.json, "a dict reads as its text"


def test_a_jam_whose_wedge_no_certificate_proves_is_not_called_a_wedge():
    # One coefficient per finger, the first frictionless (docs/formats/scenario.md): no contact mode
    # fits where the fingers stop, and no certificate shows that none does.
    r = grasplab.simulate(
        {
            "object": DISC,
            "fingers": {"radius": 0.005, "friction": [0.0, 0.2, 0.4]},
            "motion": CHUCK,
            "initial_pose": {"x": 0.009, "y": 0.01},
        }
    )
    assert r.outcome == "jammed" and not r.success
    assert (r.wedged, r.unproved_wedge) == (False, True)


def test_a_trajectory_comes_as_arrays_that_hold_what_its_document_lists(grasplab_bin, examples):
    path = examples / "fig4-disc.json"
    cli = run_cli(grasplab_bin, "simulate", "--trajectory", "--sample-interval", "0.05", str(path))
    r = grasplab.simulate(path.read_text(), trajectory=True, sample_interval=0.05)
    assert r.json + "\n" == cli.stdout
    points = r.to_dict()["trajectory"]
    t = r.trajectory
    n = len(points)
    assert t.t.shape == (n,) and t.pose.shape == (n, 3) and t.fingers.shape == (n, 3, 2)
    assert np.array_equal(t.t, [p["t"] for p in points])
    assert np.array_equal(t.pose, [[p["pose"]["x"], p["pose"]["y"], p["pose"]["theta"]] for p in points])
    assert np.array_equal(t.fingers, [p["fingers"] for p in points])
    assert len(t.contacts) == n
    # The object starts at the document's initial pose and ends at the result's final pose.
    assert np.allclose(t.pose[0], [0.009, 0.01, 0.0])
    assert np.allclose(t.pose[-1], [r.final_pose.x, r.final_pose.y, r.final_pose.theta])
    # Chuck fingers close: the last sample's finger centres are nearer the origin than the first's.
    assert np.all(np.hypot(*t.fingers[-1].T) < np.hypot(*t.fingers[0].T))


def test_a_regions_outcome_codes_say_what_its_rows_say(grasplab_bin):
    spec = region_spec()
    cli = run_cli(grasplab_bin, "region", "-", stdin=json.dumps(spec))
    assert cli.returncode == 0, cli.stderr
    r = grasplab.region(spec)
    assert r.json + "\n" == cli.stdout
    doc = r.to_dict()
    nx, ny = doc["grid"]["nx"], doc["grid"]["ny"]
    assert r.codes.shape == (ny, nx) and r.codes.dtype == np.int8
    letters = np.array([[grasplab.LETTERS[c] for c in row] for row in r.codes])
    assert ["".join(row) for row in letters] == r.rows
    assert int(r.permissible_mask.sum()) == r.permissible
    assert np.allclose(r.x, doc["grid"]["x0"] + doc["grid"]["step"] * np.arange(nx))
    assert np.allclose(r.y, doc["grid"]["y0"] + doc["grid"]["step"] * np.arange(ny))
    assert r.theta is None
    # The lattice reaches poses that fail (the outer cells) and the centre is grasped.
    assert 0 < r.permissible < r.total
    assert r.codes[ny // 2, nx // 2] == 0 and r.ra_covered


def test_a_region_over_orientations_has_one_code_layer_per_orientation(grasplab_bin, examples):
    path = examples / "fig11-rectangle.json"
    spec = json.loads(path.read_text())
    # A coarser lattice than the figure's, to keep the test short.
    spec["grid"] = {**spec["grid"], "step": spec["grid"]["step"] * 4, "theta_step": spec["grid"]["theta_step"] * 4}
    spec.pop("ra", None)
    spec.pop("certify", None)
    r = grasplab.region(spec)
    assert r.codes.ndim == 3 and r.theta is not None and r.codes.shape[0] == len(r.theta)
    for m, layer in enumerate(r.layers):
        assert ["".join(grasplab.LETTERS[c] for c in row) for row in r.codes[m]] == layer
    assert int((r.codes == 0).sum()) == r.permissible


@pytest.mark.parametrize(
    "doc",
    [
        # Every field error at once: the structural error, then the value error.
        {"object": DISC, "fingers": {"radius": -0.005}, "motion": CHUCK},
        # A size in millimetres: the error it causes, then the hint naming the slip.
        {"object": {"shape": "disc", "radius": 10}, "fingers": {"radius": 0.005}, "motion": CHUCK,
         "initial_pose": {"x": 0.0, "y": 0.0, "theta": 0.0}},
        {"object": DISC, "fingers": {"radius": 0.005}, "motion": CHUCK, "initial_pose": {"x": 0, "y": 0}, "colour": 1},
    ],
)
def test_an_invalid_document_raises_the_errors_the_command_line_reports(grasplab_bin, doc):
    cli = run_cli(grasplab_bin, "simulate", "-", stdin=json.dumps(doc))
    assert cli.returncode == 2
    with pytest.raises(grasplab.InvalidDocument) as e:
        grasplab.simulate(doc)
    assert str(e.value) + "\n" == cli.stderr
    assert len(e.value.errors) >= 1
    line = "; ".join(f"{p or 'document'}: {m}" for p, m in e.value.errors)
    assert line == str(e.value)
    assert isinstance(e.value, ValueError)


def test_invalid_json_text_is_an_invalid_document_at_the_whole_document(grasplab_bin):
    cli = run_cli(grasplab_bin, "region", "-", stdin='{"object": ')
    with pytest.raises(grasplab.InvalidDocument) as e:
        grasplab.region('{"object": ')
    assert str(e.value) + "\n" == cli.stderr
    assert e.value.errors[0][0] in ("", "/object")


def test_a_search_finds_the_command_lines_optimum_in_the_same_trials(grasplab_bin):
    cli = run_cli(grasplab_bin, "search", "-", stdin=json.dumps(SEARCH))
    assert cli.returncode == 0, cli.stderr
    expected = json.loads(cli.stdout)
    seen = []
    r = grasplab.search(SEARCH, progress=lambda done, total: seen.append((done, total)))
    got = r.to_dict()
    # Wall times differ between runs; everything else is deterministic.
    for doc in (expected, got):
        for trial in doc["trials"]:
            trial.pop("seconds", None)
    assert got == expected
    assert r.params == {"l_dot": -0.003} and r.time == pytest.approx(5.0)
    assert seen and seen[-1][0] <= seen[-1][1]


def test_calibration_reads_bench_trials_from_a_csv_file_or_a_list_as_the_command_line_does(grasplab_bin, examples):
    spec, bench = examples / "calibrate-normal-tips.json", examples / "bench-normal-tips.csv"
    cli = run_cli(grasplab_bin, "calibrate", str(spec), "--bench", str(bench))
    assert cli.returncode == 0, cli.stderr
    from_file = grasplab.calibrate(spec.read_text(), bench=bench)
    assert from_file.json + "\n" == cli.stdout
    import csv

    with open(bench) as f:
        rows = [{"x": float(r["x"]), "y": float(r["y"]), "success": r["success"] == "true", "fingertip": r["fingertip"]}
                for r in csv.DictReader(f)]
    from_list = grasplab.calibrate(spec.read_text(), bench=rows)
    assert from_list.json == from_file.json
    assert from_file.trials == len(rows)


def test_a_bench_row_with_a_bad_value_is_reported_at_its_json_pointer():
    spec = json.loads(open(os.path.join(os.path.dirname(__file__), "..", "..", "examples", "calibrate-normal-tips.json")).read())
    with pytest.raises(grasplab.InvalidDocument) as e:
        grasplab.calibrate(spec, bench=[(0.0, 0.0, True), ("left", 0.0, False)])
    assert e.value.errors[0][0] == "/outcomes/1/x"


def test_region_progress_counts_lattice_points_up_to_the_lattice():
    seen = []
    r = grasplab.region(region_spec(step=0.0005), progress=lambda done, total: seen.append((done, total)))
    # The lattice's points, then R_a's points of the coverage check, each phase counted on its own.
    lattice = [d for d, t in seen if t == r.total]
    assert lattice, f"lattice progress was reported: {seen}"
    assert lattice == sorted(lattice) and lattice[-1] <= r.total
    assert all(d <= t for d, t in seen)


def test_an_exception_in_the_progress_callback_stops_the_computation_and_is_raised():
    class Stop(Exception):
        pass

    def stop(done, total):
        raise Stop(done)

    with pytest.raises(Stop):
        grasplab.region(region_spec(step=0.001), progress=stop)


def test_other_threads_run_while_a_region_is_computed():
    # With the GIL held for the whole computation this thread's loop could not run until it ended.
    counted = []
    done = threading.Event()

    def count():
        while not done.is_set():
            counted.append(1)
            done.wait(0.002)

    ticker = threading.Thread(target=count)
    ticker.start()
    seen = []
    try:
        grasplab.region(region_spec(step=0.0005), progress=lambda d, t: seen.append(len(counted)))
    finally:
        done.set()
        ticker.join()
    # The ticker ran between progress reports, i.e. during the computation.
    assert seen[-1] > seen[0]


def test_ctrl_c_interrupts_a_long_region():
    seen = []
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # 251,001 lattice points: seconds, far longer than the timer.
            grasplab.region(region_spec(step=0.0002, half=0.05), progress=lambda d, t: seen.append((d, t)))
    finally:
        timer.cancel()
    assert not seen or seen[-1][0] < seen[-1][1], "stopped before the last lattice point"


def test_a_design_chooses_the_command_lines_hand(grasplab_bin, examples):
    spec = json.loads((examples / "design-family.json").read_text())
    # Two candidate hands for the first two parts of the family, to keep the test short.
    spec["hands"] = {"kind": "chuck", "fingers": [3, 4], "finger_radius": [0.006], "friction": [0.0]}
    spec["parts"] = spec["parts"][:2]
    cli = run_cli(grasplab_bin, "design", "-", stdin=json.dumps(spec))
    assert cli.returncode == 0, cli.stderr
    seen = []
    r = grasplab.design(spec, progress=lambda d, t: seen.append((d, t)))
    expected, got = json.loads(cli.stdout), r.to_dict()
    assert got["best"] == expected["best"] and got["candidates"] == expected["candidates"]
    assert r.best is not None and r.certified and r.best["hand"]["fingers"] in (3, 4)
    assert r.evaluations == expected["evaluations"]

