"""What ``neuroevo analyze --plots`` writes: :func:`write_analysis_plots` (the command
itself, which reads the argparse namespace, is ``neuroevo.cli.cmd_analyze``)."""

from __future__ import annotations

import pathlib

from neuroevo.errors import UserError

__all__ = ["write_analysis_plots"]


def write_analysis_plots(res: dict, out_dir, records=None) -> list:
    """PNG plots of an :func:`~neuroevo.analysis.analyze.analyze_genome` result made
    with ``keep_traces=True``: ``OUT/task/`` (the task's episodes, and the run
    log's plots when ``records`` are given) and ``OUT/probe/`` (the probe's
    episode); each recruitment plot's title gives rho and concordance."""
    from neuroevo.view.plots import make_plots, plot_recruitment

    out = pathlib.Path(out_dir)
    tr = res.get("_traces") or {}
    written = []
    try:
        if tr.get("task"):
            written += make_plots(tr["task"], records, out / "task")
            written.append(plot_recruitment(tr["task"][0], out / "task" / "recruitment.png",
                                            metrics=res["task"]["episodes"][0]))
        if tr.get("probe"):
            written += make_plots(tr["probe"], None, out / "probe")
            written.append(plot_recruitment(tr["probe"][0], out / "probe" / "recruitment.png",
                                            metrics=res["probe"]))
    except OSError as exc:
        raise UserError(f"{out}: cannot write the plots ({exc.strerror or exc})") from None
    return sorted(set(written))
