"""Rerun logging (a .rrd file, optionally a live viewer), image frames and run summaries.

Everything is logged on the `sim_time` timeline. The file sink is always there, so a
live session is also saved; `close` flushes it and is called on every exit path.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from datetime import timedelta
from pathlib import Path

import cv2
import numpy as np
import rerun as rr

TIMELINE = "sim_time"
BATCHING = rr.ChunkBatcherConfig(
    flush_tick=timedelta(seconds=1.0), flush_num_bytes=8 * 2**20, flush_num_rows=2**16
)


class Recorder:
    """One run's Rerun stream plus its output folder."""

    def __init__(
        self,
        out_dir: Path,
        app_id: str,
        spawn: bool = False,
        connect: str | None = None,
        record_images: bool = False,
    ):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.rrd_path = self.out_dir / "recording.rrd"
        self.app_id = app_id
        # Rows are batched into chunks for up to a second of wall time: with the default 8 ms
        # a run at 10x real time wrote one small chunk per entity and log (3x the bytes).
        self.rec = rr.RecordingStream(app_id, batcher_config=BATCHING)
        sinks: list = [rr.FileSink(str(self.rrd_path))]
        if spawn:
            rr.spawn(connect=False, recording=self.rec)
            sinks.append(rr.GrpcSink())
        elif connect:
            sinks.append(rr.GrpcSink(connect))
        self.rec.set_sinks(*sinks)
        self.image_dir = self.out_dir / "images" if record_images else None
        if self.image_dir:
            self.image_dir.mkdir(exist_ok=True)
        self._closed = False

    def set_time(self, t: float) -> None:
        self.rec.set_time(TIMELINE, duration=t)

    def log(self, path: str, entity, static: bool = False) -> None:
        self.rec.log(path, entity, static=static)

    def send_blueprint(self, blueprint) -> None:
        """The viewer's layout, saved in the recording (`rerun file.rrd` opens on it) and
        beside it as blueprint.rbl (`rerun part.rrd blueprint.rbl` applies it to a part of
        the recording: tools/snapshot_recording.py)."""
        self.rec.send_blueprint(blueprint)
        blueprint.save(self.app_id, self.out_dir / "blueprint.rbl")

    def image(self, path: str, rgb: np.ndarray, jpeg_quality: int = 80) -> None:
        self.rec.log(path, rr.Image(rgb).compress(jpeg_quality=jpeg_quality))

    def save_frame(self, camera: str, index: int, rgb: np.ndarray) -> None:
        """Write one camera frame as PNG under images/<camera>/, if images are recorded."""
        if self.image_dir is None:
            return
        folder = self.image_dir / camera
        folder.mkdir(exist_ok=True)
        cv2.imwrite(
            str(folder / f"{index:06d}.png"), rgb[:, :, ::-1], [cv2.IMWRITE_PNG_COMPRESSION, 1]
        )

    def close(self) -> None:
        if not self._closed:
            self.rec.flush()
            self.rec.disconnect()
            self._closed = True


def planar_arrows(
    poses: np.ndarray, z: float, length: float, colours=None, labels=None
) -> rr.Arrows3D:
    """Planar poses (n, 3) as arrows of `length` at height z."""
    poses = np.atleast_2d(poses)
    n = len(poses)
    return rr.Arrows3D(
        origins=np.c_[poses[:, :2], np.full(n, z)],
        vectors=np.c_[length * np.cos(poses[:, 2]), length * np.sin(poses[:, 2]), np.zeros(n)],
        colors=colours,
        labels=labels,
    )


class Columns:
    """Rows of several entities, buffered and sent as columns: one call per entity every
    `every` ticks instead of one per tick (logged row by row, the robots' arrows took
    about 15 % of a profiled run's time). 50 ticks (5 s at the 10 Hz pose rate) keep the
    file as small as row logging did (10 doubled it: a chunk per call); a live viewer sees
    them that much late. `columns(rows)` turns one entity's rows (an array each, or None:
    nothing at that tick) into Rerun columns. `flush` sends what is buffered; a bed calls
    it on close."""

    def __init__(self, recorder: Recorder, paths: list[str], columns: Callable, every: int = 50):
        self.recorder, self.paths, self.columns, self.every = recorder, paths, columns, every
        self.times: list[float] = []
        self.rows: list[list] = []

    def add(self, t: float, rows) -> None:
        """One tick: a row per entity (an array, or None)."""
        self.times.append(t)
        self.rows.append([None if r is None else np.array(r, dtype=float) for r in rows])
        if len(self.times) >= self.every:
            self.flush()

    def flush(self) -> None:
        if not self.times or self.recorder._closed:
            return
        index = [rr.TimeColumn(TIMELINE, duration=np.array(self.times))]
        for i, path in enumerate(self.paths):
            columns = self.columns([row[i] for row in self.rows])
            self.recorder.rec.send_columns(path, indexes=index, columns=columns)
        self.times.clear()
        self.rows.clear()


def _stacked(rows: list) -> tuple[np.ndarray, list[int]]:
    """Rows of (m, d) or (d,) arrays, or None, stacked; with each row's length."""
    parts = [np.atleast_2d(r) for r in rows if r is not None]
    lengths = [0 if r is None else len(np.atleast_2d(r)) for r in rows]
    return (np.concatenate(parts) if parts else np.zeros((0, 3))), lengths


def arrow_columns(z: float, length: float) -> Callable:
    """Planar poses (x, y, θ) as arrows of `length` at height z."""

    def columns(rows: list):
        p, lengths = _stacked(rows)
        return rr.Arrows3D.columns(
            origins=np.c_[p[:, :2], np.full(len(p), z)],
            vectors=np.c_[length * np.cos(p[:, 2]), length * np.sin(p[:, 2]), np.zeros(len(p))],
        ).partition(lengths)

    return columns


def ellipse_columns(z: float, sigmas: float = 2.0) -> Callable:
    """Planar Gaussians, rows (x, y, Pxx, Pxy, Pyy), as their `sigmas`-σ ellipses at z."""

    def columns(rows: list):
        g, lengths = _stacked(rows)
        cov = g[:, [2, 3, 3, 4]].reshape(-1, 2, 2) if len(g) else np.zeros((0, 2, 2))
        values, vectors = np.linalg.eigh(cov)
        half = np.c_[sigmas * np.sqrt(np.maximum(values, 0.0)), np.full(len(g), 1e-4)]
        angle = np.arctan2(vectors[:, 1, 0], vectors[:, 0, 0])
        zero = np.zeros(len(g))
        quats = np.c_[zero, zero, np.sin(angle / 2), np.cos(angle / 2)]  # x, y, z, w
        return rr.Ellipsoids3D.columns(
            centers=np.c_[g[:, :2], np.full(len(g), z)], half_sizes=half, quaternions=quats
        ).partition(lengths)

    return columns


def point_columns(z: float) -> Callable:
    """Planar points (x, y, ...) at height z; a None row shows none at that tick."""

    def columns(rows: list):
        p, lengths = _stacked(rows)
        return rr.Points3D.columns(positions=np.c_[p[:, :2], np.full(len(p), z)]).partition(lengths)

    return columns


def point3_columns() -> Callable:
    """Points (x, y, z); a None row shows none at that tick."""

    def columns(rows: list):
        p, lengths = _stacked(rows)
        return rr.Points3D.columns(positions=p[:, :3]).partition(lengths)

    return columns


def arrow3_columns() -> Callable:
    """Arrows, rows (origin x, y, z, vector x, y, z)."""

    def columns(rows: list):
        a, lengths = _stacked(rows)
        a = a.reshape(-1, 6)
        return rr.Arrows3D.columns(origins=a[:, :3], vectors=a[:, 3:]).partition(lengths)

    return columns


def planar_transform_columns() -> Callable:
    """Planar poses (x, y, θ) as rigid poses on the ground, one at every tick."""

    def columns(rows: list):
        p = np.array(rows, dtype=float).reshape(-1, 3)
        zero = np.zeros(len(p))
        quats = np.c_[zero, zero, np.sin(p[:, 2] / 2), np.cos(p[:, 2] / 2)]  # x, y, z, w
        return rr.Transform3D.columns(translation=np.c_[p[:, :2], zero], quaternion=quats)

    return columns


def transform_columns() -> Callable:
    """Rigid poses, rows (x, y, z, qx, qy, qz, qw): one at every tick."""

    def columns(rows: list):
        q = np.array(rows, dtype=float).reshape(-1, 7)
        return rr.Transform3D.columns(translation=q[:, :3], quaternion=q[:, 3:])

    return columns


def strip_columns() -> Callable:
    """A line strip, rows (m, 3) (a plan); a None row shows none at that tick."""

    def columns(rows: list):
        strips = [r for r in rows if r is not None]
        return rr.LineStrips3D.columns(strips=strips).partition(
            [0 if r is None else 1 for r in rows]
        )

    return columns


def scalar_columns() -> Callable:
    """Scalars, a row of k values (k named series) or one; None: none at that tick."""

    def columns(rows: list):
        parts = [np.atleast_1d(r) for r in rows if r is not None]
        flat = np.concatenate(parts) if parts else np.zeros(0)
        lengths = [0 if r is None else np.atleast_1d(r).size for r in rows]
        return rr.Scalars.columns(scalars=flat).partition(lengths)

    return columns


def stats(values: np.ndarray | list[float]) -> dict[str, float | int | None]:
    """Mean, max, 95th percentile and count of a sample, rounded for the summary."""
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        return {"n": 0, "mean": None, "max": None, "p95": None}
    return {
        "n": int(a.size),
        "mean": _round(a.mean()),
        "max": _round(a.max()),
        "p95": _round(np.percentile(a, 95)),
    }


def _round(x: float, digits: int = 4) -> float:
    return float(round(float(x), digits)) if math.isfinite(x) else float(x)


def write_summary(out_dir: Path, summary: dict) -> Path:
    path = Path(out_dir) / "summary.json"
    path.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    return path


def recorded_entities(rrd: Path) -> list[str]:
    """Entity paths stored in a .rrd file (to check a recording after the fact)."""
    from rerun.chunk import RrdReader

    return list(RrdReader(str(rrd)).store().schema().entity_paths())


def recorded_views(rrd: Path) -> dict[str, dict]:
    """The views of the blueprint a .rrd file carries, by display name: each view's kind
    (`3D`, `2D`, `TimeSeries`, ...), origin, and 3-D eye (position, look target, tracked
    entity) where it sets one."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(rrd))
    views: dict[str, dict] = {}
    eyes: dict[str, dict] = {}
    for entry in reader.blueprints():
        for chunk in reader.stream(store=entry):
            batch, path = chunk.to_record_batch(), chunk.entity_path
            cols = {}
            for n in batch.schema.names:
                kind, _, field = n.partition(":")
                if kind in ("ViewBlueprint", "EyeControls3D"):
                    cols[field] = batch.column(n).to_pylist()[-1]
            if path.endswith("/EyeControls3D"):
                eyes[path.rsplit("/", 1)[0]] = {k: v[0] if v else None for k, v in cols.items()}
            elif "display_name" in cols:
                views[path] = {
                    "name": cols["display_name"][0],
                    "kind": cols.get("class_identifier", [None])[0],
                    "origin": (cols.get("space_origin") or [None])[0],
                }
    return {v["name"]: {**v, "eye": eyes.get(path)} for path, v in views.items()}


def recorded_series(rrd: Path) -> dict[str, list[str]]:
    """Every entity of a .rrd file that logs scalars, with the names its series carry
    (an empty list: the series are unnamed)."""
    from rerun.chunk import RrdReader

    scalars: set[str] = set()
    names: dict[str, list[str]] = {}
    for chunk in RrdReader(str(rrd)).stream():
        batch = chunk.to_record_batch()
        if "Scalars:scalars" in batch.schema.names:
            scalars.add(chunk.entity_path)
        if "SeriesLines:names" in batch.schema.names:
            names[chunk.entity_path] = batch.column("SeriesLines:names").to_pylist()[-1]
    return {e: names.get(e) or [] for e in sorted(scalars)}
