"""One agent's run in its own process: what ``bt run SCENARIO --agent NAME`` does."""

from __future__ import annotations

from bt.runner import Runner
from bt.spec import Scenario

from .hub import ZenohBarrierHub
from .session import DEFAULT_LEASE_S, open_session


def open_agent_hub(
    scenario: Scenario,
    agent: str,
    *,
    listen: list[str],
    connect: list[str],
    run_id: str | None = None,
    clock: str = "sim",
    lease: float = DEFAULT_LEASE_S,
    join_timeout: float = 10.0,
) -> ZenohBarrierHub:
    """A Zenoh peer session and the barrier hub of ``agent`` (the run id defaults to the scenario name)."""
    session = open_session(listen, connect, lease)
    try:
        return ZenohBarrierHub(session, run_id or scenario.name, agent, list(scenario.agents), clock=clock,
                               join_timeout=join_timeout)
    except Exception:
        session.close()
        raise


def agent_runner(scenario: Scenario, agent: str, hub: ZenohBarrierHub, **runner_options) -> Runner:
    """A runner that ticks only ``agent``'s tree and meets the others through ``hub``."""
    return Runner(scenario, hub=hub, agents=[agent], wall_clock=hub.clock_mode == "wall", **runner_options)


def run_agent(
    file: str,
    agent: str,
    *,
    listen: list[str],
    connect: list[str],
    run_id: str | None = None,
    clock: str = "sim",
    lease: float = DEFAULT_LEASE_S,
    join_timeout: float = 10.0,
    trace_path: str | None = None,
    overrides: tuple[str, ...] = (),
    max_sim_time: float | None = None,
) -> int:
    """Load ``file``, run ``agent``'s tree in this process, return the exit code (as ``bt run --agent``)."""
    from bt.registry import default_registry
    from bt.spec import Loader

    scenario = Loader(default_registry()).load_scenario(file, overrides=overrides)
    hub = open_agent_hub(scenario, agent, listen=listen, connect=connect, run_id=run_id, clock=clock,
                         lease=lease, join_timeout=join_timeout)
    runner = agent_runner(scenario, agent, hub, trace_path=trace_path, max_sim_time=max_sim_time)
    return runner.run().exit_code


def process_main(*args, **kwargs) -> None:
    """:func:`run_agent` as a process's whole life (a ``multiprocessing`` target): exits with its code."""
    import sys

    sys.exit(run_agent(*args, **kwargs))
