"""Sweeps: grid and sample points, identical tables on the process pool and a Dask LocalCluster,
failing and killed runs reported while the others finish, the summary plot."""
import csv
import io
import json

import pytest

from trainer.cli import main as cli
from trainer.errors import ConfigError
from trainer.studies.regress.backends import DaskBackend, ProcessBackend, run_all
from trainer.studies.regress.runner import execute
from trainer.studies.regress.scenario import validate_scenario
from trainer.studies.regress.sweep import apply_point, parse_grid, parse_range, plot_sweep, points, run_sweep

from crash_injection import crashing_execute

STEP = validate_scenario({"name": "sw", "mode": "step", "duration": 0.15, "step": {"servo": 3, "size_mm": 5}},
                         "test").spec
GRID = [parse_grid("control.preset=fb-pi,zn-pi"), parse_grid("step.size_mm=4,8")]
SWEEP_ARGS = ["sweep", "--mode", "step", "--duration", "0.15", "--size-mm", "5",
              "--grid", "control.preset=fb-pi,zn-pi", "--grid", "step.size_mm=4,8"]


def test_grid_is_the_product_first_axis_slowest():
    pts = points([parse_grid("control.preset=1,fb-pi"), parse_grid("operator.speed=0.5,1,2")])
    assert [(p["control.preset"], p["operator.speed"]) for p in pts] == [
        ("1", "0.5"), ("1", "1"), ("1", "2"), ("fb-pi", "0.5"), ("fb-pi", "1"), ("fb-pi", "2")]


def test_sample_is_seeded_and_within_ranges():
    axes = [parse_range("hydraulics.beta=5e8:1.4e9"), parse_range("operator.speed=0.2:2:log"),
            parse_grid("control.preset=zn-pi,fb-pi")]
    a, b, c = points(axes, sample=20, seed=7), points(axes, sample=20, seed=7), points(axes, sample=20, seed=8)
    assert a == b and a != c
    assert all(5e8 <= float(p["hydraulics.beta"]) <= 1.4e9 and 0.2 <= float(p["operator.speed"]) <= 2
               and p["control.preset"] in ("zn-pi", "fb-pi") for p in a)


@pytest.mark.parametrize("fn, text", [(parse_grid, "control.preset"), (parse_grid, "=1,2"),
                                      (parse_range, "hydraulics.beta=2:1"), (parse_range, "x=0:1:log"),
                                      (parse_range, "x=a:b")])
def test_bad_axes(fn, text):
    with pytest.raises(ConfigError):
        fn(text)


def test_range_needs_sample_and_bad_set_path_named(capsys):
    with pytest.raises(ConfigError, match="needs a sample count"):
        points([parse_range("hydraulics.beta=5e8:1e9")])
    assert cli(["sweep", "--grid", "hydraulics.nope=1,2"]) == 2
    assert "sweep point sweep-0000: --set hydraulics.nope" in capsys.readouterr().err


def test_apply_point_run_keys_and_set_paths():
    rec = validate_scenario({"mode": "record", "record": {"operator": "line"}}, "t").spec
    spec = apply_point(rec, {"operator.speed": "2", "control.preset": "1", "duration": "1.5"}, 3)
    assert spec["record"]["speed"] == 2.0 and spec["duration"] == 1.5
    assert spec["set"] == ["control.preset=1"] and spec["name"].endswith("-0003")
    with pytest.raises(ConfigError, match="only a record sweep"):
        apply_point(STEP, {"operator.speed": "2"}, 0)


def test_process_pool_and_dask_give_identical_tables_and_survive_killed_workers(tmp_path, capsys):
    out, png = tmp_path / "pool", tmp_path / "sweep.png"
    assert cli(SWEEP_ARGS + ["-j", "2", "--out", str(out), "--plot", str(png)]) == 0
    capsys.readouterr()
    pool_csv = (out.with_suffix(".csv")).read_text()
    rows = list(csv.DictReader(io.StringIO(pool_csv)))
    assert len(rows) == 4 and {r["status"] for r in rows} == {"ok"}
    assert float(rows[0]["rise_time_s"]) < float(rows[2]["rise_time_s"])  # fb-pi rises faster than zn-pi
    js = json.loads(out.with_suffix(".json").read_text())
    assert js["runs"] == 4 and js["failed"] == 0 and "wall_time_s" not in js["rows"][0]
    assert png.stat().st_size > 10_000

    payloads = [{"spec": dict(STEP, name="p1-killed" if i == 1 else f"p{i}")} for i in range(4)]
    with DaskBackend("local", jobs=2) as dask_backend:
        res = run_sweep(STEP, GRID, dask_backend)
        assert res.to_csv() == pool_csv  # same seeds, same table, whichever backend
        ans = run_all(crashing_execute, payloads, dask_backend)
    assert [a["status"] for a in ans] == ["ok", "failed", "ok", "ok"]
    assert "worker process died" in ans[1]["error"]

    with ProcessBackend(jobs=2) as pool:
        ans = run_all(crashing_execute, payloads, pool)
    assert [a["status"] for a in ans] == ["ok", "failed", "ok", "ok"]
    assert "worker process died" in ans[1]["error"] and ans[1]["attempts"] == 2
    assert len({a["report"]["rise_time_s"] for a in ans if a["status"] == "ok"}) == 1


def test_raising_run_is_reported_and_others_finish():
    payloads = [{"spec": dict(STEP, name="a")}, {"spec": dict(STEP, name="b-raises")},
                {"spec": dict(STEP, name="c", set=["hydraulics.nope=1"])}]
    with ProcessBackend(jobs=1) as pool:
        ans = run_all(crashing_execute, payloads, pool)
    assert [a["status"] for a in ans] == ["ok", "failed", "error"]
    assert "deliberate crash" in ans[1]["error"] and "hydraulics.nope" in ans[2]["error"]


def test_plot_comes_from_the_table(tmp_path):
    with ProcessBackend(jobs=2) as pool:
        res = run_sweep(STEP, [parse_grid("control.preset=fb-pi,zn-pi"), parse_grid("step.size_mm=4,8")], pool)
    x, y = plot_sweep(res, str(tmp_path / "p.png"))
    assert (x, y) == ("step.size_mm", "rise_time_s")
    assert (tmp_path / "p.png").stat().st_size > 10_000
