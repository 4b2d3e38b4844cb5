"""The size-principle reference controller's figures (docs/recruitment.md, "Reference controller").

Prints, for every ``experiments/*.yaml``, the baseline's cost on the
experiment's task (episodes of generation 0, the experiment's fitness
weights), its error term and the task's rho / concordance per muscle; then
its figures on the ramp probe (demo plant).  ``python benchmarks/reference_controller.py``
"""

import glob
import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _r(x, n=3):
    return None if x is None else round(float(x), n)


def main() -> int:
    from neuroevo.analysis.analyze import analyze_genome
    from neuroevo.analysis.baselines import make_baseline
    from neuroevo.config import load_experiment

    for f in sorted(glob.glob(str(ROOT / "experiments" / "*.yaml"))):
        cfg = load_experiment(f)
        probe = "ramp" if f.endswith("demo.yaml") else None
        r = analyze_genome(cfg, make_baseline("size-principle", cfg), probe=probe)
        t = r["task"]
        print(json.dumps({"experiment": pathlib.Path(f).name, "task": t["name"],
                          "cost": t["fitness"], "error": _r(t["terms"]["error"]),
                          "diverged": t["diverged"],
                          **{m: {"rho": _r(t[m]["rho"], 2), "concordance": _r(t[m]["concordance"], 2)}
                             for m in ("muscle1", "muscle2")}}))
        if r["probe"]:
            p = r["probe"]
            print("probe ramp:", json.dumps({"cost": _r(p["cost"]), "error": _r(p["terms"]["error"]), **{
                m: {"rho": _r(p[m]["rho"], 2), "rho_null_975": _r(p[m]["rho_null_975"], 2),
                    "concordance": _r(p[m]["concordance"], 2),
                    "threshold_fraction": [_r(x, 2) for x in p[m]["threshold_fraction"]],
                    "pulse_share": {k: _r(v, 2) for k, v in p[m]["pulse_share"].items()},
                    "min_c0_ratio": {k: _r(v, 3) for k, v in p[m]["min_c0_ratio"].items()}}
                for m in ("muscle1", "muscle2")}}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
