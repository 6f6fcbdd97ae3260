"""Worked example: a greedy gradient-climbing planner for the robot bed (docs/controllers.md).

Each robot keeps its heading while the field it measures rises and turns about when it
falls (a finite-difference climb along its own path), stepping `step` a period; a heading
whose segment would pass within `clearance` of another robot's next segment is skipped,
trying headings fanning out from the wanted one. Run against the shipped field (4.45):

    rcsim run docs/examples/epuck_greedy.yaml
    rcsim sweep docs/examples/epuck_greedy.yaml --runs 11 --engine processes

It uses only numpy: the same file would run on the lab PC.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def segment_gap(a0, a1, b0, b1) -> float:
    """Least distance between segments a0-a1 and b0-b1 (sampled; 2-D)."""
    s = np.linspace(0.0, 1.0, 9)[:, None]
    pa, pb = a0 + s * (a1 - a0), b0 + s * (b1 - b0)
    return float(np.min(np.hypot(*(pa[:, None] - pb[None, :]).transpose(2, 0, 1))))


class GreedyClimb:
    """Greedy hill climbing on the measured field, with the robots kept apart."""

    @dataclass(frozen=True)
    class Config:
        step: float = 0.2  # m a period
        clearance: float = 0.2  # m between the robots' segments of a period
        margin: float = 0.1  # m kept from the search space's edge
        turn_deg: float = 60.0  # spread of the new heading when the field falls

    def __init__(self, config: Config, context):
        self.c = config
        self.bounds = context.search_bounds
        self.rng = np.random.default_rng(context.seed)
        self.heading = np.array(context.starts[:, 2], dtype=float)
        self.last: np.ndarray | None = None

    def _inside(self, p: np.ndarray) -> bool:
        xmin, xmax, ymin, ymax = self.bounds
        m = self.c.margin
        return xmin + m <= p[0] <= xmax - m and ymin + m <= p[1] <= ymax - m

    def plan(self, poses: np.ndarray, measurements: np.ndarray | None, share: bool = False):
        if measurements is None:
            raise ValueError("GreedyClimb needs a field to climb (a `field:` section)")
        c, n = self.c, len(poses)
        refs = poses.copy()
        segments = [(p[:2], p[:2]) for p in poses]  # standing until planned
        for i in range(n):
            want = self.heading[i]
            if self.last is not None and measurements[i] < self.last[i]:  # falling: turn about
                want += np.pi + np.deg2rad(c.turn_deg) * self.rng.uniform(-1.0, 1.0)
            start = poses[i, :2]
            chosen = None
            for d in np.deg2rad(np.arange(0.0, 181.0, 15.0)):
                for th in (want + d, want - d):
                    end = start + c.step * np.array([np.cos(th), np.sin(th)])
                    if not self._inside(end):
                        continue
                    gaps = [segment_gap(start, end, *segments[j]) for j in range(n) if j != i]
                    now = [np.hypot(*(start - segments[j][0])) for j in range(n) if j != i]
                    if all(g >= min(c.clearance, h - 1e-6) for g, h in zip(gaps, now, strict=True)):
                        chosen = (end, th)
                        break
                if chosen:
                    break
            if chosen is None:  # boxed in: wait, facing the wanted heading
                refs[i] = (*start, np.angle(np.exp(1j * want)))
                continue
            end, th = chosen
            self.heading[i] = np.angle(np.exp(1j * th))
            refs[i] = (*end, self.heading[i])
            segments[i] = (start, end)
        self.last = np.array(measurements, dtype=float)
        return refs
