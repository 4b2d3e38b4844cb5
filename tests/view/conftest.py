"""Fixtures of the plot tests: run-log records with known numbers."""
import pytest


def make_records(n=5, terms=("error", "pain")):
    """``n`` run-log records (``read_generations``'s form) with hand-set statistics:
    error mean 1/(g+1), min 0.5/(g+1), max 3; pain mean 0.1 g, min 0, max 0.3 g; any
    other term mean 0.1, min 0, max 0.2; best fitness 2/(g+2)."""
    def stats(term, g):
        if term == "error":
            return {"min": 0.5 / (g + 1), "mean": 1.0 / (g + 1), "max": 3.0}
        if term == "pain":
            return {"min": 0.0, "mean": 0.1 * g, "max": 0.3 * g}
        return {"min": 0.0, "mean": 0.1, "max": 0.2}
    return [{"generation": g, "stats": {"terms": {t: stats(t, g) for t in terms}},
             "best": {"fitness": 2.0 / (g + 2)}} for g in range(n)]


def make_recruitment_records(n=5, with_rec=True):
    """``n`` run-log records with a probe's recruitment record per generation (or none):
    rho 0.1 g, its null's 97.5th percentile 0.73, concordance 0.5 and pulse shares
    S 0.5, FR 0.3, FF 0.2 in both muscles; best fitness 1/(g+1)."""
    out = []
    for g in range(n):
        m = {"rho": 0.1 * g, "rho_null_975": 0.73, "concordance": 0.5,
             "pulse_share": {"S": 0.5, "FR": 0.3, "FF": 0.2}}
        rec = {"task": None, "probe": {"name": "ramp", "muscle1": m, "muscle2": m}}
        r = {"generation": g, "stats": {"terms": {"error": {"min": 0, "mean": 1, "max": 2}}},
             "best": {"fitness": 1.0 / (g + 1)}}
        if with_rec:
            r["recruitment"] = rec
        out.append(r)
    return out


@pytest.fixture
def run_log_records():
    """``make(n=5, terms=("error", "pain")) -> records`` (:func:`make_records`)."""
    return make_records


@pytest.fixture
def recruitment_records():
    """``make(n=5, with_rec=True) -> records`` (:func:`make_recruitment_records`)."""
    return make_recruitment_records
