"""``python -m motorjax.rig TRUTH_CONFIG --out DIR [--seed N]``: the virtual test rig.

Measures the twin of TRUTH_CONFIG (see :mod:`motorjax.rig`) and writes a measurement
set to DIR (manifest.toml + UFF files), plus the measured run-up Campbell diagram
(``campbell.npz``: rpm, freq_hz, amplitude_db; ``campbell.png``). The same seed gives
identical files. Nothing is written if the twin fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from motorjax.cli import (atomic_write_bytes, atomic_write_npz, elapsed_logger, run,
                          use_all_cpu_cores)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.rig", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("truth_config", help="truth TOML (e.g. configs/atlas_truth.toml)")
    parser.add_argument("--out", required=True, help="output folder of the measurement set")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random part")
    args = parser.parse_args(argv)
    from motorjax.io.manifest import write_set
    from motorjax.plots import campbell_png
    from motorjax.rig import measure

    log = elapsed_logger()
    mset, campbell = measure(args.truth_config, seed=args.seed, progress=log)
    out = Path(args.out)
    write_set(out, mset, file_of=lambda r: f"{r.kind}_{r.part}.uff")
    if campbell["rpm"].size:             # a motor without [operating] runup_rpm has none
        atomic_write_npz(out / "campbell.npz", campbell)
        atomic_write_bytes(out / "campbell.png", campbell_png(
            campbell["rpm"], campbell["freq_hz"], campbell["amplitude_db"],
            title="Measured run-up (virtual rig), accelerometer"))
    log(f"wrote {len(mset.records)} records to {out}")
    return 0


if __name__ == "__main__":
    use_all_cpu_cores()                  # the twin's sweep is sharded over the cores
    sys.exit(run(main))
