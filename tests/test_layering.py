"""Imports go one way: the layers of the workbench, checked over the module graph (ast).

Every ``import`` of the project's packages is read from the sources, the ones
inside functions too (a lazy import is still a dependency).  The layers, lowest
first; a module may import its own layer and the ones below, never above:

====  ===========================================================================
 0    ``plant``                 the musculoskeletal plant (its kernels), and what every
                                package stands on: ``plant.errors`` (``UserError``),
                                ``plant.jit`` (the numba configuration), ``plant.libm``
 1    ``genomes``               encodings, the spiking network (its kernels)
 2    ``neuroevo.errors``, ``neuroevo.version``   (the error re-exported, the code version)
 3    ``neuroevo.sim``          tasks, the closed-loop kernel, evaluate, episode traces;
      ``neuroevo.metrics``      (pure metrics: recruitment of one trace, tau_b, its null)
 4    ``neuroevo.config``       the experiment schema (the task schema is sim's)
 5    ``neuroevo.evolution``    algorithms, operators, the generation loop, fitness
 6    ``neuroevo.backends``     local and Dask evaluation
 7    ``neuroevo.view``         plots, Foxglove scenes
 8    ``neuroevo.runs``         run folders: checkpoints, run log, replay, start/resume
 9    ``neuroevo.analysis``, ``neuroevo.study``, ``neuroevo.export``   (finished runs)
10    ``neuroevo.cli``, ``neuroevo.cli_study``, ``neuroevo.bench``; the public API: ``neuroevo`` (the package
      facade, its names resolved lazily), ``neuroevo.api``, ``neuroevo.plot``
====  ===========================================================================

Every module sits in the layer of its package: no module is placed apart.  Besides:
no import cycle among the units of the table (modules of one package may import each
other), and the kernels (``plant``, ``genomes``,
``neuroevo.sim.closed_loop``, ``neuroevo.sim.lockstep``, ``neuroevo.sim.lanes``, ``neuroevo.sim.block_network``) import nothing of config, evolution, runs, view or the CLI.
"""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("plant", "genomes", "neuroevo")

LAYERS = [
    ("plant",),
    ("genomes",),
    ("neuroevo.errors", "neuroevo.version"),
    ("neuroevo.sim", "neuroevo.metrics"),
    ("neuroevo.config",),
    ("neuroevo.evolution",),
    ("neuroevo.backends",),
    ("neuroevo.view",),
    ("neuroevo.runs",),
    ("neuroevo.analysis", "neuroevo.study", "neuroevo.export"),
    ("neuroevo.cli", "neuroevo.cli_study", "neuroevo.bench", "neuroevo", "neuroevo.api",
     "neuroevo.plot"),
]

KERNELS = ("plant", "genomes", "neuroevo.sim.closed_loop", "neuroevo.sim.lockstep", "neuroevo.sim.lanes",
           "neuroevo.sim.block_network")
KERNEL_FORBIDDEN = ("neuroevo.config", "neuroevo.evolution", "neuroevo.runs", "neuroevo.view",
                    "neuroevo.cli", "neuroevo.bench", "neuroevo.backends")


def _modules() -> dict[str, pathlib.Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The project module ``name`` refers to (``from pkg import obj``: ``pkg``)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imports(path: pathlib.Path) -> set[str]:
    """Project modules imported anywhere in the file (lazy imports included)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [f"{node.module}.{a.name}" for a in node.names]
        else:
            continue
        for n in names:
            if n.split(".")[0] in PACKAGES:
                m = _resolve(n)
                if m is not None:
                    out.add(m)
    return out


GRAPH = {m: _imports(p) - {m} for m, p in MODULES.items()}


def unit_of(module: str) -> tuple[int, str]:
    """``(layer index, unit)``: the longest prefix in LAYERS naming ``module``."""
    best, unit = None, ""
    for i, prefixes in enumerate(LAYERS):
        for p in prefixes:
            hit = module == p or (module.startswith(p + ".") and p != "neuroevo")
            if hit and len(p) > len(unit):
                best, unit = i, p
    if best is None:
        raise AssertionError(f"{module}: in no layer of LAYERS (add its package there)")
    return best, unit


def layer_of(module: str) -> int:
    return unit_of(module)[0]


def test_every_module_has_a_layer():
    assert {"plant.errors", "neuroevo.errors", "neuroevo.version", "plant.step", "genomes.network", "neuroevo.sim.closed_loop",
            "neuroevo.config.load", "neuroevo.cli"} <= set(MODULES)
    for m in MODULES:
        layer_of(m)


def test_no_import_goes_up():
    bad = [f"{m} (layer {layer_of(m)}) imports {d} (layer {layer_of(d)})"
           for m, deps in sorted(GRAPH.items()) for d in sorted(deps)
           if layer_of(d) > layer_of(m)]
    assert not bad, "\n".join(bad)


def test_kernels_import_no_upper_layer():
    bad = [f"{m} imports {d}" for m, deps in sorted(GRAPH.items())
           if any(m == k or m.startswith(k + ".") for k in KERNELS)
           for d in sorted(deps)
           if any(d == f or d.startswith(f + ".") for f in KERNEL_FORBIDDEN)]
    assert not bad, "\n".join(bad)


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_among_units():
    units: dict[str, set[str]] = {}
    for m, deps in GRAPH.items():
        u = unit_of(m)[1]
        units.setdefault(u, set()).update(unit_of(d)[1] for d in deps)
        units[u].discard(u)
    assert not _cycles(units), _cycles(units)


def test_the_checker_sees_a_violation():
    """The rules bite: an upward import and a cycle are found."""
    assert layer_of("neuroevo.sim.tasks") < layer_of("neuroevo.config.load")
    assert layer_of("plant.step") < layer_of("genomes.network")
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(g) == [["a", "b", "c"]]
    assert "neuroevo.config.fitness" in GRAPH["neuroevo.evolution.fitness"]
    assert "neuroevo.sim.closed_loop" in GRAPH["neuroevo.sim.evaluate"]     # lazy import seen


@pytest.mark.parametrize("pkg,allowed", [
    ("plant", ()),
    ("genomes", ("plant",)),
])
def test_base_packages(pkg, allowed):
    """plant imports nothing of the project but itself; genomes only plant."""
    bad = [f"{m} imports {d}" for m, deps in sorted(GRAPH.items())
           if m == pkg or m.startswith(pkg + ".")
           for d in sorted(deps)
           if d.split(".")[0] not in (pkg, *allowed)]
    assert not bad, "\n".join(bad)
