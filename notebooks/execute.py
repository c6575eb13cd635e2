"""Strip and re-execute the calibration notebooks, or check them as CI does.

    python notebooks/execute.py                  # strip every notebook, run it in place
    python notebooks/execute.py 01_simulate      # one notebook (name or path)
    python notebooks/execute.py --quick --check --out DIR   # what the test suite runs

In place, each notebook is stripped of its outputs and executed top to bottom in a fresh
kernel (working directory notebooks/), so that the committed outputs are exactly what the
code gives. ``--quick`` sets MOTORJAX_QUICK=1, which each notebook reads to shorten its
runs (its first cell says what it shortens). ``--check`` then fails (exit 1) unless every
notebook ran without error, shows at least one figure, and no cell printed a traceback
or a warning; ``--out`` writes the executed copies there instead of in place.
Needs the ``notebooks`` or ``test`` extra (nbclient, ipykernel).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

HERE = Path(__file__).resolve().parent
CELL_TIMEOUT_S = 900


def strip(nb) -> None:
    """Remove outputs and execution counts (the state a reader's kernel starts from)."""
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
        cell.metadata.pop("execution", None)


def problems(nb) -> list[str]:
    """What a user would not want to see in the outputs: errors, tracebacks, warnings
    (stderr), and a notebook without a figure."""
    out, figures = [], 0
    for i, cell in enumerate(nb.cells):
        for o in cell.get("outputs", []):
            if o.output_type == "error":
                out.append(f"cell {i}: {o.ename}: {o.evalue}")
            elif o.output_type == "stream" and o.name == "stderr":
                out.append(f"cell {i}: stderr: {o.text.strip()[:300]}")
            elif o.output_type in ("display_data", "execute_result"):
                figures += "image/png" in o.get("data", {})
                text = o.get("data", {}).get("text/plain", "")
                if "Traceback" in text or "Warning" in text:
                    out.append(f"cell {i}: output holds a traceback or warning")
    if not figures:
        out.append("no figure in the outputs")
    return out


def execute(path: Path, out_path: Path, quick: bool) -> tuple[list[str], float]:
    """Run the notebook at ``path`` stripped, write it to ``out_path``; (problems, s)."""
    nb = nbformat.read(path, as_version=4)
    strip(nb)
    env_before = os.environ.get("MOTORJAX_QUICK")
    os.environ["MOTORJAX_QUICK"] = "1" if quick else "0"
    t0 = time.perf_counter()
    try:
        NotebookClient(nb, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                       resources={"metadata": {"path": str(HERE)}}).execute()
        found = []
    except Exception as exc:                 # the error is in the notebook's outputs too
        found = [f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1][:300]}"]
    finally:
        if env_before is None:
            os.environ.pop("MOTORJAX_QUICK")
        else:
            os.environ["MOTORJAX_QUICK"] = env_before
    seconds = time.perf_counter() - t0
    tmp = out_path.with_suffix(".ipynb.tmp")
    nbformat.write(nb, tmp)
    tmp.replace(out_path)
    return found + problems(nb), seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("names", nargs="*", help="notebooks (default: all in notebooks/)")
    parser.add_argument("--quick", action="store_true", help="MOTORJAX_QUICK=1")
    parser.add_argument("--check", action="store_true", help="exit 1 on any problem")
    parser.add_argument("--out", help="write the executed copies here (default: in place)")
    args = parser.parse_args(argv)
    paths = [HERE / f"{Path(n).stem}.ipynb" for n in args.names] or sorted(HERE.glob("[0-9]*.ipynb"))
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        print(f"error: no such notebook: {', '.join(missing)}", file=sys.stderr)
        return 2
    failed = False
    for path in paths:
        out = Path(args.out) / path.name if args.out else path
        out.parent.mkdir(parents=True, exist_ok=True)
        found, seconds = execute(path, out, args.quick)
        print(f"{path.name}: {seconds:.0f} s" + "".join(f"\n  {p}" for p in found), flush=True)
        failed |= bool(found)
    return 1 if failed and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
