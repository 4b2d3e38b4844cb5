"""Every registered study's committed champions replay to their recorded score, bit for bit,
on today's code: a refactor or a faster kernel must not move a published result.

One champion per study and encoding kind (the direct encoding on the seed pool, the free and
the sized common drive on graded pools), replayed by ``neuroevo study replay`` from the
committed results folder alone; the expected score is the one the study's run recorded
(``champions/C-sS.json`` metadata), not recomputed here."""
import json
import pathlib

import pytest

from neuroevo.cli import main

RESULTS = pathlib.Path(__file__).resolve().parents[2] / "experiments" / "studies" / "results"

CASES = [("control", "direct", 2), ("precision", "free", 3), ("precision", "sized", 7),
         ("seed_hypothesis", "pen_sized", 4), ("energy", "cyclic_free", 1)]


@pytest.mark.parametrize("study, condition, seed", CASES)
def test_a_committed_champion_replays_to_its_score(study, condition, seed, tmp_path, capsys):
    d = RESULTS / study
    recorded = json.loads((d / "champions" / f"{condition}-s{seed}.json").read_text())
    score = recorded["metadata"]["score"]
    rc = main(["study", "replay", str(d), "--condition", condition, "--seed", str(seed),
               "--out", str(tmp_path / "r.mcap")])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert f"weighted cost {score!r}" in out and "equal bit for bit" in out
