"""The diagnosis on the CWRU Bearing Data Center's real development records (data/cwru/):
normal, inner race, ball and outer race at 0 hp, each against the running-only class
fitted to the normal record (``python bench/cwru.py``, configs/cwru/real.toml)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORDS = ("97", "109", "122", "135")
DEFECTS = {"outer_race_defect", "inner_race_defect", "ball_defect"}

pytestmark = [pytest.mark.slow, pytest.mark.skipif(
    not os.environ.get("MOTORJAX_LONG"), reason=(
        "the healthy fit and four diagnoses take 49 min on 2 cores (12 min a record), "
        "twice CI's whole budget; MOTORJAX_LONG=1 runs them"))]


@pytest.fixture(scope="module")
def verdicts(tmp_path_factory):
    """{record: its JSON line} of bench/cwru.py on the four development records."""
    out = tmp_path_factory.mktemp("cwru_real")
    run = subprocess.run([sys.executable, str(ROOT / "bench/cwru.py"),
                          *(str(ROOT / f"data/cwru/{r}.mat") for r in RECORDS),
                          "--out", str(out)], capture_output=True, text=True, timeout=5400,
                         cwd=ROOT)
    assert run.returncode == 0, run.stderr[-3000:]
    lines = [json.loads(x) for x in run.stdout.splitlines() if x.startswith("{")]
    return {Path(x["file"]).stem: x for x in lines}


def test_the_normal_record_is_none_though_the_rigs_line_stands_in_its_envelope(verdicts):
    """Record 97: "none". Its 162 Hz rig line, 0.3 % from BPFI, stands in its envelope
    (among the gap's largest lines): no defect is named for it, and the outer race,
    whose BPFO lines 135 shows, is not in the first three."""
    v = verdicts["97"]
    assert v["verdict"] == "none"
    assert "envelope BPFI 1" in [g["feature"] for g in v["gap_lines"]]
    assert "outer_race_defect" not in [r["effect"] for r in v["top3"]]


def test_the_outer_race_record_ranks_the_outer_race_first(verdicts):
    """Record 135: whatever the verdict, the outer-race bump is the best-ranked refit
    and its fault's envelope line BPFO 1 is among the gap's largest lines."""
    v = verdicts["135"]
    assert v["top3"][0]["effect"] == "outer_race_defect"
    assert v["top3"][0]["delta_qbic"] < 0
    assert "envelope BPFO 1" in [g["feature"] for g in v["gap_lines"]]


@pytest.mark.parametrize("record, effect", [
    pytest.param("135", "outer_race_defect", marks=pytest.mark.xfail(strict=True, reason=(
        "ranked first but not named (2026-12-24): ΔQBIC -8.0 at 2 um, over the -10 the "
        "verdict needs; the record's 25-34 dB of broadband energy the class cannot make "
        "sets the overdispersion to 16.8 (docs/results/diagnosis.md, On real data)"))),
    ("109", "inner_race_defect")])
def test_a_race_fault_is_named_with_its_size_and_its_envelope_line(verdicts, record, effect):
    """The seeded race faults are named; the named effect's fitted depth is inside its
    ladder's span, and the gap's lines include the fault's own envelope line."""
    v = verdicts[record]
    assert v["verdict"] == effect
    depth = v["fitted_size_m"][f"{effect}.depth_m"]
    assert 0.25e-6 <= depth <= 2e-5
    line = {"outer_race_defect": "envelope BPFO", "inner_race_defect": "envelope BPFI"}[effect]
    assert any(g["feature"].startswith(line) for g in v["gap_lines"])


def test_the_ball_record_names_no_defect_and_its_envelope_shows_bpfo(verdicts):
    """Record 122 (ball, 0.007 in) is scored only if its signature is present (Smith &
    Randall 2015 found several CWRU ball records without one, or with a race fault's):
    below 3.2 kHz its envelope's gap is at BPFO, not at 2·BSF, and no defect is named."""
    v = verdicts["122"]
    assert v["verdict"] not in DEFECTS
    lines = [g["feature"] for g in v["gap_lines"]]
    assert "envelope BPFO 1" in lines
    if "envelope 2BSF 1" in lines:
        assert lines.index("envelope BPFO 1") < lines.index("envelope 2BSF 1")
