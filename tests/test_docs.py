"""The API reference builds from the docstrings (Sphinx autodoc, the ``docs`` extra; slow tier).

``make test-slow`` installs the extra first (``make docs`` builds the same pages).  Sphinx is
an optional dependency, so without it the test is skipped with the command that installs it.
"""
import importlib.util
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_the_api_reference_builds_and_documents_the_public_api(tmp_path):
    if importlib.util.find_spec("sphinx") is None:
        pytest.skip("Sphinx is not installed: pip install -c constraints.txt -e '.[docs]' "
                    "(make docs)")
    out = tmp_path / "html"
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, "-m", "sphinx", "-q", "-b", "html", str(ROOT / "docs" / "api"),
                        str(out)], capture_output=True, text=True, env=env, timeout=1800)
    assert r.returncode == 0, r.stderr[-3000:]
    assert not [ln for ln in r.stderr.splitlines() if "failed to import" in ln], r.stderr
    pages = {p.name: p.read_text(encoding="utf-8") for p in out.glob("*.html")}
    # each a documented object's anchor (its docstring reached the page)
    for page, anchor in [("public.html", 'id="neuroevo.api.load_run"'),
                         ("public.html", 'id="neuroevo.api.Run.champion"'),
                         ("public.html", 'id="neuroevo.plot.recruitment"'),
                         ("runs.html", 'id="neuroevo.runs.episode.Episode"'),
                         ("metrics.html", 'id="neuroevo.metrics.recruitment.recruitment_metrics"'),
                         ("metrics.html", 'id="neuroevo.metrics.order_stats.kendall_tau_b"'),
                         ("plant.html", 'id="plant.params.PlantParams"'),
                         ("genomes.html", 'id="genomes.encodings.DirectEncoding"')]:
        assert anchor in pages[page], (page, anchor)
