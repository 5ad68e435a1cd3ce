"""``scara-tpp serve``: the planning server a cell controller (a PLC) calls, over OPC UA.

It loads Drake and the robot once and keeps them warm. Under ``Objects`` one object
``ScaraTpp`` (namespace ``urn:scara-tpp``) offers (``docs/controllers.md`` has the table):

- ``Plan(ScenarioJson) -> (Status, Message, DurationS, Job)``: plan and certify a scenario
  given as JSON text (any version, cycles included). ``Status`` mirrors the command line's exit
  codes (0 certified, 1 no certified trajectory, 2 bad input, 3 no path) and 4 when the server
  is busy with another request: requests are served one at a time and a second one is answered
  at once with 4 (no queue: the PLC decides when to call again). ``Message`` is one line
  (naming the field on bad input); ``DurationS`` the motion's duration or the cycle time;
  ``Job`` the number to read its set-points by (0 when there are none).
- ``PlanPath(ScenarioJson) -> (Status, Message, LengthM, Job)``: the path only (no
  trajectory, ``Job`` 0, ``LengthM`` the tool path's length; not for cycles).
- ``ReadSetpoints(Job, PeriodS, Start, Count) -> (Total, T, Q1, Q2, Q3)``: rows ``Start`` to
  ``Start + Count - 1`` of the job's set-points at ``PeriodS`` (the rows of ``scara-tpp export
  --to csp`` at that period; ``Q3`` empty in version 1; ``Total`` the number of rows), so a
  PLC with a small buffer fetches a long cycle in chunks. An unknown job or a bad period is
  ``BadInvalidArgument``.
- ``Replan(Job, ScenarioJson, AtS) -> (Status, Message, Outcome, Job)``: replan the motion of
  job ``Job`` in the cell given as JSON text, the change known at ``AtS`` on the motion's clock,
  with the default commit of 50 ms (:mod:`optimization.replan`). ``Outcome`` is ``unchanged``,
  ``continued``, ``stopped`` or ``unavoidable``; ``Status`` 0 with a motion (the new ``Job``:
  the whole motion as executed, from t = 0, whose set-points from the junction on are what the
  drive runs next), 1 when even the fastest stop collides (``Message``: when, the body and the
  obstacle), 2 bad input (an unknown job, a cell that does not belong to it, ``AtS`` outside
  the motion), 4 busy.
- variables ``State`` (``idle``, ``planning``, ``ready``, ``error``), ``LastStatus``,
  ``LastMessage``, ``LastDurationS``, ``LastVerdict`` (the certificate's: ``certified``,
  ``not certified`` or ``none``), ``LastJob`` and ``LastPlanS`` (the planning's own wall time in
  the worker: a call's latency less this is the server's overhead).

Nothing a client sends stops the server: every error of a request is its status and message.

Security: it listens on the loopback address by default, where anonymous sessions may call.
Any other ``--host`` needs ``--allow-remote``; then anonymous sessions may browse and read but
not call methods or write, unless ``--anonymous``; ``--users FILE`` (``name:password`` per line)
admits named users, ``--certificate CERT.der --private-key KEY.pem`` adds encrypted endpoints
(Basic256Sha256, sign and encrypt).
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import logging
import math
import socket
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from optimization.app.serve_rules import ServeOptions, check_options, read_users, rules
from optimization.app.usage import UsageError
from optimization.app.worker import ready, timed_plan_text, timed_replan_text, warm

__all__ = ["PlanningServer", "ServeOptions", "add_serve", "serve_command"]

NAMESPACE = "urn:scara-tpp"
BUSY = 4
#: Jobs kept for ReadSetpoints (the oldest go first).
MAX_JOBS = 32
#: The most rows one ReadSetpoints call returns.
MAX_CHUNK = 100_000


@dataclass
class _Job:
    doc: dict[str, Any]
    source: Any = None
    streams: dict[float, Any] = field(default_factory=dict)


class PlanningServer:
    """The OPC UA server (module docstring); ``async with`` runs it on its event loop."""

    def __init__(self, options: ServeOptions) -> None:
        check_options(options)
        self.options = options
        self._busy = threading.Lock()
        self._jobs: dict[int, _Job] = {}
        self._next_job = 1
        self._server: Any = None
        self._pool: Any = None
        self._vars: dict[str, Any] = {}
        from scara import Scara

        self.robot = Scara()

    def _start_pool(self) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # A process, not a thread: the solvers hold the interpreter lock for long stretches,
        # and the server must answer (State, a busy status, the clients' keep-alive) meanwhile.
        self._pool = ProcessPoolExecutor(
            max_workers=1, mp_context=multiprocessing.get_context("spawn"), initializer=warm
        )

    async def _run_plan(
        self, text: str, optimize: bool = True
    ) -> tuple[tuple[int, str, float, dict[str, Any] | None], float]:
        from concurrent.futures.process import BrokenProcessPool

        loop = asyncio.get_running_loop()
        try:
            return await loop.run_in_executor(self._pool, timed_plan_text, text, optimize)
        except BrokenProcessPool:
            self._start_pool()  # the worker died (it never should): a new one for the next
            return (1, "internal error: the planning process stopped", math.nan, None), math.nan

    def setpoints(
        self, job: int, period: float, start: int, count: int
    ) -> tuple[int, list[list[float]]]:
        """The job's rows ``start`` to ``start + count - 1`` at ``period``: the total and the
        columns T, Q1, Q2, Q3."""
        from optimization.export.csp import csp_stream

        if job not in self._jobs:
            raise KeyError(f"no job {job}")
        if not (math.isfinite(period) and 1e-5 <= period <= 1.0):
            raise ValueError(f"PeriodS must be 1e-5 to 1 s, got {period}")
        entry = self._jobs[job]
        if entry.source is None:
            from optimization.export.source import read_result

            entry.source = read_result(entry.doc, robot=self.robot)
        stream = entry.streams.get(period)
        if stream is None:
            stream = csp_stream(entry.source, period)
            entry.streams = {period: stream}
        total = int(stream.t.size)
        stop = min(total, start + min(count, MAX_CHUNK))
        rows = slice(min(start, total), stop)
        cols = [stream.t[rows].tolist()]
        for j in range(3):
            cols.append(stream.q[rows, j].tolist() if j < stream.q.shape[1] else [])
        return total, cols

    # -- OPC UA ------------------------------------------------------------------------------
    async def _set(self, name: str, value: Any, kind: Any) -> None:
        from asyncua import ua

        await self._vars[name].write_value(ua.Variant(value, kind))

    async def _plan_path(self, parent: Any, text: Any) -> list[Any]:
        return await self._plan(parent, text, optimize=False)

    async def _plan(self, parent: Any, text: Any, optimize: bool = True) -> list[Any]:
        from asyncua import ua

        string, double, uint = ua.VariantType.String, ua.VariantType.Double, ua.VariantType.UInt32

        def answer(status: int, message: str, value: float, job: int) -> list[Any]:
            return [
                ua.Variant(status, ua.VariantType.Int32),
                ua.Variant(message, string),
                ua.Variant(value, double),
                ua.Variant(job, uint),
            ]

        if not isinstance(text.Value, str):
            return answer(2, "ScenarioJson: not a string", math.nan, 0)
        if not self._busy.acquire(blocking=False):
            return answer(BUSY, "busy: another plan is running", math.nan, 0)
        try:
            await self._set("State", "planning", string)
            (status, message, duration, doc), plan_s = await self._run_plan(text.Value, optimize)
            number = self._add_job(doc) if doc is not None and optimize else 0
            verdict = "certified" if status == 0 and optimize else "none"
            verdict = "not certified" if status == 1 else verdict
            await self._set("LastStatus", status, ua.VariantType.Int32)
            await self._set("LastMessage", message, string)
            await self._set("LastDurationS", duration, double)
            await self._set("LastVerdict", verdict, string)
            await self._set("LastJob", number, uint)
            await self._set("LastPlanS", plan_s, double)
            await self._set("State", "ready" if status == 0 else "error", string)
            return answer(status, message, duration, number)
        finally:
            self._busy.release()

    async def _replan(self, parent: Any, job: Any, text: Any, at: Any) -> list[Any]:
        from asyncua import ua

        string = ua.VariantType.String

        def answer(status: int, message: str, outcome: str, number: int) -> list[Any]:
            return [
                ua.Variant(status, ua.VariantType.Int32),
                ua.Variant(message, string),
                ua.Variant(outcome, string),
                ua.Variant(number, ua.VariantType.UInt32),
            ]

        if not isinstance(text.Value, str):
            return answer(2, "ScenarioJson: not a string", "", 0)
        if isinstance(at.Value, bool) or not isinstance(at.Value, (int, float)):
            return answer(2, f"AtS: not a number ({at.Value!r})", "", 0)
        old = self._jobs.get(int(job.Value)) if isinstance(job.Value, int) else None
        if old is None:
            return answer(2, f"Job: no job {job.Value}", "", 0)
        if not self._busy.acquire(blocking=False):
            return answer(BUSY, "busy: another plan is running", "", 0)
        try:
            await self._set("State", "planning", string)
            from concurrent.futures.process import BrokenProcessPool

            loop = asyncio.get_running_loop()
            try:
                (status, message, outcome, doc), plan_s = await loop.run_in_executor(
                    self._pool, timed_replan_text, old.doc, text.Value, float(at.Value)
                )
            except BrokenProcessPool:
                self._start_pool()
                status, message, outcome, doc, plan_s = (
                    1,
                    "internal error: the planning process stopped",
                    "",
                    None,
                    math.nan,
                )
            number = self._add_job(doc) if doc is not None else 0
            duration = float(doc["trajectory"]["duration"]) if doc is not None else math.nan
            await self._set("LastStatus", status, ua.VariantType.Int32)
            await self._set("LastMessage", message, string)
            await self._set("LastDurationS", duration, ua.VariantType.Double)
            await self._set("LastVerdict", "certified" if status == 0 else "none", string)
            await self._set("LastJob", number, ua.VariantType.UInt32)
            await self._set("LastPlanS", plan_s, ua.VariantType.Double)
            await self._set("State", "ready" if status == 0 else "error", string)
            return answer(status, message, outcome, number)
        finally:
            self._busy.release()

    def _add_job(self, doc: dict[str, Any]) -> int:
        """Keep ``doc`` as a new job (read back for set-points on the first ReadSetpoints); the
        oldest jobs go beyond ``MAX_JOBS``."""
        number = self._next_job
        self._next_job += 1
        self._jobs[number] = _Job(doc)
        while len(self._jobs) > MAX_JOBS:
            del self._jobs[min(self._jobs)]
        return number

    async def _read(self, parent: Any, job: Any, period: Any, start: Any, count: Any) -> list[Any]:
        from asyncua import ua

        try:
            total, cols = self.setpoints(
                int(job.Value), float(period.Value), int(start.Value), int(count.Value)
            )
        except (KeyError, ValueError, TypeError) as exc:
            raise ua.UaStatusCodeError(ua.StatusCodes.BadInvalidArgument) from exc
        return [ua.Variant(total, ua.VariantType.UInt32)] + [
            ua.Variant(c, ua.VariantType.Double, is_array=True) for c in cols
        ]

    async def __aenter__(self) -> PlanningServer:
        from asyncua import Server, ua
        from asyncua.crypto.permission_rules import User, UserRole
        from asyncua.server.user_managers import UserManager

        options = self.options
        open_door = options.anonymous or not options.allow_remote

        class Users(UserManager):
            def get_user(
                self,
                iserver: Any,
                username: str | None = None,
                password: str | None = None,
                certificate: Any = None,
            ) -> User | None:
                if username is None:
                    return User(role=UserRole.User if open_door else UserRole.Anonymous)
                if options.users.get(username) == password:
                    return User(role=UserRole.User, name=username)
                return None

        server = Server(user_manager=Users())
        await server.init()
        server.set_endpoint(f"opc.tcp://{options.host}:{options.port}/scara-tpp/")
        server.set_server_name("scara-tpp planning server")
        policies = [ua.SecurityPolicyType.NoSecurity]
        if options.certificate is not None:
            await server.load_certificate(str(options.certificate))
            await server.load_private_key(str(options.private_key))
            policies = [ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt]
            if not options.allow_remote:
                policies.append(ua.SecurityPolicyType.NoSecurity)
        server.set_security_policy(policies, permission_ruleset=rules())
        server.set_identity_tokens([ua.AnonymousIdentityToken, ua.UserNameIdentityToken])
        idx = await server.register_namespace(NAMESPACE)
        obj = await server.nodes.objects.add_object(idx, "ScaraTpp")
        for name, value, kind in (
            ("State", "idle", ua.VariantType.String),
            ("LastStatus", -1, ua.VariantType.Int32),
            ("LastMessage", "", ua.VariantType.String),
            ("LastDurationS", math.nan, ua.VariantType.Double),
            ("LastVerdict", "none", ua.VariantType.String),
            ("LastJob", 0, ua.VariantType.UInt32),
            ("LastPlanS", math.nan, ua.VariantType.Double),
        ):
            self._vars[name] = await obj.add_variable(idx, name, ua.Variant(value, kind))
        for name, call, value in (
            ("Plan", self._plan, "DurationS"),
            ("PlanPath", self._plan_path, "LengthM"),
        ):
            await obj.add_method(
                idx,
                name,
                call,
                [_arg("ScenarioJson", ua.ObjectIds.String)],
                [
                    _arg("Status", ua.ObjectIds.Int32),
                    _arg("Message", ua.ObjectIds.String),
                    _arg(value, ua.ObjectIds.Double),
                    _arg("Job", ua.ObjectIds.UInt32),
                ],
            )
        await obj.add_method(
            idx,
            "Replan",
            self._replan,
            [
                _arg("Job", ua.ObjectIds.UInt32),
                _arg("ScenarioJson", ua.ObjectIds.String),
                _arg("AtS", ua.ObjectIds.Double),
            ],
            [
                _arg("Status", ua.ObjectIds.Int32),
                _arg("Message", ua.ObjectIds.String),
                _arg("Outcome", ua.ObjectIds.String),
                _arg("Job", ua.ObjectIds.UInt32),
            ],
        )
        await obj.add_method(
            idx,
            "ReadSetpoints",
            self._read,
            [
                _arg("Job", ua.ObjectIds.UInt32),
                _arg("PeriodS", ua.ObjectIds.Double),
                _arg("Start", ua.ObjectIds.UInt32),
                _arg("Count", ua.ObjectIds.UInt32),
            ],
            [_arg("Total", ua.ObjectIds.UInt32)]
            + [_arg(n, ua.ObjectIds.Double, array=True) for n in ("T", "Q1", "Q2", "Q3")],
        )
        self._start_pool()
        await asyncio.get_running_loop().run_in_executor(self._pool, ready)  # warm before serving
        await server.start()
        self._server = server
        return self

    async def __aexit__(self, *exc: object) -> None:
        if self._server is not None:
            await self._server.stop()
            self._server = None
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _arg(name: str, type_id: int, *, array: bool = False) -> Any:
    from asyncua import ua

    arg = ua.Argument()
    arg.Name = name
    arg.DataType = ua.NodeId(ua.Int32(type_id))
    arg.ValueRank = 1 if array else -1
    arg.ArrayDimensions = [0] if array else []
    return arg


def free_port() -> int:
    """A TCP port free on the loopback address now (for tests and the bench)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def add_serve(sub: Any, fmt: type[Any]) -> None:
    """The ``serve`` command's options."""
    s = sub.add_parser(
        "serve",
        help="a planning server for a cell controller (PLC), over OPC UA",
        description="Serve planning over OPC UA (pip install 'scara-tpp[server]'): methods Plan "
        "and ReadSetpoints, variables State, LastStatus, LastMessage, ... under Objects/ScaraTpp "
        "(docs/controllers.md).",
        formatter_class=fmt,
    )
    s.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    s.add_argument("--port", type=int, default=4840, help="TCP port (default 4840)")
    s.add_argument(
        "--allow-remote", action="store_true", help="listen on an address other than loopback"
    )
    s.add_argument(
        "--anonymous",
        action="store_true",
        help="with --allow-remote: let anonymous sessions call the methods",
    )
    s.add_argument(
        "--certificate", metavar="CERT.der", help="server certificate (encrypted endpoints)"
    )
    s.add_argument("--private-key", metavar="KEY.pem", help="the certificate's private key")
    s.add_argument("--users", metavar="USERS.txt", help="name:password per line")


def serve_command(args: Any) -> int:
    """Run ``scara-tpp serve`` until interrupted."""
    options = ServeOptions(
        host=args.host,
        port=args.port,
        allow_remote=args.allow_remote,
        anonymous=args.anonymous,
        certificate=Path(args.certificate) if args.certificate else None,
        private_key=Path(args.private_key) if args.private_key else None,
        users=read_users(args.users) if args.users else {},
    )
    if importlib.util.find_spec("asyncua") is None:
        raise UsageError("serve: needs asyncua (pip install 'scara-tpp[server]')")
    server = PlanningServer(options)
    logging.getLogger("asyncua").setLevel(logging.WARNING)

    async def run() -> None:
        async with server:
            where = f"opc.tcp://{options.host}:{options.port}/scara-tpp/"
            print(f"scara-tpp serving {where} (Ctrl-C stops)", flush=True)
            while True:
                await asyncio.sleep(3600)

    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(run())
    return 0
