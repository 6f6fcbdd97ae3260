"""Who leads whom in a formation, and from where, through a flight's run-time changes.

The lab software added and removed helicopters and switched their roles during a flight
(thesis §6.3). A scenario says when a follower joins (takes off from its pad), leaves
(lands on it), is re-assigned to another leader, or is handed the lead; `Roster` applies
those changes in time order and checks each one where the scenario is loaded, so the bed
flies only changes that make sense. Every change keeps every place where it was: a
follower handed to another leader, because its own left or the lead moved, takes an
offset composed of the old ones (controllers/heli/formation.py, `Composed`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.heli.formation import Composed

LEAD = None  # a role's leader when it flies the mission's reference itself
ORDER = {"join": 0, "reassign": 1, "lead": 2, "leave": 3}  # at one instant, in this order


@dataclass(frozen=True)
class Role:
    """Whom a helicopter follows (LEAD: none, it flies the reference) and its offset d."""

    leader: str | None
    offset: Composed


@dataclass(frozen=True)
class Event:
    t: float
    kind: str  # "join" | "reassign" | "lead" | "leave"
    name: str  # the helicopter it changes
    other: str | None  # the new leader of a reassignment
    where: str  # the scenario field that asks for it


class RosterError(ValueError):
    """A change the formation cannot make at its time (the message names the field)."""


class Roster:
    """The formation's roles over time: `roles` and `air` (taken off, not yet left) as of
    the last event applied; `apply(event)` applies one, `events` lists the scenario's."""

    def __init__(self, formation):
        fs = formation.followers
        self.names = ["h1", *(f.name for f in fs)]
        self.roles: dict[str, Role] = {"h1": Role(LEAD, Composed([]))}
        self.air = {"h1"}
        events = []
        for k, f in enumerate(fs):
            self.roles[f.name] = Role(f.leader, Composed([(1.0, f.offsets)]))
            where = f"formation.followers[{k}]"
            if f.join > 0:
                events.append(Event(f.join, "join", f.name, None, f"{where}.join"))
            else:
                self.air.add(f.name)
            for j, (t, leader) in enumerate(f.reassign):
                events.append(Event(t, "reassign", f.name, leader, f"{where}.reassign[{j}]"))
        for j, (t, name) in enumerate(formation.lead):
            events.append(Event(t, "lead", name, None, f"formation.lead[{j}]"))
        for j, (t, name) in enumerate(formation.leave):
            events.append(Event(t, "leave", name, None, f"formation.leave[{j}]"))
        order = {n: i for i, n in enumerate(self.names)}
        self.events = sorted(events, key=lambda e: (e.t, ORDER[e.kind], order.get(e.name, 0)))
        for f in fs:  # who follows a helicopter still on its pad at the start
            if f.name in self.air and f.leader not in self.air:
                raise RosterError(
                    f"formation.followers[{self.names.index(f.name) - 1}].leader: "
                    f"{f.leader} is on its pad at t = 0; {f.name} cannot follow it from the start"
                )

    @property
    def lead(self) -> str:
        return next(n for n, r in self.roles.items() if r.leader is LEAD)

    def followers_of(self, name: str) -> list[str]:
        return [n for n, r in self.roles.items() if r.leader == name and n in self.air]

    def order(self) -> list[str]:
        """The helicopters in the air, each after its leader (each solves after it)."""
        out = [self.lead]
        for n in out:
            out += [f for f in self.names if f in self.air and self.roles[f].leader == n]
        return out

    def _above(self, name: str) -> list[str]:
        """Its leaders up to the lead."""
        out, n = [], self.roles[name].leader
        while n is not LEAD:
            out.append(n)
            n = self.roles[n].leader
        return out

    def apply(self, e: Event) -> list[str]:
        """Make the change; the helicopters whose role changed (the lead first)."""
        if e.name not in self.roles:
            raise RosterError(f"{e.where}: {e.name!r} is not a helicopter of the formation")
        if e.kind == "join":
            leader = self.roles[e.name].leader
            if leader not in self.air:
                raise RosterError(
                    f"{e.where}: {e.name} joins at {e.t} s following {leader}, which is "
                    "not in the air then"
                )
            self.air.add(e.name)
            return [e.name]
        if e.name not in self.air:
            raise RosterError(f"{e.where}: {e.name} is not in the air at {e.t} s")
        if e.kind == "reassign":
            if e.other not in self.air or e.other == e.name or e.name in self._above(e.other):
                raise RosterError(
                    f"{e.where}: {e.name} cannot follow {e.other} at {e.t} s (it is not in "
                    "the air then, or it follows " + e.name + ")"
                )
            self.roles[e.name] = Role(e.other, self.roles[e.name].offset)
            return [e.name]
        if e.kind == "lead":
            old = self.lead
            if e.name == old:
                raise RosterError(f"{e.where}: {e.name} leads already at {e.t} s")
            if self.roles[e.name].leader != old:
                raise RosterError(
                    f"{e.where}: the lead passes only to a direct follower of the helicopter "
                    f"leading ({old} at {e.t} s); {e.name} follows "
                    f"{self.roles[e.name].leader}"
                )
            d = self.roles[e.name].offset
            changed = [e.name, old]
            for f in self.followers_of(old):
                if f != e.name:
                    self.roles[f] = Role(e.name, self.roles[f].offset - d)
                    changed.append(f)
            self.roles[e.name] = Role(LEAD, self.roles[old].offset + d)
            self.roles[old] = Role(e.name, -d)
            return changed
        # leave: its followers follow its leader, each keeping its place
        me = self.roles[e.name]
        if me.leader is LEAD:
            raise RosterError(
                f"{e.where}: {e.name} leads at {e.t} s; hand the lead on (formation.lead) "
                "before it leaves"
            )
        changed = [e.name]
        for f in self.followers_of(e.name):
            self.roles[f] = Role(me.leader, self.roles[f].offset + me.offset)
            changed.append(f)
        self.air.discard(e.name)
        return changed


def places(formation, w: np.ndarray, t: np.ndarray) -> tuple[dict[str, np.ndarray], Roster]:
    """Each helicopter's place (x, y, z) at the times t of the reference samples w, NaN
    while it is not in the formation (on its pad, or landed), through every change; the
    roster as it ends. A RosterError names the change the formation cannot make."""
    roster = Roster(formation)
    out = {n: np.full((len(t), 3), np.nan) for n in roster.names}
    bounds = [e.t for e in roster.events]
    edges = [0.0, *bounds, np.inf]
    events = iter(roster.events)
    for k in range(len(edges) - 1):
        if k:  # the change(s) at this edge
            roster.apply(next(events))
        rows = (t >= edges[k] - 1e-9) & (t < edges[k + 1] - 1e-9)
        if not rows.any():
            continue
        for n in roster.order():
            role = roster.roles[n]
            d = role.offset.over(t[rows])[:, :3]
            base = w[rows, :3] if role.leader is LEAD else out[role.leader][rows]
            out[n][rows] = base + d
    return out, roster
