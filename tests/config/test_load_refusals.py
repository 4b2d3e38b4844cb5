"""Experiment files refused at load time (issue 13 items 7 and 8): an empty or
comment-only file, and an ``initial_genomes`` file that is missing, unreadable or of
another encoding.  Each is one line on stderr and exit status 2 from the CLI."""
import numpy as np
import pytest

from neuroevo.errors import UserError
from neuroevo.cli import main
from neuroevo.config import load_experiment, parse_experiment, resolve_encoding

TINY = """\
name: tiny
population: 6
generations: 1
encoding: {name: direct, params: {n_cmd: 2, n_inter: 2}}
task: {name: hold, episodes: 1, duration_s: 0.5, settle_s: 0.2}
"""


def _one_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("text", ["", "\n\n", "# nothing but a comment\n", "---\n# c\n...\n"])
def test_empty_or_comment_only_file_is_refused(tmp_path, capsys, text):
    f = tmp_path / "e.yaml"
    f.write_text(text)
    for cmd in ("validate", "run"):
        assert main([cmd, str(f)] + (["--out", str(tmp_path / "r")] if cmd == "run" else [])) == 2
        line = _one_line(capsys)
        assert f"{f}: empty experiment file" in line
    assert not (tmp_path / "r").exists()                 # no default run was started
    with pytest.raises(UserError, match="empty experiment file"):
        load_experiment(f, {"population": 8})            # overrides do not rescue it
    with pytest.raises(UserError, match="empty experiment file"):
        parse_experiment(text, "x.yaml")


def test_explicit_empty_mapping_is_still_all_defaults(tmp_path):
    f = tmp_path / "d.yaml"
    f.write_text("{}\n")
    assert load_experiment(f).population > 0


def test_missing_initial_genomes_is_refused_by_validate(tmp_path, capsys):
    f = tmp_path / "ig.yaml"
    f.write_text(TINY + f"initial_genomes: {tmp_path / 'nope.json'}\n")
    assert main(["validate", str(f)]) == 2
    line = _one_line(capsys)
    assert line == f"error: {f}:6: initial_genomes: {tmp_path / 'nope.json'}: no such file"


def test_unreadable_and_foreign_initial_genomes(tmp_path, capsys):
    from genomes import io as gio
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    f = tmp_path / "ig.yaml"
    f.write_text(TINY + f"initial_genomes: {bad}\n")
    assert main(["validate", str(f)]) == 2
    assert f"{f}:6: initial_genomes: {bad}" in _one_line(capsys)
    # a genome of another encoding (more inter neurons: another gene count)
    other = parse_experiment(TINY.replace("n_inter: 2", "n_inter: 3"), "o.yaml")
    enc = resolve_encoding(other)
    g = enc.random_genomes(np.random.default_rng(0), 1)[0]
    gio.save_genome(tmp_path / "other.json", enc, g)
    f.write_text(TINY + f"initial_genomes: {tmp_path / 'other.json'}\n")
    assert main(["validate", str(f)]) == 2
    assert "genomes of encoding" in _one_line(capsys)
    # and one of the experiment's own encoding passes
    own = resolve_encoding(parse_experiment(TINY, "t.yaml"))
    gio.save_genome(tmp_path / "own.json", own, own.random_genomes(np.random.default_rng(1), 1)[0])
    f.write_text(TINY + f"initial_genomes: {tmp_path / 'own.json'}\n")
    assert main(["validate", str(f)]) == 0
