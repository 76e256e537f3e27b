"""`slung.simulate` is `slung sim`: the same TOML file's keys give every CSV column bit for bit
and summary.json's figures; a refused description raises before anything runs, naming its
key; the progress callback counts up to the total; the GIL is released while it runs; and
`slung.Experiment` built from keywords is the dict."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Dict, Iterator, List, Tuple

import numpy as np
import pytest

import slung
from slung import errors

tomllib = pytest.importorskip("tomllib")  # Python ≥ 3.11 (to read the TOML files as dicts)

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"


@pytest.fixture(scope="session")
def slung_binary() -> Path:
    """The `slung` binary: release or debug, whichever was built last (CI's `cargo test
    --workspace` builds the debug one); built with `cargo build --release` if neither is."""
    release, debug = (ROOT / "target" / p / "slung" for p in ("release", "debug"))
    built = [b for b in (release, debug) if b.exists()]
    if not built:
        subprocess.run(["cargo", "build", "--release", "-p", "slung"], cwd=ROOT, check=True)
        return release
    return max(built, key=lambda b: b.stat().st_mtime)


def toml_keys(name: str) -> Dict[str, Any]:
    with open(CONFIGS / name, "rb") as f:
        keys: Dict[str, Any] = tomllib.load(f)
    return keys


def read_csv(path: Path) -> Tuple[List[str], np.ndarray]:
    """The header and the cells as float64 (the CSV has the shortest round-trip form of each
    number, so float() gives back the simulated value exactly)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(c) for c in r] for r in rows[1:]], dtype=np.float64)


WALL = "wall_time"  # every key of a wall time has it: they differ between any two runs


def compare(a: Any, b: Any, path: str = "") -> Iterator[Tuple[str, Any, Any]]:
    """(path, a, b) of every difference between two JSON documents, wall times left out;
    numbers compared exactly."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            yield path, sorted(a.keys() - b.keys()), sorted(b.keys() - a.keys())
        for k in a.keys() & b.keys():
            if WALL not in k:
                yield from compare(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield path, len(a), len(b)
        for i, (x, y) in enumerate(zip(a, b)):
            yield from compare(x, y, f"{path}[{i}]")
    elif a != b or type(a) is not type(b):
        yield path, a, b


def numbers(doc: Any) -> int:
    """How many numbers a JSON document has (outside wall times): what `compare` checked."""
    if isinstance(doc, dict):
        return sum(numbers(v) for k, v in doc.items() if WALL not in k)
    if isinstance(doc, list):
        return sum(numbers(v) for v in doc)
    return int(isinstance(doc, (int, float)) and not isinstance(doc, bool))


def with_keys(keys: Dict[str, Any], **tables: Dict[str, Any]) -> Dict[str, Any]:
    out = dict(keys)
    for t, v in tables.items():
        out[t] = {**out.get(t, {}), **v}
    return out


def assert_same_as_cli(
    binary: Path, config: Path, keys: Dict[str, Any], duration: float, out: Path,
    ended_early: bool = False,
) -> slung.Simulation:
    """`slung sim --config config --duration d --no-plots` and `slung.simulate(keys)` with the
    same duration, plots off and out: every CSV column equal to its array, the summaries equal
    but for wall times and `files` (a run that ended early: exit status 1, and the same)."""
    cli = subprocess.run(
        [str(binary), "sim", "--config", str(config), "--duration", repr(duration),
         "--no-plots", "--quiet", "--out", str(out)],
        capture_output=True, text=True,
    )
    assert cli.returncode == (1 if ended_early else 0), cli.stderr
    keys = with_keys(keys, output={"plots": False})
    keys["duration"], keys["out"] = duration, str(out)
    sim = slung.simulate(keys)
    expected = json.loads((out / "summary.json").read_text())

    files = [f for f in expected["files"] if f.endswith(".csv")]
    assert len(files) == len(sim.runs) == len(expected["runs"]) and files
    cells = 0
    for run, file, part in zip(sim.runs, files, expected["runs"]):
        assert run.label == part["label"]
        header, table = read_csv(out / file)
        assert header == list(run.channels) == list(run.units)
        assert table.shape[0] == part["samples"] > 1
        for j, name in enumerate(header):
            got, want = run.channels[name], table[:, j]
            assert got.dtype == np.float64 and got.shape == want.shape, name
            # Equal as float64 values, so the same bits for every nonzero number (the CSV
            # writes −0 as 0, and NaN has one spelling).
            same = (got == want) | (np.isnan(got) & np.isnan(want))
            if not same.all():
                i = int(np.argmin(same))
                pytest.fail(f"{file}, column {name}, row {i}: {got[i]!r} != {want[i]!r}")
            cells += want.size
    assert cells > 0

    assert "files" not in sim.summary
    del expected["files"]
    diff = list(compare(sim.summary, expected))
    assert not diff, diff[:10]
    assert numbers(expected) > 50
    assert sim.ended_early is (len(expected["errors"]) > 0) is ended_early
    return sim


CASES = [
    ("sim_default.toml", 2.0, 1),
    ("sim_load_quadrotor.toml", 2.0, 1),
    ("sim_fig6_2_offsets.toml", 2.0, 4),
    ("sim_waypoints.toml", 8.0, 1),
]


@pytest.mark.parametrize("name,duration,runs", CASES)
def test_simulate_gives_what_slung_sim_writes(
    slung_binary: Path, tmp_path: Path, name: str, duration: float, runs: int
) -> None:
    sim = assert_same_as_cli(slung_binary, CONFIGS / name, toml_keys(name), duration, tmp_path)
    assert len(sim.runs) == runs and sim.channels is sim.runs[0].channels
    assert sim.units["t"] == "s" and sim.channels["t"][-1] == duration


def test_the_rope_estimator_flies_the_same_in_python(slung_binary: Path, tmp_path: Path) -> None:
    """`[estimator] kind = "ekf"` with RTK: the same seeded run as `slung sim`, bit for bit,
    and summary.json's `estimation` object."""
    keys = with_keys(toml_keys("sim_load_quadrotor.toml"), estimator={"kind": "ekf", "sensors": "rtk"})
    config = tmp_path / "ekf.toml"
    text = (CONFIGS / "sim_load_quadrotor.toml").read_text()
    config.write_text(text + '\n[estimator]\nkind = "ekf"\nsensors = "rtk"\n')
    sim = assert_same_as_cli(slung_binary, config, keys, 2.0, tmp_path / "out")
    e = sim.summary["estimation"]
    assert e["estimator"] == "ekf" and e["sensors"] == "rtk", e
    assert 0.0 < e["rope_angle_rms_deg"] < 2.0, e
    assert "rope_angle_error_deg" in sim.channels
    with pytest.raises(errors.ParamError) as info:
        slung.Experiment(**with_keys(keys, estimator={"imu_rate": 300.0}))
    assert info.value.name == "estimator.imu_rate"


FILE_FLIGHT = """
system = "load_quadrotor"
scenario = "waypoints"
[physical]
m = 0.75
m_l = 0.15
[controller]
shaping = "c5"
[attitude]
inertia = [0.0053, 0.0049, 0.0098]
[trajectory]
waypoints_file = "points.csv"
[sim]
control_rate = 250.0
substeps = 4
record_rate = 50.0
"""


def test_a_waypoints_file_is_read_as_given(slung_binary: Path, tmp_path: Path) -> None:
    # The command line reads a relative `waypoints_file` from the TOML file's folder; a dict
    # has no folder, so Python is given the path itself (here the one the CLI resolves to).
    points = tmp_path / "points.csv"
    points.write_text("t,x,y,z\n0,0,0,1.5\n3,1,0,2\n6,1,1,2\n")
    config = tmp_path / "flight.toml"
    config.write_text(FILE_FLIGHT)
    keys = tomllib.loads(FILE_FLIGHT)
    keys["trajectory"]["waypoints_file"] = str(points)
    sim = assert_same_as_cli(slung_binary, config, keys, 4.0, tmp_path / "out")
    assert sim.summary["config"]["trajectory"]["waypoints_file"] == str(points)


# (keys, exception, the dotted key its message names, its `.name` for a ParamError)
REFUSED = [
    ({"physical": {"mass": 2.0}, "speed": 3}, errors.ParamError, "physical.mass", "physical.mass"),
    ({"controller": {"k": math.nan}}, errors.ParamError, "controller.k", "controller.k"),
    ({"controller": {"k_r": -math.inf}}, errors.ParamError, "controller.k_r", "controller.k_r"),
    ({"physical": {"g": "high"}}, errors.ParamError, "physical.g", "physical.g"),
    ({"sim": {"substeps": True}}, errors.ParamError, "sim.substeps", "sim.substeps"),  # not 1
    ({"sim": {"max_events": 10**30}}, errors.ParamError, "sim.max_events", "sim.max_events"),
    ({"controller": {"k": 1 + 2j}}, TypeError, "controller.k", None),
    ({"controller": {"k": np.complex128(1)}}, TypeError, "controller.k", None),
    ({"initial": {"position": [0.0, object(), 1.5]}}, TypeError, "initial.position[1]", None),
    ({"initial": {"position": np.array([0, 1j, 1.5])}}, TypeError, "initial.position[0]", None),
    ({"trajectory": {"setpoint": None}}, TypeError, "trajectory.setpoint", None),
    ({"physical": {1: 2.0}}, TypeError, "physical", None),
]


@pytest.mark.parametrize("keys,cls,key,name", REFUSED)
def test_a_refused_description_names_its_key_and_runs_nothing(
    keys: Dict[str, Any], cls: type, key: str, name: Any
) -> None:
    calls: List[float] = []
    for attempt in (
        lambda: slung.simulate(keys, progress=lambda done, total: calls.append(done)),
        lambda: slung.Experiment(**keys),
    ):
        with pytest.raises(cls) as info:
            attempt()
        e = info.value
        assert f"`{key}`" in str(e) or f"{key}:" in str(e), str(e)
        if isinstance(e, errors.ParamError):
            assert e.name == name and isinstance(e, slung.SlungError)
    assert calls == []


@pytest.mark.parametrize(
    "keys,message,name",
    [
        (
            {"controller": {"law": "linear", "k1": 0.1, "k2": 1.5}},
            "invalid parameter `k2` = 1.5",
            "controller.k2",
        ),
        (
            {"system": "load_quadrotor", "controller": {"shaping": "thesis"}},
            "shaping set `thesis`",
            "controller.shaping",
        ),
    ],
)
def test_a_controller_that_refuses_its_parameters_is_refused_up_front(
    keys: Dict[str, Any], message: str, name: str
) -> None:
    # The plan builds the controllers once: what they refuse comes out before anything runs.
    with pytest.raises(errors.ParamError) as built:
        slung.Experiment(**keys)
    assert message in str(built.value) and built.value.name == name
    calls: List[float] = []
    with pytest.raises(errors.ParamError) as info:
        slung.simulate(keys, progress=lambda done, total: calls.append(done))
    assert message in str(info.value) and info.value.name == name and calls == []


def test_unknown_keys_are_all_named() -> None:
    with pytest.raises(errors.ParamError) as info:
        slung.simulate({"speed": 3, "physical": {"mass": 2.0, "g": 9.8}, "bogus": {"y": 1}})
    for k in ("`speed`", "`physical.mass`", "`bogus`"):
        assert k in str(info.value)
    assert "`physical.g`" not in str(info.value)


def test_progress_counts_up_to_the_total_and_a_raising_callback_surfaces() -> None:
    calls: List[Tuple[float, float]] = []
    sim = slung.simulate({"duration": 2.0}, progress=lambda d, t: calls.append((d, t)))
    done = [d for d, _ in calls]
    # One run and its consistency check: 2 × 2 simulated seconds, at most ~400 updates.
    assert {t for _, t in calls} == {4.0} and 20 < len(calls) <= 410
    assert done == sorted(done) and done[0] < done[-1] == 4.0 and max(done) <= 4.0
    assert not sim.ended_early

    class Enough(Exception):
        pass

    seen: List[float] = []

    def stop(d: float, t: float) -> None:
        seen.append(d)
        if len(seen) == 3:
            raise Enough("stop")

    with pytest.raises(Enough, match="stop"):
        slung.simulate({"duration": 2.0}, progress=stop)
    assert len(seen) == 3  # not called again after it raised
    with pytest.raises(TypeError, match="progress"):
        slung.simulate({"duration": 2.0}, progress=3)  # type: ignore[arg-type]


def test_the_gil_is_released_while_it_runs() -> None:
    count = [0]
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            count[0] += 1

    thread = threading.Thread(target=spin)
    thread.start()
    try:
        time.sleep(0.2)
        c0, t0 = count[0], time.perf_counter()
        time.sleep(0.2)  # the spinner's rate with the main thread idle
        rate = (count[0] - c0) / (time.perf_counter() - t0)
        c0, t0 = count[0], time.perf_counter()
        sim = slung.simulate({"duration": 60.0, "output": {"plots": False}})
        elapsed, spun = time.perf_counter() - t0, count[0] - c0
    finally:
        stop.set()
        thread.join()
    assert sim.channels["t"][-1] == 60.0 and elapsed > 0.05
    # Holding the GIL, the spinner would get one switch interval (5 ms) of the whole call.
    assert spun > 0.2 * rate * elapsed, (spun, rate, elapsed)
    print(f"spinner: {spun} iterations in {elapsed:.3f} s, {spun / (rate * elapsed):.2f} of its idle rate")


WAYPOINTS = [[0, 0, 0, 1.5], [3.0, 1.0, 0, 2.0], [6.0, 1.0, 1.0, 2.0]]


def test_an_experiment_from_keywords_is_the_dict() -> None:
    keys = with_keys(
        toml_keys("sim_waypoints.toml"), output={"plots": False}, reference={"waypoints": WAYPOINTS}
    )
    keys["duration"] = 3.0
    e = slung.Experiment(**keys)
    assert e.to_dict() == keys and e == slung.Experiment.from_dict(keys)
    a, b = slung.simulate(e), slung.simulate(keys)
    assert list(a.channels) == list(b.channels)
    assert all(np.array_equal(a.channels[k], b.channels[k], equal_nan=True) for k in a.channels)
    assert not list(compare(a.summary, b.summary))

    # NumPy arrays and scalars are their values; keywords are the TOML's top-level keys.
    n = slung.Experiment(
        system="load_quadrotor", scenario="waypoints", duration=np.float64(3.0),
        physical={"m": np.float32(0.75), "m_l": 0.15, "L": np.int64(1)},
        controller={"shaping": np.str_("c5")}, attitude={"inertia": np.array([0.0053, 0.0049, 0.0098])},
        rotors={"max_force": 10.0}, reference={"waypoints": np.array(WAYPOINTS, dtype=float)},
        sim={"control_rate": 250.0, "substeps": np.int32(4), "record_rate": 50.0},
        output={"plots": np.bool_(False)},
    )
    c = slung.simulate(n)
    assert c.summary["config"]["physical"]["m"] == float(np.float32(0.75))  # float32's value
    same = slung.simulate(e.replace(physical={"m": float(np.float32(0.75))}))
    assert all(np.array_equal(c.channels[k], same.channels[k], equal_nan=True) for k in c.channels)
    assert not list(compare(c.summary, same.summary))


def test_replace_merges_tables_and_is_checked() -> None:
    e = slung.Experiment(duration=1.0, physical={"m": 0.75, "m_l": 0.15})
    f = e.replace(physical={"m": 0.8}, controller={"k": 2.0})
    assert f.to_dict() == {"duration": 1.0, "physical": {"m": 0.8, "m_l": 0.15}, "controller": {"k": 2.0}}
    assert e.to_dict()["physical"] == {"m": 0.75, "m_l": 0.15}  # the original is unchanged
    with pytest.raises(errors.ParamError) as info:
        e.replace(physical={"m": -1.0})
    assert info.value.name == "physical.m"
    keys = e.to_dict()
    keys["physical"]["m"] = 5.0  # a copy: the experiment keeps its own keys
    assert e.to_dict()["physical"]["m"] == 0.75
    s = slung.simulate(f)
    assert s.summary["config"]["physical"] == {"g": 9.81, "m": 0.8, "m_l": 0.15, "L": 1.0}
    assert s.summary["duration_s"] == 1.0 and s.runs[0].error is None and s.errors == []


def test_a_run_that_ends_early_is_reported_not_raised(slung_binary: Path, tmp_path: Path) -> None:
    # The load thrown down at 20 m/s: the rope goes slack at once, and one rope event is the
    # limit. `slung sim` writes the samples up to then and exits 1; simulate raises nothing.
    # (No consistency check: its nominal run of the throw would take seconds.)
    text = (
        "[sim]\nmax_events = 1\nsample_every = 1\n[initial]\nvelocity = [0.0, 0.0, -20.0]\n"
        "[consistency]\nenabled = false\n"
    )
    config = tmp_path / "thrown.toml"
    config.write_text(text)
    sim = assert_same_as_cli(
        slung_binary, config, tomllib.loads(text), 1.0, tmp_path / "out", ended_early=True
    )
    assert sim.ended_early and sim.errors[0]["run"] == sim.runs[0].label == "circle"
    assert "more than 1 events" in (sim.runs[0].error or "") and sim.errors[0]["error"] == sim.runs[0].error
    assert 0 < sim.channels["t"][-1] < 0.1
