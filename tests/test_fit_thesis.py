"""The fit to the thesis' real numbers (``python -m motorjax.fit CONFIG --thesis``).

What it must do: report, beside the thesis' own errors, how close the model gets to the
measured natural frequencies of Tables 4.2–4.5 and to the two 10000 RPM facts (1X =
8.92 dB, assumed re 1 m/s²; sideband spacing 14.5 Hz at 2X). The running part is a fit
(unbalance, clearance) and is held to the thesis' own results: 1X within 0.3 dB (the
thesis stopped at 0.31 dB) and the spacing within the thesis' ≈3 %. The frequency tables
are reported here, and asserted against the thesis' tolerances in test_thesis_tables.py
(KT and the welded assembly as strict expected failures, docs/theory/flexbody.md).
"""

import json
from pathlib import Path

import pytest

from helpers import run_cli
from motorjax.fit.__main__ import main as fit_main

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
MEASURED = {"KT": [872.0, 1341.0, 1930.0, 2175.0, 3113.0], "KTA": [1157.0, 1252.0, 2390.0, 2938.0],
            "stator": [986.0, 1516.0, 3133.0], "assembly": [1306.0, 1997.0, 2667.0, 3180.0]}


@pytest.fixture(scope="module")
def thesis(tmp_path_factory):
    out = tmp_path_factory.mktemp("thesis")
    code, _, stderr = run_cli(fit_main, ROOT / "configs" / "atlas.toml", "--thesis", "--out", out)
    assert code == 0, stderr
    return json.loads((out / "thesis_fit.json").read_text()), (out / "thesis_fit.md").read_text()


def test_every_measured_mode_is_paired_and_reported_beside_the_thesis_error(thesis):
    res, md = thesis
    for part, measured in MEASURED.items():
        rows = res["components"][part]
        assert [r["measured_hz"] for r in rows] == measured
        model_modes = [r["model_mode"] for r in rows]
        assert model_modes == sorted(set(model_modes))          # explicit, one-to-one, in order
        for r in rows:
            assert r["error_percent"] == pytest.approx(100 * (r["model_hz"] / r["measured_hz"] - 1))
    for bound in ("≤ 0.84 %", "≤ 0.95 %", "≤ 1.51 %", "≤ 4.71 %"):         # Tables 4.2–4.5
        assert bound in md


def test_the_running_facts_are_reached(thesis):
    run = thesis[0]["running"]
    assert abs(run["one_x_db"]["after"] - 8.92) < 0.3
    assert run["spacing_2x_hz"]["after"] == pytest.approx(14.5, rel=0.03)
    assert run["converged"]
