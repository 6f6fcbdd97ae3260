"""What the robot bed measures of a run against ground truth (never fed back).

The reference-vs-measured pose errors when each next reference is issued (thesis
Fig. 4.12), the perception errors per frame, identity swaps and robot contacts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from controllers.common.angles import wrap_angle
from rcsim.record import stats

# Thesis Fig. 4.12 (hardware, 6 robots, 80 min): mean errors between reference and measurement.
THESIS_FIG_4_12 = {"mean_position_error_cm": 1.7, "mean_heading_error_deg": 5.4}


@dataclass
class Metrics:
    """What the summary reports, gathered while the run goes."""

    n: int
    ref_head_err: list[float] = field(default_factory=list)  # rad
    ref_pos_err_true: list[float] = field(default_factory=list)  # m, ground truth vs reference
    ref_head_err_true: list[float] = field(default_factory=list)
    est_pos_err: list[float] = field(default_factory=list)  # m, estimate vs ground truth
    est_head_err: list[float] = field(default_factory=list)
    det_pos_err: list[float] = field(default_factory=list)  # m, raw detection vs ground truth
    det_head_err: list[float] = field(default_factory=list)
    contacts: int = 0  # robot-robot contacts begun (bodies touching), seen at camera rate
    frames: int = 0
    swaps: int = 0
    _swapped: np.ndarray | None = None
    active: np.ndarray = None  # robots still on the table (the bed's own mask)
    pair_contacts: dict = field(default_factory=dict)  # (i, j) → contacts begun
    robot_ref_err: list = None  # per robot: m, measured vs reference
    robot_missed: np.ndarray = None  # per robot: frames without an associated detection
    _touching: set = field(default_factory=set)

    def frame(
        self, detections: list, used: dict, est: np.ndarray, truth: np.ndarray,
        truth_now: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        """One camera frame: its detections against the truth when it was taken, the
        tracker's estimates against the truth when it fused them (`truth_now`); `used` the
        tracker's {robot: detection} of the frame."""
        now = truth if truth_now is None else truth_now
        on = self.active
        self.frames += 1
        seen = np.zeros(self.n, dtype=bool)
        seen[list(used)] = True
        self.robot_missed += ~seen & on
        self.est_pos_err.extend(np.hypot(*(est[on, :2] - now[on, :2]).T))
        self.est_head_err.extend(np.abs(wrap_angle(est[on, 2] - now[on, 2])))
        if detections:
            z = np.array([(d.x, d.y, d.theta) for d in detections])
            dist = np.hypot(z[:, None, 0] - truth[None, :, 0], z[:, None, 1] - truth[None, :, 1])
            j = np.argmin(dist, axis=1)
            self.det_pos_err.extend(dist[np.arange(len(z)), j])
            self.det_head_err.extend(np.abs(wrap_angle(z[:, 2] - truth[j, 2])))
        # A swap: a track's estimate is nearer another robot than its own.
        gaps = np.hypot(est[:, None, 0] - now[None, :, 0], est[:, None, 1] - now[None, :, 1])
        gaps[:, ~on] = np.inf  # a robot taken off the table is nobody's
        swapped = (np.argmin(gaps, axis=1) != np.arange(self.n)) & on
        before = self._swapped if self._swapped is not None else np.zeros(self.n, dtype=bool)
        self.swaps += int(np.sum(swapped & ~before))
        self._swapped = swapped

    def __post_init__(self) -> None:
        if self.active is None:
            self.active = np.ones(self.n, dtype=bool)
        self.robot_ref_err = [[] for _ in range(self.n)]
        self.robot_missed = np.zeros(self.n, dtype=int)

    @property
    def missed(self) -> int:
        """Robot-frames without an associated detection."""
        return int(self.robot_missed.sum())

    @property
    def ref_pos_err(self) -> list[float]:
        """m, measured vs reference, every robot's."""
        return [e for errs in self.robot_ref_err for e in errs]

    def touching(self, pairs: set[tuple[int, int]]) -> None:
        """Count the contacts that began since the last look, in all and per pair."""
        for pair in pairs - self._touching:
            self.contacts += 1
            self.pair_contacts[pair] = self.pair_contacts.get(pair, 0) + 1
        self._touching = pairs

    def references(
        self, refs: np.ndarray, measured: np.ndarray, truth: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """When the next references are issued: how far each robot is from its last one.
        Returns every robot's position (m) and heading (rad) error, NaN for a robot out of
        the run (the recording's series)."""
        on = self.active
        for i in np.flatnonzero(on):
            self.robot_ref_err[i].append(float(np.hypot(*(measured[i, :2] - refs[i, :2]))))
        for ref, meas, true in zip(refs[on], measured[on], truth[on], strict=True):
            self.ref_head_err.append(float(abs(wrap_angle(meas[2] - ref[2]))))
            self.ref_pos_err_true.append(float(np.hypot(*(true[:2] - ref[:2]))))
            self.ref_head_err_true.append(float(abs(wrap_angle(true[2] - ref[2]))))
        d = measured - refs
        position = np.where(on, np.hypot(d[:, 0], d[:, 1]), np.nan)
        return position, np.where(on, np.abs(wrap_angle(d[:, 2])), np.nan)

    def report(self) -> dict:
        cm = lambda v: [100.0 * x for x in v]  # noqa: E731
        deg = lambda v: list(np.rad2deg(v))  # noqa: E731
        return {
            "tracking": {
                "about": "reference pose vs measured pose when the next reference is issued "
                "(thesis Fig. 4.12)",
                "position_error_cm": stats(cm(self.ref_pos_err)),
                "heading_error_deg": stats(deg(self.ref_head_err)),
                "ground_truth_position_error_cm": stats(cm(self.ref_pos_err_true)),
                "ground_truth_heading_error_deg": stats(deg(self.ref_head_err_true)),
                "thesis_fig_4_12": THESIS_FIG_4_12,
            },
            "perception": {
                "frames": self.frames,
                "missed_detections": self.missed,
                "estimate_position_error_cm": stats(cm(self.est_pos_err)),
                "estimate_heading_error_deg": stats(deg(self.est_head_err)),
                "detection_position_error_cm": stats(cm(self.det_pos_err)),
                "detection_heading_error_deg": stats(deg(self.det_head_err)),
            },
            "identity_swaps": self.swaps,
            "robot_contacts": self.contacts,
        }

    def per_robot(self, names: list[str]) -> dict:
        """Each robot's own figures: its reference error (cm), the frames it was missed in."""
        return {
            name: {
                "position_error_cm": stats([100.0 * e for e in self.robot_ref_err[i]]),
                "missed_frames": int(self.robot_missed[i]),
            }
            for i, name in enumerate(names)
        }

    def contacts_by_pair(self, names: list[str]) -> dict:
        return {f"{names[i]}-{names[j]}": n for (i, j), n in sorted(self.pair_contacts.items())}
