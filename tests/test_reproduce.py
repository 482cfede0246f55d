"""``reproduce``: the dissertation's figures beside this project's models."""
import json
import math

import pytest

from trainer.cli import main
from trainer.config import make_config
from trainer.studies.reproduce import reproduce

NAMES = ("kt kh kq ku J1 J2 J3 J12 J13 omega_x[2] omega_x[3] omega_phi[2] omega_phi[3] "
         "v_P[2] v_P[3] a_PI[2] a_PI[3]").split()
NAMES_FB = [f"{n}_fb" for n in NAMES[9:]]
PRESETS = ("preset1.kp preset2.Ti preset5.kp preset5.g_tau preset5.g_v preset6.Ti "
           "preset1.v_P preset2.a_PI preset5.v_P preset6.a_PI").split()
#: Servo 3 of (8.1) comes out low on the printed constants (ωx −8.6 %, ωφ −3.7 %; the seed's
#: pair is consistent with ks ≈ 615e3 N·m/rad instead of A2.2's 500e3), so their product
#: a_PI[3] = 0.09 E ωx ωφ is 11.9 % low. Documented in README; held to 13 % here.
KNOWN = {"a_PI[3]": 0.13}


@pytest.fixture(scope="module")
def rows():
    return {r["name"]: r for r in reproduce(make_config())}


def test_row_names_are_the_issue_list(rows):
    names = list(rows)
    for n in NAMES[:9] + NAMES[9:] + NAMES_FB + PRESETS:
        assert n in names
    assert len(names) == len(set(names))


def test_model_rows_agree_with_the_seed(rows):
    for name, r in rows.items():
        if name not in NAMES + NAMES_FB + PRESETS:
            continue  # the other row modules' rows: test_the_whole_table_meets_the_target
        tol = KNOWN.get(name, 0.10)
        assert abs(r["rel_diff"]) <= tol, (name, r)
        assert r["source"] in ("model", "experiment")


def test_rows_move_with_the_parameters(rows):
    half = {r["name"]: r for r in reproduce(make_config(["hydraulics.beta=5e8"]))}
    assert half["kt"]["model"] == pytest.approx(rows["kt"]["model"] / 2, rel=1e-6)
    assert half["kh"]["model"] == pytest.approx(rows["kh"]["model"] / 2, rel=1e-6)
    for s in ("omega_phi[2]", "omega_phi[2]_fb"):
        assert half[s]["model"] == pytest.approx(rows[s]["model"] / math.sqrt(2), rel=0.05)
    assert half["omega_phi[3]"]["model"] < 0.8 * rows["omega_phi[3]"]["model"]


def test_cli_writes_the_json(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main(["reproduce", "--report", str(out)]) == 0
    data = json.loads(out.read_text())
    assert set(data["rows"][0]) == {"name", "equation", "seed", "model", "rel_diff", "source", "within", "note"}
    assert "omega_x[3]_fb" in capsys.readouterr().out
    assert main(["reproduce", "--set", "hydraulics.nothing=1"]) == 2


def test_the_whole_table_meets_the_target_and_explains_each_miss():
    from trainer.studies.fidelity import all_rows

    rows = all_rows(make_config())
    inside = [r for r in rows if r["within"]]
    assert len(rows) >= 75 and len(inside) >= 0.9 * len(rows)
    for r in rows:
        assert r["within"] or r["note"], r["name"]
    names = {r["name"] for r in rows}
    assert {"A5.2 y1(7,0)", "A5.4 y5(x5=46)", "c_r order 4", "Newton 2 it."} <= names


def test_the_slips_come_out_of_the_seeds_own_numbers():
    from trainer.studies.fidelity import slips

    by = {s["where"].split(",")[0]: s for s in slips(make_config())}
    assert by["Table A5.2"]["printed"].startswith("4 cells")
    assert float(by["(A3.15)"]["ours"]) == pytest.approx(1.06, abs=0.005)
    ratio = next(s for s in slips(make_config()) if "factor of 10" in s["where"])
    assert 7.5 < float(ratio["ours"].split()[0]) < 8.1


def test_the_checked_in_fidelity_page_has_every_row():
    import re
    from pathlib import Path

    from trainer.studies.fidelity import all_rows

    page = (Path(__file__).parent.parent / "docs" / "fidelity.md").read_text(encoding="utf-8")
    rows = all_rows(make_config())
    m = re.search(r"\*\*(\d+) printed numbers, (\d+) within tolerance", page)
    assert m and int(m.group(1)) == len(rows) and int(m.group(2)) == sum(r["within"] for r in rows), \
        "docs/fidelity.md is stale: python main.py reproduce --fidelity docs/fidelity.md --force"
    for r in rows:
        assert f"| {r['name']} |" in page, r["name"]
