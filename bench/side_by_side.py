"""Benchmark: JAX processes side by side on a small machine, pinned or not.

Run:  python bench/side_by_side.py

The work is the components stage's grid search on the stator (289 vmapped FRF costs of
the main job's model class, motorjax.fit.search.grid_costs), timed in a child process:
(a) alone; (b) two children at once, unpinned; (c) two at once, each started on its own
core (its affinity set before it starts, as ``taskset -c I`` does, so that every thread
pool it creates is sized to one core); (d) two at once, each pinning its main thread
after its imports (numpy's BLAS pool, started at import, keeps two threads; this is
what a pytest-xdist worker could do from a conftest, where numpy is already loaded).
Reported: each run's seconds and the ratios to (a).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

CHILD = "--child"
TIMEOUT_S = 600.0          # a child still running then is reported as inf


def child(pin: int | None) -> None:
    import numpy as np
    if pin is not None:                  # after numpy's import, before JAX's backend
        cores = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cores[pin % len(cores)]})

    import motorjax as mj
    from motorjax.fit.job import frf_pairs, frf_stage_residual, jvals
    from motorjax.fit.model import FitModel
    from motorjax.fit.search import grid_costs, part_grid
    from motorjax.io import FIT, read_set
    from motorjax.parameters import internal_values

    cfg, data = mj.load_config("configs/atlas_fit.toml"), read_set("data/atlas_rig")
    fm = FitModel.from_config(cfg)
    values = {**fm.initial_values(), **cfg.fit.initial}
    free = ["armature_modulus_pa", "steel_modulus_pa", "damping_ratio"]
    residual = frf_stage_residual(fm, frf_pairs(data, ("stator",), FIT), free,
                                  jvals({k: v for k, v in values.items() if k not in free}),
                                  cfg.fit.frf_averages, data.exponential_window_s)
    grid = part_grid(free, [0, 1], np.asarray(internal_values(free, values)), values)
    grid_costs(residual, grid[:64])                        # compile outside the timing
    t0 = time.perf_counter()
    grid_costs(residual, grid)
    print(json.dumps({"seconds": time.perf_counter() - t0}))


def timed(pins: list, started_on=None) -> list[dict]:
    """Children side by side; ``pins``: the core each pins itself to, or "none";
    ``started_on``: each one's core from the start (None: the parent's mask)."""
    starts = started_on or [None] * len(pins)
    procs = [subprocess.Popen([sys.executable, __file__, CHILD, str(p)], text=True,
                              stdout=subprocess.PIPE, preexec_fn=None if c is None else
                              (lambda c=c: os.sched_setaffinity(0, {c})))
             for p, c in zip(pins, starts)]
    out = []
    for p in procs:
        try:
            out.append(json.loads(p.communicate(timeout=TIMEOUT_S)[0].strip().splitlines()[-1]))
        except subprocess.TimeoutExpired:
            p.kill()
            out.append({"seconds": float("inf")})
    return out


def main() -> None:
    alone = timed(["none"])[0]["seconds"]
    rows = [("alone", [alone]),
            ("2 side by side, unpinned", [r["seconds"] for r in timed(["none", "none"])]),
            ("2 side by side, each started on its core", [r["seconds"] for r in timed(
                ["none", "none"], started_on=sorted(os.sched_getaffinity(0))[:2])]),
            ("2 side by side, each pinning itself after its imports",
             [r["seconds"] for r in timed([0, 1])])]
    print(f"cores: {sorted(os.sched_getaffinity(0))}")
    print("| run | seconds (each process) | × alone |\n|---|---|---|")
    for name, secs in rows:
        print(f"| {name} | {', '.join(f'{s:.1f}' if s < TIMEOUT_S else f'> {TIMEOUT_S:.0f}' for s in secs)} | "
              f"{', '.join(f'{s / alone:.2f}' for s in secs)} |")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == CHILD:
        child(None if sys.argv[2] == "none" else int(sys.argv[2]))
    else:
        main()
