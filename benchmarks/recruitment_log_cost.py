"""Cost of the run log's per-generation recruitment metrics (docs/recruitment.md).

Runs experiments/demo.yaml (optionally another population / generation count)
with the recruitment log on, in this process, and prints the share of each
generation spent on it: the ``recruit_s`` of the run loop's timings against
the rest of the generation (kernel evaluation, selection, variation, log,
checkpoint), measured in the same generations, so the machine's load affects
both alike.  ``NEUROEVO_RECRUITMENT_LOG`` chooses what is measured (default:
the probe)::

    python benchmarks/recruitment_log_cost.py [GENERATIONS [POPULATION]]
    NEUROEVO_RECRUITMENT_LOG=both python benchmarks/recruitment_log_cost.py 20 100
"""

import json
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    import numpy as np

    from neuroevo.config import load_experiment
    from neuroevo.runs.recruitment_log import mode_from_env
    from neuroevo.runs.run import start_run
    from neuroevo.runs.runlog import read_generations

    gens = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    pop = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    cfg = load_experiment(ROOT / "experiments" / "demo.yaml",
                          {"generations": gens, "population": pop})
    with tempfile.TemporaryDirectory() as d:
        res = start_run(cfg, pathlib.Path(d) / "run", progress=False)
        recs = [g["recruitment"] for g in read_generations(pathlib.Path(d) / "run")
                if "recruitment" in g]
    ts = res.timings[1:]                     # generation 0 includes warm-up
    rec = np.array([t.get("recruit_s", 0.0) for t in ts])
    rest = np.array([sum(v for k, v in t.items() if k not in ("gen", "recruit_s")) for t in ts])
    computed = [not r["reused"] for r in recs[1:]]
    print(json.dumps({
        "mode": mode_from_env(), "population": pop, "generations_timed": len(ts),
        "generation_without_s": round(float(rest.mean()), 4),
        "recruit_s_mean": round(float(rec.mean()), 4),
        "recruit_s_when_measured": round(float(rec[computed].mean()), 4) if any(computed) else 0.0,
        "generations_measured": int(sum(computed)), "generations_reused": len(computed) - int(sum(computed)),
        "added_share": round(float(rec.sum() / rest.sum()), 4)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
