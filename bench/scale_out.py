"""Benchmark: a tolerance sweep over Dask, 1 worker against 2, and in-process.

Run:  python bench/scale_out.py [--sets 4] [--speeds 8]

The job: ``--sets`` motors (the default one with the armature modulus and the unbalance
drawn ±20 % and ±50 %, seeded) × ``--speeds`` speeds 6500–10000 RPM, one chunk per motor
(its speeds vmapped), through :func:`motorjax.scale_out.sweep_parameter_sets`. Timed side
by side in one session: in this process (no Dask), a LocalCluster of 1 worker, and of 2
workers (each single-threaded, motorjax.scale_out.WORKER_ENV). Each run starts from an
empty folder, so every worker pays its compile once. The results must be equal.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import motorjax as mj
from motorjax.scale_out import dask_client, sweep_parameter_sets


def parameter_sets(n: int, seed: int = 0) -> list[dict]:
    rng = np.random.default_rng(seed)
    return [{"armature_modulus_pa": 6.4e9 * rng.uniform(0.8, 1.2),
             "unbalance_kg_m": 1.3e-5 * rng.uniform(0.5, 1.5)} for _ in range(n)]


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sets", type=int, default=4)
    parser.add_argument("--speeds", type=int, default=8)
    args = parser.parse_args()
    cfg = mj.atlas_config()
    rpms = np.linspace(6500.0, 10000.0, args.speeds)
    sets = parameter_sets(args.sets)
    results, seconds = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, workers in (("in-process", None), ("1 worker", 1), ("2 workers", 2)):
            out = Path(tmp) / label.replace(" ", "_")
            client = dask_client(n_workers=workers) if workers else None
            t0 = time.perf_counter()
            results[label] = sweep_parameter_sets(cfg, rpms, sets, out,
                                                  speeds_per_chunk=args.speeds, client=client)
            seconds[label] = time.perf_counter() - t0
            if client is not None:
                client.close()
                client.cluster.close()
            print(f"{label:10s} {seconds[label]:7.1f} s", flush=True)
    same = np.array_equal(results["1 worker"]["amplitude_db"],
                          results["2 workers"]["amplitude_db"])
    diff = float(np.max(np.abs(results["in-process"]["amplitude_db"]
                               - results["2 workers"]["amplitude_db"])))
    print(f"{args.sets} motors × {args.speeds} speeds: speed-up 1 → 2 workers "
          f"{seconds['1 worker'] / seconds['2 workers']:.2f}×; 2 workers against in-process "
          f"{seconds['in-process'] / seconds['2 workers']:.2f}×")
    print(f"1 and 2 workers bit-identical: {same}; in-process (default XLA threads) against "
          f"the workers (one thread): max |Δ| {diff:.2e} dB")


if __name__ == "__main__":
    main()
