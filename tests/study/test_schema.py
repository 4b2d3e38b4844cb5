"""The study file: strict schema, published JSON Schema, one-line errors naming the condition."""
import json
import pathlib

import jsonschema
import pytest
import yaml

from neuroevo.errors import UserError
from neuroevo.cli import main
from neuroevo.study.schema import load_study, study_json_schema

ROOT = pathlib.Path(__file__).resolve().parents[2]

STUDY = """\
name: tiny-study
base: base.yaml
conditions:
  a: {}
  nodesens: {fitness.weights.desens: 0.0}
seeds: [1, 2]
reference: a
probe: null
"""


@pytest.fixture
def write(study_files):
    """``write(study=STUDY, base=None) -> path``: ``study_files`` with this file's study."""
    return lambda study=STUDY, base=None: study_files(study, base)


def test_schema_file_is_current():
    on_disk = json.loads((ROOT / "experiments/studies/schema.json").read_text())
    assert on_disk == study_json_schema(), \
        "regenerate with: neuroevo study schema --out experiments/studies/schema.json"


def test_study_files_validate_against_the_schema():
    schema = study_json_schema()
    for p in sorted((ROOT / "experiments/studies").glob("*.yaml")):
        jsonschema.validate(yaml.safe_load(p.read_text()), schema)
        load_study(p)                       # and against the experiment schema, every condition


def test_resolves_every_condition(write):
    rs = load_study(write())
    assert rs.conditions == ["a", "nodesens"]
    assert rs.experiments["a"]["fitness"]["weights"]["desens"] == 0.5       # the default
    assert rs.experiments["nodesens"]["fitness"]["weights"]["desens"] == 0.0
    cfg = rs.run_config("nodesens", 2)
    assert cfg.seed == 2 and cfg.population == 6


def _err(capsys, argv):
    rc = main(argv)
    err = capsys.readouterr().err.strip()
    return rc, err


BAD = [
    # (what, study text change, words the one line must contain)
    ("unknown condition key", ("nodesens: {fitness.weights.desens: 0.0}",
                               "nodesens: {fitness.weights.desnes: 0.0}"),
     ["conditions.nodesens", "desnes"]),
    ("unknown top-level key in a condition", ("a: {}", "a: {populaton: 4}"),
     ["conditions.a", "populaton"]),
    ("bad value in a condition", ("a: {}", "a: {population: -1}"),
     ["conditions.a", "population"]),
    ("condition sets the seed", ("a: {}", "a: {seed: 3}"), ["conditions.a", "seed"]),
    ("duplicate seeds", ("seeds: [1, 2]", "seeds: [1, 2, 1]"), ["seeds", "seed 1", "twice"]),
    ("reference not a condition", ("reference: a", "reference: b"), ["reference", "'b'"]),
    ("unknown study key", ("probe: null", "probe: null\nrepeats: 3"), ["repeats"]),
    ("no conditions", ("conditions:\n  a: {}\n  nodesens: {fitness.weights.desens: 0.0}",
                       "conditions: {}"), ["conditions"]),
    ("missing base", ("base: base.yaml", "base: nowhere.yaml"), ["base", "nowhere.yaml"]),
    ("unknown baseline", ("probe: null", "probe: null\nbaselines: [no-such-baseline]"),
     ["baselines", "no-such-baseline"]),
]


@pytest.mark.parametrize("what,change,words", BAD, ids=[b[0] for b in BAD])
@pytest.mark.parametrize("cmd", ["validate", "run"])
def test_bad_study_one_line_exit_2(tmp_path, capsys, what, change, words, cmd, write):
    old, new = change
    assert old in STUDY
    p = write(STUDY.replace(old, new))
    argv = ["study", cmd, str(p)] + (["--out", str(tmp_path / "out")] if cmd == "run" else [])
    rc, err = _err(capsys, argv)
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "out").exists()          # nothing ran, no folder made


def test_base_that_does_not_validate(tmp_path, capsys, write, tiny_base):
    p = write(base=tiny_base.replace("population: 6", "population: many"))
    rc, err = _err(capsys, ["study", "run", str(p), "--out", str(tmp_path / "out")])
    assert rc == 2 and len(err.splitlines()) == 1
    assert "base" in err and "population" in err
    assert not (tmp_path / "out").exists()


def test_error_names_the_line_of_the_condition(write):
    p = write(STUDY.replace("nodesens: {fitness.weights.desens: 0.0}",
                                      "nodesens: {fitness.weights.desens: -1}"))
    with pytest.raises(UserError) as e:
        load_study(p)
    assert str(e.value).startswith(f"{p}:5: conditions.nodesens:")


def test_resume_a_folder_that_is_not_a_study(tmp_path, capsys):
    (tmp_path / "junk").mkdir()
    rc, err = _err(capsys, ["study", "resume", str(tmp_path / "junk")])
    assert rc == 2 and "not a study folder" in err and len(err.splitlines()) == 1
    rc, err = _err(capsys, ["study", "resume", str(tmp_path / "nowhere")])
    assert rc == 2 and "no such study folder" in err
    rc, err = _err(capsys, ["study", "report", str(tmp_path / "junk")])
    assert rc == 2 and "not a study folder" in err


def test_probe_unknown(capsys, write):
    p = write(STUDY.replace("probe: null", "probe: wobble"))
    rc, err = _err(capsys, ["study", "validate", str(p)])
    assert rc == 2 and "probe" in err and "wobble" in err
