"""Campbell sweep: ``python -m motorjax.sweep CONFIG --rpm START:STOP:STEP [--out DIR]``.

Runs the steady state at every speed START, START+STEP, …, STOP (STOP included;
START = STOP gives one speed) as one vmapped batch sharded over the CPU cores, and
writes ``OUT/campbell.npz`` (arrays ``rpm`` [RPM], ``freq_hz`` [Hz], ``amplitude_db``
[dB re 1 m/s² peak, Hann window], ``ok`` [bool per RPM]) and ``OUT/campbell.png``: both
or neither (a failed run or write removes them; an old pair is removed when it starts).
Progress is printed after each chunk of speeds.

``--workers N`` runs the chunks over a Dask LocalCluster of N worker processes,
``--scheduler ADDRESS`` (or ``$MOTORJAX_SCHEDULER``) on a running Dask cluster
(:mod:`motorjax.scale_out`, docs/guides/scale-out.md); the chunks are saved in ``OUT/chunks``
as they arrive, so a rerun after an interruption skips the chunks already done.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

from motorjax.cli import (UsageError, atomic_write_bytes, atomic_write_npz, output_folder, run,
                          use_all_cpu_cores)
from motorjax.scale_out import SCHEDULER_ENV

OUTPUTS = ("campbell.npz", "campbell.png")


def parse_rpm_range(text: str) -> np.ndarray:
    """'START:STOP:STEP' → speeds including STOP; errors say what was expected."""
    parts = text.split(":")
    if len(parts) != 3:
        raise UsageError(f"--rpm {text!r}: expected START:STOP:STEP, e.g. 6500:10000:50")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise UsageError(f"--rpm {text!r}: START, STOP and STEP must be numbers") from None
    if not all(np.isfinite([start, stop, step])):
        raise UsageError(f"--rpm {text!r}: values must be finite")
    if start <= 0:
        raise UsageError(f"--rpm {text!r}: START must be > 0 RPM")
    if stop < start:
        raise UsageError(f"--rpm {text!r}: STOP must be >= START")
    if step <= 0:
        raise UsageError(f"--rpm {text!r}: STEP must be > 0")
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    rpms = start + step * np.arange(n)
    if not np.isclose(rpms[-1], stop, rtol=0, atol=1e-9 * max(1.0, stop)):
        raise UsageError(f"--rpm {text!r}: STOP - START must be a multiple of STEP")
    rpms[-1] = stop
    return rpms


def _progress(t0: float):
    def report(done: int, total: int) -> None:
        el = time.perf_counter() - t0
        eta = el / done * (total - done)
        print(f"  {done}/{total} speeds, {el:6.1f} s elapsed, ~{eta:5.1f} s left", flush=True)
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.sweep", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", help="motor config (TOML)")
    parser.add_argument("--rpm", required=True, help="START:STOP:STEP in RPM, STOP included")
    parser.add_argument("--out", default="out/sweep", help="output folder (default out/sweep)")
    parser.add_argument("--chunk", type=int, default=None,
                        help="speeds per batch (default: 2 per CPU device, at least 8); over "
                             "Dask, per task")
    parser.add_argument("--workers", type=int, default=None,
                        help="run over a Dask LocalCluster of N single-threaded worker "
                             "processes; each chunk is saved in OUT/chunks as it arrives, "
                             "and a rerun skips the chunks already there")
    parser.add_argument("--scheduler", default=None,
                        help=f"address of a running Dask scheduler (default "
                             f"${SCHEDULER_ENV}): run there, as --workers does locally")
    args = parser.parse_args(argv)
    rpms = parse_rpm_range(args.rpm)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers {args.workers}: expected a whole number ≥ 1")
    over_dask = args.workers is not None or bool(args.scheduler or os.environ.get(SCHEDULER_ENV))

    import jax

    from motorjax.assemble import motor_from_config
    from motorjax.load import load_config
    from motorjax.plots import campbell_png

    cfg = load_config(args.config)
    model = motor_from_config(cfg)
    n_dev = len(jax.local_devices())
    chunk = args.chunk or max(8, 2 * n_dev)
    print(f"motorjax.sweep: {len(rpms)} speeds {rpms[0]:.0f}–{rpms[-1]:.0f} RPM on {n_dev} "
          f"CPU device(s), {model.settings.settle_s + model.settings.record_s:.2f} s "
          "simulated per speed", flush=True)
    t0 = time.perf_counter()
    with output_folder(args.out, OUTPUTS) as out:
        arrays = _spectra(cfg, model, rpms, chunk, out, over_dask, args, t0)
        atomic_write_npz(out / "campbell.npz", arrays)
        atomic_write_bytes(out / "campbell.png", campbell_png(
            arrays["rpm"], arrays["freq_hz"], arrays["amplitude_db"],
            title=f"Campbell diagram, {Path(args.config).name} (accelerometer on the stator)"))
    print(f"wrote {out / 'campbell.npz'} and {out / 'campbell.png'} "
          f"({time.perf_counter() - t0:.1f} s)")
    failed = [float(r) for r, ok in zip(arrays["rpm"], arrays["ok"]) if not ok]
    if failed:
        print(f"error: the run failed (non-finite signal) at RPM {failed}", file=sys.stderr)
        return 1
    return 0


def _spectra(cfg, model, rpms, chunk: int, out: Path, over_dask: bool, args, t0) -> dict:
    """The Campbell arrays, in this process or over Dask (chunks in ``out/chunks``)."""
    from motorjax.simulate import campbell, sweep

    if over_dask:
        from motorjax.scale_out import dask_client, sweep_parameter_sets

        report = _progress(t0)
        with dask_client(args.scheduler, args.workers) as client:
            print(f"  over Dask: {len(client.scheduler_info()['workers'])} worker(s), "
                  f"{chunk} speeds per task, chunks in {out / 'chunks'}; dashboard "
                  f"{client.dashboard_link}", flush=True)
            got = sweep_parameter_sets(cfg, rpms, [{}], out / "chunks", speeds_per_chunk=chunk,
                                       client=client, progress=lambda done, total, key:
                                       report(min(done * chunk, len(rpms)), len(rpms)))
        return {"rpm": got["rpm"], "freq_hz": got["freq_hz"],
                "amplitude_db": got["amplitude_db"][0], "ok": got["ok"][0]}
    result = sweep(model, rpms, chunk_size=chunk, progress=_progress(t0))
    arrays = campbell(result)
    arrays["ok"] = np.asarray(result.ok)
    return arrays


if __name__ == "__main__":
    use_all_cpu_cores()
    sys.exit(run(main))
