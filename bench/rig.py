"""Benchmark: time to produce the default measurement set with the virtual rig.

Run:  python bench/rig.py      (writes to a temporary folder; data/atlas_rig is made by
      python -m motorjax.rig configs/atlas_truth.toml --out data/atlas_rig --seed 0)
"""

import os

os.environ.setdefault("XLA_FLAGS", f"--xla_force_host_platform_device_count={os.cpu_count()}")

import tempfile  # noqa: E402
import time  # noqa: E402

from motorjax.io import write_set  # noqa: E402
from motorjax.rig import measure  # noqa: E402


def main():
    t0 = time.perf_counter()
    marks = []
    mset, _ = measure("configs/atlas_truth.toml", seed=0,
                      progress=lambda msg: marks.append((time.perf_counter() - t0, msg)))
    t_measure = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        t1 = time.perf_counter()
        write_set(d, mset, file_of=lambda r: f"{r.kind}_{r.part}.uff")
        t_write = time.perf_counter() - t1
    hammer = max(t for t, m in marks if m.startswith("hammer"))
    print(f"default data set ({len(mset.records)} records): {t_measure:.0f} s to measure "
          f"(hammer tests done at {hammer:.0f} s, incl. loading; running twin 48 speeds "
          f"{t_measure - hammer:.0f} s), {t_write:.1f} s to write the UFF files")


if __name__ == "__main__":
    main()
