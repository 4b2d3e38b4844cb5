"""``neuroevo study ...``: the study subcommands (registered by ``neuroevo.cli``; the CLI
layer, beside it: these functions read argparse namespaces, the library in
``neuroevo.study`` never does).

::

    neuroevo study run STUDY.yaml --out DIR [--backend local|dask] [--workers N]
                       [--scheduler ADDR] [--threads T] [--progress] [--no-report]
    neuroevo study resume DIR [--backend local|dask] [--workers N] [--scheduler ADDR]
                       [--threads T] [--progress]
    neuroevo study report DIR [--json] [--no-plots]
    neuroevo study validate STUDY.yaml
    neuroevo study columns STUDY.yaml [--condition C]
    neuroevo study replay RESULTS --condition C --seed S [--probe NAME] --out F.mcap
    neuroevo study schema [--out FILE]
"""
from __future__ import annotations

import json
import pathlib
import sys

from neuroevo.errors import UserError

__all__ = ["add_parser", "cmd_schema"]


def _dask(args):
    backend = args.backend
    if backend is None and (args.scheduler or args.workers is not None):
        backend = "dask"
    if backend == "local" and (args.scheduler or args.workers is not None):
        raise UserError("--scheduler and --workers need --backend dask, not --backend local")
    if backend != "dask":
        return None
    if args.scheduler and args.workers is not None:
        raise UserError("give either --scheduler (connect to a cluster) or --workers (start one)")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: expected an integer >= 1, got {args.workers}")
    return {"scheduler": args.scheduler} if args.scheduler else {"workers": args.workers or 2}


def _threads(args):
    if args.threads is not None and args.threads < 1:
        raise UserError(f"--threads: expected an integer >= 1, got {args.threads}")
    return args.threads


def _summary(res) -> None:
    t = res.timings
    print(f"{res.out}: {t['n_runs']} runs ({t['already_done']} already done), "
          f"{t['total_s']:.1f} s, outside the runs {100 * (t['outside_share'] or 0):.2f} %")
    if res.report is not None:
        print(f"report: {res.out / 'study.md'}, {res.out / 'study.json'}")
        _verdict_lines(res.report)


def _verdict_lines(rep: dict) -> None:
    """Each registered hypothesis and its verdict, one line each (when the study has them)."""
    sec = rep.get("predictions")
    if sec:
        from neuroevo.study.predictions import summary_lines
        head = "registered hypotheses" + ("" if sec["complete"] else
                                          f" (incomplete: {len(sec['missing'])} runs missing)")
        print(f"{head}:")
        for line in summary_lines(sec):
            print(f"  {line}")


def _early_forkserver(dask) -> None:
    """Start the local workers' forkserver before the rest of the study code is imported:
    its preload is the longest part of a study's start."""
    if dask and not dask.get("scheduler"):
        from neuroevo.study.common import start_forkserver
        start_forkserver()


def cmd_run(args) -> int:
    from neuroevo.study.common import process_age_s
    dask = _dask(args)
    _early_forkserver(dask)
    from neuroevo.study.run import run_study
    res = run_study(args.study, args.out, dask=dask, threads=_threads(args),
                    progress=args.progress, report=not args.no_report, before_s=process_age_s())
    _summary(res)
    return 0


def cmd_resume(args) -> int:
    from neuroevo.study.common import process_age_s
    dask = _dask(args)
    _early_forkserver(dask)
    from neuroevo.study.run import resume_study
    res = resume_study(args.dir, dask=dask, threads=_threads(args),
                       progress=args.progress, report=not args.no_report,
                       before_s=process_age_s())
    _summary(res)
    return 0


def _report_results(d: pathlib.Path, as_json: bool) -> int:
    """``study report`` on a committed results folder (study.json, study.csv, no runs): the
    registered verdicts recomputed from study.csv; exit 1 if they differ from study.json's."""
    from neuroevo.study.predictions import summary_lines, verdicts_of_results
    sec = verdicts_of_results(d)
    stored = json.loads((d / "study.json").read_text(encoding="utf-8"))["predictions"]
    same = ([(h["id"], h["verdict"], h["p_corrected"]) for h in sec["hypotheses"]]
            == [(h["id"], h["verdict"], h["p_corrected"]) for h in stored["hypotheses"]])
    if as_json:
        print(json.dumps({"predictions": sec, "same_as_study_json": same}, sort_keys=False))
    else:
        print(f"{d}: registered hypotheses, recomputed from study.csv "
              f"({'the same as' if same else 'DIFFERENT FROM'} study.json's):")
        for line in summary_lines(sec):
            print(line)
    return 0 if same else 1


def cmd_report(args) -> int:
    from neuroevo.study.report import write_report
    from neuroevo.study.run import load_resolved, run_side_jobs
    d = pathlib.Path(args.dir)
    if not (d / "study.resolved.json").is_file() and (d / "study.json").is_file() \
            and (d / "study.csv").is_file():
        return _report_results(d, args.json)
    rs, _ = load_resolved(args.dir)
    run_side_jobs(args.dir, rs)          # baselines, random sample: each once, if missing
    rep = write_report(args.dir, plots=not args.no_plots)
    if args.json:
        print(json.dumps(rep, sort_keys=False))
    else:
        print((pathlib.Path(args.dir) / "study.md").read_text(encoding="utf-8"))
    return 0


def cmd_validate(args) -> int:
    from neuroevo.study.schema import load_study
    rs = load_study(args.study)
    n = len(rs.conditions) * len(rs.study.seeds)
    print(f"ok: {args.study}: {len(rs.conditions)} conditions x {len(rs.study.seeds)} seeds = "
          f"{n} runs, reference {rs.study.reference}, probe {rs.study.probe}")
    return 0


def cmd_columns(args) -> int:
    """The per-run columns each condition's runs will have (what ``predictions`` may name)."""
    from neuroevo.study.columns import study_columns
    from neuroevo.study.schema import load_study
    rs = load_study(args.study)
    cols = study_columns(rs.experiments, int(rs.study.permutations))
    if args.condition is not None and args.condition not in cols:
        raise UserError(f"--condition: {args.condition!r} is not a condition of {args.study} "
                        f"(known: {', '.join(cols)})")
    for c, cc in cols.items():
        if args.condition in (None, c):
            print(f"{c}: {' '.join(cc)}")
    return 0


def cmd_replay(args) -> int:
    from neuroevo.study.replay import replay_champion
    if args.seed < 0:
        raise UserError(f"--seed: expected an integer >= 0, got {args.seed}")
    r = replay_champion(args.results, args.condition, args.seed, out=args.out, probe=args.probe)
    where = f"probe {r['probe']}" if r["probe"] else (f"task episodes of generation "
                                                       f"{r['generation']}, individual {r['index']}")
    print(f"replay: {r['path']}")
    print(f"  {args.condition} seed {args.seed}, on the {where}: {r['episodes']} episodes x "
          f"{r['steps']} steps, {sum(r['counts'].values())} messages on {len(r['counts'])} topics")
    if r["matches"] is not None:
        same = "equal bit for bit" if r["matches"] else "DIFFERENT (not reproduced)"
        print(f"  weighted cost {r['cost']!r} (the champion's {r['score']!r}): {same}")
        if not r["matches"]:
            print("error: the replayed cost differs from the champion's", file=sys.stderr)
            return 1
    else:
        print(f"  weighted cost on the probe {r['cost']!r}")
    return 0


def _study_schema() -> dict:
    from neuroevo.study.schema import study_json_schema
    return study_json_schema()


def cmd_schema(args) -> int:
    """Print ``args.make_schema()`` as indented JSON, or write it to ``args.out``.

    Serves both ``neuroevo schema`` (the experiment schema) and ``neuroevo study schema``
    (the study schema): each parser sets ``make_schema``."""
    text = json.dumps(args.make_schema(), indent=2) + "\n"
    if args.out:
        try:
            pathlib.Path(args.out).write_text(text, encoding="utf-8")
        except OSError as exc:
            raise UserError(f"{args.out}: cannot write ({exc.strerror})") from None
    else:
        sys.stdout.write(text)
    return 0


def add_parser(sub, parser_class, progress_flags) -> None:
    """Register ``study`` and its subcommands on the top-level subparsers ``sub``."""
    st = sub.add_parser("study", help="studies: one experiment under named conditions x seeds, "
                        "with statistics")
    ss = st.add_subparsers(dest="study_cmd", metavar="STUDY_COMMAND", parser_class=parser_class)
    ss.required = True

    def backend_flags(sp):
        sp.add_argument("--backend", choices=("local", "dask"), help="local: one run after "
                        "another here; dask: several runs at once, one per worker")
        sp.add_argument("--workers", type=int, metavar="N", help="start a Dask LocalCluster of N "
                        "single-threaded workers (implies --backend dask; default 2)")
        sp.add_argument("--scheduler", metavar="ADDR", help="run on the Dask cluster at "
                        "tcp://HOST:PORT (implies --backend dask)")
        sp.add_argument("--threads", type=int, metavar="T", help="numba threads of each local "
                        "run (default: all cores)")
        sp.add_argument("--no-report", action="store_true", help="do not write the report at "
                        "the end")

    r = ss.add_parser("run", help="run every (condition, seed) of a study, then report")
    r.add_argument("study", metavar="STUDY.yaml")
    r.add_argument("--out", metavar="DIR", required=True, help="the study folder (new or empty)")
    backend_flags(r)
    progress_flags(r)
    r.set_defaults(func=cmd_run)

    s = ss.add_parser("resume", help="finish what is missing in a study folder (same bits)")
    s.add_argument("dir", metavar="DIR")
    backend_flags(s)
    progress_flags(s)
    s.set_defaults(func=cmd_resume)

    p = ss.add_parser("report", help="statistics over seeds: study.json, study.csv, study.md, plots")
    p.add_argument("dir", metavar="DIR")
    p.add_argument("--json", action="store_true", help="print study.json on stdout")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.set_defaults(func=cmd_report)

    v = ss.add_parser("validate", help="check a study file (every condition) without running it")
    v.add_argument("study", metavar="STUDY.yaml")
    v.set_defaults(func=cmd_validate)

    co = ss.add_parser("columns", help="the per-run columns (study.csv) each condition's runs "
                       "will have: what a predictions block may name as its statistic")
    co.add_argument("study", metavar="STUDY.yaml")
    co.add_argument("--condition", metavar="C", help="only this condition")
    co.set_defaults(func=cmd_columns)

    rp = ss.add_parser("replay", help="replay one champion from a study's results folder alone "
                       "(conditions/C.yaml, champions/C-sS.json) into an MCAP replay log")
    rp.add_argument("results", metavar="RESULTS", help="a study folder or its committed results "
                    "(with conditions/ and champions/)")
    rp.add_argument("--condition", metavar="C", required=True)
    rp.add_argument("--seed", metavar="S", type=int, required=True)
    rp.add_argument("--probe", metavar="NAME", help="replay on this analyze probe (e.g. ramp) "
                    "instead of the run's task episodes")
    rp.add_argument("--out", metavar="F.mcap", required=True, help="the MCAP file to write")
    rp.set_defaults(func=cmd_replay)

    sc = ss.add_parser("schema", help="print the study JSON Schema")
    sc.add_argument("--out", metavar="FILE")
    sc.set_defaults(func=cmd_schema, make_schema=_study_schema)
