"""Benchmark: does the diagnosis name an effect that was withheld from the model class?

Run:  python bench/diagnosis.py [--quick] [--brute-force] [--shard I/N] [--only ID,ID]
                                                    (case files: bench/results/diagnosis/)
      taskset -c I python bench/diagnosis.py --shard I/N     (N shards on N cores, each
                                                    started on its own core: unpinned,
                                                    each ran 6–16× slower than alone,
                                                    pinned 1.35×; bench/side_by_side.py of commit 37e43df)
      python bench/diagnosis.py --workers 2      (one case per task over a Dask
                                                    LocalCluster; --scheduler ADDRESS: a
                                                    running cluster; docs/guides/scale-out.md)
      python bench/diagnosis.py --summary-only
      python bench/diagnosis.py --family NAME        (a fresh family: the method's commit
                                                    tagged first; below)

Cases (all on the higher-fidelity truth configs/atlas_truth.toml, so nuisance mismatch
is always present; the rig without its run-up):
- every effect of the library × 3 magnitudes (barely detectable, typical, large; below,
  with their sources) × 2 noise seeds: the truth carries the effect at that magnitude;
  the model class is the main job's (configs/atlas_fit.toml) without the effect where
  it is one of its three (joint compliance, lamination damping, sensor mass);
- 8 null cases: the truth as shipped (its joints, lamination and sensor are in the
  model class), 8 noise seeds.
Each case is diagnosed with the screen choosing the refits (``--rule``: the top 3, rule
R3, under which validation sets 1–4 ran, whatever rule the library has in force, or the
sequential rule, run live) and, with
``--brute-force``, once more refitting every candidate (the baseline: the same
criterion without the screen). The brute force starts from the screened run's state
(its base fit, and the refits both make, from the same starts), so only the other
refits run again; each method's cost is the sum of the parts it needs, from the
seconds the state keeps per part (:func:`method_cost`), reported with the base fit both
start from and without it (the attribution alone). One step of the forward selection
(``steps=1``): one effect is withheld, and the first step's verdict is what is scored.
One JSON file per case: the benchmark resumes.
``--quick``: one typical case of each effect class (a structural and a running one)
and one null case, seed 0.

Reported (summary.json, confusion.png, null_pvalues_qq.png, and cases.md: a table row
per case): top-1 and top-2 accuracy over the non-null cases, per effect and magnitude,
and over the detectable ones; the null false-positive rate with its exact 95 % interval,
the share of null cases in which a screen passes its own gate and their screen p-values
against the uniform (a QQ plot with its 95 % band), the median held-out shrink after
adding the named effect, a confusion matrix (PNG), and the cost and accuracy against
the brute force.

**A family** (``--family NAME``, case files in bench/results/diagnosis_family_NAME/) judges
the method as it stands on truths no run has seen. Its seed is the first 8 bytes of
SHA-256(NAME), so a new name is a new draw; per case k it draws, from
``default_rng([seed, k])``, the withheld effect (every effect of the library
:data:`FAMILY_PER_EFFECT` times, then :data:`FAMILY_NULLS` null cases), its magnitude log-uniform between the effect's
barely-detectable and large values (:data:`MAGNITUDES`), the noise seed, and every
nuisance quantity of bench/fit_recovery.py (:func:`fit_recovery.draw_nuisance`: the EM
phases and amplitude scatter, the damping seed and scatter, the part densities, the
lamination shear, the suspension, the screws), and the truth mechanism that makes the
effect where one exists (:func:`draw_mechanism`, motorjax.truths: a spall of finite
length for a race defect, a waviness spectrum for the one-order waviness); the others
carry the candidate's own formula, and the summary's accuracy is split by mechanism
(``top1_by_truth_mechanism``). After the nulls come two cases of each cause outside the
library (:data:`OUT_OF_LIBRARY`: an oversized ball, a weakened magnet; motorjax.truths),
whose right verdict is "unexplained" or a name flagged as a possible stand-in
(:func:`right_verdict`). The rules are frozen before the family is drawn: the
run refuses to start unless HEAD carries a tag and motorjax/, configs/ and this script
are committed, and it writes the commit and its tag into every case file; a family
folder written at another commit is refused, not resumed.

**Detectable** is a property of the data, not of the method: a case is detectable when
its base fit's gap, in a stage of the fit records or on the held-out records, exceeds
that of every null case (the nuisance mismatch and the noise alone; :func:`detectable`). The threshold of
an effect is the smallest magnitude detectable in every seed, at and above which every
magnitude is too. A threshold defined by the diagnosis' own successes (the smallest
magnitude named right) would make the accuracy above it circular.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

import motorjax as mj
from motorjax.cli import atomic_write_bytes
from motorjax.diagnose import diagnose
from motorjax.diagnose.job import RULES, SCREEN_LEVEL
from motorjax.diagnose.state import STATE
from motorjax.fit.checkpoint import CHECKPOINT, FitCheckpoint
from motorjax.diagnose.screen import effect_stages
from motorjax.effects import NAMES, with_effect
from motorjax.fit.job import STAGES
from motorjax.io import read_set, write_set
from motorjax.rig import RigSettings, measure
from motorjax.truths import races as truth_races
from motorjax.truths.rotor import with_weak_magnet
from fit_recovery import draw_nuisance, with_nuisance, with_stable_step

# the magnitudes (barely detectable, typical, large) of each effect, with their sources
MAGNITUDES = {
    "contact_angle": tuple({"delta_angle_rad": d} for d in (0.02, 0.08, 0.2)),
    # a 6202's operating contact angle spans 0–15° (0.26 rad) with its clearance and
    # axial load (Harris & Kotzalas, Rolling Bearing Analysis, 2007, Ch. 2)
    "joint_compliance": tuple({"kt_compliance_m3_per_n": c, "kta_compliance_m3_per_n": c}
                              for c in (2e-14, 2e-13, 1e-12)),
    # machined Al–steel joints k = 1e12–1e13 N/m³ (Mayer & Gaul 2007): c = 1e-13–1e-12;
    # 2e-14 is a joint five times stiffer than the stiffest of that range
    "lamination_damping": tuple({"loss_factor": e} for e in (0.01, 0.05, 0.1)),
    # laminated cores in bending η ≈ 0.01–0.1 (Wang & Lai, J. Sound Vib. 224, 1999)
    "misalignment": tuple({"force_1x_n": 0.3 * f, "force_2x_n": f, "force_3x_n": 0.3 * f}
                          for f in (0.4, 2.0, 8.0)),
    # 3 %, 15 % and 60 % of the unbalance force at 10000 RPM (1.3e-5 kg·m × ω² = 14 N);
    # 2X dominant, 1X and 3X weaker (Sekhar & Prabhu, J. Sound Vib. 185, 1995)
    "outer_race_defect": tuple({"depth_m": d} for d in (0.5e-6, 1e-6, 2e-6)),
    # the thesis' bumps of 0.001 and 0.002 mm (Section 5.3), and half the smaller
    "inner_race_defect": tuple({"depth_m": d} for d in (0.5e-6, 1e-6, 2e-6)),
    "ball_defect": tuple({"depth_m": d} for d in (0.5e-6, 1e-6, 2e-6)),
    # the same bump depths on the inner race and on a ball
    "race_waviness": tuple({"amplitude_m": a, "waves": 8} for a in (0.1e-6, 0.3e-6, 1e-6)),
    # typical waviness 0.1–1 µm (Wardle 1988; Harsha 2006), 8 waves = the ball count
    "rotor_em_forces": tuple({"reaction_share": 1.0, "pull_stiffness_n_per_m": 1e6,
                         "eccentricity_m": e} for e in (25e-6, 50e-6, 100e-6)),
    # Newton's third law (s = 1), k_u ≈ 1e6 N/m (the effect's estimate), static
    # eccentricity 5–20 % of the 0.5 mm air gap (Dorrell, IEEE Trans. Ind. Appl. 47, 2011)
    "sensor_mass": tuple({"mass_kg": m} for m in (0.001, 0.005, 0.02)),
    # IEPE accelerometers weigh 1–20 g
}
LEVELS = ("barely", "typical", "large")
SEEDS = (0, 1)
NULL_SEEDS = tuple(range(100, 108))
# the validation sets (--validation N): (noise seed, null seeds) no change to the method
# was made after seeing, each run as the method stood at its run (bench/RESULTS.md at 6bb3e22).
# Set 2 judges rule R2 (motorjax.diagnose.attribute.heldout_agrees), made after set 1;
# set 3 judges rule R3 (the top three refitted, running refits from two starts), made
# after set 2; set 4 judges R3 again, and the sequential refit rule of
# bench/refit_rules.py of commit 37e43df replayed on its case files, read off sets 2 and 3.
VALIDATION_SETS = {1: ((2,), tuple(range(108, 112))), 2: ((3,), tuple(range(112, 116))),
                   3: ((4,), tuple(range(116, 120))), 4: ((5,), tuple(range(120, 124)))}


def cases(quick: bool, validation: int = 0) -> list[dict]:
    """The cases, in the order they run: a first pass (every effect at its typical
    magnitude, seed 0, and half the null cases) gives every figure of the summary
    early; then the other magnitudes, the other null cases and the second seed.
    ``validation``: validation set number N (VALIDATION_SETS), in the same order
    (typical, its null cases, barely detectable, large)."""
    if quick:
        return [{"id": "joint_compliance-typical-0", "effect": "joint_compliance",
                 "level": "typical", "seed": 0},
                {"id": "outer_race_defect-typical-0", "effect": "outer_race_defect",
                 "level": "typical", "seed": 0},
                {"id": "null-100", "effect": None, "level": None, "seed": 100}]

    def withheld(levels, seed):
        return [{"id": f"{e}-{lv}-{seed}", "effect": e, "level": lv, "seed": seed}
                for lv in levels for e in NAMES]

    def null(seeds):
        return [{"id": f"null-{s}", "effect": None, "level": None, "seed": s} for s in seeds]

    if validation:
        seeds, null_seeds = VALIDATION_SETS[validation]
        return [c for seed in seeds for c in withheld(["typical"], seed)] + \
            null(null_seeds) + [c for seed in seeds for c in withheld(["barely", "large"], seed)]
    half = len(NULL_SEEDS) // 2
    return (withheld(["typical"], SEEDS[0]) + null(NULL_SEEDS[:half])
            + withheld(["large", "barely"], SEEDS[0]) + null(NULL_SEEDS[half:])
            + [c for seed in SEEDS[1:] for c in withheld(LEVELS, seed)])


FAMILY_PER_EFFECT = 5        # withheld cases of each effect in a family: 50 of the 10 effects
FAMILY_NULLS = 16            # null cases of a family, after the withheld ones: at 0 of 16
                             # false positives, the rate's 95 % interval is [0, 0.21]
# causes outside the library, two cases each after the nulls (motorjax.truths), and their
# magnitudes' ranges (log-uniform): an oversized ball's excess diameter [m], as the
# defects' depths; a weakened magnet's lost share
OUT_OF_LIBRARY = {"ball_size_variation": ("oversize_m", 0.5e-6, 2e-6),
                  "weak_magnet": ("weakness", 0.05, 0.3)}
INTERVAL_LEVEL = 0.95        # the false-positive rate's interval and the QQ plot's band
FROZEN_PATHS = ("motorjax", "configs", "bench/diagnosis.py", "bench/fit_recovery.py")


def family_seed(name: str) -> int:
    """The family's seed: the first 8 bytes of SHA-256(name), as an integer."""
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "big")


def family_cases(name: str, base_cfg) -> list[dict]:
    """The cases of family ``name`` (module docstring), each with its effect's fields,
    its noise seed and its nuisance quantities; ``base_cfg``: the model's config, whose
    values the nuisance laws scatter about."""
    seed = family_seed(name)
    effects = [(e, None) for e in NAMES for _ in range(FAMILY_PER_EFFECT)] + \
        [(None, None)] * FAMILY_NULLS + [(None, c) for c in OUT_OF_LIBRARY for _ in range(2)]
    out = []
    for k, (effect, cause) in enumerate(effects):
        rng = np.random.default_rng([seed, k])
        params = None
        if effect is not None:
            lo, hi = MAGNITUDES[effect][0], MAGNITUDES[effect][-1]
            u = rng.uniform()
            params = {f: v if hi[f] == v else float(v * (hi[f] / v) ** u)
                      for f, v in lo.items()}
        if cause is not None:
            field, lo, hi = OUT_OF_LIBRARY[cause]
            params = {field: float(lo * (hi / lo) ** rng.uniform())}
        label = effect or (f"ool-{cause}" if cause else "null")
        case = {"id": f"{name}-{k:02d}-{label}", "effect": effect, "cause": cause,
                "level": None, "params": params,
                "seed": int(rng.integers(1000, 2**31 - 1)),   # the rig's noise
                "nuisance": draw_nuisance(rng, int(rng.integers(1000, 2**31 - 1)),
                                          base_cfg),           # its damping seed drawn
                "family": name}
        case["mechanism"] = draw_mechanism(rng, effect or cause, params)
        out.append(case)
    return out


def draw_mechanism(rng, effect: str | None, params: dict | None) -> dict | None:
    """The truth mechanism (motorjax.truths) that makes a family case's withheld
    ``effect`` at the candidate's magnitude ``params``, as {"name", "fields"}; None where
    the truth carries the candidate's own formula (motorjax/truths/__init__.py says which
    and why). A spall's length is drawn U(0.5, 2) mm, about the candidate bump's width
    (0.05 rad on the outer race: 0.8 mm), an inner-race spall's place on the ring
    uniform; the waviness' phases by :func:`motorjax.truths.races.drawn_waviness`."""
    if effect in ("outer_race_defect", "inner_race_defect"):
        fields = {"depth_m": params["depth_m"], "length_m": float(rng.uniform(0.5e-3, 2e-3))}
        if effect == "outer_race_defect":
            return mechanism_record(truth_races.OuterRaceSpall(**fields))
        return mechanism_record(truth_races.InnerRaceSpall(
            **fields, angle_rad=float(rng.uniform(0.0, 2 * np.pi))))
    if effect == "ball_size_variation":              # a cause outside the library
        return mechanism_record(truth_races.BallSizeVariation(
            oversize_m=params["oversize_m"], ball=int(rng.integers(0, 8))))
    if effect == "race_waviness":
        return mechanism_record(truth_races.drawn_waviness(rng, params["amplitude_m"]))
    return None


def mechanism_record(mechanism) -> dict:
    """{"name", "fields"} of a truth mechanism, every field of its class (tuples as
    lists): what a case file keeps and :func:`mechanism_of` rebuilds it from."""
    return {"name": type(mechanism).__name__,
            "fields": {f.name: list(v) if isinstance(v := getattr(mechanism, f.name), tuple)
                       else v for f in dataclasses.fields(mechanism)}}


def mechanism_of(case: dict):
    """The truth mechanism object of a case (:func:`draw_mechanism`'s record), or None."""
    m = case.get("mechanism")
    if m is None:
        return None
    fields = {k: tuple(v) if isinstance(v, list) else v for k, v in m["fields"].items()}
    return getattr(truth_races, m["name"])(**fields)


def rig_settings(case: dict, fit_rpm: tuple = ()) -> RigSettings:
    """The rig's settings for a case: no run-up, ``fit_rpm`` fitted too, and the case's
    truth mechanism on the running twin."""
    m = mechanism_of(case)
    return RigSettings(runup_rpm=(), fit_rpm=fit_rpm, mechanisms=() if m is None else (m,))


def frozen_method(out: Path) -> dict:
    """{commit, tag} of the method a family runs under; a SystemExit unless HEAD is
    tagged and :data:`FROZEN_PATHS` are committed, or if ``out`` holds case files of
    another commit."""
    def git(*a):
        return subprocess.run(["git", *a], capture_output=True, text=True,
                              check=True).stdout.strip()
    commit, tags = git("rev-parse", "HEAD"), git("tag", "--points-at", "HEAD").split()
    if not tags:
        raise SystemExit(f"--family: HEAD {commit[:10]} has no tag; tag the commit that fixes "
                         "the method first (git tag method-NAME) and run from it")
    dirty = git("status", "--porcelain", "--", *FROZEN_PATHS)
    if dirty:
        raise SystemExit(f"--family: uncommitted changes to the method:\n{dirty}")
    for p in sorted(out.glob("case_*.json")):
        other = json.loads(p.read_text()).get("method_commit")
        if other != commit:
            raise SystemExit(f"--family: {p} was written at commit {other}, not HEAD "
                             f"{commit[:10]}: a family is judged under one method; give "
                             "another NAME")
    return {"method_commit": commit, "method_tag": tags[0]}


def case_by_id() -> dict:
    """Every case of the development and the validation sets, by its id."""
    return {c["id"]: c for c in cases(False) + [c for n in VALIDATION_SETS
                                                 for c in cases(False, validation=n)]}


def case_configs(case: dict, truth_cfg, fit_cfg):
    """(truth config, model-class config) of a case (module docstring)."""
    truth, model = truth_cfg, fit_cfg
    if case.get("nuisance"):                       # a family's case (module docstring)
        truth = with_stable_step(with_nuisance(truth_cfg, case["nuisance"]))
    if case.get("cause") == "weak_magnet":         # outside the library (motorjax.truths)
        truth = with_weak_magnet(truth, case["params"]["weakness"])
    if case["effect"] is not None:
        params = case.get("params") or MAGNITUDES[case["effect"]][LEVELS.index(case["level"])]
        if case.get("mechanism") is None:     # else the rig's mechanism makes it (rig_settings)
            truth = with_effect(truth, case["effect"], **params)
        if case["effect"] in fit_cfg.effects:
            effects = {k: v for k, v in fit_cfg.effects.items() if k != case["effect"]}
            free = tuple(n for n in fit_cfg.fit.free if not n.startswith(case["effect"] + "."))
            model = dataclasses.replace(fit_cfg, effects=effects,
                                        fit=dataclasses.replace(fit_cfg.fit, free=free))
    return truth, model


FRF_STAGES = [s.name for s in STAGES if s.name != "running"]    # the fit's FRF stages, in order


def frf_stages_key(model, data_dir: Path) -> str:
    """What the base fit's FRF stages depend on: the model class (its config, fit
    settings included), the FRF and coherence files' bytes and the library's source.
    A running effect leaves the truth's FRFs as they are, and each record's noise is
    seeded by the rig's seed and the record's name (motorjax.rig.stream), so the 15
    running-effect cases of a seed share one key."""
    h = hashlib.sha256(repr(model).encode())
    for f in sorted(data_dir.glob("*.uff")):
        if f.name.startswith(("frf_", "coherence_")):
            h.update(f.name.encode() + f.read_bytes())
    for f in sorted(Path(mj.__file__).parent.rglob("*.py")):
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def share_frf_stages(key: str, scratch: Path, state_dir: Path, log):
    """(before the diagnosis, the progress hook): the base fit's FRF stages are run once
    per key. Their end state, fit's checkpoint at the start of the running stage, is
    kept in ``scratch/frf_stages``; a case with the same key starts its base fit from
    it (fit's own resume), which is the same computation, made once."""
    kept = scratch / "frf_stages" / f"{key}.json"
    ckpt = state_dir / "base" / CHECKPOINT
    if kept.exists() and not ckpt.exists():
        ckpt.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(kept, ckpt)
        log(f"base fit: the FRF stages of key {key} were fitted before; resuming after them")

    def hook(message: str):
        if message.startswith("running: fitting") and not kept.exists() and ckpt.exists():
            state = FitCheckpoint.read(ckpt.parent)
            if state.lm is None and not state.finals and \
                    [s["stage"] for s in state.stages] == FRF_STAGES:
                kept.parent.mkdir(parents=True, exist_ok=True)
                atomic_write_bytes(kept, ckpt.read_bytes())
    return hook


def run_case(case: dict, out: Path, scratch: Path, truth_cfg, fit_cfg, brute_force: bool,
             log, fit_rpm: tuple = (), rule: str = "top") -> dict:
    path = out / f"case_{case['id']}.json"
    record = json.loads(path.read_text()) if path.exists() else {**case}
    if "screened" in record and ("brute_force" in record or not brute_force):
        return record                                 # done: no rig data needed
    truth, model = case_configs(case, truth_cfg, fit_cfg)
    data_dir = scratch / f"rig_{case['id']}"
    if not (data_dir / "manifest.toml").exists():
        t0 = time.perf_counter()
        mset, _ = measure(truth, seed=case["seed"], settings=rig_settings(case, fit_rpm),
                          progress=lambda m: None)
        write_set(data_dir, mset, file_of=lambda r: f"{r.kind}_{r.part}.uff")
        record["rig_seconds"] = time.perf_counter() - t0
    data = read_set(data_dir)
    key = frf_stages_key(model, data_dir)
    for label, run_rule in (("screened", rule), ("brute_force", "every")):
        if label in record or (label == "brute_force" and not brute_force):
            continue
        t0 = time.perf_counter()
        state_dir = scratch / f"state_{case['id']}_{label}"
        screened_state = scratch / f"state_{case['id']}_screened" / STATE
        if label == "brute_force" and not (state_dir / STATE).exists() and \
                screened_state.exists():
            # the same base fit, screens and refit starts: only the other refits are new
            state_dir.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(screened_state, state_dir / STATE)
        resumed = any((state_dir / f).exists() for f in (STATE, f"base/{CHECKPOINT}"))
        hook = share_frf_stages(key, scratch, state_dir, log)

        def progress(m, label=label, hook=hook):
            hook(m)
            log(f"{case['id']} {label}: {m}")
        d = diagnose(model, data, rule=run_rule, steps=1, out_dir=state_dir, resume=True,
                     progress=progress)
        ranking = [r["effect"] for r in d["ranking"]]
        record[label] = {"verdict": d["verdict"], "rule": run_rule, "ranking": ranking,
                         "rows": d["ranking"], "gap": d["gap"], "stand_in": d["stand_in"],
                         "seconds": time.perf_counter() - t0, "frf_stages_key": key,
                         "resumed": resumed,     # seconds of a resumed run: not its cost
                         "seconds_by_step": d["seconds_by_step"]}
        log(f"{case['id']} {label}: verdict {d['verdict']}, "
            f"{record[label]['seconds']:.0f} s")
        atomic_write_bytes(path, json.dumps(record, indent=1).encode())
    return record


def refitted(run: dict) -> list[str]:
    """The candidates a run (``record["screened"]`` or ``record["brute_force"]``)
    refitted: those with a ΔQBIC, or whose refit failed."""
    return [r["effect"] for r in run["rows"]
            if r["delta_qbic"] is not None or r.get("refit_error")]


def method_cost(run: dict, screened: bool, with_base_fit: bool = True,
                refits: list[str] | None = None) -> float | None:
    """The seconds a method needs, from a case's run (``record["screened"]`` or
    ``record["brute_force"]``: its ``seconds_by_step`` and ranking ``rows``): the screens,
    profiles and the chosen refits (``screened``), or every candidate's refit (the brute
    force, which needs no screen); ``refits``: those candidates' refits instead of the
    run's (bench/refit_rules.py of commit 37e43df); ``with_base_fit``: also the base fit and the base
    point (its stage Jacobians and gap), which both methods start from. Without them it
    is the attribution's cost alone, the base point counted to the screen (its
    Jacobians serve the screen only; the brute force needs the gap alone, a few
    seconds). None if a part's time was not recorded (a state saved before timings
    were kept)."""
    t = run["seconds_by_step"]
    parts = [f"refit:{e}" for e in (refitted(run) if refits is None else refits)]
    if screened:
        parts += [k for k in t if k.startswith(("screen:", "profile:"))]
    if with_base_fit:
        parts += ["base", "base_point"]
    elif screened:
        parts += ["base_point"]
    return float(sum(t[k] for k in parts)) if all(k in t for k in parts) else None


def run_over_dask(chosen: list, out: Path, scratch: Path, truth_cfg, fit_cfg, args, log):
    """Each case one task (its case file is its result, written by the worker: a lost
    worker costs its case, which Dask runs again and which resumes from its state)."""
    from motorjax.scale_out import dask_client, each_completed

    todo = [c for c in chosen if not (out / f"case_{c['id']}.json").exists() or
            "screened" not in json.loads((out / f"case_{c['id']}.json").read_text())]
    tasks = {c["id"]: (c, out.resolve(), scratch.resolve(), truth_cfg, fit_cfg,
                       args.brute_force, print, args.fit_rpm, args.rule) for c in todo}
    with dask_client(args.scheduler, args.workers) as client:
        log(f"{len(todo)} cases over {len(client.scheduler_info()['workers'])} Dask worker(s)")
        for case_id, record in each_completed(client, run_case, tasks,
                                              f"diagnosis benchmark {out.resolve()}"):
            log(f"{case_id}: verdict {record['screened']['verdict']}")


def summarise(records: list[dict]) -> dict:
    """Top-1/top-2 accuracy, null false-positive rate, median held-out shrink, per
    effect and level, and against the brute force (module docstring)."""
    withheld = [r for r in records if r["effect"] is not None and "screened" in r]
    nulls = null_cases(records)
    outside = [r for r in records if r.get("cause") and "screened" in r]
    seeds = sorted({r["seed"] for r in withheld})
    top2 = [r["effect"] in r["screened"]["ranking"][:2] for r in withheld]
    shrink = [row["heldout_shrink"] for r in withheld for row in r["screened"]["rows"]
              if row["effect"] == r["screened"]["verdict"] == r["effect"]
              and row["heldout_shrink"] is not None]
    by, seen, seen_fit = {}, {}, {}
    for r in withheld:
        by.setdefault(r["effect"], {}).setdefault(r["level"], []).append(
            r["screened"]["verdict"] == r["effect"])
        seen.setdefault(r["effect"], {}).setdefault(r["level"], []).append(
            detectable(r, nulls))
        seen_fit.setdefault(r["effect"], {}).setdefault(r["level"], []).append(
            detectable(r, nulls, held_out=False))
    top1_detectable = [r["screened"]["verdict"] == r["effect"] for r in withheld
                       if detectable(r, nulls)]
    top1_in_fit = [r["screened"]["verdict"] == r["effect"] for r in withheld
                   if detectable(r, nulls, held_out=False)]
    brute = [r for r in records if "brute_force" in r and "screened" in r]
    false_positive = [r["screened"]["verdict"] not in ("none", "unexplained") for r in nulls]
    seconds = [r["screened"]["seconds"] for r in withheld + nulls
               if not r["screened"].get("resumed", True)]
    return {
        "cases": len(withheld), "null_cases": len(nulls),
        "top1": top1_rate(withheld, "screened"),
        "top2": float(np.mean(top2)) if top2 else None,
        # seed 0's misses shaped the method (docs/results/diagnosis.md); seed 1 was run after
        "top1_by_seed": {str(seed): float(np.mean([r["screened"]["verdict"] == r["effect"]
                                                   for r in withheld if r["seed"] == seed]))
                         for seed in seeds},
        "null_false_positive_rate": float(np.mean(false_positive)) if nulls else None,
        "null_false_positive_interval": binomial_interval(sum(false_positive), len(nulls)),
        "null_screen_gate_share": screen_gate_share(nulls),
        "median_heldout_shrink": float(np.median(shrink)) if shrink else None,
        "by_effect_and_level": {e: {lv: float(np.mean(x)) for lv, x in v.items()}
                                for e, v in by.items()},
        "top1_by_truth_mechanism": top1_by_mechanism(withheld),
        # the right verdict: "unexplained", or a name flagged as a possible stand-in
        "out_of_library": [{"id": r["id"], "cause": r["cause"], "params": r["params"],
                            "verdict": r["screened"]["verdict"],
                            "stand_in": r["screened"].get("stand_in") is not None}
                           for r in outside],
        "out_of_library_named_without_warning": sum(
            r["screened"]["verdict"] in NAMES and not r["screened"].get("stand_in")
            for r in outside),
        "detectability_threshold": {e: detection_threshold(v, len(seeds))
                                    for e, v in seen.items()},
        "detectable_cases": len(top1_detectable),
        "top1_detectable": float(np.mean(top1_detectable)) if top1_detectable else None,
        # seen in the fit records, which the diagnosis fits (the held-out ones only check)
        "detectability_threshold_in_fit": {e: detection_threshold(v, len(seeds))
                                           for e, v in seen_fit.items()},
        "detectable_in_fit_cases": len(top1_in_fit),
        "top1_detectable_in_fit": float(np.mean(top1_in_fit)) if top1_in_fit else None,
        "median_seconds": float(np.median(seconds)) if seconds else None,
        "brute_force": {
            "cases": len(brute),
            "same_verdict": float(np.mean([r["screened"]["verdict"] ==
                                           r["brute_force"]["verdict"] for r in brute]))
            if brute else None,
            "top1": top1_rate(brute, "brute_force"),
            "top1_screened": top1_rate(brute, "screened"),
            **cost_ratios(brute)}}


def null_cases(records: list[dict]) -> list[dict]:
    """The run null cases: nothing withheld and no cause outside the library."""
    return [r for r in records if r["effect"] is None and not r.get("cause")
            and "screened" in r]


def top1_by_mechanism(withheld: list[dict]) -> dict:
    """{effect: {truth mechanism: top-1 rate}} over the withheld cases; "candidate" where
    the truth carried the candidate's own formula."""
    by = {}
    for r in withheld:
        truth = (r.get("mechanism") or {}).get("name", "candidate")
        by.setdefault(r["effect"], {}).setdefault(truth, []).append(
            r["screened"]["verdict"] == r["effect"])
    return {e: {m: float(np.mean(x)) for m, x in v.items()} for e, v in by.items()}


def top1_rate(records: list[dict], label: str) -> float | None:
    """The share of the withheld cases among ``records`` whose ``label`` run
    ("screened", "brute_force") named the withheld effect; None without any."""
    named = [r[label]["verdict"] == r["effect"] for r in records if r["effect"] is not None]
    return float(np.mean(named)) if named else None


def cost_ratios(brute: list[dict]) -> dict:
    """The screened method's cost over the brute force's, summed over the cases both
    were timed on: with the base fit both start from, and the attribution alone
    (:func:`method_cost`)."""
    out = {}
    for key, with_base in (("cost_ratio", True), ("attribution_cost_ratio", False)):
        pairs = [(method_cost(r["screened"], True, with_base),
                  method_cost(r["brute_force"], False, with_base)) for r in brute]
        pairs = [p for p in pairs if None not in p]
        out[key] = float(sum(a for a, _ in pairs) / sum(b for _, b in pairs)) \
            if pairs else None
        out[f"{key}_cases"] = len(pairs)
    return out


def detectable(record: dict, nulls: list[dict], held_out: bool = True) -> bool:
    """The case's base-fit gap exceeds every null case's in a fit-record stage the
    withheld effect acts on (its cost ½‖r‖²: the running stage's 30 features would
    vanish in a ratio over all 15 535 fit residuals; in a stage it does not act on, the
    cost is a null's with the case's noise seed) or, with ``held_out``, on the held-out
    records (module docstring); with no null case run yet, nothing is."""
    if not nulls:
        return False
    gap = record["screened"]["gap"]
    null_gaps = [n["screened"]["gap"] for n in nulls]
    by_stage = any(gap["stage_costs"][stage] > max(g["stage_costs"].get(stage, np.inf)
                                                    for g in null_gaps)
                   for stage in effect_stages(record["effect"]) if stage in gap["stage_costs"])
    held = held_out and gap["heldout_noise_ratio"] is not None and \
        gap["heldout_noise_ratio"] > max(g["heldout_noise_ratio"] or 0.0 for g in null_gaps)
    return by_stage or held


def detection_threshold(seen: dict, n_seeds: int) -> str | None:
    """The smallest level detectable in every seed, with every level above it too, once
    each of the ``n_seeds`` seeds has run at each of them; ``seen``: level →
    [detectable per seed]."""
    found = None
    for lv in reversed(LEVELS):
        if len(seen.get(lv, [])) != n_seeds or not all(seen[lv]):
            break
        found = lv
    return found


def binomial_interval(k: int, n: int, level: float = INTERVAL_LEVEL) -> list[float] | None:
    """The exact (Clopper–Pearson) two-sided interval of a rate from k of n:
    [B⁻¹(α/2; k, n−k+1), B⁻¹(1−α/2; k+1, n−k)], 0 and 1 at k = 0 and k = n
    (Clopper & Pearson, Biometrika 26, 1934); None for n = 0."""
    from scipy.stats import beta

    if n == 0:
        return None
    a = 1.0 - level
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return [lo, hi]


def null_screen_pvalues(nulls: list[dict]) -> dict[str, list[float]]:
    """Every candidate's screen p-value over the null cases' screened runs, by candidate.
    Under the null (no effect withheld) a calibrated screen's p-values are uniform."""
    out = {}
    for r in nulls:
        for row in r["screened"]["rows"]:
            out.setdefault(row["effect"], []).append(float(row["p_value"]))
    return out


def screen_gate_share(nulls: list[dict]) -> float | None:
    """The share of null cases in which the best screen passes the screen's own gate,
    p < SCREEN_LEVEL / (number of candidates) (motorjax.diagnose.job.worth_refitting):
    a calibrated screen passes it in at most SCREEN_LEVEL of them."""
    passed = [min(row["p_value"] for row in r["screened"]["rows"])
              < SCREEN_LEVEL / len(r["screened"]["rows"]) for r in nulls]
    return float(np.mean(passed)) if passed else None


def uniform_qq_band(n: int, level: float = INTERVAL_LEVEL):
    """(expected, low, high) of the i-th smallest of n uniform p-values, i = 1 … n: its
    mean i/(n+1) and the pointwise ``level`` interval of its Beta(i, n+1−i) law."""
    from scipy.stats import beta

    i = np.arange(1, n + 1)
    a = 1.0 - level
    return i / (n + 1), beta.ppf(a / 2, i, n + 1 - i), beta.ppf(1 - a / 2, i, n + 1 - i)


def pvalue_qq_png(pvalues: dict[str, list[float]], title: str) -> bytes:
    """The null cases' screen p-values against the uniform (log–log QQ plot), every
    candidate's pooled, marked by candidate, with the uniform's pointwise 95 % band.
    The candidates of one case share its data, so the pooled points are not independent;
    the band is each point's under independence."""
    from motorjax.plots import png_bytes, subplots

    pooled = sorted((p, e) for e, ps in pvalues.items() for p in ps)
    n = len(pooled)
    expected, lo, hi = uniform_qq_band(n)
    fig, ax = subplots(figsize=(6, 5.5))
    ax.fill_between(expected, lo, hi, color="0.85", label=f"{INTERVAL_LEVEL:.0%} band (uniform)")
    ax.plot(expected, expected, "k", lw=0.8)
    floor = 1e-300                                     # a p-value of 0 drawn at the axis floor
    for k, effect in enumerate(sorted(pvalues)):
        idx = [i for i, (_, e) in enumerate(pooled) if e == effect]
        ax.loglog(expected[idx], [max(pooled[i][0], floor) for i in idx], "o", ms=3.5,
                  color=f"C{k % 10}", label=effect)
    ax.set_xlabel("expected p (uniform quantile)")
    ax.set_ylabel("screen p-value")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, loc="lower right")
    return png_bytes(fig)


def _number(x: float) -> str:
    """A ΔQBIC or a score as printed in the table: thousands grouped, else 3–4 digits."""
    text = f"{x:,.0f}".replace(",", " ") if abs(x) >= 1000 else f"{x:.4g}"
    return text.replace("-", "−", 1) if text.startswith("-") else text


def case_table(records: list[dict]) -> str:
    """cases.md: one row per case, its verdict (✗: wrong; the verdict as run where
    bench/rejudge.py of commit 37e43df judged it again under a later rule), the two best screens (and
    their profiles' decrease), the refits, and the named (or withheld) effect's ΔQBIC,
    gaps before → after and fitted values."""
    head = ("| case | verdict | best two screens: score (profile) | refitted | ΔQBIC | fit gap "
            "| held-out gap (shrink) | fitted | seconds |\n|---|---|---|---|---|---|---|---|---|")
    rows = []
    for r in (r for r in records if "screened" in r):
        s, effect = r["screened"], r["effect"]
        best = sorted(s["rows"], key=lambda x: -x["screen_score"])[:2]
        screens = ", ".join(
            f"{x['effect']} {_number(x['screen_score'])}" +
            (f" ({_number(x['profile_decrease'])})" if x.get("profile_decrease") is not None
             else "") for x in best)
        row = next((x for x in s["rows"] if x["effect"] == s["verdict"]), None) or \
            next((x for x in s["rows"] if x["effect"] == effect), None)
        refitted = ", ".join(x["effect"] for x in s["rows"] if x["delta_qbic"] is not None)
        after = row is not None and row["gap_after"] is not None
        fit_gap = (f"{row['gap_before']:.2f} → {row['gap_after']:.2f}" if after
                   else f"{s['gap']['fit_noise_ratio']:.2f}")
        held = (f"{row['heldout_before']:.2f} → {row['heldout_after']:.2f} "
                f"({_number(round(100 * row['heldout_shrink']))} %)" if after and
                row["heldout_shrink"] is not None else f"{s['gap']['heldout_noise_ratio']:.2f}")
        fitted = ", ".join(f"{k.split('.')[-1]} {v:.3g}" for k, v in
                           ((row or {}).get("parameters") or {}).items())
        wrong = "" if right_verdict(r) else " ✗"
        if s.get("stand_in"):                    # motorjax.diagnose.job.stand_in
            wrong += " (possibly a stand-in)"
        if "verdict_as_run" in s:                          # bench/rejudge.py of commit 37e43df
            wrong += f" (re-judged; as run: {s['verdict_as_run']})"
        dq = _number(row["delta_qbic"]) if after and row["delta_qbic"] is not None else ""
        rows.append(f"| {r['id']} | {s['verdict']}{wrong} | {screens} | {refitted or '–'} "
                    f"| {dq} | {fit_gap} | {held} | {fitted} | {s['seconds']:.0f}"
                    f"{' (resumed)' if s.get('resumed') else ''} |")
    return "\n".join([head, *rows]) + "\n"


def right_verdict(record: dict) -> bool:
    """Whether a run case's verdict is right: the withheld effect's name; "none" for a
    null case; for a cause outside the library "unexplained", or a name flagged as a
    possible stand-in."""
    s = record["screened"]
    if record.get("cause"):
        return s["verdict"] == "unexplained" or (s["verdict"] in NAMES and bool(s.get("stand_in")))
    return s["verdict"] == (record["effect"] or "none")


def confusion_png(records: list[dict]) -> bytes:
    from motorjax.plots import png_bytes, subplots

    labels = [*NAMES, "none", "unexplained"]
    truth = [*NAMES, "none", "outside the library"]
    m = np.zeros((len(truth), len(labels)))
    for r in records:
        if "screened" in r:
            row = r["effect"] or ("outside the library" if r.get("cause") else "none")
            m[truth.index(row), labels.index(r["screened"]["verdict"])] += 1
    fig, ax = subplots(figsize=(9, 6))
    ax.imshow(m, cmap="Blues")
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            if m[i, j]:
                ax.text(j, i, f"{m[i, j]:.0f}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(labels)), labels, rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(len(truth)), truth, fontsize=8)
    ax.set_xlabel("verdict")
    ax.set_ylabel("withheld effect")
    ax.set_title("Gap diagnosis: withheld effect vs verdict")
    return png_bytes(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--brute-force", action="store_true",
                        help="also refit every candidate (the baseline)")
    parser.add_argument("--validation", type=int, nargs="?", const=1, default=0,
                        choices=sorted(VALIDATION_SETS), metavar="N",
                        help="validation set N instead (1, the default: seed 2, null seeds "
                        "108-111; 2: seed 3, null seeds 112-115; 3: seed 4, 116-119; 4: seed "
                        "5, 120-123)")
    parser.add_argument("--rule", choices=[r for r in RULES if r != "every"], default="top",
                        help="the screened run's refit rule (motorjax.diagnose.job.RULES; "
                        "default top, R3, under which validation sets 1-4 ran; sequential "
                        "needs its own --out and --scratch)")
    parser.add_argument("--fit-rpm", type=lambda t: tuple(float(x) for x in t.split(",")),
                        default=(), help="RPM,…: the spectra at these speeds (of 7000, 8500) "
                        "are fit records too, not held out (needs its own --out and --scratch)")
    parser.add_argument("--out", help="the case files, summary and confusion matrix "
                        "(committed; default bench/results/diagnosis, with --validation "
                        "bench/results/diagnosis_validation, with --validation N ≥ 2 "
                        "bench/results/diagnosis_validationN)")
    parser.add_argument("--scratch", default="bench/out/diagnosis",
                        help="rig data and diagnosis states (regenerated when missing)")
    parser.add_argument("--summary-only", action="store_true")
    parser.add_argument("--family", metavar="NAME",
                        help="a fresh family of cases drawn from NAME's seed, under the "
                        "tagged method at HEAD (module docstring); its own --out default "
                        "bench/results/diagnosis_family_NAME")
    parser.add_argument("--shard", default="0/1",
                        help="I/N: run the cases k with k mod N = I (N processes side by side "
                             "use N cores; each case is one file, so shards share --out)")
    parser.add_argument("--only", help="comma-separated case ids to run, in this order "
                        "(default: all)")
    parser.add_argument("--workers", type=int, help="one case per task over a Dask "
                        "LocalCluster of N single-threaded workers (motorjax.scale_out)")
    parser.add_argument("--scheduler", help="one case per task on the Dask cluster there")
    args = parser.parse_args()
    out = Path(args.out or "bench/results/diagnosis" + (
        f"_family_{args.family}" if args.family else
        {0: "", 1: "_validation"}.get(args.validation, f"_validation{args.validation}")))
    if args.family and (args.quick or args.validation or args.only):
        parser.error("--family takes no --quick, --validation or --only")
    scratch = Path(args.scratch)
    if args.rule != "top" and (args.out is None or
                               args.scratch == parser.get_default("scratch")):
        parser.error(f"--rule {args.rule}: give it its own --out and --scratch (the case "
                     "files and states of the sets run under R3 stay as they are, and no "
                     "base fit is shared with them)")
    if args.fit_rpm and (args.out is None or args.scratch == parser.get_default("scratch")):
        parser.error("--fit-rpm changes the rig data: give it its own --out and --scratch")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    log = lambda m: print(f"[{time.perf_counter() - t0:7.1f} s] {m}", flush=True)  # noqa: E731
    if args.summary_only:
        records = [json.loads(p.read_text()) for p in sorted(out.glob("case_*.json"))]
    else:
        truth_cfg = mj.load_config("configs/atlas_truth.toml")
        fit_cfg = mj.load_config("configs/atlas_fit.toml")
        shard, n_shards = (int(x) for x in args.shard.split("/"))
        if args.family:
            method = frozen_method(out)
            chosen = [{**c, **method} for c in family_cases(
                args.family, mj.load_config("configs/atlas.toml"))]
        else:
            chosen = cases(args.quick, args.validation)
        if args.only:                                     # these cases, in this order
            by_id = {c["id"]: c for c in chosen}
            unknown = [i for i in args.only.split(",") if i not in by_id]
            if unknown:
                parser.error(f"--only: unknown case id(s) {unknown}; expected some of "
                             f"{list(by_id)}")
            chosen = [by_id[i] for i in args.only.split(",")]
        mine = chosen[shard::n_shards]
        if args.workers or args.scheduler:
            run_over_dask(mine, out, scratch, truth_cfg, fit_cfg, args, log)
        else:
            for c in mine:
                run_case(c, out, scratch, truth_cfg, fit_cfg, args.brute_force, log,
                         args.fit_rpm, args.rule)
        records = [json.loads(p.read_text()) for p in sorted(out.glob("case_*.json"))]
    summary = summarise(records)
    atomic_write_bytes(out / "summary.json", json.dumps(summary, indent=1).encode())
    atomic_write_bytes(out / "confusion.png", confusion_png(records))
    nulls = null_cases(records)
    if nulls:
        atomic_write_bytes(out / "null_pvalues_qq.png", pvalue_qq_png(
            null_screen_pvalues(nulls), f"{out.name}: screen p-values of {len(nulls)} null "
            "cases against the uniform"))
    atomic_write_bytes(out / "cases.md", case_table(records).encode())
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
