"""What the robot bed records (Rerun): the static scene and blueprint, the series at the
recording's periods. A mixin of the bed's (it reads the bed's state; the bed calls it).
"""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from rcsim.record import (
    Columns,
    arrow_columns,
    ellipse_columns,
    planar_arrows,
    planar_transform_columns,
    point_columns,
)
from rcsim.record_shapes import log_part_shapes
from rcsim.world import GLOBAL_EYE


class RobotRecording:
    """The robot bed in Rerun: the platform, each robot's truth, estimate, detection,
    reference and path, the global eye's image with its detections, the errors of
    Fig. 4.12; the blueprint."""

    def _robot(self, i: int) -> str:
        return f"world/robots/{self.world.names[i]}"

    def _series(self, what: str, columns) -> Columns:
        """The buffered per-robot series `world/robots/<name>/<what>`."""
        if what not in self._columns:
            paths = [f"{self._robot(i)}/{what}" for i in range(self.n)]
            self._columns[what] = Columns(self.recorder, paths, columns)
        return self._columns[what]

    def _record_task(self, t: float) -> None:
        rec = self.recorder
        if rec is None:
            return
        self._on_pc(self._record_estimates, t, self.world.poses())

    def _record_estimates(self, t: float, truth: np.ndarray) -> None:
        rec = self.recorder
        rec.set_time(t)
        est = self._measured_poses(t)
        err = np.hypot(*(est[:, :2] - truth[:, :2]).T)
        z = self.robot.marker_height
        self._series("truth", planar_transform_columns()).add(t, truth)  # the model drawn
        self._series("estimate", arrow_columns(z, 0.05)).add(t, est)
        cov = getattr(self.tracker, "covariances", None) if self.camera else None
        if cov is not None:  # a user's estimator may keep none
            rows = np.c_[est[:, :2], cov[:, 0, 0], cov[:, 0, 1], cov[:, 1, 1]]
            self._series("estimate/covariance", ellipse_columns(z)).add(t, rows)
        rec.log("errors/estimate_cm", rr.Scalars(100.0 * err))  # a named series per robot

    def _record_reference_errors(self, t: float, position: np.ndarray, heading: np.ndarray) -> None:
        """Fig. 4.12's errors (the metrics' own, m and rad) as the planner issues the next
        references; a robot out of the run is a gap (NaN)."""
        if self.recorder is None:
            return
        rec = self.recorder
        rec.set_time(t)
        rec.log("errors/reference_cm", rr.Scalars(100.0 * position))
        rec.log("errors/reference_heading_deg", rr.Scalars(np.degrees(heading)))

    def _record_detections(self, taken: float, detections: list, used: dict) -> None:
        """Each robot's detection of a frame (none when it was missed), at the frame's time;
        detections no track took, apart."""
        rows = [None] * self.n
        for i, j in used.items():
            rows[i] = (detections[j].x, detections[j].y)
        self._series("detection", point_columns(self.robot.marker_height)).add(taken, rows)
        assigned = set(used.values())
        spare = [d for j, d in enumerate(detections) if j not in assigned]
        if spare or self._unassigned:
            rec = self.recorder
            rec.set_time(taken)
            z = self.robot.marker_height
            points = rr.Points3D([[d.x, d.y, z] for d in spare], radii=0.01, colors=[255, 0, 200])
            rec.log("world/unassigned_detections", points)
            self._unassigned = bool(spare)

    def _image_due(self, t: float) -> bool:
        """Whether the frame taken at t goes into the recording (at the image period)."""
        if self.recorder is None:
            return False
        period = self.scenario.recording.image_every(self.scenario.camera.fps)
        # A half-frame tolerance: "every" frame is not lost to the frame times' rounding.
        if period is None or t - self._last_image_log < period - 0.5 / self.scenario.camera.fps:
            return False
        self._last_image_log = t
        return True

    def _record_frame(self, t: float, index: int, image: np.ndarray | None, detections: list,
                      log_image: bool) -> None:  # fmt: skip
        """The frame taken at t: its PNG, and its image with its detections when due."""
        rec = self.recorder
        if image is not None:
            rec.save_frame(GLOBAL_EYE, index, image)
        if not log_image:
            return
        rec.set_time(t)
        rec.image(f"world/{GLOBAL_EYE}", image)
        rec.log(  # drawn on the image it was found in
            f"world/{GLOBAL_EYE}/detections",
            rr.Points2D([[d.u, d.v] for d in detections], radii=3, colors=[255, 200, 0]),
        )

    def _record_plans(self, t: float, paths: list[np.ndarray]) -> None:
        rec = self.recorder
        rec.set_time(t)
        for i, path in enumerate(paths):
            rec.log(
                f"{self._robot(i)}/reference",
                planar_arrows(self.references[i : i + 1], 0.002, 0.06, colours=[220, 40, 40]),
            )
            rec.log(
                f"{self._robot(i)}/path",
                rr.LineStrips3D(
                    [np.c_[path, np.full(len(path), 0.001)]], colors=[220, 40, 40], radii=0.002
                ),
            )

    def log_static(self) -> None:
        rec = self.recorder
        if rec is None:
            return
        rec.send_blueprint(self.blueprint())
        hx, hy = self.plat.half_size
        sx, sy = self.plat.search_half_size
        rec.log(
            "world/table",
            rr.Boxes3D(half_sizes=[hx, hy, 0.005], centers=[0, 0, -0.005], colors=[200, 200, 190]),
            static=True,
        )
        corners = [[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy], [-sx, -sy]]
        rec.log(
            "world/search_space",
            rr.LineStrips3D(
                [[[x, y, 0.001] for x, y in corners]], colors=[90, 90, 90], radii=0.004
            ),
            static=True,
        )
        names = self.world.names[: self.n]
        for what, unit in (("estimate_cm", "cm"), ("reference_cm", "cm"),
                           ("reference_heading_deg", "deg")):  # fmt: skip
            rec.log(f"errors/{what}", rr.SeriesLines(names=[f"{n} ({unit})" for n in names]),
                    static=True)  # fmt: skip
        z = self.robot.marker_height
        model = self.world.model
        for i, name in enumerate(names):
            truth = f"{self._robot(i)}/truth"  # posed every tick; the model's geoms under it
            rec.log(truth, rr.Arrows3D(origins=[[0, 0, z]], vectors=[[0.05, 0, 0]],
                    colors=[40, 160, 40], labels=[name]), static=True)  # fmt: skip
            log_part_shapes(rec, f"{truth}/shape", model, model.body(f"{name}/").id)
            rec.log(f"{self._robot(i)}/estimate", rr.Arrows3D.from_fields(colors=[40, 80, 230]),
                    static=True)  # fmt: skip
            rec.log(f"{self._robot(i)}/estimate/covariance",
                    rr.Ellipsoids3D.from_fields(colors=[40, 80, 230, 90], fill_mode="solid"),
                    static=True)  # fmt: skip
            rec.log(f"{self._robot(i)}/detection",
                    rr.Points3D.from_fields(colors=[255, 200, 0], radii=0.008),
                    static=True)  # fmt: skip
        if self.camera is not None:
            c = self.scenario.camera
            cal = self.detector.camera
            # Rerun's pinhole frame is x right, y down, z forward; the calibration's is
            # x right, y up, z backward.
            rdf = cal.rotation * np.array([1.0, -1.0, -1.0])
            rec.log(
                f"world/{GLOBAL_EYE}",
                rr.Transform3D(translation=cal.position, mat3x3=rdf),
                static=True,
            )
            rec.log(
                f"world/{GLOBAL_EYE}",
                rr.Pinhole(
                    focal_length=[cal.fx, cal.fy],
                    principal_point=[cal.cx + 0.5, cal.cy + 0.5],
                    width=c.width,
                    height=c.height,
                    image_plane_distance=0.4,
                ),
                static=True,
            )

    def side_views(self) -> list:
        """The time series beside the platform, a tab each: per robot the error to its
        reference as the next is issued (Fig. 4.12), and the estimate's error."""
        return [
            rrb.TimeSeriesView(origin="errors/reference_cm", name="reference error (cm)"),
            rrb.TimeSeriesView(
                origin="errors/reference_heading_deg", name="reference heading error (deg)"
            ),
            rrb.TimeSeriesView(origin="errors/estimate_cm", name="estimate error (cm)"),
        ]

    def platform_view(self) -> rrb.Spatial3DView:
        """The table from the south, above and at an angle, the whole of it in view."""
        hx, hy = self.plat.half_size
        return rrb.Spatial3DView(
            origin="world",
            name=self.view_name,
            eye_controls=rrb.EyeControls3D(
                position=[0.0, -1.2 * hy - 0.75, 0.6 * hx + 1.0],
                look_target=[0.0, -0.05 * hy, 0.0],
                eye_up=[0.0, 0.0, 1.0],
            ),
        )

    def blueprint(self) -> rrb.Blueprint:
        """The platform in 3-D; the global eye's image with its detections and the bed's
        `side_views` (tabs) beside."""
        return rrb.Blueprint(
            rrb.Horizontal(
                self.platform_view(),
                rrb.Vertical(
                    rrb.Spatial2DView(origin=f"world/{GLOBAL_EYE}", name="global eye"),
                    rrb.Tabs(*self.side_views()),
                ),
                column_shares=[2, 1],
            ),
            collapse_panels=True,
        )


class FieldRecording:
    """A field's search in Rerun, on top of the robot bed's: the field under the
    platform and its maximiser, the robots' histogram (Fig. 4.14), κ, the measurements."""

    def _record_mcmc(self, t: float, y: np.ndarray) -> None:
        rec = self.recorder
        rec.set_time(t)
        if self.field is None:
            return
        bx, by = self.grid
        h = self.counts.reshape(bx, by).T[::-1].astype(float)
        rec.log("mcmc/histogram", rr.Image((255 * h / max(h.max(), 1.0)).astype(np.uint8)))
        if self.kappa_trace:
            rec.log("mcmc/kappa_percent", rr.Scalars(100.0 * self.kappa_trace[-1][1]))
        rec.log("mcmc/measurement", rr.Scalars(y))

    def log_static(self) -> None:
        super().log_static()
        rec = self.recorder
        if rec is None or self.field is None:
            return
        xmin, xmax, ymin, ymax = self.bounds
        gx, gy = np.linspace(xmin, xmax, 97), np.linspace(ymin, ymax, 71)
        X, Y = np.meshgrid(gx, gy, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel()], -1)
        c = np.clip(self.field(pts), 0.0, 1.0)
        colours = np.stack([40 + 215 * c, 60 + 100 * c, 120 - 100 * c], -1).astype(np.uint8)
        nx, ny = len(gx), len(gy)
        idx = np.arange(nx * ny).reshape(nx, ny)
        a, b, cc, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
        tris = np.concatenate(
            [np.stack([a, b, cc], -1).reshape(-1, 3), np.stack([a, cc, d], -1).reshape(-1, 3)]
        )
        rec.log(
            "world/field",
            rr.Mesh3D(
                vertex_positions=np.c_[pts, np.full(len(pts), 0.0005)],
                triangle_indices=tris,
                vertex_colors=colours,
            ),
            static=True,
        )
        rec.log(
            "world/field_maximum",
            rr.Points3D([[*self.maximiser, 0.002]], radii=0.02, colors=[255, 255, 255]),
            static=True,
        )
        names = [f"{n} (concentration, 0–1)" for n in self.world.names[: self.n]]
        rec.log("mcmc/measurement", rr.SeriesLines(names=names), static=True)
        rec.log("mcmc/kappa_percent", rr.SeriesLines(names="κ (% of X)"), static=True)

    def side_views(self) -> list:
        """Beside the platform over the field: the histogram, κ, the measurements, and
        the robot bed's own."""
        return [
            rrb.Spatial2DView(origin="mcmc/histogram", name="histogram (Fig. 4.14)"),
            rrb.TimeSeriesView(origin="mcmc/kappa_percent", name="κ (%)"),
            rrb.TimeSeriesView(origin="mcmc/measurement", name="measured concentration"),
            *super().side_views(),
        ]
