"""The diagnosis on CWRU Bearing Data Center records, against the healthy model.

    python bench/cwru.py FILE.mat [FILE.mat ...] [--fs HZ] --out DIR
        [--normal data/cwru/97.mat] [--config configs/cwru/real.toml]

1. **The healthy model**: the normal record (``--normal``) is imported
   (``python -m motorjax.io import-mat``'s path: its drive-end channel, the speed from its
   RPM variable) and the running-only class of ``--config`` is fitted to it
   (``OUT/healthy``: fit.json and the background.json of
   :mod:`motorjax.fit.running_records`).
2. **Each FILE** is imported alone as the set's fit record, and diagnosed
   (:func:`motorjax.diagnose.diagnose`, one step) from the healthy fit's values with its
   background: the base fit starts at the healthy model, and every candidate of the
   effect library is screened and the best refitted (docs/theory/diagnosis.md).

The drive-end channel is the file's one variable ending in ``_DE_time``, the speed its
one variable ending in ``RPM``; the sampling rate is ``--fs`` (default 48000 Hz, the
CWRU drive-end fault records'), never the file's name or number. One JSON line per file
goes to stdout and to ``OUT/results.jsonl``: file, verdict, the named effect's fitted
size (its defect depth [m] against the seeded 0.007 in = 0.178 mm spall's diameter),
the first three of the ranking, the lines that carry the gap (the five largest shares
of the fit record) before and after the best-ranked refit (the named effect's, when
one is named), and the diagnosis' seconds. Each file's diagnosis keeps its state and diagnosis.json in ``OUT/<stem>/``;
a finished one is not run again, and an interrupted one resumes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from motorjax.cli import atomic_write_bytes  # noqa: E402
from motorjax.io import FIT, read_set  # noqa: E402
from motorjax.io.mat import mat_variables  # noqa: E402

SEEDED_SPALL_M = 0.007 * 0.0254        # the CWRU faults of this size: 0.178 mm diameter
SENSOR = "DE accelerometer"


def drive_end_variables(path) -> tuple[str, str]:
    """(the ``*_DE_time`` variable, the ``*RPM`` variable) of a CWRU file: one of each."""
    names = sorted(mat_variables(path))
    de = [n for n in names if n.endswith("_DE_time")]
    rpm = [n for n in names if n.endswith("RPM")]
    if len(de) != 1 or len(rpm) != 1:
        raise SystemExit(f"{path}: expected one *_DE_time and one *RPM variable, found "
                         f"{names}")
    return de[0], rpm[0]


def import_record(path, cfg, fs_hz: float, out_dir: Path):
    """The measurement set of a CWRU file's drive-end channel alone, role fit, written by
    ``python -m motorjax.io import-mat`` (unit g, the speed from the file)."""
    from motorjax.io.__main__ import main as io_main

    if not (out_dir / "manifest.toml").exists():
        var, rpm_var = drive_end_variables(path)
        code = io_main(["import-mat", str(path), "--var", var, "--fs", repr(fs_hz), "--unit",
                        "g", "--rpm-var", rpm_var, "--config", str(cfg.source), "--sensor",
                        SENSOR, "--role", FIT, "--out", str(out_dir), "--id", Path(path).stem])
        if code:
            raise SystemExit(code)
    return read_set(out_dir)


def healthy_model(cfg, normal, fs_hz: float, out: Path) -> dict:
    """The fit of the class to the normal record: (fit.json, background.json path)."""
    from motorjax.fit.__main__ import main as fit_main

    folder = out / "healthy"
    if not (folder / "fit.json").exists():
        import_record(normal, cfg, fs_hz, out / "sets" / "normal")
        fit_main([str(cfg.source), "--data", str(out / "sets" / "normal"), "--out",
                  str(folder), "--resume"])
    return json.loads((folder / "fit.json").read_text()), folder / "background.json"


def against_healthy(cfg, fitted: dict, background: Path):
    """``cfg`` with the healthy fit's values as its start and its background."""
    settings = dataclasses.replace(cfg.fit, initial={
        **cfg.fit.initial, **{n: p["value"] for n, p in fitted["parameters"].items()}})
    return dataclasses.replace(cfg, fit=settings, measurement=dataclasses.replace(
        cfg.measurement, background_file=str(background)))


def gap_lines(located: list, n: int = 5) -> list:
    """The ``n`` largest shares of the fit record's gap (its localisation)."""
    return [{"feature": f["feature"], "share": round(f["share"], 4), "gap": f.get("gap"),
             "unit": f.get("unit")} for f in located if f.get("role") == FIT][:n]


def gap_lines_after(cfg, data, state, effect: str) -> list:
    """:func:`gap_lines` at the named effect's refit (its values from the diagnosis'
    state): the localisation after."""
    from motorjax.diagnose.gap import blocks
    from motorjax.diagnose.job import with_selected
    from motorjax.diagnose.localize import localize
    from motorjax.fit.model import FitModel

    values = state.refits[effect]["values"]
    fm = FitModel.from_config(with_selected(cfg, effect, values))
    return gap_lines(localize(blocks(fm, data, values, FIT, cfg.fit.frf_averages),
                              fm.features))


def summary(path, result: dict, after: list | None) -> dict:
    """The JSON line of one file (module docstring); ``after``: the gap's lines at the
    best-ranked refit."""
    verdict = result["verdict"]
    named = next((r for r in result["ranking"] if r["effect"] == verdict), None)
    size = None
    if named and named["parameters"]:
        size = {k: v for k, v in named["parameters"].items() if k.endswith("depth_m")}
    return {"file": str(path), "verdict": verdict, "fitted_size_m": size,
            "seeded_spall_m": SEEDED_SPALL_M,
            "top3": [{"effect": r["effect"], "delta_qbic": r["delta_qbic"],
                      "screen_score": r["screen_score"],
                      "profile_decrease": r["profile_decrease"]}
                     for r in result["ranking"][:3]],
            "gap_lines": gap_lines(result["localization"]),
            "gap_lines_after": after and {"refit": result["ranking"][0]["effect"],
                                          "lines": after},
            "seconds": round(result["seconds"], 1)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", help="CWRU MAT files")
    parser.add_argument("--fs", type=float, default=48000.0, help="sampling rate [Hz]")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--normal", default=str(ROOT / "data/cwru/97.mat"),
                        help="the normal record the healthy model is fitted to")
    parser.add_argument("--config", default=str(ROOT / "configs/cwru/real.toml"))
    args = parser.parse_args(argv)

    from motorjax.diagnose import diagnose
    from motorjax.diagnose.state import DiagnosisState
    from motorjax.load import load_config

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = load_config(args.config)
    fitted, bg = healthy_model(cfg, args.normal, args.fs, out)
    cfg = against_healthy(cfg, fitted, bg)
    for path in args.files:
        stem = Path(path).stem
        data = import_record(path, cfg, args.fs, out / "sets" / stem)
        done = out / stem / "diagnosis.json"
        if done.exists():
            result = json.loads(done.read_text())
        else:
            result = diagnose(cfg, data, out_dir=out / stem, resume=True, steps=1,
                              progress=lambda m, s=stem: print(f"[{s}] {m}", file=sys.stderr,
                                                                flush=True))
            atomic_write_bytes(done, json.dumps(result, indent=1, default=float).encode())
        state = DiagnosisState.read(out / stem)
        best = next((r["effect"] for r in result["ranking"] if r["delta_qbic"] is not None),
                    None)
        after = gap_lines_after(cfg, data, state, best) if best else None
        line = summary(path, result, after)
        with open(out / "results.jsonl", "a") as f:
            f.write(json.dumps(line) + "\n")
        print(json.dumps(line), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
