"""What AuRoPaS records (Rerun) on top of the robot bed's: each rig's footprint, image
with its detections and MPC plan on the platform, its detection events and solve times,
the importance and guidance maps; the blueprint. A mixin of the bed's.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

if TYPE_CHECKING:  # the bed's rig, which this module's methods are handed
    from rcsim.beds.auropas.bed import Rig


class AuropasRecording:
    """The rigs in Rerun; its `log_static` adds to the robot bed's."""

    def _record_ptz(self, t: float, rig: Rig, image: np.ndarray, blobs: list) -> None:
        rec = self.recorder
        rec.set_time(t)
        poly = rig.cam.footprint(*rig.z)
        if len(poly):
            ring = np.vstack([poly, poly[:1]])
            rec.log(
                f"world/ptz/{rig.name}/footprint",
                rr.LineStrips3D([np.c_[ring, np.full(len(ring), 0.002)]], colors=[240, 160, 0]),
            )
        fps = self.scenario.ptz_image.fps
        period = self.scenario.recording.image_every(fps)
        # Images at the recording's image period, from each rig's first frame on.
        if period is not None and (rig.frames - 1) % max(1, round(period * fps)) == 0:
            rec.image(f"ptz/{rig.name}/image", image)
        rec.log(
            f"ptz/{rig.name}/image/detections",
            rr.Points2D([[b.u, b.v] for b in blobs], radii=4, colors=[255, 200, 0]),
        )
        if rig.mpc.plan_z is not None:  # the MPC's plan, as image-centre ground points
            pts = [rig.cam.centre_ground(*z) for z in rig.mpc.plan_z]
            pts = [p for p in pts if p is not None]
            if len(pts) > 1:
                strip = np.c_[np.array(pts), np.full(len(pts), 0.003)]
                rec.log(
                    f"world/ptz/{rig.name}/plan",
                    rr.LineStrips3D([strip], colors=[40, 80, 230], radii=0.004),
                )
        rec.log(f"ptz/{rig.name}/detections", rr.Scalars(float(rig.events)))
        if rig.mpc.solve_ms:
            rec.log(f"ptz/{rig.name}/solver_ms", rr.Scalars(rig.mpc.solve_ms[-1]))

    def log_static(self) -> None:
        super().log_static()
        rec = self.recorder
        if rec is None:
            return
        n1, n2 = self.ground.shape
        imp = (255 * self.importance.reshape(n1, n2).T[::-1]).astype(np.uint8)
        rec.log("maps/importance", rr.Image(imp), static=True)
        for i, rig in enumerate(self.rigs):
            xi = self.xi[i].reshape(rig.grid.shape).T[::-1]
            top = max(xi.max(), 1e-12)
            rec.log(f"maps/guidance_{rig.name}", rr.Image((255 * xi / top).astype(np.uint8)),
                    static=True)  # fmt: skip
            rec.log(f"ptz/{rig.name}/detections",
                    rr.SeriesLines(names=[f"{rig.name} (detection events)"]),
                    static=True)  # fmt: skip
            rec.log(f"ptz/{rig.name}/solver_ms",
                    rr.SeriesLines(names=[f"{rig.name} pan-tilt MPC (ms)"]),
                    static=True)  # fmt: skip

    def blueprint(self) -> rrb.Blueprint:
        """The platform in 3-D (the rigs' footprints on it); each rig's image with its
        detections; the detection events per camera, and the pan-tilt MPC's solve times."""
        names = [r.name for r in self.scenario.rigs]
        return rrb.Blueprint(
            rrb.Horizontal(
                self.platform_view(),
                rrb.Vertical(
                    *[rrb.Spatial2DView(origin=f"ptz/{n}/image", name=n) for n in names],
                    rrb.Tabs(
                        rrb.TimeSeriesView(
                            origin="ptz",
                            name="detection events",
                            contents=[f"ptz/{n}/detections" for n in names],
                        ),
                        rrb.TimeSeriesView(
                            origin="ptz",
                            name="pan-tilt MPC solve (ms)",
                            contents=[f"ptz/{n}/solver_ms" for n in names],
                        ),
                    ),
                ),
                column_shares=[2, 1],
            ),
            collapse_panels=True,
        )
