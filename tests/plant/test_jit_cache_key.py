"""The numba cache folder's key (``plant.jit.source_hash``) covers every kernel source.

numba checks only the file that defines a cached function; a ``law_inline`` function of
another file, inlined into it, is not checked.  ``neuroevo/sim/block_network.py`` (the
lockstep kernel's LIF, encoder and delivery loops, inlined into ``lockstep._run_block``)
uses plant.jit's decorators only, without the text ``njit``: before this test, editing it
left the old machine code in the cache (found in session 3 by a deliberate break that
a second run did not see).
"""

import plant.jit as jit


def _tree(tmp_path, body: str):
    for pkg in ("plant", "genomes"):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    sim = tmp_path / "neuroevo" / "sim"
    sim.mkdir(parents=True)
    (sim / "block_network.py").write_text(body)
    (tmp_path / "neuroevo" / "cli.py").write_text("print('no kernel here')\n")
    return sim / "block_network.py"


def test_a_law_inline_module_is_in_the_key(tmp_path, monkeypatch):
    monkeypatch.setattr(jit, "_ROOT", tmp_path)
    f = _tree(tmp_path, "from plant.jit import law_inline\n\n@law_inline\ndef f(a, b):\n    return a + b\n")
    h0 = jit.source_hash()
    f.write_text("from plant.jit import law_inline\n\n@law_inline\ndef f(a, b):\n    return b + a\n")
    assert jit.source_hash() != h0
    # a module without kernels (the CLI) stays out of the key
    h1 = jit.source_hash()
    (tmp_path / "neuroevo" / "cli.py").write_text("print('still no kernel')\n")
    assert jit.source_hash() == h1
