"""Fixtures of the study tests.

- ``study_files``: ``write(study_text, base=None) -> path`` writes ``base.yaml``
  (``base``, or the tiny experiment a study's conditions start from) and
  ``study.yaml`` into ``tmp_path`` and returns the study file's path;
- ``tiny_base``: that tiny experiment's YAML text.
"""
import pytest

#: The smallest study base: 6 individuals of a 2-command 2-interneuron direct network,
#: 3 generations of one 0.5 s hold episode.
TINY_BASE = """\
name: tiny
seed: 5
population: 6
generations: 3
encoding: {name: direct, params: {n_cmd: 2, n_inter: 2}}
task: {name: hold, episodes: 1, duration_s: 0.5, settle_s: 0.2}
algorithm: {name: ga, elitism: 1}
"""


@pytest.fixture
def tiny_base() -> str:
    """The YAML text of the tiny study base."""
    return TINY_BASE


@pytest.fixture
def study_files(tmp_path):
    """``write(study, base=None) -> tmp_path / "study.yaml"`` (both files written)."""
    def write(study: str, base=None):
        (tmp_path / "base.yaml").write_text(TINY_BASE if base is None else base)
        p = tmp_path / "study.yaml"
        p.write_text(study)
        return p
    return write
