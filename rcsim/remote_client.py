"""A role's controller in another process, as the bed sees it (rcsim/remote.py): the
role's methods and attributes forwarded over Zenoh.

In lockstep the simulator waits for each reply up to the link's `timeout_s` of wall
time; with a modelled compute time (`compute: ideal` or `lab`) a run is then
deterministic and its summary is the in-process run's. On the real-time clock a call
waits up to `wait_s` (the bed's failsafe horizon) and is then owed (`busy`), the loop
going on without it, until its reply comes or `timeout_s` has passed. A process that
ends, a reply that does not come, a garbled or wrong-version message: the run fails,
naming the role and why.
"""

from __future__ import annotations

import atexit
import os
import time
from types import SimpleNamespace

from rcsim.remote import (
    DEFAULT_KEY,
    PUBLISHED,
    VERSION,
    Calls,
    ContextServer,
    LinkError,
    Liveliness,
    context_message,
    decode,
    encode,
    mirror,
    query,
    session,
)

# s a controller's construction (the hello) may take whatever the link's timeout: building
# is not a real-time call (an MPC's CasADi build takes seconds on a slow host), and a
# timeout chosen for the calls in flight (the real-time clock's 0.5 s) must not fail it.
BUILD_TIMEOUT_S = 60.0


class RemoteController:
    """The controller of `role` at `link.connect` (its queryable `link.key`)."""

    def __init__(self, link, role: str, params: dict, context, where: str):
        self.role, self.link, self.where = role, link, where
        self.key = link.key or DEFAULT_KEY
        self._s = self._open(link, role, where)
        self._ctx = ContextServer(self._s, self.key, context)
        self._alive = Liveliness(self._s, self.key)
        self._token = self._s.liveliness().declare_token(f"{self.key}/sim/{os.getpid()}")
        self._calls = Calls(self._s, self.key, spin=not self._ctx.serves)
        # A run that ends by an exception before its summary still closes the link: a
        # Zenoh session left to the interpreter's teardown can hang it there
        atexit.register(self.close, False)
        self.closed = False
        self._attrs: dict = {}
        self._callables: dict[str, bool] = {}
        # The real-time clock: a call's wait for its reply before the loop goes on
        # without it (the bed sets it, `watch`), and the replies that came after that
        self.wait_s: float | None = None
        self.dropped = 0
        if not self._alive.wait(link.timeout_s):
            self.close(bye=False)
            raise LinkError(
                f"{where}: no controller process for the role {role!r} at {link.connect} "
                f"(key {self.key!r}) within {link.timeout_s:g} s: start one with `rcsim "
                f"controller serve FILE.py:Class --role {role} --listen {link.connect}`"
            )
        hello = {"v": VERSION, "kind": "hello", "role": role, "params": encode(params),
                 "context": context_message(context), "sim": os.getpid()}  # fmt: skip
        end = time.monotonic() + link.timeout_s
        while True:  # a process just started may not answer on its key yet
            try:
                m = self._ask(hello, max(link.timeout_s, BUILD_TIMEOUT_S))
                break
            except LinkError as e:
                if "no reply on" not in str(e) or time.monotonic() > end:
                    self.close(bye=False)
                    raise
                time.sleep(0.1)
        self.served_class = m.get("class", "?")
        self._alive.watch(m.get("pid"))
        self._attrs = m.get("attrs", {})

    @staticmethod
    def _open(link, role: str, where: str):
        """A session with the controller's process, waiting up to the link's timeout for
        it to listen."""
        import zenoh

        end = time.monotonic() + link.timeout_s
        while True:
            try:
                return session(connect=link.connect)
            except zenoh.ZError:
                if time.monotonic() > end:
                    raise LinkError(
                        f"{where}: no controller process for the role {role!r} listens at "
                        f"{link.connect} (waited {link.timeout_s:g} s): start one with "
                        f"`rcsim controller serve FILE.py:Class --role {role} --listen "
                        f"{link.connect}`"
                    ) from None
                time.sleep(0.2)

    def _sent(self, send, message: dict) -> dict:
        """`send(message, where)`'s reply; a LinkError that says so when the controller's
        process has ended."""
        if self._alive.gone():
            raise LinkError(f"{self.where}: the {self.role} controller's process ended")
        try:
            return send(message, f"{self.where} ({self.role} at {self.link.connect})")
        except LinkError as e:
            if self._alive.gone():
                raise LinkError(
                    f"{self.where}: the {self.role} controller's process ended ({e})"
                ) from None
            raise

    def _ask(self, message: dict, timeout: float | None = None) -> dict:
        def send(m: dict, where: str) -> dict:
            return query(self._s, self.key, m, timeout or self.link.timeout_s, where,
                         spin=not self._ctx.serves)  # fmt: skip

        return self._sent(send, message)

    @property
    def realtime(self) -> bool:
        return self.link.clock == "realtime"

    def _call(self, path: str, args: tuple):
        message = {"v": VERSION, "kind": "call", "path": path, "args": encode(list(args))}

        def send(m: dict, where: str) -> dict:
            return self._calls.ask(m, self.link.timeout_s, where, self._alive.gone, self.wait_s)

        return self._took(self._sent(send, message), path)

    def _took(self, m: dict, path: str):
        """A call's reply: the attributes it reports and the mirrored context taken, its
        value returned."""
        where = f"{self.where} ({self.role} at {self.link.connect})"
        self._attrs = m.get("attrs", {})
        mirror(self._ctx.context, self.role, m.get("ctx", {}), f"{where}: {path}() reply")
        return decode(m.get("value"), f"{self.where}: {path}() result")

    def busy(self) -> bool:
        """Whether a call (on the real-time clock) is still owed, looked at without waiting.
        A reply that comes after its wait is dropped (counted), what it reports of the
        controller's state taken; none within the link's `timeout_s` fails the run."""
        if self._calls.owed is None:
            return False
        seq, sent = self._calls.owed
        m = self._sent(lambda _m, where: self._calls.late(where), {})
        if m is None:
            if time.monotonic() - sent > self.link.timeout_s:
                raise LinkError(
                    f"{self.where}: the {self.role} controller at {self.link.connect} has "
                    f"not answered call {seq} within timeout_s = {self.link.timeout_s:g} s "
                    "(real-time clock)"
                )
            return True
        self.dropped += 1
        self._took(m, "late call")
        return False

    def __getattr__(self, name: str):
        if name.startswith("_") or self.__dict__.get("closed", True):
            raise AttributeError(name)
        roots = {p.split(".")[0]: p for p in PUBLISHED.get(self.role, ())}
        if name in roots:  # the state after the last call, sent with its reply
            if "." in roots[name]:
                sub = {p.split(".", 1)[1]: decode(v, p) for p, v in self._attrs.items()
                       if p.startswith(name + ".")}  # fmt: skip
                if not sub:
                    raise AttributeError(name)
                return SimpleNamespace(**sub)
            if name not in self._attrs:
                raise AttributeError(name)
            return decode(self._attrs[name], name)
        return self._attr(name)

    def _attr(self, path: str):
        """The controller's attribute at `path`: a value, a method to call, or an object
        read in turn through its attributes."""
        if self._callables.get(path):
            return lambda *a: self._call(path, a)
        if self._calls.owed is not None or self._alive.gone():
            # a hung or ended controller answers nothing more: the summary goes without
            raise AttributeError(f"{path} (the {self.role} controller does not answer)")
        m = self._ask({"v": VERSION, "kind": "attr", "path": path})
        if m.get("missing"):
            raise AttributeError(path)
        if m.get("callable"):
            self._callables[path] = True
            return lambda *a: self._call(path, a)
        if m.get("object"):
            return _Member(self, path)
        return decode(m.get("value"), path)

    def close(self, bye: bool = True) -> None:
        """The end of the run: `bye` to the controller (it exits), the link closed."""
        if self.closed:
            return
        self.closed = True
        atexit.unregister(self.close)
        if bye and not self._alive.gone():
            try:
                query(self._s, self.key, {"v": VERSION, "kind": "bye"}, 2.0, self.where)
            except LinkError:
                pass
        self._calls.close()
        self._ctx.close()
        self._token.undeclare()
        self._alive.close()
        self._s.close()


class _Member:
    """An object attribute of a controller in another process, read by path."""

    def __init__(self, owner: RemoteController, path: str):
        self._owner, self._path = owner, path

    def __getattr__(self, name: str):
        if name.startswith("_") or self._owner.closed:
            raise AttributeError(name)
        return self._owner._attr(f"{self._path}.{name}")
