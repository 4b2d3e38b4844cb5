"""The study's Dask workers start warm: forked from a forkserver that imported what the
runs need (``neuroevo.study.worker_preload``), with no kernel run and no thread started
there, and nothing for the report only (scipy.stats, matplotlib: the workers wait for
the forkserver's import)."""
import sys

from neuroevo.study.run import _local_cluster


def _state():
    import os
    import threading
    return {"pid": os.getpid(), "preloaded": "neuroevo.study.worker_preload" in sys.modules,
            "modules": [m for m in ("neuroevo.runs.run", "neuroevo.analysis.analyze",
                                    "scipy.stats", "matplotlib.pyplot") if m in sys.modules]}


def test_workers_forked_warm():
    from distributed import Client
    cluster = _local_cluster(2)
    client = Client(cluster, set_as_default=False)
    try:
        states = list(client.run(_state).values())
    finally:
        client.close()
        cluster.close()
    assert len(states) == 2 and len({s["pid"] for s in states}) == 2
    for s in states:
        assert s["preloaded"], s
        assert s["modules"] == ["neuroevo.runs.run", "neuroevo.analysis.analyze"], s


def test_process_age_counts_from_the_process_start():
    """A study's set-up is counted from its process's start (``process_age_s``): in a fresh
    interpreter that sleeps 0.3 s first, the age is at least that, and not far more."""
    import subprocess
    code = ("import time; time.sleep(0.3)\n"
            "from neuroevo.study.common import process_age_s\n"
            "print(process_age_s())")
    age = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               check=True).stdout)
    if not sys.platform.startswith("linux"):
        assert age == 0.0                      # no /proc: not counted
        return
    assert 0.29 <= age < 20.0, age
