"""A4 RANSAC line fit."""

import numpy as np

from modules.lanegeom.difference import fit_difference
from modules.lanegeom.ransac import RansacParams, match_cutoff, ransac_fit

TRUE = np.array([0.002, -0.05, 1.7])
PARAMS = RansacParams(cutoff_min=0.1, cutoff_max=0.2, dist_min=5.0, dist_max=40.0)


def _planted(seed, n=400, outliers=0.4, noise=0.05, coeffs=TRUE):
    rng = np.random.default_rng(seed)
    y = rng.uniform(3.0, 40.0, n)
    x = np.polyval(coeffs, y) + rng.normal(0.0, noise, n)
    bad = rng.random(n) < outliers
    x[bad] = rng.uniform(-6.0, 6.0, bad.sum())
    return x, y, bad


def _max_error(coeffs, truth=TRUE):
    y = np.linspace(3.0, 40.0, 75)
    return np.abs(np.polyval(coeffs, y) - np.polyval(truth, y)).max()


def test_finds_a_planted_curve_among_40_percent_outliers_in_99_of_100_seeds():
    found = 0
    for seed in range(100):
        x, y, _ = _planted(seed)
        best = ransac_fit(x, y, PARAMS, np.random.default_rng(seed))[0]
        found += _max_error(best.coeffs) < 0.15
    assert found >= 99


def test_the_seeded_candidate_wins_when_it_is_right():
    # Few good points and few hypotheses: random subsets rarely hit the curve, the seed does.
    x, y, _ = _planted(7, n=120, outliers=0.75)
    wrong = np.array([[0.0, 0.0, -3.0]])
    res = ransac_fit(x, y, RansacParams(n_hypotheses=10, cutoff_min=0.1, cutoff_max=0.2),
                     np.random.default_rng(1), seeds=np.vstack([wrong, TRUE]))
    assert res[0].seed_index == 1 and _max_error(res[0].coeffs) < 0.1
    # A wrong seed does not beat the random hypotheses.
    x, y, _ = _planted(8)
    res = ransac_fit(x, y, PARAMS, np.random.default_rng(2), seeds=wrong)
    assert not res[0].seeded and _max_error(res[0].coeffs) < 0.15


def test_returns_top_k_distinct_fits_best_first():
    x1, y1, _ = _planted(3, n=200, outliers=0.0)
    x2, y2, _ = _planted(4, n=120, outliers=0.0, coeffs=TRUE + [0, 0, 3.6])  # a second lane line
    res = ransac_fit(np.r_[x1, x2], np.r_[y1, y2], RansacParams(top_k=3, cutoff_min=0.1, cutoff_max=0.2),
                     np.random.default_rng(0))
    assert len(res) == 3
    assert [r.inliers for r in res] == sorted((r.inliers for r in res), reverse=True)
    assert _max_error(res[0].coeffs) < 0.1
    assert min(_max_error(r.coeffs, TRUE + [0, 0, 3.6]) for r in res[1:]) < 0.1
    for i in range(3):
        for j in range(i):
            assert fit_difference(res[i].coeffs, res[j].coeffs, 5.0, 40.0) > 1.0


def test_same_generator_seed_same_result_and_first_order():
    x, y, _ = _planted(5)
    r1 = ransac_fit(x, y, PARAMS, np.random.default_rng(42))
    r2 = ransac_fit(x, y, PARAMS, np.random.default_rng(42))
    assert all(np.array_equal(a.coeffs, b.coeffs) for a, b in zip(r1, r2, strict=True))
    line = np.array([0.0, 0.03, -1.7])
    x, y, _ = _planted(6, coeffs=line)
    best = ransac_fit(x, y, RansacParams(order=1, cutoff_min=0.1, cutoff_max=0.2), np.random.default_rng(0))[0]
    assert best.coeffs[0] == 0.0 and _max_error(best.coeffs, line) < 0.1


def test_cutoff_interpolates_and_clamps_and_too_few_points():
    p = RansacParams(cutoff_min=0.1, cutoff_max=0.5, dist_min=10.0, dist_max=30.0)
    assert np.allclose(match_cutoff(np.array([0.0, 10.0, 20.0, 30.0, 99.0]), p), [0.1, 0.1, 0.3, 0.5, 0.5])
    assert ransac_fit(np.array([1.0, 2.0]), np.array([3.0, 4.0]), p, np.random.default_rng(0)) == []
    # Exactly the minimum: a single subset, the exact fit.
    y = np.array([5.0, 10.0, 20.0])
    r = ransac_fit(np.polyval(TRUE, y), y, p, np.random.default_rng(0))
    assert r[0].inliers == 3 and np.allclose(r[0].coeffs, TRUE)


def test_subsets_are_distinct_and_uniform_and_larger_samples_work():
    from modules.lanegeom.ransac import _distinct_indices

    idx = _distinct_indices(np.random.default_rng(0), 10, 20000, 4)
    assert all(len(set(row)) == 4 for row in idx[:2000])
    counts = np.bincount(idx.ravel(), minlength=10)
    assert np.abs(counts / counts.mean() - 1).max() < 0.05  # each point equally likely
    x, y, _ = _planted(9)
    best = ransac_fit(x, y, RansacParams(sample_size=6, cutoff_min=0.1, cutoff_max=0.2), np.random.default_rng(0))[0]
    assert _max_error(best.coeffs) < 0.15
