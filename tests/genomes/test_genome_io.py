"""Genome files: exact round trips (single, population) and each refusal."""

import json

import numpy as np
import pytest

from genomes import ENCODINGS, make_encoding
from genomes.io import (GenomeFileError, load_genome, load_population, save_genome,
                        save_population)
from neuroevo.errors import UserError

# a second variant per encoding (a new encoding adds its own)
SECOND = {"direct": {"n_inter": 3, "masks": True},
          "common_drive": {"n_inter": 3, "order": "sized", "common_noise_sigma_mV": 2.0,
                           "common_noise_band_hz": [0.5, 4.0]}}
ENC_CASES = [(n, p) for n in sorted(ENCODINGS) for p in ({}, SECOND[n])]


@pytest.fixture(params=ENC_CASES, ids=lambda c: f"{c[0]}-{len(c[1])}")
def enc(request):
    return make_encoding(request.param[0], **request.param[1])


def _awkward_genes(enc, n, seed=0):
    # values whose decimal form is long: repr round trip must keep every bit
    rng = np.random.default_rng(seed)
    g = enc.random_genomes(rng, n)
    g[:, 0] = [np.nextafter(0.1, 1.0), 5e-324, -0.0][: n] + [1 / 3] * max(0, n - 3)
    return g


def test_single_round_trip_bit_exact(tmp_path, enc):
    g = _awkward_genes(enc, 1)[0]
    p = save_genome(tmp_path / "best.json", enc, g, fitness=[0.25, np.inf],
                    metadata={"generation": 7, "note": "best"})
    rec = load_genome(p)
    assert rec.encoding == enc and rec.encoding.name == enc.name
    assert rec.genes.dtype == np.float64 and rec.genes.tobytes() == g.tobytes()
    assert rec.fitness.tolist() == [0.25, np.inf]
    assert rec.metadata == {"generation": 7, "note": "best"}
    json.loads(p.read_text())  # strict JSON (no NaN/Infinity literals)
    assert "Infinity" not in p.read_text()


def test_population_round_trip_bit_exact(tmp_path, enc):
    g = _awkward_genes(enc, 6, seed=1)
    fit = np.array([[1.0, 2.0], [np.nan, -np.inf], [0.1, 0.2], [3, 4], [5, 6], [7, 8]])
    p = save_population(tmp_path / "pop.json", enc, g, fitness=fit)
    rec = load_population(p)
    assert rec.genes.shape == g.shape and rec.genes.tobytes() == g.tobytes()
    assert np.array_equal(rec.fitness, fit, equal_nan=True)
    assert rec.metadata == {}
    # decode of the read genes is the decode of the written ones
    assert np.array_equal(enc.decode(rec.genes).w, enc.decode(g).w)
    p2 = save_population(tmp_path / "pop2.json", enc, g)
    assert load_population(p2).fitness is None


def test_save_refuses_bad_genes(tmp_path):
    enc = make_encoding("direct")
    with pytest.raises(ValueError, match="shape"):
        save_genome(tmp_path / "x.json", enc, np.zeros(enc.n_genes + 1))
    g = np.zeros(enc.n_genes)
    g[3] = np.nan
    with pytest.raises(ValueError, match="finite"):
        save_genome(tmp_path / "x.json", enc, g)
    assert not list(tmp_path.iterdir())


def _good(tmp_path, kind="single"):
    enc = make_encoding("direct", n_inter=2, n_cmd=2)
    g = enc.random_genomes(np.random.default_rng(0), 2)
    if kind == "single":
        p = save_genome(tmp_path / "g.json", enc, g[0])
    else:
        p = save_population(tmp_path / "g.json", enc, g)
    return p, json.loads(p.read_text())


def _mut(fn):
    def edit(d):
        fn(d)
        return d
    return edit


REFUSALS = [
    ("wrong gene length", _mut(lambda d: d["genes"].pop()), r"has \d+ genes, the encoding needs"),
    ("unknown encoding", _mut(lambda d: d.update(encoding="neat")), r"unknown encoding 'neat' \(known: common_drive, direct"),
    ("unknown version", _mut(lambda d: d.update(version=2)), r"unsupported genome file version 2"),
    ("unknown format", _mut(lambda d: d.update(format="something-else")), r"not a genome file"),
    ("nan gene", _mut(lambda d: d["genes"].__setitem__(1, float("nan"))), r"genes\[1\] is not finite"),
    ("inf gene", _mut(lambda d: d["genes"].__setitem__(0, float("inf"))), r"genes\[0\] is not finite"),
    ("string gene", _mut(lambda d: d["genes"].__setitem__(2, "1.0")), r"genes\[2\] is not a number"),
    ("missing genes", _mut(lambda d: d.pop("genes")), r"missing key 'genes'"),
    ("missing params", _mut(lambda d: d.pop("params")), r"missing key 'params'"),
    ("bad params", _mut(lambda d: d["params"].update(n_inter=-4)), r"params: .*n_inter"),
    ("unknown param", _mut(lambda d: d["params"].update(colour="red")), r"params: .*colour"),
    ("n_genes mismatch", _mut(lambda d: d.update(n_genes=5)), r"n_genes is 5"),
    ("population as single", None, r"holds kind 'population'"),
    ("bad fitness", _mut(lambda d: d.update(fitness=["fast"])), r"fitness\[0\]"),
]


@pytest.mark.parametrize("what,edit,msg", REFUSALS, ids=[r[0] for r in REFUSALS])
def test_refusals_name_file_and_problem(tmp_path, what, edit, msg):
    if edit is None:
        p, _ = _good(tmp_path, "population")
    else:
        p, d = _good(tmp_path)
        # allow_nan: the file may hold NaN/Infinity literals (another writer's), and must be refused
        p.write_text(json.dumps(edit(d)))
    with pytest.raises(GenomeFileError, match=msg) as e:
        load_genome(p)
    text = str(e.value)
    assert str(p) in text and "\n" not in text
    assert isinstance(e.value, ValueError) and isinstance(e.value, UserError)


@pytest.mark.parametrize("content,msg", [
    ("{not json", "not valid JSON"),
    ("", "not valid JSON"),
    ("[1, 2, 3]", "not a genome file"),
    ('{"hello": "world"}', "not a genome file"),
    ('{"format": "neuroevo-genome"}', "unsupported genome file version None"),
])
def test_refuses_non_genome_files(tmp_path, content, msg):
    p = tmp_path / "x.json"
    p.write_text(content)
    with pytest.raises(GenomeFileError, match=msg):
        load_population(p)


def test_refuses_missing_file_and_binary(tmp_path):
    with pytest.raises(GenomeFileError, match="no such file"):
        load_genome(tmp_path / "nope.json")
    p = tmp_path / "b.npz"
    p.write_bytes(b"PK\x03\x04\xff\xfe\x00")
    with pytest.raises(GenomeFileError, match=str(p).replace("\\", "\\\\")):
        load_genome(p)


def test_population_refusals(tmp_path):
    p, d = _good(tmp_path, "population")
    d["genes"][1] = d["genes"][1][:-1]
    p.write_text(json.dumps(d))
    with pytest.raises(GenomeFileError, match=r"genes\[1\] has"):
        load_population(p)
    p, d = _good(tmp_path, "population")
    d["genes"] = []
    p.write_text(json.dumps(d))
    with pytest.raises(GenomeFileError, match="non-empty"):
        load_population(p)
    p, d = _good(tmp_path, "single")
    with pytest.raises(GenomeFileError, match="holds kind 'single'"):
        load_population(p)


def test_metadata_numpy_values_and_rewrite_is_atomic(tmp_path):
    enc = make_encoding("direct", n_inter=2)
    g = enc.random_genomes(np.random.default_rng(0), 1)[0]
    p = save_genome(tmp_path / "g.json", enc, g, metadata={"generation": np.int64(4), "v": np.arange(2)})
    assert load_genome(p).metadata == {"generation": 4, "v": [0, 1]}
    save_genome(p, enc, g * 0.5)  # overwrite in place: no temp files left behind
    assert [x.name for x in tmp_path.iterdir()] == ["g.json"]
    assert load_genome(p).genes.tobytes() == (g * 0.5).tobytes()
