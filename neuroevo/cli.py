"""The ``neuroevo`` command line.

Subcommands (``neuroevo SUBCOMMAND --help`` for each)::

    run EXPERIMENT.yaml [--out RUN_DIR] [--generations N] [--seed S] [--backend local|dask]
                        [--threads T] [--scheduler ADDR] [--workers W] [--set KEY=VALUE ...]
    resume RUN_DIR [--generations N] [--force] [--backend local|dask] [--threads T]
                   [--scheduler ADDR] [--workers W]
    replay RUN_DIR [--generation G] [--genome FILE] [--out FILE] [--plots DIR]
    analyze RUN_DIR [--generation G] [--genome FILE] [--probe NAME] [--permutations K] [--shuffle K]
                    [--seed S] [--json] [--plots DIR]
    baseline NAME EXPERIMENT.yaml --out FILE [--set KEY=VALUE ...]
    validate EXPERIMENT.yaml [--set KEY=VALUE ...] [--print]
    inspect RUN_DIR [--json]
    export RUN_DIR [--generation G | --genome FILE] --format nir --out FILE.nir
    schema [--out FILE]
    bench [--quick] [--skip-cold] [--kernel lockstep|pair|both]
    demo [--out RUN_DIR] [--generations N]

Exit status: 0 success; 2 user error (bad or missing file, bad key, type or
range, unknown name, refused resume, run folder in use, disk full): one line on
stderr, no traceback (the library raises ``ValueError`` for bad input, its
``neuroevo.errors.UserError`` among them; this module alone maps them to exit 2); 1 anything else (an internal error, with its traceback);
130 / 143 interrupted by SIGINT / SIGTERM (run and resume first checkpoint the
last complete generation and say so in one line).
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import warnings
from typing import Optional, Sequence

import yaml

from neuroevo.errors import UserError

__all__ = ["main", "build_parser"]


#: The --set example of the help (tests run it on experiments/demo.yaml).
SET_EXAMPLE = "--set population=8 --set task.duration_s=2.0"


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (exit status 2)."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"error: {self.prog}: {message} (see --help)\n")


def _overrides(args) -> dict:
    """Dotted-key overrides from the run/validate flags."""
    ov: dict = {}
    for item in getattr(args, "set", None) or []:
        if "=" not in item:
            raise UserError(f"--set {item!r}: expected KEY=VALUE (e.g. --set population=8)")
        key, _, text = item.partition("=")
        key = key.strip()
        if not key or any(not p for p in key.split(".")):
            raise UserError(f"--set {item!r}: bad key {key!r}")
        try:
            ov[key] = yaml.safe_load(text) if text.strip() else ""
        except yaml.YAMLError:
            raise UserError(f"--set {item!r}: cannot parse the value {text!r}") from None
    if getattr(args, "generations", None) is not None:
        ov["generations"] = args.generations
    if getattr(args, "seed", None) is not None:
        ov["seed"] = args.seed
    backend = getattr(args, "backend", None)
    if backend is None and (getattr(args, "scheduler", None) or getattr(args, "workers", None) is not None):
        backend = "dask"  # --scheduler / --workers only make sense on dask
    if backend == "local" and (getattr(args, "scheduler", None) or getattr(args, "workers", None) is not None):
        raise UserError("--scheduler and --workers need --backend dask, not --backend local")
    if backend == "local":
        ov["backend"] = {"name": "local"}
        if args.threads is not None:
            ov["backend"]["threads"] = args.threads
    elif backend == "dask":
        ov["backend"] = {"name": "dask"}
        if args.scheduler:
            ov["backend"]["scheduler"] = args.scheduler
        if args.workers is not None:
            ov["backend"]["workers"] = args.workers
        if args.threads is not None:
            ov["backend"]["threads_per_worker"] = args.threads
    elif backend is None and getattr(args, "threads", None) is not None:
        ov["backend.threads"] = args.threads
    if getattr(args, "out", None) and getattr(args, "cmd", "") in ("run",):
        ov["output"] = str(args.out)
    return ov


def _load(path, overrides):
    from neuroevo.config import load_experiment
    return load_experiment(path, overrides or None)


# ---------------------------------------------------------------------------
# subcommands
# ---------------------------------------------------------------------------
def cmd_run(args) -> int:
    from neuroevo.runs.run import start_run
    cfg = _load(args.experiment, _overrides(args))
    res = start_run(cfg, cfg.run_dir, progress=args.progress)
    _summary(res)
    return 0


def _summary(res) -> None:
    evo = res.evo
    first = evo.records[0]["best_fitness"] if evo.records else float("nan")
    print(f"{res.run_dir}: generation {evo.generation}, best fitness {evo.best_fitness:.6g} "
          f"(generation 0: {first:.6g}), evaluations {evo.evaluations}")


def cmd_resume(args) -> int:
    from neuroevo.runs.run import resume_run
    implied = "dask" if (args.scheduler or args.workers is not None) else (
        "local" if args.threads is not None else None)
    ov = _overrides(argparse.Namespace(backend=args.backend or implied, threads=args.threads,
        scheduler=args.scheduler, workers=args.workers))
    res = resume_run(args.run_dir, generations=args.generations, force=args.force,
                     backend=ov.get("backend"), progress=args.progress)
    _summary(res)
    return 0


def cmd_replay(args) -> int:
    return _replay(args.run_dir, generation=args.generation, out=args.out, plots=args.plots,
                   genome=args.genome)


def _replay(run_dir, *, generation=None, out=None, plots=None, genome=None) -> int:
    """Replay a run folder and report it (``neuroevo replay``, and the end of ``demo``)."""
    from neuroevo.runs.replay import replay_run
    run_dir = pathlib.Path(run_dir)
    if not run_dir.is_dir():
        raise UserError(f"{run_dir}: no such run folder")
    result = replay_run(str(run_dir), generation=generation, out=out, plots_dir=plots,
                        genome_file=genome)
    if result is not None:
        desc = getattr(result, "summary", None)
        print(desc() if callable(desc) else f"replay: {getattr(result, 'path', result)}")
        if getattr(result, "note", None):
            print(f"warning: {result.note}", file=sys.stderr)
        if getattr(result, "matches", True) is False:
            print(f"error: replayed fitness {result.fitness!r} differs from the logged "
                  f"{result.logged_fitness!r}", file=sys.stderr)
            return 1
    return 0


def cmd_analyze(args) -> int:
    """``neuroevo analyze RUN_DIR [--generation G] [--genome FILE] [--probe NAME]
    [--permutations K] [--shuffle K] [--seed S] [--json] [--plots DIR]``."""
    from neuroevo.analysis.analyze import analyze_run, summary_text
    from neuroevo.analysis.command import write_analysis_plots

    if args.permutations is not None and args.permutations < 0:
        raise UserError(f"--permutations: expected an integer >= 0, got {args.permutations}")
    if args.shuffle is not None and args.shuffle < 0:
        raise UserError(f"--shuffle: expected an integer >= 0, got {args.shuffle}")
    probe = None if str(args.probe).lower() == "none" else args.probe
    res = analyze_run(args.run_dir, generation=args.generation, genome_file=args.genome,
                      probe=probe, permutations=args.permutations, seed=args.seed,
                      shuffle=args.shuffle or 0, keep_traces=args.plots is not None)
    plots = []
    if args.plots is not None:
        from neuroevo.runs.runlog import read_generations, runlog_path
        records = None
        if runlog_path(args.run_dir).is_file():
            try:
                records = read_generations(args.run_dir)
            except ValueError:
                records = None
        plots = write_analysis_plots(res, args.plots, records)
    res.pop("_traces", None)
    if args.json:
        if plots:
            res["plots"] = [str(p) for p in plots]
        sys.stdout.write(json.dumps(res, allow_nan=False, sort_keys=False) + "\n")
    else:
        print(summary_text(res))
        if plots:
            print(f"plots: {len(plots)} PNGs in {args.plots}")
    return 0


def cmd_baseline(args) -> int:
    """``neuroevo baseline NAME EXPERIMENT.yaml --out FILE``: the genome file of a
    hand-wired reference controller (``neuroevo.analysis.baselines``)."""
    from genomes import io as gio
    from neuroevo.analysis.baselines import make_baseline
    from neuroevo.config import resolve_encoding, resolve_plant

    cfg = _load(args.experiment, _overrides(args))
    genes = make_baseline(args.name, cfg)              # unknown name -> UserError
    encoding = resolve_encoding(cfg, resolve_plant(cfg))
    try:
        path = gio.save_genome(args.out, encoding, genes,
                               metadata={"baseline": args.name, "experiment": cfg.name,
                                         "source": "neuroevo.analysis.baselines"})
    except OSError as exc:
        raise UserError(f"{args.out}: cannot write ({exc.strerror or exc})") from None
    print(f"baseline {args.name}: {path} ({encoding.n_genes} genes, encoding {encoding.name})")
    return 0


def cmd_validate(args) -> int:
    from neuroevo.config import resolved_dict
    cfg = _load(args.experiment, _overrides(args))
    if args.print:
        sys.stdout.write(yaml.safe_dump(resolved_dict(cfg), sort_keys=False))
    else:
        print(f"ok: {args.experiment}: {cfg.algorithm.name}, population {cfg.population}, "
              f"generations {cfg.generations}, task {cfg.task.name}, encoding {cfg.encoding.name}")
    return 0


def cmd_inspect(args) -> int:
    from neuroevo.runs.run import inspect_run
    info = inspect_run(args.run_dir)
    if args.json:
        print(json.dumps(info, sort_keys=True))
    else:
        for k, v in info.items():
            if k == "pareto_front":
                lo = [min(row[i] for row in v) for i in range(len(v[0]))] if v else []
                v = f"{len(v)} non-dominated individuals; per-objective minima " + \
                    ", ".join(f"{x:.4g}" for x in lo)
            elif isinstance(v, dict):
                v = ", ".join(f"{kk}={vv:.6g}" if isinstance(vv, float) else f"{kk}={vv}"
                              for kk, vv in v.items())
            print(f"{k:24s} {v}")
    return 0


def cmd_export(args) -> int:
    """``neuroevo export``: one summary line; each NIR export warning one stderr line."""
    from neuroevo.export import NIRExportWarning, export_run
    if args.generation is not None and args.genome is not None:
        raise UserError("--generation and --genome: give one of them, not both")
    with warnings.catch_warnings():
        # each export warning as one stderr line, not Python's two-line form
        warnings.simplefilter("ignore", NIRExportWarning)
        res = export_run(args.run_dir, out=args.out, fmt=args.format or "nir",
                         generation=args.generation, genome=args.genome)
    for m in res.warnings:
        print(f"warning: {m}", file=sys.stderr, flush=True)
    print(res.summary())
    return 0


def _experiment_schema() -> dict:
    from neuroevo.config import experiment_json_schema
    return experiment_json_schema()


def cmd_bench(args) -> int:
    from neuroevo.bench import main as bench_main
    return bench_main(quick=args.quick, skip_cold=args.skip_cold, kernel=args.kernel)


def _find_demo() -> Optional[pathlib.Path]:
    for base in (pathlib.Path.cwd(), pathlib.Path(__file__).resolve().parents[1]):
        p = base / "experiments" / "demo.yaml"
        if p.is_file():
            return p
    return None


def cmd_demo(args) -> int:
    from neuroevo.runs import checkpoint as ck
    from neuroevo.config import ExperimentConfig, apply_overrides, resolved_dict, validate_dict
    from neuroevo.runs.run import resume_run, start_run
    path = _find_demo()
    ov = {"output": str(args.out)}
    if args.generations is not None:
        ov["generations"] = args.generations
    if path is not None:
        print(f"demo: {path}", file=sys.stderr)
        cfg = _load(path, ov)
    else:
        print("demo: experiments/demo.yaml not found; using the embedded defaults",
              file=sys.stderr)
        cfg = validate_dict(apply_overrides(resolved_dict(ExperimentConfig(name="demo")), ov),
                            "<embedded defaults>")
    run_dir = pathlib.Path(cfg.run_dir)
    res = None
    if ck.list_checkpoints(run_dir):
        try:
            res = resume_run(run_dir, generations=cfg.generations, progress=args.progress)
            print(f"demo: continued the run in {run_dir}", file=sys.stderr)
        except UserError as exc:
            # another config or code version: leave that run alone, start a new one beside it
            n = 2
            while (run_dir.parent / f"{run_dir.name}-{n}").exists():
                n += 1
            print(f"demo: not continuing {run_dir} ({exc}); starting a new run in "
                  f"{run_dir.name}-{n}", file=sys.stderr)
            run_dir = run_dir.parent / f"{run_dir.name}-{n}"
    if res is None:
        res = start_run(cfg, run_dir, progress=args.progress)
    _summary(res)
    return _replay(run_dir, plots=run_dir / "plots")


# ---------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="neuroevo", description="Evolve pulse-coded (spiking) controllers for a "
                "single-joint limb driven by two motor-unit muscles.",
                epilog="Exit status: 0 success; 2 user error (bad or missing file, key, type, "
                "range or name; refused resume), one line on stderr; 1 internal error. "
                "Example: neuroevo run experiments/demo.yaml --out runs/d1 --generations 20")
    sub = p.add_subparsers(dest="cmd", metavar="SUBCOMMAND", parser_class=_Parser)
    sub.required = True

    def progress_flags(sp):
        g = sp.add_mutually_exclusive_group()
        g.add_argument("--progress", dest="progress", action="store_const", const=True,
                       default=None, help="always show the progress bar")
        g.add_argument("--no-progress", dest="progress", action="store_const", const=False,
                       help="never show it (default: only when stderr is a terminal)")

    def backend_flags(sp):
        sp.add_argument("--threads", type=int, metavar="T", help="numba threads (local) or "
                        "threads per worker (dask)")
        sp.add_argument("--scheduler", metavar="ADDR", help="dask scheduler, tcp://HOST:PORT "
                        "(implies --backend dask)")
        sp.add_argument("--workers", type=int, metavar="W", help="dask LocalCluster workers "
                        "(implies --backend dask)")

    def set_flag(sp):
        sp.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override a key of the experiment (dotted path, YAML value), "
                             f"e.g. {SET_EXAMPLE}; repeatable")

    r = sub.add_parser("run", help="start a run of an experiment")
    r.add_argument("experiment", metavar="EXPERIMENT.yaml")
    r.add_argument("--out", metavar="RUN_DIR", help="run folder (default: the experiment's "
                   "output key, else runs/<name>)")
    r.add_argument("--generations", type=int, metavar="N", help="generations to run")
    r.add_argument("--seed", type=int, metavar="S", help="master seed")
    r.add_argument("--backend", choices=("local", "dask"), help="evaluation backend")
    backend_flags(r)
    set_flag(r)
    progress_flags(r)
    r.set_defaults(func=cmd_run)

    s = sub.add_parser("resume", help="continue a run from its newest valid checkpoint")
    s.add_argument("run_dir", metavar="RUN_DIR")
    s.add_argument("--generations", type=int, metavar="N", help="total generations to reach "
                   "(default: the run's own)")
    s.add_argument("--force", action="store_true", help="resume even if the config or the "
                   "code version changed")
    s.add_argument("--backend", choices=("local", "dask"), help="evaluate on another backend "
                   "(results are the same bits)")
    backend_flags(s)
    progress_flags(s)
    s.set_defaults(func=cmd_resume)

    rp = sub.add_parser("replay", help="re-simulate a run's best genome into replay.mcap and plots")
    rp.add_argument("run_dir", metavar="RUN_DIR")
    rp.add_argument("--generation", type=int, metavar="G", help="replay generation G's best "
                    "(default: the run's best)")
    rp.add_argument("--out", metavar="FILE", help="MCAP file (default RUN_DIR/replay.mcap)")
    rp.add_argument("--plots", metavar="DIR", help="also write PNG plots into DIR")
    rp.add_argument("--genome", metavar="FILE", help="replay this genome file (of the run's "
                    "encoding) on the run's task instead of a logged best")
    rp.set_defaults(func=cmd_replay)

    an = sub.add_parser("analyze", help="recruitment metrics of a run's best genome on its task "
                        "and on a fixed probe (docs/recruitment.md)")
    an.add_argument("run_dir", metavar="RUN_DIR")
    an.add_argument("--generation", type=int, metavar="G", help="generation G's best (run log; "
                    "default: the newest checkpoint's best)")
    an.add_argument("--genome", metavar="FILE", help="a genome file of the run's encoding instead")
    an.add_argument("--probe", default="ramp", metavar="NAME", help="fixed probe task "
                    "(default ramp; 'none': no probe)")
    an.add_argument("--permutations", type=int, default=0, metavar="K", help="Dideriksen et al. "
                    "2013: re-evaluate with the motoneuron-to-unit assignment in size order and "
                    "K random orders (default 0: no test)")
    an.add_argument("--shuffle", type=int, default=0, metavar="K", help="shuffle the champion's "
                    "motoneuron genes across each muscle's units K times, re-evaluate, report the "
                    "fitness loss beside size order (default 0: off; docs/recruitment.md)")
    an.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the random orders")
    an.add_argument("--json", action="store_true", help="one JSON object on stdout")
    an.add_argument("--plots", metavar="DIR", help="also write PNG plots of the task and the "
                    "probe episodes into DIR")
    an.set_defaults(func=cmd_analyze)

    bl = sub.add_parser("baseline", help="write a hand-wired reference controller's genome "
                        "(size-principle) for an experiment")
    bl.add_argument("name", metavar="NAME", help="baseline name (size-principle)")
    bl.add_argument("experiment", metavar="EXPERIMENT.yaml")
    bl.add_argument("--out", required=True, metavar="FILE", help="genome file to write")
    set_flag(bl)
    bl.set_defaults(func=cmd_baseline)

    v = sub.add_parser("validate", help="check an experiment file")
    v.add_argument("experiment", metavar="EXPERIMENT.yaml")
    v.add_argument("--print", action="store_true", help="print the resolved experiment (YAML)")
    set_flag(v)
    v.set_defaults(func=cmd_validate)

    i = sub.add_parser("inspect", help="summarise a run folder")
    i.add_argument("run_dir", metavar="RUN_DIR")
    i.add_argument("--json", action="store_true", help="one JSON object on stdout")
    i.set_defaults(func=cmd_inspect)

    ex = sub.add_parser("export", help="write a run's controller as a NIR graph (docs/export.md)")
    ex.add_argument("run_dir", metavar="RUN_DIR")
    ex.add_argument("--generation", type=int, metavar="G", help="generation G's best (run log; "
                    "default: the newest checkpoint's best)")
    ex.add_argument("--genome", metavar="FILE", help="a genome file of the run's encoding instead")
    ex.add_argument("--format", default="nir", metavar="FORMAT", help="export format (nir)")
    ex.add_argument("--out", required=True, metavar="FILE.nir", help="file to write")
    ex.set_defaults(func=cmd_export)

    sc = sub.add_parser("schema", help="print the experiment JSON Schema (for editors)")
    sc.add_argument("--out", metavar="FILE", help="write it to FILE instead of stdout")
    from neuroevo.cli_study import cmd_schema
    sc.set_defaults(func=cmd_schema, make_schema=_experiment_schema)

    b = sub.add_parser("bench", help="time to first generation (cold/warm numba cache), "
                       "seconds per generation, share outside the kernel")
    b.add_argument("--quick", action="store_true", help="fewer generations (a smoke run)")
    b.add_argument("--skip-cold", action="store_true",
                   help="skip the cold-cache subprocess: warm figures from this checkout's own "
                        "numba cache")
    b.add_argument("--kernel", choices=["lockstep", "pair", "both"], default=None,
                   help="closed-loop kernel of the runs (default lockstep); both: the demo with "
                        "each, interleaved, and their ratio (same bits)")
    b.set_defaults(func=cmd_bench)

    d = sub.add_parser("demo", help="run experiments/demo.yaml into runs/demo, then replay it")
    d.add_argument("--out", metavar="RUN_DIR", default="runs/demo")
    d.add_argument("--generations", type=int, metavar="N")
    progress_flags(d)
    d.set_defaults(func=cmd_demo)

    from neuroevo.cli_study import add_parser as add_study_parser
    add_study_parser(sub, _Parser, progress_flags)   # neuroevo study run|resume|report|...
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``neuroevo`` console script; returns the exit status."""
    from neuroevo.runs.run import RunInterrupted
    # the command line draws into files only: matplotlib's Agg backend (set here, not by an
    # import of the library; the library's file plots use no pyplot and need none)
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:   # reported by the subcommand's parser: "neuroevo resume: unrecognized ..."
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        sub.choices[args.cmd].error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return int(args.func(args) or 0)
    except RunInterrupted as exc:
        print(f"{exc}", file=sys.stderr, flush=True)
        return exc.exit_status
    except ValueError as exc:        # UserError and every other bad-input error of the library
        msg = " ".join(str(exc).split("\n")).strip() or type(exc).__name__
        print(f"error: {msg}", file=sys.stderr, flush=True)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # pragma: no cover - e.g. `neuroevo schema | head`
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
