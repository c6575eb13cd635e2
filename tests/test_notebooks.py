"""The calibration notebooks (notebooks/): they run top to bottom on a fresh clone, use
the public API only, and their committed outputs show figures and no traceback.

Executed through notebooks/execute.py, the command a developer uses to strip and
re-run them, with MOTORJAX_QUICK=1 (each notebook's first cell says what it shortens).
"""

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9]*.ipynb"))
spec = importlib.util.spec_from_file_location("execute", ROOT / "notebooks" / "execute.py")
execute = importlib.util.module_from_spec(spec)
spec.loader.exec_module(execute)


def test_there_are_the_four_workflows():
    assert [p.stem for p in NOTEBOOKS] == ["01_simulate", "02_flexbody_calibration",
                                           "03_model_updating", "04_gap_diagnosis"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_committed_outputs_show_a_figure_and_no_traceback_or_warning(path):
    nb = nbformat.read(path, as_version=4)
    assert all(c.execution_count is not None for c in nb.cells if c.cell_type == "code"), \
        "committed unexecuted: run python notebooks/execute.py"
    assert execute.problems(nb) == []


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_first_cell_states_the_purpose_and_the_code_uses_public_names(path):
    nb = nbformat.read(path, as_version=4)
    assert nb.cells[0].cell_type == "markdown" and "**Purpose.**" in nb.cells[0].source
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        for node in ast.walk(ast.parse(cell.source)):
            if isinstance(node, ast.ImportFrom):
                names = [node.module or "", *(a.name for a in node.names)]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.Attribute):
                names = [node.attr]
            else:
                continue
            private = [n for n in names for part in n.split(".") if part.startswith("_")
                       and not part.startswith("__")]
            assert not private, f"{path.name}: private name {private} in\n{cell.source}"


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_notebook_runs_top_to_bottom(path, tmp_path):
    run = subprocess.run([sys.executable, str(ROOT / "notebooks" / "execute.py"), path.stem,
                          "--quick", "--check", "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr[-3000:]
