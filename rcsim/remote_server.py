"""`rcsim controller serve`: a role's class in its own process, answering the simulator
over Zenoh (rcsim/remote.py; docs/controllers.md, "A controller in its own process").

The class is imported and checked against the role at start (as `rcsim run` checks a
class in its own process). The simulator's `hello` brings the params and the context; the
process builds `Class(config, context)`, answers every `call` with the method's result
and the role's published attributes, and exits at `bye` (or, with `--keep`, waits for
the next run). SIGINT and SIGTERM end it at once; the simulator sees its liveliness
token go.
"""

from __future__ import annotations

import os
import queue
import signal
import sys
import threading
import traceback

import zenoh

from rcsim.remote import (
    DEFAULT_KEY,
    VERSION,
    LinkError,
    answer,
    build_context,
    decode,
    dumps,
    encode,
    loads,
    published,
    resolve,
    session,
)


class _Stop(Exception):
    pass


def _error(text: str) -> dict:
    return {"v": VERSION, "ok": False, "error": text}


class Served:
    """One run's controller: built at `hello`, called until `bye`."""

    def __init__(self, spec: str, role: str, sess, key: str, timeout: float):
        from rcsim.user_code import ROLES, _import, check_interface

        self.spec, self.role, self.sess, self.key, self.timeout = spec, role, sess, key, timeout
        self.cls = _import(spec, "controller")
        check_interface(self.cls, ROLES[role], "controller")
        self.obj = None

    def handle(self, m: dict) -> dict:
        kind = m.get("kind")
        if kind == "hello":
            return self._hello(m)
        if kind == "bye":
            raise _Stop
        if self.obj is None:
            return _error(f"kind: {kind!r} before hello")
        if kind == "call":
            path = m.get("path")
            if not isinstance(path, str):
                return _error("path: missing")
            fn = resolve(self.obj, path)
            try:
                value = fn(*decode(m.get("args", []), "args"))
            except Exception as e:
                tb = traceback.format_exception(type(e), e, e.__traceback__)
                return _error(f"{self.cls.__qualname__}.{path} raised {type(e).__name__}: "
                              f"{e}\n" + "".join(tb[1:]))  # fmt: skip
            return {"v": VERSION, "ok": True, "value": encode(value),
                    "attrs": published(self.obj, self.role)}  # fmt: skip
        if kind == "attr":
            return answer(self.obj, m)
        return _error(f"kind: {kind!r} is not a message of version {VERSION}")

    def _hello(self, m: dict) -> dict:
        from rcsim.user_code import make_config

        if m.get("role") != self.role:
            return _error(
                f"role: this process serves the role {self.role!r} ({self.spec}); the "
                f"simulator asked for {m.get('role')!r}"
            )
        config = make_config(self.cls, decode(m.get("params", {}), "params"), "params")
        context = build_context(m.get("context", {}), self.sess, self.key, self.timeout)
        self.obj = self.cls(config, context)
        return {"v": VERSION, "ok": True, "class": self.cls.__qualname__, "pid": os.getpid(),
                "attrs": published(self.obj, self.role)}  # fmt: skip


def serve(spec: str, role: str, listen: str, key: str | None, keep: bool,
          timeout: float = 10.0) -> int:  # fmt: skip
    """Serve `spec` (module:Class or file.py:Class) in `role` until the simulator's bye
    (or a signal); the exit code."""
    key = key or DEFAULT_KEY
    sess = session(listen=listen)
    inbox: queue.Queue = queue.Queue()
    queryable = sess.declare_queryable(key, inbox.put)
    token = sess.liveliness().declare_token(f"{key}/alive/{os.getpid()}")
    # The simulator's own token: when it goes (a run that failed, a killed simulator),
    # the run is over for this process too
    sim = threading.Event()
    watch = sess.liveliness().declare_subscriber(
        f"{key}/sim/*", lambda s: s.kind == zenoh.SampleKind.DELETE and sim.set()
    )
    stop = {"signal": None}

    def on_signal(signum, frame):
        stop["signal"] = signal.Signals(signum).name

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    print(f"rcsim controller: {spec} as {role} on {listen} (key {key!r})", file=sys.stderr,
          flush=True)  # fmt: skip
    served = Served(spec, role, sess, key, timeout)
    code = 0
    try:
        while stop["signal"] is None:
            try:
                q = inbox.get(timeout=0.1)
            except queue.Empty:
                if sim.is_set() and served.obj is not None:  # the simulator left: no bye
                    sim.clear()
                    print("rcsim controller: the simulator is gone", file=sys.stderr)
                    if not keep:
                        break
                    served = Served(spec, role, sess, key, timeout)
                continue
            try:
                reply = served.handle(loads(q.payload.to_bytes(), "message"))
            except _Stop:
                q.reply(q.key_expr, dumps({"v": VERSION, "ok": True}))
                del q
                if not keep:
                    break
                served = Served(spec, role, sess, key, timeout)
                continue
            except LinkError as e:
                reply = _error(str(e))
            except Exception as e:  # a bad message or a context that does not build
                reply = _error(f"{type(e).__name__}: {e}")
            q.reply(q.key_expr, dumps(reply))
            del q
        if stop["signal"] is not None:
            print(f"rcsim controller: {stop['signal']}, stopping", file=sys.stderr)
            code = 143 if stop["signal"] == "SIGTERM" else 130
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        watch.undeclare()
        token.undeclare()
        queryable.undeclare()
        sess.close()
    return code
