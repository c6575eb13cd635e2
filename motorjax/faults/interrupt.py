"""Jobs killed with SIGKILL at seeded moments, resumed, and compared with an unbroken run.

A job is a command line (``python -m motorjax.fit …`` or ``python -m motorjax.diagnose
…``) with an output folder, the names of its outputs and the one it writes last
(``fit.json``, ``diagnosis.json``: the mark of a finished run). :func:`kill_and_resume`
starts it, kills it after a given time, checks that the folder does not look finished
(:func:`looks_complete`), runs it again with ``--resume`` and returns the resumed
result; :func:`differences` compares two results number by number. A kill time drawn
over the unbroken run's wall time lands where intended only if the killed run compiles
as the unbroken one did, so every run here goes without a persistent compilation cache
(:func:`uncached_environment`): one the unbroken run filled would let the killed run skip
those compiles and finish first.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

NOT_RESULTS = ("seconds", "elapsed_s", "wall_s", "evaluations", "jacobians")
"""Fields that are not results, not compared: wall-clock times, and the counts of
residual and Jacobian evaluations (a resumed job evaluates both once more, at its
checkpoint)."""


@dataclass(frozen=True)
class Job:
    """A command line writing ``outputs`` into the folder after ``--out``; ``last``: the
    output written last, which marks a finished run."""

    args: tuple[str, ...]
    outputs: tuple[str, ...]
    last: str
    cpu: int | None = None            # pin to this core (taskset), None: not pinned

    def command(self, out: Path, resume: bool) -> list[str]:
        cmd = [sys.executable, "-m", *self.args, "--out", str(out)]
        cmd += ["--resume"] if resume else []
        return (["taskset", "-c", str(self.cpu)] if self.cpu is not None else []) + cmd


def uncached_environment() -> dict[str, str]:
    """This process's environment without ``JAX_COMPILATION_CACHE_DIR`` (module docstring)."""
    return {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}


def run(job: Job, out: Path, *, resume: bool = False, log=None) -> float:
    """Run ``job`` to its end; its wall time [s]. A failure raises with its stderr."""
    t0 = time.perf_counter()
    done = subprocess.run(job.command(out, resume), capture_output=True, text=True,
                          env=uncached_environment())
    if done.returncode not in (0, 1):            # 1: finished without converging
        raise RuntimeError(f"{' '.join(job.args)} exited {done.returncode}: "
                           f"{done.stderr.strip()[-2000:]}")
    if log is not None:
        log(f"  ran to the end in {time.perf_counter() - t0:.1f} s")
    return time.perf_counter() - t0


def looks_complete(job: Job, out: Path) -> bool:
    """Whether the folder holds the job's last output, and then every output, parsed."""
    if not (out / job.last).exists():
        return False
    missing = [n for n in job.outputs if not (out / n).exists()]
    if missing:
        raise AssertionError(f"{out / job.last} exists but {missing} do not: the folder looks "
                             "complete when it is not")
    json.loads((out / job.last).read_text())
    return True


def kill_and_resume(job: Job, out: Path, after_s: float, log=None) -> dict:
    """Start ``job``, SIGKILL it ``after_s`` seconds in, check the folder, resume it to
    the end; {"killed_at_s", "finished_before_kill", "complete_after_kill",
    "resumed_s", "result"}. A job whose folder looks complete when the kill lands had
    made its last write and was only exiting (its interpreter's and XLA's teardown
    takes seconds): it counts as finished before the kill, which then tested nothing.
    Its result is still returned, to be compared with an unbroken run's."""
    proc = subprocess.Popen(job.command(out, False), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=uncached_environment())
    try:
        proc.wait(timeout=after_s)
        finished = True
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        finished = False
    complete = looks_complete(job, out)
    finished = finished or complete
    resumed_s = run(job, out, resume=True)
    if log is not None:
        log(f"  killed at {after_s:.1f} s{' (had finished)' if finished else ''}, resumed in "
            f"{resumed_s:.1f} s")
    return {"killed_at_s": after_s, "finished_before_kill": finished,
            "complete_after_kill": complete, "resumed_s": resumed_s,
            "result": json.loads((out / job.last).read_text())}


def differences(a, b, rtol: float, path: str = "") -> list[str]:
    """Where the JSON values ``a`` and ``b`` differ: numbers by more than ``rtol``
    (relative), anything else at all; :data:`NOT_RESULTS` skipped."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [f"{path}: keys {sorted(set(a) ^ set(b))}"]
        return [d for k in a if k not in NOT_RESULTS
                for d in differences(a[k], b[k], rtol, f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} vs {len(b)} items"]
        return [d for i, (x, y) in enumerate(zip(a, b))
                for d in differences(x, y, rtol, f"{path}[{i}]")]
    if isinstance(a, float) or isinstance(b, float):
        if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
            return [] if a == b else [f"{path}: {a!r} vs {b!r}"]
        if math.isnan(a) and math.isnan(b):
            return []
        scale = max(abs(a), abs(b))
        return [] if abs(a - b) <= rtol * scale else [f"{path}: {a!r} vs {b!r}"]
    return [] if a == b else [f"{path}: {a!r} vs {b!r}"]


FIT_OUTPUTS = ("fit.json", "report.md", "frf_overlay.png")
DIAGNOSE_OUTPUTS = ("diagnosis.json", "report.md", "residual_map.png", "ranking.png")
CANDIDATES = "sensor_mass,joint_compliance"


def small_set(source: Path, folder: Path, parts) -> Path:
    """The FRF and coherence records of ``parts`` in the set ``source``, written as a
    set in ``folder``."""
    from motorjax.io import MeasurementSet, read_set, write_set

    full = read_set(source)
    keep = tuple(r for r in full.records if r.kind in ("frf", "coherence") and r.part in parts)
    write_set(folder, MeasurementSet(f"{full.name}, {'+'.join(parts)} FRFs", keep, full.nodes,
                                     full.synthetic, full.description,
                                     full.exponential_window_s))
    return folder


def job_config(folder: Path, base: Path, data: Path, free) -> Path:
    """``base`` with a [fit] of ``free`` on ``data`` and 6 iterations per start."""
    path = folder / "job.toml"
    names = ", ".join(f'"{n}"' for n in free)
    path.write_text(f'base = "{base}"\n[fit]\ndata_dir = "{data}"\nfree = [{names}]\n'
                    "max_iterations = 6\n")
    return path


def example_jobs(work: Path, source: Path, base: Path, cpu=None) -> dict[str, Job]:
    """Two small jobs: the fit of the KT cover's moduli and damping to the covers' FRFs
    of ``source`` (about 30 s on one core), and the diagnosis of ``base``'s model class
    on the covers' and the assembly's FRFs over two candidates (about 2 minutes)."""
    covers = small_set(source, work / "covers", ("KT", "KTA"))
    with_assembly = small_set(source, work / "with_assembly", ("KT", "KTA", "assembly"))
    fit_cfg = job_config(work / "covers", base, covers,
                         ("kt_modulus_pa", "kt_skirt_modulus_pa", "damping_ratio"))
    diag_cfg = job_config(work / "with_assembly", base, with_assembly,
                          ("kt_modulus_pa", "kta_modulus_pa", "damping_ratio"))
    return {"fit": Job(("motorjax.fit", str(fit_cfg)), FIT_OUTPUTS, "fit.json", cpu),
            "diagnose": Job(("motorjax.diagnose", str(diag_cfg), "--candidates", CANDIDATES,
                             "--steps", "1"), DIAGNOSE_OUTPUTS, "diagnosis.json", cpu)}
