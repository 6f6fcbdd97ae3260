"""What RCopterX records (Rerun): the room, each helicopter's body, reference, Vicon pose,
estimate and MPC plan, its inputs, error, RMS so far and solve time; the blueprint. A
mixin of the bed's (it reads the bed's state; the bed calls it).
"""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from rcsim.beds.heli.craft import Craft
from rcsim.record import (
    Columns,
    arrow3_columns,
    point3_columns,
    scalar_columns,
    strip_columns,
    transform_columns,
)
from rcsim.record_shapes import log_part_shapes

# The sticks as the recording names them: roll, pitch and yaw in [-1, 1], thrust in [0, 1].
INPUTS = ("roll u_x (-1..1)", "pitch u_y (-1..1)", "thrust u_z (0..1)", "yaw u_psi (-1..1)")
AXES = ("x", "y", "z")

# Each entity a helicopter has a tick, buffered and sent as columns (record.Columns):
# one rr.log a tick and entity took half a recorded flight's time.
SERIES = {
    "body": transform_columns, "reference": point3_columns,
    "reference/heading": arrow3_columns, "vicon": point3_columns,
    "estimate": point3_columns, "plan": strip_columns,
    "inputs": scalar_columns, "error_m": scalar_columns, "rms_cm": scalar_columns,
    "solver_ms": scalar_columns,
}  # fmt: skip

TIME_SERIES = ("inputs", "error_m", "rms_cm", "solver_ms")  # under the series prefix


class HeliRecording:
    """The flight room in Rerun, per helicopter (a horizon sweep's flights under their
    `prefix`)."""

    def _entity(self, craft: Craft) -> tuple[str, str]:
        """(the 3-D entity of a helicopter, the prefix of its time series)."""
        return f"{self.prefix}room/{craft.name}", f"{self.prefix}{craft.name}"

    def _record_task(self, t: float) -> None:
        rec = self.recorder
        if rec is None:
            return
        rec.set_time(t)
        truths, refs = self._now(t)
        for craft, truth, ref in zip(self.craft, truths, refs, strict=True):
            _, series = self._entity(craft)
            a = self.scene.qpos_adr[craft.index]
            q = self.data.qpos[a : a + 7]
            heading = 0.12 * np.array([np.cos(ref[3]), np.sin(ref[3]), 0.0])
            est = getattr(craft.controller, "last_x", None)
            plan = getattr(getattr(craft.controller, "mpc", None), "plan_x", None)
            rows = {  # what the lab PC had too: the Vicon pose and its filter's estimate
                "body": np.r_[q[:3], np.roll(q[3:], -1)],
                "reference": ref[:3],
                "reference/heading": np.r_[ref[:3], heading],
                "vicon": craft.measured[:3],
                "estimate": None if est is None else est[:3],
                "plan": None if plan is None else plan[:, :3],
                "inputs": craft.received,
                "error_m": truth[:3] - ref[:3],
                "rms_cm": self._rms_cm(craft),
                "solver_ms": craft.solve_ms[-1] if craft.solve_ms else None,
            }
            for what, row in rows.items():
                self._row(craft, what, t, row)
            kind = craft.controller.kind
            if kind != getattr(craft, "_recorded_kind", None):  # on a change, not every tick
                rec.log(f"{series}/controller", rr.TextLog(kind))
                craft._recorded_kind = kind
            phase = craft.transit.phase(t)
            if phase != getattr(craft, "_recorded_phase", "flying"):  # joins, leaves, lands
                rec.log(f"{series}/formation", rr.TextLog(f"{craft.name} {phase}"))
                craft._recorded_phase = phase
            lost = bool(craft.lost) and craft.lost[-1][1] is None
            if lost != getattr(craft, "_recorded_lost", False):
                what = "lost its leader: hovering in place" if lost else "has its leader again"
                rec.log(f"{series}/formation", rr.TextLog(f"{craft.name} {what}", level="WARN"))
                craft._recorded_lost = lost
            if craft.fenced.clipping != getattr(craft, "_recorded_clip", False):
                what = "clipped to the geofence" if craft.fenced.clipping else "back inside"
                rec.log(f"{series}/geofence", rr.TextLog(f"reference {what}", level="WARN"))
                craft._recorded_clip = craft.fenced.clipping

    @staticmethod
    def _rms_cm(craft: Craft) -> np.ndarray | None:
        """The summary's RMS error per axis (cm) and heading (deg) so far."""
        if not craft.errors:
            return None
        rms = np.sqrt(craft.squared_error / len(craft.errors))
        return np.r_[100.0 * rms[:3], np.degrees(rms[3])]

    def _row(self, craft: Craft, what: str, t: float, row) -> None:
        key = (craft.name, what)
        if key not in self._columns:
            body, series = self._entity(craft)
            path = f"{series if what in TIME_SERIES else body}/{what}"
            self._columns[key] = Columns(self.recorder, [path], SERIES[what]())
        self._columns[key].add(t, [row])

    def log_static(self) -> None:
        rec = self.recorder
        if rec is None:
            return
        if not self.prefix:
            rec.send_blueprint(self.blueprint())
        p = self.prefix
        rec.log(
            f"{p}room/flyable_volume",
            rr.Boxes3D(half_sizes=[1.0, 1.0, 1.25], centers=[0, 0, 1.25], colors=[40, 160, 40]),
            static=True,
        )
        for craft in self.craft:
            body, series = self._entity(craft)
            frame = self.model.body(f"{craft.name}/").id
            log_part_shapes(rec, f"{body}/body/shape", self.model, frame)  # posed by body
            for what, radius, colour in (("reference", 0.02, [220, 40, 40]),
                                         ("vicon", 0.006, [250, 200, 0]),
                                         ("estimate", 0.008, [40, 80, 230])):  # fmt: skip
                rec.log(f"{body}/{what}", rr.Points3D.from_fields(radii=radius, colors=colour),
                        static=True)  # fmt: skip
            rec.log(f"{body}/reference/heading", rr.Arrows3D.from_fields(colors=[220, 40, 40]),
                    static=True)  # fmt: skip
            rec.log(f"{body}/plan", rr.LineStrips3D.from_fields(colors=[40, 80, 230],
                    radii=0.004), static=True)  # fmt: skip
            rec.log(f"{series}/inputs", rr.SeriesLines(names=list(INPUTS)), static=True)
            names = [f"{a} (m)" for a in AXES]
            rec.log(f"{series}/error_m", rr.SeriesLines(names=names), static=True)
            names = [*(f"{a} (cm)" for a in AXES), "heading (deg)"]
            rec.log(f"{series}/rms_cm", rr.SeriesLines(names=names), static=True)
            rec.log(f"{series}/solver_ms", rr.SeriesLines(names=["solve (ms)"]), static=True)
        rec.log(
            f"{p}room/trajectory",
            rr.LineStrips3D([self.trajectory.w[::5, :3]], colors=[220, 120, 40], radii=0.002),
            static=True,
        )

    @property
    def _tag(self) -> str:
        """What a view's name starts with: the flight's prefix in a horizon sweep."""
        return f"{self.prefix.rstrip('/')} " if self.prefix else ""

    def room_view(self) -> rrb.Spatial3DView:
        """The flight room in 3-D, the eye turning to follow the (lead) helicopter: it
        stands behind and above the flight, 0.8 m beyond the farthest point of the
        trajectory and the starts from their middle, so the helicopter is seen large
        (its rotors, reference and plan) and never passes through the eye. (A tracked
        eye keeps its position and turns: Rerun 0.41.)"""
        body, _ = self._entity(self.craft[0])
        pts = np.vstack([self.trajectory.w[:, :3], *(c.pose()[:3] for c in self.craft)])
        mid = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        reach = float(np.linalg.norm(pts - mid, axis=1).max())
        away = np.array([-1.0, -1.1, 0.6]) / np.linalg.norm([-1.0, -1.1, 0.6])
        return rrb.Spatial3DView(
            origin=f"{self.prefix}room",
            name=f"{self._tag}flight room",
            eye_controls=rrb.EyeControls3D(
                position=mid + (reach + 0.8) * away,
                look_target=mid,
                eye_up=[0.0, 0.0, 1.0],
                tracking_entity=f"{body}/body",
            ),
        )

    def blueprint(self) -> rrb.Blueprint:
        """The room in 3-D; per helicopter (a tab each in a formation) its RMS error so
        far, its error, its inputs and its MPC's solve time."""
        return rrb.Blueprint(self.layout(), collapse_panels=True)

    def layout(self, name: str | None = None) -> rrb.Horizontal:
        """`blueprint`'s container (a horizon sweep puts one per N in a tab)."""
        views = (("rms_cm", "RMS error"), ("error_m", "error (m)"), ("inputs", "inputs"),
                 ("solver_ms", "MPC solve (ms)"))  # fmt: skip
        tabs = []
        for c in self.craft:
            _, series = self._entity(c)
            tag = f"{self._tag}{c.name}"
            plots = [rrb.TimeSeriesView(origin=f"{series}/{what}", name=f"{tag} {title}")
                     for what, title in views]  # fmt: skip
            tabs.append(rrb.Vertical(*plots, name=c.name))
        return rrb.Horizontal(
            self.room_view(),
            rrb.Tabs(*tabs) if len(tabs) > 1 else tabs[0],
            column_shares=[3, 2],
            name=name,
        )
