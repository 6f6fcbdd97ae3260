"""The formation's run-time changes as the bed flies them: a late joiner's take-off, a
leaver's landing, each helicopter's reference anew when its role changes (who leads whom:
`controllers/heli/roster.py`; the legs to and from a pad: controllers/heli/pad.py)."""

from __future__ import annotations

from controllers.heli.formation import FollowReference, LeadReference
from controllers.heli.pad import PadTransit
from controllers.heli.roster import LEAD
from rcsim.beds.heli.craft import Craft, rest_height
from rcsim.runner import Task


class FormationChanges:
    """HeliBed's part that applies `self.roster`'s changes at their times (it reads the
    bed's craft, scene, trajectory, fence, links and period)."""

    def _transit(self, craft: Craft, joined: bool) -> PadTransit:
        """Its reference as its controller sees it: its place, and the legs from and to its
        pad (its start's x, y on the floor) when it joins late or leaves."""
        x, y, _, yaw = craft.pose()
        pad = (x, y, rest_height(self.scene, craft.index), yaw)
        return PadTransit(craft.fenced, pad, self.params.hover_uz, self._period, joined)

    def _roster_tasks(self) -> list[Task]:
        """One task an instant of formation changes, firing once (its period past the end)."""
        times = sorted({e.t for e in self.roster.events}) if self.roster else []
        once = 10.0 * self.scenario.duration + 1.0
        return [Task(f"formation@{t0}", once, self._roster_task, offset=t0) for t0 in times]

    def _roster_task(self, t: float) -> None:
        """The formation's changes due now: each helicopter whose role changed gets its
        reference anew (its place kept); one joining takes off, one leaving lands."""
        names = [c.name for c in self.craft]
        changed: list[str] = []
        for e in self.roster.events:
            if abs(t - e.t) < 0.5 * self.dt:
                craft = self.craft[names.index(e.name)]
                if e.kind == "join":
                    craft.transit.takeoff(t, craft.fenced.place(t))
                    craft.parked = False
                elif e.kind == "leave":
                    craft.transit.land(t, craft.fenced.place(t))
                elif e.kind == "reassign":
                    craft.reassigned.append([round(t, 3), e.other])
                craft.events.append([round(t, 3), e.kind, *([e.other] if e.other else [])])
                changed += self.roster.apply(e)
        for name in dict.fromkeys(changed):  # the lead first, each once
            self._take_role(self.craft[names.index(name)])
        order = self.roster.order()
        leaving = [c.name for c in self.craft if c.transit.phase(t) == "leaving"]
        self.order = [names.index(n) for n in order + leaving]
        self.leader_of = [
            i if (r := self.roster.roles[c.name]).leader is LEAD else names.index(r.leader)
            for i, c in enumerate(self.craft)
        ]

    def _take_role(self, craft: Craft) -> None:
        """Its reference from its role: the mission's reference at its offset (the lead), or
        its leader's plan at its offset."""
        role = self.roster.roles[craft.name]
        ref = craft.fenced.reference
        if role.leader is LEAD:
            if not isinstance(ref, LeadReference) and craft.index == 0 and not role.offset.terms:
                return  # h1 leading as it started
            craft.fenced.reference = LeadReference(self.trajectory, role.offset)
            return
        boss = self.craft[[c.name for c in self.craft].index(role.leader)]
        leader = self._leader_for(boss)
        pose = lambda b=boss: b.measured  # noqa: E731
        if isinstance(ref, FollowReference):
            ref.follow(leader, pose, role.offset)
        else:  # it led until now
            follow = FollowReference(leader, [(0.0, 0.0, 0.0, 0.0, 0.0)], self.params, pose)
            follow.offset = role.offset
            follow.w = self.trajectory.w
            craft.fenced.reference = follow
