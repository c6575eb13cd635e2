"""Benchmark: does the main job recover truths it was not developed on?

Run:  python bench/fit_recovery.py [--cases 12] [--shard I/N] [--summary-only]
      (N shards side by side: start each on its own core, taskset -c I; bench/side_by_side.py of commit 37e43df)
      python bench/fit_recovery.py --workers N | --scheduler ADDRESS   (one case per Dask
      task; docs/guides/scale-out.md)

For each case k, a truth is drawn (seed stream :data:`TRUTH_STREAM`) within the declared
prior ranges about configs/atlas.toml's values:
- each free modulus ×U(0.75, 1.25) (inside the parameter's bounds);
- the modal damping U(0.01, 0.04) (the rig scatters it per mode, σ = 20 %, seed k);
- the unbalance and the five EM amplitudes ×10^U(log 0.5, log 2);
- the joint compliances log-uniform in [1e-13, 1e-12] m³/N (screwed Al–steel joints,
  1e12–1e13 N/m³, Mayer & Gaul 2007), the lamination loss factor U(0.01, 0.1)
  (Wang & Lai 1999);
on top of the higher-fidelity truth configs/atlas_truth.toml (150 modes, seat
compliance), with every nuisance quantity drawn per case from its law
(:data:`NUISANCE`, docs/theory/rig.md): the EM phases (the case's own seed; the model keeps
its own), the EM amplitude scatter, the damping seed and scatter, the part densities,
the lamination shear modulus, the suspension and the screws' modulus (on reductions
enriched over it, :data:`TRUTH_REDUCTION`). The rig measures it with noise seed k
(no run-up: the job does not use it). Then:
1. the main job, configs/atlas_fit.toml as shipped: the same default start for every case;
2. the floor: the same job started at the case's truth, without the start search. What
   it misses is model-form error, not a wrong minimum; it is reported beside each case
   as the model-form share of its error, never used as a limit.
A case succeeds when every identifiable parameter meets its tolerance (:data:`TOLERANCE`:
moduli 3 %, damping 20 %, unbalance 5 %, EM amplitudes 10 %, joint compliances 25 %)
and the assembly's cross FRF ends within 1 dB rms (:data:`CROSS_FRF_DB`). Beside the success
rate, per parameter, the share of cases whose fit's own 2σ lies within the tolerance
(:func:`determined_to_tolerance`: the data determine it that well) and the success
rate among those; beside the order lines' error, the floor's. Reported per
case, beside it: the order lines' rms error on the fit and held-out spectra (target
1.5 dB, :data:`ORDER_RMS_DB`), each parameter's error and its floor, converged, the cost over the noise level,
time, and whether the truth lies within ±2σ. The fitted damping is judged against what
it stands for with damping per mode: the truth's mean ζ over the modes visible in the
fit records that no measured mode pairs with (:func:`unpaired_damping_truth`); its
error against the mean over all modes below 3.2 kHz is kept beside it. Beside the two issue-39 targets, what the
data allow: the cross FRF metric the model reads at the truth's values (a target below
it is out of any fit's reach), and each joint's 2σ (relative), since a split the data
do not determine cannot be recovered to 25 %. One JSON file per case in
bench/results/fit_recovery/ (committed: the benchmark resumes where it stopped, in a
later checkout too; a case file of another method commit, :func:`is_current`, runs again);
the rig data in bench/out/fit_recovery/ (not committed).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import time
from pathlib import Path

import numpy as np

import motorjax as mj
from motorjax.cli import atomic_write_bytes
from motorjax.fit.job import (RUNNING_RPM, RunningTarget, damping_from_json, fit, frf_pairs,
                              jvals, metrics, spectrum_record)
from motorjax.fit.mode_damping import record_dofs, unpaired_visible
from motorjax.fit.model import FitModel
from motorjax.assemble import RK4_STABILITY_LIMIT
from motorjax.flexbody.housing import modal_damping
from motorjax.io import FIT, HAMMER_PARTS, read_set, write_set
from motorjax.parameters import MODULI, PARAMETERS
from motorjax.rig import RigSettings, mean_damping, measure

ORDERS = mj.atlas_config().excitation.orders
AMPLITUDES = tuple(f"{o.name}_n" for o in ORDERS)      # the EM amplitude parameters
JOINTS = ("joint_compliance.kt_compliance_m3_per_n", "joint_compliance.kta_compliance_m3_per_n")
DENSITIES = ("kt_density_scale", "kta_density_scale", "stator_density_scale")
NUISANCE = {   # drawn per case (draw_nuisance); the laws and their sources are in docs/theory/rig.md
    "excitation.phase_seed": "its own draw: uniform phases per armature and order",
    "excitation.amplitude_scatter": "U(0.01, 0.05)",
    "flexbody.damping_seed": "the case number", "flexbody.damping_scatter": "U(0.1, 0.3)",
    **{f"flexbody.{d}": "N(1, 0.01)" for d in DENSITIES},
    "flexbody.lamination_shear_modulus_pa": "nominal x N(1, 0.05)",
    "housing.suspension_hz": "nominal x U(0.8, 1.2)",
    "flexbody.screw_modulus_pa": "U(150, 230) GPa, its declared range, on TRUTH_REDUCTION",
}
NUISANCE_FLEXBODY = tuple(n.removeprefix("flexbody.") for n in NUISANCE if n.startswith("flexbody."))
LOSS = "lamination_damping.loss_factor"
# the truths' seed stream, [*TRUTH_STREAM, k] for case k: one that no earlier version of
# this benchmark drew from ([2026, k]), so that the job was not developed on its truths
TRUTH_STREAM = (2026, 43, 1)
# issue 5's tolerances (docs/results/updating.md) and issue 39's for the joints
TOLERANCE = {**{m: 0.03 for m in MODULI}, "damping_ratio": 0.20, "unbalance_kg_m": 0.05,
             **{k: 0.10 for k in AMPLITUDES}, **{j: 0.25 for j in JOINTS}}
CROSS_FRF = "fit FRF rms dB: frf/assembly/accelerometer:y/KT hammer:z"
CROSS_FRF_DB = 1.0            # issue 39: the assembly's cross FRF after the fit
ORDER_RMS_DB = 1.5            # issue 43: the order lines on the fit and held-out spectra
ROOT = Path(__file__).resolve().parents[1]
# the truths' reductions: the shipped ones, with the assembly and the housing enriched over
# the screws' modulus as well (data/README.md), so that a truth's screws move off nominal
# while the model's reduction declares no range for them
TRUTH_REDUCTION = ROOT / "data" / "housing_truth"
METHOD_PATHS = ("motorjax", "configs", "data/housing", "data/housing_truth",
                "bench/fit_recovery.py")                   # what the cases measure,
# but for library code this script never imports (tests/test_architecture.py checks it):
# the diagnosis, and the truth mechanisms of the diagnosis benchmark's family
METHOD_EXCLUDED = ("motorjax/diagnose", "motorjax/truths")


def draw_nuisance(rng, k: int, base_cfg) -> dict:
    """Case k's nuisance quantities, each from its declared law (:data:`NUISANCE`):
    {"flexbody": {...}, "excitation": {...}, "suspension_hz": float}."""
    fb = {"damping_seed": k, "damping_scatter": float(rng.uniform(0.1, 0.3)),
          "lamination_shear_modulus_pa": float(base_cfg.flexbody.lamination_shear_modulus_pa
                                               * rng.normal(1.0, 0.05))}
    fb.update({f: float(rng.normal(1.0, 0.01)) for f in DENSITIES})
    out = {"flexbody": fb,
           "excitation": {"phase_seed": int(rng.integers(1, 2**31 - 1)),
                          "amplitude_scatter": float(rng.uniform(0.01, 0.05))},
           "suspension_hz": float(base_cfg.housing.suspension_hz * rng.uniform(0.8, 1.2))}
    screw = PARAMETERS["screw_modulus_pa"]
    fb.update(screw_modulus_pa=float(rng.uniform(screw.lo, screw.hi)),
              reduced_model_dir=str(TRUTH_REDUCTION))
    return out


def with_nuisance(cfg, nuisance: dict):
    """``cfg`` with a case's nuisance quantities (:func:`draw_nuisance`'s dict)."""
    return dataclasses.replace(
        cfg, flexbody=dataclasses.replace(cfg.flexbody, **nuisance["flexbody"]),
        excitation=dataclasses.replace(cfg.excitation, **nuisance["excitation"]),
        housing=dataclasses.replace(cfg.housing, suspension_hz=nuisance["suspension_hz"]))


def with_stable_step(cfg):
    """``cfg`` with its RK4 step doubled from the config's until it resolves the truth's
    stiffest kept housing mode, ω_max Δt ≤ 2√2 (:data:`motorjax.assemble.RK4_STABILITY_LIMIT`),
    and the output decimation doubled with it, so that the accelerometer keeps its rate:
    drawn parts up to 25 % stiffer lift the truth's 150th mode over the shipped step's
    58 kHz. ω_max is the assembled motor's (its effects applied), read off a model built
    at a step 16 times finer, where the stability check cannot stop the build."""
    sim, factor = cfg.simulation, 1
    fine = dataclasses.replace(cfg, simulation=dataclasses.replace(sim, step_hz=16 * sim.step_hz))
    w_max = float(np.max(np.asarray(mj.motor_from_config(fine).housing.omega)))
    while w_max / (sim.step_hz * factor) > RK4_STABILITY_LIMIT:
        factor *= 2
    if factor == 1:
        return cfg
    return dataclasses.replace(cfg, simulation=dataclasses.replace(
        sim, step_hz=sim.step_hz * factor, output_decimation=sim.output_decimation * factor))


def draw_truth(k: int, base_cfg, truth_cfg):
    """Case k's truth config and its parameter values (module docstring)."""
    rng = np.random.default_rng([*TRUTH_STREAM, k])
    nuisance = draw_nuisance(np.random.default_rng([2026, 43, k]), k, base_cfg)
    fb = {"damping_ratio": float(rng.uniform(0.01, 0.04))}
    values = {}
    for name in MODULI:
        if name in ("lamination_shear_modulus_pa", "screw_modulus_pa"):
            continue
        p = PARAMETERS[name]
        v = getattr(base_cfg.flexbody, name) * rng.uniform(0.75, 1.25)
        fb[name] = values[name] = float(np.clip(v, p.lo * 1.02, p.hi / 1.02))
    factor = lambda: float(10 ** rng.uniform(np.log10(0.5), np.log10(2.0)))
    orders = tuple(dataclasses.replace(o, amplitude_n=o.amplitude_n * factor())
                   for o in base_cfg.excitation.orders)
    unb = dataclasses.replace(truth_cfg.unbalance, mass_kg=base_cfg.unbalance.mass_kg * factor())
    joints = {f: float(10 ** rng.uniform(-13, -12)) for f in
              ("kt_compliance_m3_per_n", "kta_compliance_m3_per_n")}
    loss = float(rng.uniform(0.01, 0.1))
    effects = dict(truth_cfg.effects)
    effects["joint_compliance"] = dataclasses.replace(effects["joint_compliance"], **joints)
    effects["lamination_damping"] = dataclasses.replace(effects["lamination_damping"],
                                                        loss_factor=loss)
    cfg = with_nuisance(truth_cfg, nuisance)
    cfg = dataclasses.replace(
        cfg, flexbody=dataclasses.replace(cfg.flexbody, **fb),
        excitation=dataclasses.replace(cfg.excitation, orders=orders),
        unbalance=unb, effects=effects)
    values.update({f"{o.name}_n": o.amplitude_n for o in orders})
    values["unbalance_kg_m"] = unb.mass_kg * unb.radius_m
    values.update({f"joint_compliance.{f}": v for f, v in joints.items()})
    values[LOSS] = loss
    values["damping_ratio"] = mean_damping(cfg)
    return cfg, values


def identifiable(data) -> list[str]:
    """The parameters with a tolerance the data can meet: the moduli, damping and
    unbalance, and the EM amplitudes of orders 10 dB above the S1 noise floor."""
    target = RunningTarget.from_record(spectrum_record(data, RUNNING_RPM, FIT))
    floor = 10 * np.log10(target.floor_power) + 10.0
    out = [n for n in TOLERANCE if n not in AMPLITUDES]
    for o in ORDERS:
        if target.features.get(f"order {int(o.shaft_order)}X", -np.inf) > floor:
            out.append(f"{o.name}_n")
    return out


def errors(result, truth: dict) -> dict:
    return {n: p["value"] / truth[n] - 1.0 for n, p in result.parameters.items() if n in truth}


def within_2sigma(result, truth: dict, key: str = "std") -> dict:
    """Whether the truth lies within ±2σ, σ the job's std (``key="std_noise"``: its noise
    part alone); None where the job gives no std."""
    return {n: (abs(p["value"] - truth[n]) <= 2 * p[key]) if p[key] else None
            for n, p in result.parameters.items() if n in truth}


def method_commit() -> str:
    """The last commit that changed the method (:data:`METHOD_PATHS` but
    :data:`METHOD_EXCLUDED`): each case file
    names it, so a case measured under another method runs again. A SystemExit while
    those paths hold uncommitted changes, which no commit would name."""
    def git(*a):
        return subprocess.run(["git", *a], capture_output=True, text=True, check=True,
                              cwd=ROOT).stdout.strip()
    paths = [*METHOD_PATHS, *(f":(exclude){p}" for p in METHOD_EXCLUDED)]
    dirty = git("status", "--porcelain", "--", *paths)
    if dirty:
        raise SystemExit(f"fit_recovery: uncommitted changes to the method:\n{dirty}")
    return git("log", "-1", "--format=%H", "--", *paths)


def is_current(case: dict, method: str) -> bool:
    """Whether a case file was written from this truth stream under the method of
    commit ``method`` (:func:`method_commit`)."""
    return case.get("truth_stream") == list(TRUTH_STREAM) and case.get("method_commit") == method


def truth_reads(fm: FitModel, result, truth: dict, data, averages: int) -> float:
    """The cross FRF metric of the model ``fm`` (with the fit's measured modes) at the
    truth's values: what a fit that found the truth would read on these data (noise and
    the acquisition chain's bias, and the model-form error left at the truth)."""
    values = {n: truth[n] for n in result.parameters if n in truth}
    return float(metrics(fm, jvals(values), data, averages)[CROSS_FRF])


def unpaired_damping_truth(fm: FitModel, result, truth_cfg, data) -> float | None:
    """The truth's mean ζ_i (before the effects' added damping) over the modes the fitted
    ζ acts on at the fit's end: per fit FRF record, the modes visible in it and paired
    with no measured mode (:func:`motorjax.fit.mode_damping.unpaired_visible`). Modes
    are matched by index, the model and the truth sharing the reduced model; None where
    every visible mode is paired."""
    values = jvals({n: p["value"] for n, p in result.parameters.items()})
    zeta = {}
    for rec, _ in frf_pairs(data, HAMMER_PARTS, FIT):
        body = fm.part_body(rec.part, values, rec.response[0])
        truth = np.asarray(modal_damping(truth_cfg.flexbody, body.n_modes - body.n_rigid,
                                         rec.part))
        for i in unpaired_visible(body, fm.damping.get(rec.part), [record_dofs(rec)]):
            zeta[(rec.part, i)] = float(truth[i - body.n_rigid])
    return float(np.mean(list(zeta.values()))) if zeta else None


def run_case(k: int, out: Path, scratch: Path, cfg_fit, base_cfg, truth_cfg, log,
             method: str) -> dict:
    path = out / f"case_{k:02d}.json"
    if path.exists():
        done = json.loads(path.read_text())
        if is_current(done, method):
            return done
    cfg, truth = draw_truth(k, base_cfg, truth_cfg)
    cfg = with_stable_step(cfg)
    for f in ("kt_density_scale", "kta_density_scale", "stator_density_scale",
              "lamination_shear_modulus_pa"):
        truth[f] = getattr(cfg.flexbody, f)
    t0 = time.perf_counter()
    mset, _ = measure(cfg, seed=k, settings=RigSettings(runup_rpm=()), progress=lambda m: None)
    write_set(scratch / f"rig_{k:02d}", mset, file_of=lambda r: f"{r.kind}_{r.part}.uff")
    data = read_set(scratch / f"rig_{k:02d}")
    t_rig = time.perf_counter() - t0
    settings = cfg_fit.fit
    runs = {}
    for label, initial, search in (("default", settings.initial, True),
                                   ("floor", {n: truth[n] for n in settings.free if n in truth},
                                    False)):
        t0 = time.perf_counter()
        s = dataclasses.replace(settings, initial=initial)
        res = fit(cfg_fit, data, settings=s, search=search, progress=lambda m: None)
        seconds = time.perf_counter() - t0
        fm = FitModel.from_config(cfg_fit).with_damping(damping_from_json(res.damping))
        unpaired = unpaired_damping_truth(fm, res, cfg, data)
        # the fitted ζ against what it stands for: the unpaired visible modes' truth
        judged = dict(truth, damping_ratio=unpaired if unpaired is not None else np.nan)
        runs[label] = {"values": {n: p["value"] for n, p in res.parameters.items()},
                       "std": {n: p["std"] for n, p in res.parameters.items()},
                       "std_noise": {n: p["std_noise"] for n, p in res.parameters.items()},
                       "errors": errors(res, judged), "within_2sigma": within_2sigma(res, judged),
                       "within_2sigma_noise": within_2sigma(res, judged, "std_noise"),
                       "damping_error_all_modes": res.parameters["damping_ratio"]["value"]
                       / truth["damping_ratio"] - 1.0,
                       "converged": res.converged, "messages": res.messages,
                       "noise_ratio": {st["stage"]: st["noise_ratio"] for st in res.stages},
                       "heldout": {k: v for k, v in res.metrics.items() if k.startswith("heldout")},
                       "order_rms_db": {k: v["after"] for k, v in res.metrics.items()
                                        if k.endswith("order level rms error dB")},
                       "cross_frf_db": res.metrics[CROSS_FRF]["after"],
                       "damping": res.damping,
                       "truth_cross_frf_db": truth_reads(fm, res, truth, data,
                                                         settings.frf_averages),
                       "damping_truth_unpaired": unpaired,
                       "seconds": seconds}
        log(f"case {k} {label}: converged {res.converged}, {runs[label]['seconds']:.0f} s")
    shown = identifiable(data)
    if runs["default"]["damping_truth_unpaired"] is None:   # the fitted ζ acts on no visible mode
        shown.remove("damping_ratio")
    record = {"case": k, "truth_stream": list(TRUTH_STREAM), "method_commit": method,
              "truth": truth,
              "identifiable": shown, "rig_seconds": t_rig,
              "truth_step_hz": cfg.simulation.step_hz,
              "nuisance": {"excitation": {"phase_seed": cfg.excitation.phase_seed,
                                          "amplitude_scatter": cfg.excitation.amplitude_scatter},
                           "flexbody": {f: getattr(cfg.flexbody, f) for f in NUISANCE_FLEXBODY},
                           "suspension_hz": cfg.housing.suspension_hz}, **runs}
    atomic_write_bytes(path, json.dumps(record, indent=1).encode())
    return record


def summarise(cases: list[dict]) -> dict:
    """The success rate against the tolerances, per parameter too, and the 2σ coverage
    (module docstring); the floors beside them."""
    for c in cases:                         # the identifiable parameters that are free
        c["identifiable"] = list(dict.fromkeys(n for n in c["identifiable"]
                                               if n in c["default"]["errors"]))
    names = sorted({n for c in cases for n in c["identifiable"]})
    floor = {n: float(np.max([abs(c["floor"]["errors"][n]) for c in cases
                              if n in c["identifiable"]])) for n in names}
    rows, ok = [], 0
    for c in cases:
        miss = [n for n in c["identifiable"] if abs(c["default"]["errors"][n]) > TOLERANCE[n]]
        if c["default"]["cross_frf_db"] > CROSS_FRF_DB:
            miss.append("cross FRF")
        ok += not miss
        rows.append({"case": c["case"], "miss": miss, "converged": c["default"]["converged"],
                     "false_convergence": bool(miss) and c["default"]["converged"]})
    per_parameter = {n: float(np.mean([abs(c["default"]["errors"][n]) <= TOLERANCE[n]
                                       for c in cases if n in c["identifiable"]]))
                     for n in names}
    def coverage(key):
        by_name = {n: [c["default"][key][n] for c in cases
                       if n in c["identifiable"] and c["default"][key][n] is not None]
                   for n in names}
        pooled = [v for vs in by_name.values() for v in vs]
        return by_name, pooled

    cover, allc = coverage("within_2sigma")
    _, noise_only = coverage("within_2sigma_noise")
    same = [max(abs(c["default"]["values"][n] / c["floor"]["values"][n] - 1)
                for n in c["identifiable"]) for c in cases]
    reachable_frf = [c["case"] for c in cases if c["default"]["truth_cross_frf_db"] <= CROSS_FRF_DB]
    determined = [c["case"] for c in cases if all(determined_to_tolerance(c, j) for j in JOINTS)]
    tags = sorted({t for c in cases for t in c["default"]["order_rms_db"]})
    order_rms = {t: {"median": float(np.median([c["default"]["order_rms_db"][t] for c in cases
                                                if t in c["default"]["order_rms_db"]])),
                     "within_1.5_dB": float(np.mean([c["default"]["order_rms_db"][t]
                                                     <= ORDER_RMS_DB for c in cases
                                                     if t in c["default"]["order_rms_db"]])),
                     "floor_median": float(np.median([c["floor"]["order_rms_db"][t]
                                                      for c in cases
                                                      if t in c["floor"]["order_rms_db"]]))}
                 for t in tags}
    # the fit's own 2σ within the tolerance: the data determine the parameter to it
    sure = {n: [c for c in cases if n in c["identifiable"] and determined_to_tolerance(c, n)]
            for n in names}
    return {"cases": len(cases), "tolerances": {n: TOLERANCE[n] for n in names},
            "order_level_rms_db": order_rms,
            "cases_where_the_truth_reads_within_the_cross_frf_target": reachable_frf,
            "cases_where_both_joints_2sigma_within_25_percent": determined,
            "worst_floor_errors": floor, "rows": rows, "success_rate": ok / len(cases),
            "success_rate_by_parameter": per_parameter,
            "determined_to_tolerance_by_parameter": {
                n: len(sure[n]) / sum(n in c["identifiable"] for c in cases) for n in names},
            "success_rate_where_determined_by_parameter": {
                n: float(np.mean([abs(c["default"]["errors"][n]) <= TOLERANCE[n]
                                  for c in sure[n]])) if sure[n] else None for n in names},
            "converged_rate": float(np.mean([c["default"]["converged"] for c in cases])),
            "coverage_2sigma": float(np.mean(allc)) if allc else None,
            "coverage_2sigma_noise_alone": float(np.mean(noise_only)) if noise_only else None,
            "coverage_2sigma_by_parameter": {n: float(np.mean(v)) if v else None
                                             for n, v in cover.items()},
            "default_vs_floor_max_relative_difference": same}


def determined_to_tolerance(case: dict, name: str) -> bool:
    """Whether the main job's own 2σ of ``name`` lies within its tolerance,
    2σ ≤ tol × |value|: the data determine the parameter to the tolerance, by the fit's
    covariance (its consider part included); a parameter they do not determine cannot
    be asked to meet it."""
    d = case["default"]
    return bool(d["std"][name]) and 2 * d["std"][name] <= TOLERANCE[name] * abs(d["values"][name])


def markdown(cases: list[dict], summary: dict) -> str:
    """Per-case table for bench/RESULTS.md: each identifiable parameter's error (its
    floor, the fit started at the truth, in brackets), the cross FRF, convergence, the
    cost over the noise level, time and 2σ coverage, against the raw tolerances."""
    names = [n for n in TOLERANCE if any(n in c["identifiable"] for c in cases)]
    short = lambda n: n.replace("joint_compliance.", "").replace("_m3_per_n", "") \
        .replace("_modulus_pa", " E").replace("_n", "")  # noqa: E731
    head = ("| case | " + " | ".join(f"{short(n)} (±{100 * TOLERANCE[n]:.0f} %)"
                                     + (" [against all modes' mean ζ]" if n == "damping_ratio"
                                        else "") for n in names)
            + f" | cross FRF dB (≤ {CROSS_FRF_DB:g}) [the truth reads] | joints 2σ % (KT, KTA)"
            " | converged | cost / noise (components, "
            "assembly) | time default / floor (s) | within 2σ | within tolerances |")
    lines = [head, "|" + "---|" * (len(names) + 8)]
    for c, row in zip(cases, summary["rows"]):
        d, fl = c["default"], c["floor"]
        cells = [f"{100 * d['errors'][n]:+.1f} ({100 * fl['errors'][n]:+.1f})"
                 + (f" [{100 * d['damping_error_all_modes']:+.0f}]" if n == "damping_ratio"
                    else "") if n in c["identifiable"] else "–" for n in names]
        cover = [v for n, v in d["within_2sigma"].items() if n in c["identifiable"] and v is not None]
        nr = d["noise_ratio"]
        lines.append(f"| {c['case']} | " + " | ".join(cells) +
                     f" | {d['cross_frf_db']:.2f} [{d['truth_cross_frf_db']:.2f}] | "
                     + ", ".join(f"{200 * d['std'][j] / abs(d['values'][j]):.0f}"
                                 if d['std'][j] else "–" for j in JOINTS)
                     + f" | {d['converged']} | "
                     f"{nr.get('components', 0):.2f}, {nr.get('assembly', 0):.2f} | "
                     f"{d['seconds']:.0f} / {fl['seconds']:.0f} | {sum(cover)}/{len(cover)} | "
                     f"{'yes' if not row['miss'] else 'no: ' + ', '.join(row['miss'])} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cases", type=int, default=12)
    parser.add_argument("--out", default="bench/results/fit_recovery",
                        help="the case files and the summary (committed: the raw numbers "
                             "behind bench/RESULTS.md)")
    parser.add_argument("--scratch", default="bench/out/fit_recovery",
                        help="the cases' rig data (regenerated from the seed when missing)")
    parser.add_argument("--summary-only", action="store_true",
                        help="summarise the case files already written, run nothing")
    parser.add_argument("--shard", default="0/1",
                        help="I/N: run the cases k with k mod N = I (N processes side by side "
                             "use N cores; each case is one file, so shards share --out)")
    parser.add_argument("--workers", type=int, help="one case per task over a Dask "
                        "LocalCluster of N single-threaded workers (motorjax.scale_out)")
    parser.add_argument("--scheduler", help="one case per task on the Dask cluster there")
    args = parser.parse_args()
    out, scratch = Path(args.out), Path(args.scratch)
    out.mkdir(parents=True, exist_ok=True)
    scratch.mkdir(parents=True, exist_ok=True)
    cfg_fit = mj.load_config("configs/atlas_fit.toml")
    base_cfg = mj.load_config("configs/atlas.toml")
    truth_cfg = mj.load_config("configs/atlas_truth.toml")
    t0 = time.perf_counter()
    log = lambda m: print(f"[{time.perf_counter() - t0:7.1f} s] {m}", flush=True)
    method = method_commit()
    if args.summary_only:
        cases = [json.loads(p.read_text()) for p in sorted(out.glob("case_*.json"))]
    else:
        shard, n_shards = (int(x) for x in args.shard.split("/"))
        mine = [k for k in range(args.cases) if k % n_shards == shard]
        if args.workers or args.scheduler:   # one case (its two fits) per Dask task
            from motorjax.scale_out import dask_client, each_completed

            tasks = {k: (k, out.resolve(), scratch.resolve(), cfg_fit, base_cfg, truth_cfg,
                         print, method) for k in mine}
            with dask_client(args.scheduler, args.workers) as client:
                for k, _ in each_completed(client, run_case, tasks,
                                           f"fit recovery {out.resolve()}"):
                    log(f"case {k} done")
        else:
            for k in mine:
                run_case(k, out, scratch, cfg_fit, base_cfg, truth_cfg, log, method)
        # one shard: the cases asked for; several: what every shard has written so far
        paths = [out / f"case_{k:02d}.json" for k in mine] if n_shards == 1 else \
            sorted(out.glob("case_*.json"))
        cases = [json.loads(p.read_text()) for p in paths]
    cases = [c for c in cases if is_current(c, method)]   # another shard may still be running
    summary = summarise(cases)
    atomic_write_bytes(out / "summary.json", json.dumps(summary, indent=1).encode())
    print(json.dumps({k: v for k, v in summary.items() if k != "rows"}, indent=1))
    print(markdown(cases, summary))


if __name__ == "__main__":
    main()
