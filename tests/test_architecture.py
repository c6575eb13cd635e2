"""The package's wiring: imports run one way, no private names cross modules, and
importing a library module changes nothing outside Python.

The layers, lowest first (a module may import from its own layer and those below):
schema/CLI plumbing, the result records' JSON and the least-squares solver → config (with its part tables) → physics (bearing, flexbody, rotor, excitation, em_orders,
signal, envelope, io, plots, coupling, effects, parameters) → motor → simulate/assemble → fit →
diagnose → entry points (the loader, the rig, the sweep, the faults, the rig's truth mechanisms,
every ``__main__`` and the
flexbody build and calibrate commands, the package itself).
"""

import ast
import os
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "motorjax"

LAYERS = (
    ("errors", "schema", "cli", "json_record", "least_squares", "threads"),
    ("config", "part_config"),
    ("bearing", "flexbody", "rotor", "excitation", "em_orders", "signal", "envelope", "io",
     "plots", "coupling", "effects", "parameters"),
    ("motor",),
    ("simulate", "assemble"),
    ("fit",),
    ("diagnose",),
    ("load", "rig", "sweep", "scale_out", "faults", "truths"),
)
ENTRY_POINTS = ("flexbody.build", "flexbody.calibrate")


def _modules(root: Path = PACKAGE) -> dict[str, Path]:
    out = {}
    for f in root.rglob("*.py"):
        parts = list(f.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def _layer(module: str) -> int:
    """Rank of a module (``motorjax.x.y``) in :data:`LAYERS`."""
    rel = module.split(".", 1)[1] if "." in module else ""
    if not rel or rel.endswith("__main__") or rel in ENTRY_POINTS:
        return len(LAYERS) - 1
    top = rel.split(".")[0]
    return next(i for i, names in enumerate(LAYERS) if top in names)


def _imports(modules) -> dict[str, set[tuple[str, str]]]:
    """module → {(imported module, imported name)}, lazy imports included."""
    graph = {}
    for m, f in modules.items():
        is_pkg = f.name == "__init__.py"
        edges = set()
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                edges |= {(a.name, "") for a in node.names if a.name.startswith("motorjax")}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = m.split(".") if is_pkg else m.split(".")[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                if mod.startswith("motorjax"):
                    edges |= {(mod, a.name) for a in node.names}
        graph[m] = edges
    return graph


def _resolve(name: str, modules) -> str:
    while name not in modules:
        name = name.rpartition(".")[0]
    return name


def test_every_module_has_a_layer():
    for m in _modules():
        _layer(m)                       # StopIteration for a package nobody placed


def import_cycle(modules) -> list[str] | None:
    """The first import cycle found (as a path of modules), None if there is none."""
    graph = {m: {_resolve(t, modules) for t, _ in edges} - {m, "motorjax"}
             for m, edges in _imports(modules).items()}
    # a submodule importing its own package's __init__ is not an edge of the cycle kind
    graph = {m: {t for t in ts if not m.startswith(t + ".")} for m, ts in graph.items()}
    state: dict[str, int] = {}

    def visit(m, path):
        state[m] = 1
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                return path[path.index(t):] + [t]
            if t not in state:
                found = visit(t, path + [t])
                if found:
                    return found
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m, [m])
            if found:
                return found
    return None


def upward_imports(modules) -> list[str]:
    bad = []
    for m, edges in _imports(modules).items():
        for target, _ in edges:
            t = _resolve(target, modules)
            if t != "motorjax" and _layer(t) > _layer(m):
                bad.append(f"{m} (layer {_layer(m)}) imports {t} (layer {_layer(t)})")
    return sorted(set(bad))


def test_no_import_cycles():
    cycle = import_cycle(_modules())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_no_upward_imports():
    bad = upward_imports(_modules())
    assert not bad, "\n".join(bad)


def test_no_private_name_crosses_a_module():
    """Nor do the tests and benchmarks reach into a module's private names."""
    root = PACKAGE.parent
    users = {**_modules(), **{str(f.relative_to(root)): f for folder in ("tests", "bench")
                              for f in (root / folder).glob("*.py")}}
    bad = [f"{m} imports {name} from {mod}" for m, edges in _imports(users).items()
           for mod, name in edges if name.startswith("_") and not name.startswith("__")]
    assert not bad, "\n".join(sorted(bad))


def test_the_checks_find_a_planted_cycle_and_upward_import(tmp_path):
    """A synthetic package whose config imports the fit (and back): both are reported."""
    pkg = tmp_path / "motorjax"
    (pkg / "fit").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "config.py").write_text("from motorjax.fit.job import fit\n")
    (pkg / "fit" / "__init__.py").write_text("")
    (pkg / "fit" / "job.py").write_text("def fit():\n    from motorjax.config import x\n")
    modules = _modules(pkg)
    assert import_cycle(modules) in (["motorjax.config", "motorjax.fit.job", "motorjax.config"],
                                     ["motorjax.fit.job", "motorjax.config", "motorjax.fit.job"])
    assert upward_imports(modules) == ["motorjax.config (layer 1) imports motorjax.fit.job "
                                       "(layer 5)"]


def test_importing_the_library_changes_no_environment_variable():
    """XLA_FLAGS and the like are the entry points' business, set before JAX starts
    (``motorjax.cli.use_all_cpu_cores``), never a side effect of an import."""
    names = sorted(m for m in _modules() if not m.endswith("__main__"))
    code = ("import os, importlib; before = dict(os.environ)\n"
            f"for m in {names!r}: importlib.import_module(m)\n"
            "changed = sorted(k for k in set(before) | set(os.environ) "
            "if before.get(k) != os.environ.get(k))\n"
            "assert not changed, changed")
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]


def test_the_sharding_entry_points_set_xla_flags_only_when_run():
    for path in (PACKAGE / "sweep.py", PACKAGE / "rig" / "__main__.py"):
        src = path.read_text()
        top_calls = [n for n in ast.parse(src).body
                     if isinstance(n, ast.Expr) and isinstance(n.value, ast.Call)]
        assert not top_calls, f"{path}: module-level calls with side effects"
        assert "use_all_cpu_cores()" in src.split('if __name__ == "__main__":', 1)[1], path


def imported_closure(start: str, modules) -> set[str]:
    """The modules of ``modules`` that ``start`` imports, directly or through others
    (lazy imports included; a package's ``__init__`` counts as importing its modules'
    names only where it names them)."""
    graph = _imports(modules)
    seen, todo = set(), [start]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        for mod, name in graph.get(m, ()):
            target = f"{mod}.{name}" if f"{mod}.{name}" in modules else _resolve(mod, modules)
            todo += [target] + ([_resolve(mod, modules)] if target != mod else [])
    return seen


def test_the_fit_recovery_method_leaves_out_only_code_it_never_imports():
    """bench/fit_recovery.py names a case's method by the last commit of its paths but
    METHOD_EXCLUDED, so that work on those leaves its 24 truths' case files current:
    nothing it imports, directly or through the library, may lie there."""
    root = PACKAGE.parent
    script = root / "bench" / "fit_recovery.py"
    assigned = {t.id: n.value for n in ast.parse(script.read_text()).body
                if isinstance(n, ast.Assign) for t in n.targets if isinstance(t, ast.Name)}
    excluded = ast.literal_eval(assigned["METHOD_EXCLUDED"])
    modules = {**_modules(), "bench.fit_recovery": script}
    used = imported_closure("bench.fit_recovery", modules)
    assert "motorjax.fit.job" in used and "motorjax.rig" in used
    prefixes = [p.replace("/", ".") for p in excluded]
    bad = sorted(m for m in used if any(m == p or m.startswith(p + ".") for p in prefixes))
    assert not bad, f"bench/fit_recovery.py imports {bad}, which METHOD_EXCLUDED leaves out"
