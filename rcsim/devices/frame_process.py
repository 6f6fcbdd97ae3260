"""The lab PC's frame pipeline — render, sensor model, blob detection — in processes of
their own, beside the physics (issue "robot bed faithful enough to validate against
hardware").

In the lab the camera, its USB stream and the PC's detector run while the robots move; a
frame's detections reach the tracker a latency later. Here that latency is what lets both
cores work at once: the main process steps the physics and the onboard control, worker
processes turn frames into detections (frame k to worker k mod n). Threads cannot do it:
the physics loop holds the GIL most of the time, and a worker thread that gives it up for
each OpenCV call waits for it again (a frame's 4 ms became 10 ms). Only what the renderer
reads crosses over — the frame's geom, body, camera and light poses, a few kB — so a worker
renders the very scene the main process holds; the sensor's random draws are made in the
main process in frame order (`Sensor.draw`) and sent along: the same numbers as in one
process, whichever worker takes a frame.
"""

from __future__ import annotations

import os
import pickle
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait

import cv2
import mujoco
import numpy as np

from rcsim.devices.camera import RenderedCamera

# What mjv_updateScene reads of MjData for a scene without contacts, forces or tendons.
POSE_FIELDS = ("xpos", "xmat", "xquat", "geom_xpos", "geom_xmat", "site_xpos", "site_xmat",
               "cam_xpos", "cam_xmat", "light_xpos", "light_xdir")  # fmt: skip


def poses_of(data: mujoco.MjData) -> tuple[np.ndarray, ...]:
    """The state a render needs, copied (the physics goes on)."""
    return tuple(getattr(data, f).copy() for f in POSE_FIELDS)


@dataclass(frozen=True)
class FrameSetup:
    """What a worker is built from (pickled once, at its start)."""

    model: mujoco.MjModel
    camera: str
    width: int
    height: int
    hidden: tuple[int, ...]
    sensor: object  # rcsim.devices.imaging.Sensor (its draws come with each frame)
    detector: object  # controllers.perception.blobs.BlobDetector


def _serve(conn: Connection) -> None:
    """A worker: its setup, then frames in, (index, detections, image or None) out, in
    order, until the main process closes the connection."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the terminal's ^C is the main's to handle
    cv2.setNumThreads(1)  # see FramePipeline: the parallelism is the processes'
    setup: FrameSetup = pickle.load(sys.stdin.buffer)
    camera = RenderedCamera(setup.model, setup.camera, setup.width, setup.height,
                            hidden=setup.hidden)  # fmt: skip
    data = mujoco.MjData(setup.model)
    try:
        while True:
            try:
                index, renders, draws, keep_image = conn.recv()
            except EOFError:
                return
            images = []
            for poses in renders:
                for field, value in zip(POSE_FIELDS, poses, strict=True):
                    getattr(data, field)[:] = value
                images.append(camera.capture(data, count=False))
            image = setup.sensor.frame(images, draws)
            detections = setup.detector.detect(image)
            conn.send((index, detections, image if keep_image else None))
    finally:
        camera.close()


def _send_setup(process: subprocess.Popen, blob: bytes) -> None:
    try:
        process.stdin.write(blob)
        process.stdin.close()
    except (BrokenPipeError, OSError):
        pass  # the worker ended: its connection says so


class FrameResult:
    """A frame's detections when a worker has them: `done()`, `result()` as a Future's."""

    def __init__(self, pipeline: FramePipeline, index: int):
        self._pipeline, self.index = pipeline, index

    def done(self) -> bool:
        return self._pipeline.done(self.index)

    def result(self) -> list:
        return self._pipeline.result(self.index)


class FramePipeline:
    """The worker processes and the frames in them. `on_frame(index, detections, image)`
    is called in the main process for every frame, in frame order, once it is back (the
    recording's; image None unless asked for)."""

    def __init__(self, setup: FrameSetup, on_frame: Callable[[int, list, object], None],
                 workers: int = 2):  # fmt: skip
        blob = pickle.dumps(setup, protocol=pickle.HIGHEST_PROTOCOL)
        self._workers: list[tuple[subprocess.Popen, Connection]] = []
        # The parallelism is the processes': each renders (Mesa's llvmpipe) and filters
        # (OpenCV) on one thread, not spawning threads of its own to fight over two cores.
        env = {**os.environ, "LP_NUM_THREADS": "0"}
        for _ in range(workers):
            # A fresh interpreter (not a fork: the recorder's and the renderer's threads; not
            # multiprocessing's spawn, which re-runs the user's main script).
            ours, theirs = socket.socketpair()
            process = subprocess.Popen(
                [sys.executable, "-m", "rcsim.devices.frame_process", str(theirs.fileno())],
                pass_fds=[theirs.fileno()],
                stdin=subprocess.PIPE,
                env=env,
                start_new_session=True,  # a terminal's ^C is the main process's to handle
            )
            theirs.close()
            conn = Connection(os.dup(ours.fileno()))
            ours.close()
            # The setup (~10 MB: the sensor's noise bank) on the worker's stdin from a thread:
            # the physics starts while the worker starts up (~0.5 s), its first frames wait
            # in the socket.
            threading.Thread(target=_send_setup, args=(process, blob), daemon=True).start()
            self._workers.append((process, conn))
        self._on_frame = on_frame
        self._sent: list[int] = [0] * workers  # frames sent to each worker, not yet back
        self._back: dict[int, tuple[list, object]] = {}  # back, not yet passed on
        self._next = None  # the next frame to pass to on_frame, in order
        # Detections back and not yet taken (a frame the link loses stays: ~1 % of them).
        self._results: dict[int, list] = {}

    def _worker_of(self, index: int) -> int:
        return index % len(self._workers)

    def submit(self, index: int, renders: list[tuple], draws, keep_image: bool) -> FrameResult:
        """Queue frame `index` (the poses of each render over its exposure, the sensor's
        draws for it); frames are numbered consecutively."""
        if self._next is None:
            self._next = index
        k = self._worker_of(index)
        # A worker's last frame back before it gets the next. Unbounded, frames queued to a
        # starved worker (a loaded host) filled its socket while it sat blocked sending a
        # result (a recorded image) the main process was not reading: both waited for
        # ever. The physics waits for the worker instead (wall time only: each frame's
        # detections are still taken at its simulated time).
        while self._sent[k]:
            self._take(k)
        self._workers[k][1].send((index, renders, draws, keep_image))
        self._sent[k] += 1
        return FrameResult(self, index)

    def _take(self, k: int) -> None:
        """Worker k's next frame, waited for. A SIGINT or SIGTERM may end the wait, not the
        reading of a message half-way (the stream would be lost) nor its bookkeeping."""
        process, conn = self._workers[k]
        conn.poll(None)
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        try:
            try:
                index, detections, image = conn.recv()
            except EOFError:
                raise RuntimeError(
                    f"a frame worker process ended (exit code {process.poll()})"
                ) from None
            self._sent[k] -= 1
            self._back[index] = (detections, image)
            while self._next in self._back:
                detections, image = self._back.pop(self._next)
                self._results[self._next] = detections
                self._on_frame(self._next, detections, image)
                self._next += 1
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)

    def _poll(self) -> None:
        busy = [self._workers[k][1] for k in range(len(self._workers)) if self._sent[k]]
        for conn in wait(busy, timeout=0) if busy else ():
            self._take(next(k for k, (_, c) in enumerate(self._workers) if c is conn))

    def done(self, index: int) -> bool:
        if index not in self._results and self._workers:
            self._poll()
        return index in self._results

    def result(self, index: int) -> list:
        while index not in self._results:
            self._take(self._worker_of(self._next))  # frames come back in order
        return self._results.pop(index)

    def settle(self, timeout: float = 10.0) -> None:
        """Every frame still in a worker back (and recorded), waiting at most `timeout` s:
        a run that ends — interrupted too, maybe in the middle of a message — does not hang
        on a frame that will not come. A frame not back stays not `done()`."""
        deadline = time.monotonic() + timeout
        try:
            while any(self._sent) and time.monotonic() < deadline:
                k = self._worker_of(self._next)
                if not self._sent[k] or not self._workers[k][1].poll(deadline - time.monotonic()):
                    return
                self._take(k)
        except (RuntimeError, OSError, EOFError, pickle.UnpicklingError, ValueError):
            return

    def close(self) -> None:
        """Every frame still in a worker back (and recorded), then the workers ended."""
        self.settle()
        for _, conn in self._workers:
            conn.close()  # the worker reads EOF and ends
        for process, _ in self._workers:
            try:
                process.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        self._workers = []


if __name__ == "__main__":
    _serve(Connection(int(sys.argv[1])))
    os._exit(0)  # nothing left to flush: skip the interpreter's teardown the main waits for
