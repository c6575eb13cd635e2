"""The jobs' resumable state files (motorjax.fit.checkpoint, motorjax.diagnose.state):
typed in memory, versioned on disk, and a file the running motorjax cannot resume is
refused by name and left as it was."""

import json

import pytest

from motorjax.diagnose import state as diagnosis_state
from motorjax.diagnose.state import STATE, DiagnosisState
from motorjax.errors import InputError
from motorjax.fit import checkpoint as fit_state
from motorjax.fit.checkpoint import CHECKPOINT, FitCheckpoint
from motorjax.least_squares import LMState


def test_a_fit_checkpoint_round_trips_with_its_lm_states(tmp_path):
    running = LMState(u=[0.1, -0.2], lam=0.03, iteration=2, cost=4.5,
                      history=[{"iteration": 0, "cost": 9.0, "u": [0.0, 0.0]}])
    state = FitCheckpoint({"damping_ratio": 0.026}, {"KT": {"modes": []}}, stage=1, start=1,
                          finals=[LMState(u=[0.3], cost=1.25, converged=True)],
                          stages=[{"stage": "components", "free": ["damping_ratio"]}])
    state.write(tmp_path, lm=running)
    back = FitCheckpoint.read(tmp_path)
    assert back.lm == running and back.finals == state.finals and state.lm is None
    assert (back.values, back.damping, back.stage, back.start, back.stages) == \
        (state.values, state.damping, state.stage, state.start, state.stages)


def test_finishing_a_start_and_a_stage_moves_the_checkpoint_on():
    state = FitCheckpoint({"a": 1.0}, {}, stage=0, lm=LMState(u=[0.0]))
    state.finals.append(LMState(u=[0.5], cost=2.0))
    state.next_start()
    assert (state.start, state.lm) == (1, None)
    state.next_stage(2, {"stage": "running"}, {"a": 3.0})       # the plan skipped stage 1
    assert (state.stage, state.start, state.finals, state.values) == (3, 0, [], {"a": 3.0})


def test_a_diagnosis_state_round_trips(tmp_path):
    state = DiagnosisState(base={"parameters": {}}, screens={"sensor_mass": {"p_value": 0.5}},
                           refits={"sensor_mass": {"start": 1.0, "from": None}},
                           seconds={"base": 12.5})
    state.write(tmp_path)
    assert DiagnosisState.read(tmp_path) == state


@pytest.mark.parametrize("name, read, kind, other", [
    (CHECKPOINT, FitCheckpoint.read, fit_state.KIND, diagnosis_state.KIND),
    (STATE, DiagnosisState.read, diagnosis_state.KIND, fit_state.KIND)])
def test_a_state_of_another_version_or_job_is_refused_by_name_and_kept(tmp_path, name, read,
                                                                       kind, other):
    """An unversioned file (what motorjax wrote before the state had a version), one of a
    later version and the other job's: each is an InputError that names the file and the
    version expected, and the file is left as it was."""
    for d in ({"values": {}, "stage": 0}, {"kind": kind, "version": 99},
              {"kind": other, "version": 1}):
        text = json.dumps(d)
        (tmp_path / name).write_text(text)
        with pytest.raises(InputError, match=rf"{name}: a state file of kind .* where this "
                                             rf"motorjax resumes '{kind}' version 1; remove it"):
            read(tmp_path)
        assert (tmp_path / name).read_text() == text
    (tmp_path / name).write_text("{not json")
    with pytest.raises(InputError, match=f"{name}: not a motorjax state file"):
        read(tmp_path)
