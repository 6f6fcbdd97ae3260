"""Dubins paths: known lengths, exact end poses, and optimality against a brute search."""

import numpy as np
import pytest
from scipy.optimize import least_squares

from controllers.common.angles import wrap_angle
from controllers.epuck.dubins import WORDS, DubinsPath, advance, all_paths, shortest_path

PI = np.pi


@pytest.mark.parametrize(
    ("q0", "q1", "r", "length", "word"),
    [
        ((0, 0, 0), (4, 0, 0), 1.0, 4.0, None),  # straight ahead
        ((0, 0, 0), (0, 2, PI), 1.0, PI, "LSL"),  # a half circle to the left
        ((0, 0, 0), (0, -2, PI), 1.0, PI, "RSR"),  # and to the right
        ((0, 0, 0), (1, 2, PI / 2), 1.0, PI / 2 + 1.0, "LSL"),  # quarter turn, then 1 m
        ((0, 0, 0), (2, 2, 0), 1.0, PI, None),  # two quarter circles (L then R)
        ((1, 1, 0.3), (1, 1, 0.3), 0.5, 0.0, None),  # already there
    ],
)
def test_known_lengths(q0, q1, r, length, word):
    path = shortest_path(np.array(q0, float), np.array(q1, float), r)
    assert path.length == pytest.approx(length, abs=1e-9)
    if word:
        assert path.word == word


def end_error(path: DubinsPath, q1: np.ndarray) -> float:
    end = path.pose_at(path.length)
    return float(np.hypot(end[0] - q1[0], end[1] - q1[1]) + abs(wrap_angle(end[2] - q1[2])))


def test_every_word_returned_ends_exactly_at_the_goal():
    rng = np.random.default_rng(0)
    for _ in range(500):
        q0 = rng.uniform([-1, -1, -PI], [1, 1, PI])
        q1 = rng.uniform([-1, -1, -PI], [1, 1, PI])
        paths = all_paths(q0, q1, rng.uniform(0.05, 0.6))
        assert len(paths) >= 4  # CSC words always exist when d is large enough
        for p in paths:
            assert end_error(p, q1) < 1e-9, p


def _shortest_by_search(q0, q1, r, rng) -> float:
    """Independent check: solve each word's end-pose equations from many random guesses."""
    turn = {"L": 1.0 / r, "R": -1.0 / r, "S": 0.0}
    best = np.inf
    for word in WORDS:
        k = [turn[c] for c in word]

        def residual(seg, k=k):
            pose = tuple(q0)
            for kappa, ds in zip(k, seg, strict=True):
                pose = advance(pose, kappa, ds)
            return [
                pose[0] - q1[0],
                pose[1] - q1[1],
                np.sin(pose[2] - q1[2]),
                1 - np.cos(pose[2] - q1[2]),
            ]

        for _ in range(12):
            x0 = rng.uniform(0, 2 * PI * r, 3)
            sol = least_squares(residual, x0, bounds=(0, 2 * PI * r + 10))
            if np.max(np.abs(sol.fun)) < 1e-7:
                best = min(best, float(np.sum(sol.x)))
    return best


def test_shortest_word_is_no_longer_than_any_found_by_search():
    rng = np.random.default_rng(1)
    for _ in range(15):
        q0 = rng.uniform([-0.3, -0.3, -PI], [0.3, 0.3, PI])
        q1 = rng.uniform([-0.3, -0.3, -PI], [0.3, 0.3, PI])
        r = 0.1
        ours = shortest_path(q0, q1, r).length
        assert ours <= _shortest_by_search(q0, q1, r, rng) + 1e-6


def test_ccc_is_chosen_when_the_goal_is_close_and_reversed():
    path = shortest_path(np.array([0.0, 0.0, 0.0]), np.array([0.5, 0.0, PI]), 1.0)
    assert path.word in ("RLR", "LRL")
    assert end_error(path, np.array([0.5, 0.0, PI])) < 1e-9


def test_a_non_positive_radius_is_refused():
    with pytest.raises(ValueError, match="radius"):
        shortest_path(np.zeros(3), np.ones(3), 0.0)
