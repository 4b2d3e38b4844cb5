"""Other threads drawing from Python's global ``random`` cannot shift a run.

A Dask worker's event loop (and any library thread) may call ``random.*``
while the generation loop runs DEAP's operators.  The loop's random state must
be its own: the run below has another thread draw from the global module in
the middle of every tournament, and must still give the regression table's
bits.  (With the old mechanism, which swapped the loop's state into the global
module around operator calls, this test fails: the other thread's draws came
out of the loop's stream.)
"""

import json
import pathlib
import random
import threading

import deap.tools.selection

from neuroevo.cli import main

EXP = pathlib.Path(__file__).resolve().parents[1] / "regression" / "experiments" / "demo.yaml"
# tests/regression/test_regression_table.py, the demo row (GA, DEAP's tournament)
SHA = "2024f8b052aa8590e9e571c11bce33cc674d7c2585899401e65d16b98b63ed70"
FITNESS = 0.06895330898985418


def test_draws_of_another_thread_do_not_shift_the_run(tmp_path, capsys, monkeypatch):
    original = deap.tools.selection.selRandom
    drawn = []

    def sel_random_with_a_neighbour(individuals, k):
        t = threading.Thread(target=lambda: drawn.append([random.random() for _ in range(3)]))
        t.start()
        t.join()
        return original(individuals, k)

    monkeypatch.setattr(deap.tools.selection, "selRandom", sel_random_with_a_neighbour)
    out = tmp_path / "demo"
    assert main(["run", str(EXP), "--generations", "6", "--seed", "11",
                 "--out", str(out), "--no-progress"]) == 0
    assert drawn, "the tournament never ran: the test checks nothing"
    capsys.readouterr()
    assert main(["inspect", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["best_genome_sha256"] == SHA
    assert info["best_fitness"] == FITNESS


def test_import_replaces_nothing_and_a_block_draws_the_loops_stream():
    """Importing the operators leaves DEAP's module-level ``random`` alone; inside
    ``with PyRandom(state)`` DEAP's mutGaussian draws exactly what a ``random.Random``
    with that state gives, written out by hand (DEAP 1.4's loop: one ``random()`` per
    gene, a ``gauss(mu, sigma)`` for each gene it mutates); after the block DEAP's
    modules have ``random`` back and the global module's state never moved."""
    import subprocess
    import sys
    code = ("import random, deap.tools.mutation as m, neuroevo.evolution.operators; "
            "print(m.random is random)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"

    import deap.tools
    from neuroevo.evolution import operators
    state = operators.seeded_py_state(5)
    genes = [0.1 * i for i in range(12)]
    ref = random.Random()
    ref.setstate(operators.state_from_json(state))
    want = []
    for x in genes:
        want.append(x + ref.gauss(0.0, 0.3) if ref.random() < 0.5 else x)
    global_before = random.getstate()
    with operators.PyRandom(state) as pr:
        assert deap.tools.mutation.random is operators.THREAD_RANDOM
        got, = deap.tools.mutGaussian(list(genes), [0.0] * 12, [0.3] * 12, 0.5)
    assert got == want
    assert operators.state_from_json(pr.to_json()) == ref.getstate()
    assert all(mod.random is random for mod in operators.DEAP_MODULES)
    assert random.getstate() == global_before
