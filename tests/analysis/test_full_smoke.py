"""Slow: the whole smoke profile (every method, three seeds) through figures, table and claims.

The fast tests use the cheap methods only; this one runs the runner's real smoke grid of every
method so that every claim's test meets the methods it compares. The smoke budget says nothing
about the methods, so the verdicts themselves are not asserted: only that every sim claim reaches
a verdict (holds, refuted or inconclusive) instead of 'not enough data', and that the outputs repeat.
"""

from __future__ import annotations

import pytest

from benchmark.analysis import claims, generate_all, load_results

SIM_CLAIMS = (
    "trains-faster",
    "converges-higher",
    "adapts-better",
    "zero-trial",
    "demo-beginning",
    "residual-convergence",
    "hand-engineered-poor",
)


@pytest.mark.slow
def test_every_sim_claim_reaches_a_verdict_on_the_smoke_profile(tmp_path, grid_runner):
    pytest.importorskip("benchmark.cli", reason="the runner is not importable yet")
    results_dir = tmp_path / "results"
    done = grid_runner(results_dir, ["--seeds", "0", "1", "2"])
    assert done.returncode == 0, done.stderr[-2000:]
    verdicts = {claim.key: verdict for claim, verdict in claims.evaluate(load_results(results_dir))}
    for key in SIM_CLAIMS:
        assert verdicts[key].status in (claims.HOLDS, claims.REFUTED, claims.INCONCLUSIVE), (
            key,
            verdicts[key],
        )
    first = generate_all(results_dir, tmp_path / "a")
    second = generate_all(results_dir, tmp_path / "b")
    assert [p.read_bytes() for p in first] == [p.read_bytes() for p in second]
