"""Synchronization between agents: barriers and the ``Sync`` decorator.

Semantics (docs/design.md, the team protocol):

- ``start``: on its first tick an agent *arrives* and the node returns RUNNING without ticking its child.
  The barrier releases at the first global tick after the last party arrived; in that tick every party
  ticks its child, so all children start in the same tick. Afterwards the child's status passes through.
- ``finish``: the child runs freely; its SUCCESS is held as RUNNING until every party's child has
  succeeded, then every party returns SUCCESS in the same tick. Any party's FAILURE fails all.
- A party that can no longer arrive breaks the barrier: its root ended, its Sync node was halted, or a
  waiting party's ``timeout`` (sim seconds) ran out. The waiting parties return FAILURE in the next tick and
  the reason goes to the trace.
- Every release or break ends a *generation*. Generations are counted per party (an agent's n-th
  engagement joins the n-th meeting), so a barrier works inside Repeat or Retry, and a party that reaches a
  meeting that already broke fails at once with the original reason.

Barriers are resolved by the runner *between* ticks through a :class:`BarrierHub`. The embedded
:class:`LocalBarrierHub` keeps everything in this process; a cross-process backend implements the same
interface (arrive / done / withdraw / outcome / agent_ended / resolve / drain_events).
"""

from __future__ import annotations

import abc
import enum
from dataclasses import dataclass, field
from typing import Any

import py_trees
from py_trees.common import Status

from bt.clock import SimClock
from bt.context import LeafContext


class SyncMode(str, enum.Enum):
    """When the parties meet: before their children start, or after they all succeeded."""

    START = "start"
    FINISH = "finish"


@dataclass(frozen=True)
class Outcome:
    """How a barrier generation ended."""

    released: bool
    reason: str = ""


@dataclass(frozen=True)
class Ticket:
    """A party's place in one generation of a barrier."""

    barrier: str
    agent: str
    generation: int


class BarrierHub(abc.ABC):
    """Where parties meet. Implementations must be deterministic given the same calls."""

    @abc.abstractmethod
    def declare(self, barrier: str, parties: frozenset[str], mode: SyncMode) -> None:
        """Announce a barrier and its parties before the run starts."""

    @abc.abstractmethod
    def engage(self, barrier: str, agent: str) -> Ticket:
        """Join the barrier's current generation (start mode: arrive; finish mode: child started)."""

    @abc.abstractmethod
    def arrive(self, ticket: Ticket, now: float, timeout: float | None) -> None:
        """Mark the party as ready to be released (start: at once; finish: its child succeeded)."""

    @abc.abstractmethod
    def withdraw(self, ticket: Ticket, reason: str) -> None:
        """The party can no longer arrive in this generation (halted, or its child failed)."""

    @abc.abstractmethod
    def outcome(self, ticket: Ticket) -> Outcome | None:
        """The generation's outcome, or None while it is still open."""

    @abc.abstractmethod
    def agent_ended(self, agent: str) -> None:
        """The agent's root finished: it will never arrive anywhere again."""

    @abc.abstractmethod
    def resolve(self, now: float) -> None:
        """Release or break generations; called by the runner between ticks."""

    @abc.abstractmethod
    def drain_events(self) -> list[dict[str, Any]]:
        """Barrier events since the last call (for the trace)."""


@dataclass
class _Meeting:
    """One generation of a barrier: the n-th time its parties meet."""

    engaged: set[str] = field(default_factory=set)
    arrived: dict[str, float] = field(default_factory=dict)  # agent -> arrival sim time
    deadlines: dict[str, float] = field(default_factory=dict)  # agent -> sim time at which it gives up
    withdrawn: dict[str, str] = field(default_factory=dict)  # agent -> reason


@dataclass
class _Barrier:
    parties: frozenset[str]
    mode: SyncMode
    meetings_joined: dict[str, int] = field(default_factory=dict)  # agent -> meetings engaged so far
    open: dict[int, _Meeting] = field(default_factory=dict)
    outcomes: dict[int, Outcome] = field(default_factory=dict)


class LocalBarrierHub(BarrierHub):
    """Barriers for agents that tick in one process (the embedded default).

    Generations are counted per party: an agent's n-th engagement with a barrier joins its n-th meeting.
    So a party that reaches a meeting which already broke (a peer failed, timed out or was halted before
    it got there) fails at once with the original reason instead of waiting for a meeting nobody else
    will attend; and parties that go round a Repeat or Retry together meet again in the next generation.
    """

    def __init__(self) -> None:
        self._barriers: dict[str, _Barrier] = {}
        self._ended: set[str] = set()
        self._events: list[dict[str, Any]] = []

    def declare(self, barrier: str, parties: frozenset[str], mode: SyncMode) -> None:
        existing = self._barriers.get(barrier)
        if existing is not None:
            if existing.parties != parties or existing.mode != mode:
                raise ValueError(f"barrier '{barrier}' declared twice with different parties or mode")
            return
        self._barriers[barrier] = _Barrier(parties=frozenset(parties), mode=mode)

    def _get(self, barrier: str) -> _Barrier:
        try:
            return self._barriers[barrier]
        except KeyError:
            raise KeyError(f"barrier '{barrier}' was not declared") from None

    def _meeting(self, ticket: Ticket) -> _Meeting | None:
        state = self._get(ticket.barrier)
        if ticket.generation in state.outcomes:
            return None
        return state.open.setdefault(ticket.generation, _Meeting())

    def engage(self, barrier: str, agent: str) -> Ticket:
        state = self._get(barrier)
        if agent not in state.parties:
            raise ValueError(f"agent '{agent}' is not a party of barrier '{barrier}'")
        generation = state.meetings_joined.get(agent, 0)
        state.meetings_joined[agent] = generation + 1
        ticket = Ticket(barrier, agent, generation)
        meeting = self._meeting(ticket)
        if meeting is not None:
            meeting.engaged.add(agent)
        return ticket

    def arrive(self, ticket: Ticket, now: float, timeout: float | None) -> None:
        meeting = self._meeting(ticket)
        if meeting is None:
            return  # that meeting already ended; the party reads its outcome
        meeting.arrived[ticket.agent] = now
        if timeout is not None:
            meeting.deadlines[ticket.agent] = now + timeout
        self._events.append(
            {"barrier": ticket.barrier, "event": "arrive", "agent": ticket.agent, "generation": ticket.generation}
        )

    def withdraw(self, ticket: Ticket, reason: str) -> None:
        meeting = self._meeting(ticket)
        if meeting is not None:
            meeting.withdrawn.setdefault(ticket.agent, reason)

    def outcome(self, ticket: Ticket) -> Outcome | None:
        return self._get(ticket.barrier).outcomes.get(ticket.generation)

    def agent_ended(self, agent: str) -> None:
        self._ended.add(agent)

    def resolve(self, now: float) -> None:
        for name, state in self._barriers.items():
            for generation in sorted(state.open):
                meeting = state.open[generation]
                if not meeting.engaged:
                    continue
                reason = self._break_reason(state, meeting, now)
                if reason is not None:
                    self._end_meeting(name, state, generation, Outcome(False, reason))
                elif set(meeting.arrived) >= state.parties:
                    self._end_meeting(name, state, generation, Outcome(True))

    def _break_reason(self, state: _Barrier, meeting: _Meeting, now: float) -> str | None:
        if meeting.withdrawn:
            agent = sorted(meeting.withdrawn)[0]
            return f"{agent} {meeting.withdrawn[agent]}"
        missing = sorted(state.parties - set(meeting.arrived))
        if not missing:
            return None  # everyone is here: it releases, whatever the deadlines say
        expired = [(deadline, agent) for agent, deadline in meeting.deadlines.items() if now >= deadline - 1e-9]
        if expired:
            _, agent = min(expired)
            waited = now - meeting.arrived[agent]
            return f"{agent} timed out after {waited:.3f} s waiting for {', '.join(missing)}"
        gone = [agent for agent in missing if agent in self._ended]
        if gone:
            return f"{', '.join(gone)} ended without reaching the barrier"
        return None

    def _end_meeting(self, name: str, state: _Barrier, generation: int, outcome: Outcome) -> None:
        state.outcomes[generation] = outcome
        del state.open[generation]
        event: dict[str, Any] = {
            "barrier": name,
            "event": "release" if outcome.released else "break",
            "generation": generation,
            "parties": sorted(state.parties),
        }
        if outcome.reason:
            event["reason"] = outcome.reason
        self._events.append(event)

    def drain_events(self) -> list[dict[str, Any]]:
        events, self._events = self._events, []
        return events


class Sync(py_trees.decorators.Decorator):
    """Start (or finish) the child together with the other parties of a barrier.

    Args:
        name: Node name.
        child: The decorated subtree.
        barrier: Barrier name shared by the parties.
        mode: ``start`` or ``finish`` (see the module docstring).
        parties: The agents that meet here (resolved at load time; ``auto`` means every agent whose tree
            has a Sync on this barrier).
        timeout: Sim seconds a party waits at the barrier before it breaks; None waits for ever.
    """

    def __init__(
        self,
        name: str,
        child: py_trees.behaviour.Behaviour,
        barrier: str,
        mode: SyncMode = SyncMode.START,
        parties: frozenset[str] = frozenset(),
        timeout: float | None = None,
    ) -> None:
        super().__init__(name=name, child=child)
        self.barrier = barrier
        self.mode = SyncMode(mode)
        self.parties = frozenset(parties)
        self.timeout = timeout
        self.hub: BarrierHub | None = None
        self.clock: SimClock | None = None
        self.agent_name = ""
        self.ticket: Ticket | None = None
        self.arrived = False
        self.released = False

    def setup(self, context: LeafContext, **kwargs: Any) -> None:
        self.hub, self.clock = context.need("barriers"), context.need("clock")
        self.agent_name = context.agent.name

    def initialise(self) -> None:
        assert self.hub is not None, "setup() was not called"
        self.ticket = self.hub.engage(self.barrier, self.agent_name)
        self.arrived = False
        self.released = False
        self.feedback_message = ""
        if self.mode is SyncMode.START:
            self._arrive()

    def _arrive(self) -> None:
        assert self.hub is not None and self.clock is not None and self.ticket is not None
        self.hub.arrive(self.ticket, self.clock.now, self.timeout)
        self.arrived = True

    def tick(self):  # type: ignore[override]
        if self.status != Status.RUNNING:
            self.initialise()
        assert self.hub is not None and self.ticket is not None
        outcome = None if self.released else self.hub.outcome(self.ticket)
        if outcome is not None and not outcome.released:
            self.feedback_message = f"barrier '{self.barrier}' broken: {outcome.reason}"
            self.stop(Status.FAILURE)
            yield self
            return
        if outcome is not None:
            self.released = True
        if self.mode is SyncMode.START:
            if not self.released:
                self.feedback_message = f"waiting at '{self.barrier}'"
                self.status = Status.RUNNING
                yield self
                return
            yield from self.decorated.tick()
            self._finish_with(self.decorated.status)
            yield self
            return
        # finish mode
        if self.released:
            self.feedback_message = ""
            self._finish_with(Status.SUCCESS)
            yield self
            return
        if not self.arrived:
            yield from self.decorated.tick()
            child = self.decorated.status
            if child == Status.FAILURE:
                self.hub.withdraw(self.ticket, "failed before the barrier")
                self._finish_with(Status.FAILURE)
                yield self
                return
            if child == Status.SUCCESS:
                self._arrive()
        self.feedback_message = f"waiting at '{self.barrier}'" if self.arrived else ""
        self.status = Status.RUNNING
        yield self

    def _finish_with(self, status: Status) -> None:
        if status != Status.RUNNING:
            self.stop(status)
        self.status = status

    def update(self) -> Status:
        return self.status

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.hub is not None and self.ticket is not None and not self.released:
            self.hub.withdraw(self.ticket, "was halted")
