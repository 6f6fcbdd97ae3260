"""A family of AuRoPaS layouts drawn by a stated rule (issue 34, part 1), so that the
strategies are compared over many experiments of the thesis' kind, not one hand-placed
one.

The thesis' experiment (§5.4.1, Fig. 5.5 and Table 5.3's caption), restated as a rule:

- evaders drive straight lines between way-points, each drawn by its likelihood;
- the designer's importance map has a minimal priority everywhere and important squares
  up to 5, normalised; it "represent[s] the priorities expected by the system designer
  which generally differ in shape and value from the truth": its squares sit off the
  way-points, differ in size, their importances differ from the likelihoods, and one
  way-point is left out;
- there are more important squares than cameras ("a limited amount of cameras cannot
  cover all important areas", §5.4.3), two of them of importance 5, on which the static
  cameras are held ("the topmost and the lowermost position with importance 5").

Where the thesis gives only a picture, the numbers are ours (`Rule`). A layout is drawn
from its index alone: layout k is the same on every machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

LAYOUT_STREAM = 5104  # the layouts' own random stream, apart from every run's seed


@dataclass(frozen=True)
class Rule:
    """The numbers of the rule; ours where the thesis shows a picture."""

    waypoints: tuple[int, int] = (5, 8)  # how many, inclusive
    min_gap: float = 0.35  # m between way-points
    margin: float = 0.15  # m: way-points this far inside the search space
    likelihood: tuple[int, int] = (1, 5)  # integer likelihoods, inclusive
    offset: tuple[float, float] = (0.10, 0.20)  # m: a square's centre off its way-point
    half_side: tuple[float, float] = (0.10, 0.20)  # m
    importance_jitter: int = 1  # the designer's importance: the likelihood ± this
    floor: int = 1  # the minimal priority, on the importances' scale
    top: int = 5  # the largest importance; two squares have it


def draw_layout(index: int, search_half: tuple[float, float], rule: Rule = Rule()) -> dict:
    """Layout `index`: {"waypoints": [(x, y, likelihood)], "squares": [(x, y, half,
    importance in (0, 1])], "floor": in (0, 1)} on the search space [−sx, sx] × [−sy, sy]."""
    rng = np.random.default_rng([LAYOUT_STREAM, index])
    sx, sy = search_half
    n = int(rng.integers(rule.waypoints[0], rule.waypoints[1] + 1))
    pts: list[np.ndarray] = []
    while len(pts) < n:
        p = rng.uniform(
            (-sx + rule.margin, -sy + rule.margin), (sx - rule.margin, sy - rule.margin)
        )
        if all(np.hypot(*(p - q)) >= rule.min_gap for q in pts):
            pts.append(p)
    lik = rng.integers(rule.likelihood[0], rule.likelihood[1] + 1, n)
    left_out = int(rng.integers(n))
    squares = []
    for i, (p, w) in enumerate(zip(pts, lik, strict=True)):
        angle = rng.uniform(0.0, 2 * math.pi)
        dist = rng.uniform(*rule.offset)
        half = rng.uniform(*rule.half_side)
        value = int(np.clip(w + rng.integers(-rule.importance_jitter, rule.importance_jitter + 1),
                            rule.floor + 1, rule.top))  # fmt: skip
        if i == left_out:
            continue
        c = p + dist * np.array([math.cos(angle), math.sin(angle)])
        c = np.clip(c, (-sx + half, -sy + half), (sx - half, sy - half))
        squares.append([float(c[0]), float(c[1]), float(half), value])
    # Two squares of importance 5 (the thesis' map has two): the designer's likeliest.
    order = sorted(range(len(squares)), key=lambda k: (-squares[k][3], k))
    for k in order[:2]:
        squares[k][3] = rule.top
    return {
        "waypoints": [(float(p[0]), float(p[1]), float(w)) for p, w in zip(pts, lik, strict=True)],
        "squares": [(x, y, h, v / rule.top) for x, y, h, v in squares],
        "floor": rule.floor / rule.top,
    }
