"""``scara-tpp serve``: a real OPC UA client (asyncua's) against a real server on a local port.

Every test runs the server on this event loop and talks to it through the protocol only: the
methods and variables a PLC would use."""

import asyncio
import csv
import json
import threading
from pathlib import Path

import numpy as np
import pytest
from asyncua import Client, ua

from optimization.app.cli import main
from optimization.app.serve import PlanningServer, ServeOptions, free_port
from optimization.app.usage import UsageError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "scenarios"
NO_PATH = {
    "version": 1,
    "map": {"size": [0.6, 0.6], "resolution": 0.01},
    "safety_margin": 0.02,
    "start": [0.15, 0.15],
    "goal": [0.3, 0.5],
    "obstacles": [{"type": "rectangle", "center": [0.3, 0.33], "size": [0.7, 0.02]}],
}


def _u32(x):
    return ua.Variant(x, ua.VariantType.UInt32)


class _Plc:
    """What a PLC's client does: call Plan, read set-points in chunks, poll the variables."""

    def __init__(self, client):
        self.client = client

    async def setup(self):
        self.idx = await self.client.get_namespace_index("urn:scara-tpp")
        self.obj = await self.client.nodes.objects.get_child(f"{self.idx}:ScaraTpp")
        return self

    async def plan(self, text):
        return await self.obj.call_method(f"{self.idx}:Plan", text)

    async def read(self, job, period, start, count):
        return await self.obj.call_method(
            f"{self.idx}:ReadSetpoints", _u32(job), float(period), _u32(start), _u32(count)
        )

    async def var(self, name):
        return await (await self.obj.get_child(f"{self.idx}:{name}")).read_value()


def _run(coro):
    return asyncio.run(coro)


async def _with_server(body, options=None, user=None):
    port = free_port()
    opts = options or ServeOptions(port=port)
    opts.port = port
    async with PlanningServer(opts):
        return await _with_client(body, port, user)


async def _with_client(body, port, user=None):
    client = _client(port, user)
    async with client:
        plc = await _Plc(client).setup()
        plc.port = port
        return await body(plc)


@pytest.fixture(scope="module")
def served():
    """One server with the default options for the module's tests that need no other (it runs
    on its own event loop in a thread, as it would in its own process); its port."""
    port = free_port()
    loop = asyncio.new_event_loop()
    up, stop = threading.Event(), asyncio.Event()
    failed = []

    async def run():
        try:
            async with PlanningServer(ServeOptions(port=port)):
                up.set()
                await stop.wait()
        except Exception as exc:  # surfaced to the tests below
            failed.append(exc)
            up.set()

    thread = threading.Thread(target=loop.run_until_complete, args=(run(),), daemon=True)
    thread.start()
    up.wait(120)
    assert not failed, failed
    yield port
    loop.call_soon_threadsafe(stop.set)
    thread.join(60)
    loop.close()


def _client(port, user=None):
    # Plan answers when the plan is done: a client waits that long for it (timeout), and its
    # connection probe waits behind it on the same connection (watchdog).
    client = Client(f"opc.tcp://127.0.0.1:{port}/scara-tpp/", timeout=120, watchdog_intervall=600)
    if user is not None:
        client.set_user(user[0])
        client.set_password(user[1])
    return client


@pytest.mark.parametrize("name", ["default", "arm_post", "cycle_standard"])
def test_plan_and_read_every_setpoint_in_chunks(served, name, tmp_path):
    text = (EXAMPLES / f"{name}.json").read_text()
    period = 0.004

    async def body(plc):
        status, message, duration, job = await plc.plan(text)
        assert (status, message) == (0, "certified") and job >= 1
        assert await plc.var("State") == "ready"
        assert await plc.var("LastVerdict") == "certified"
        assert await plc.var("LastDurationS") == duration
        first = await plc.read(job, period, 0, 100)
        total = first[0]
        columns = [list(c) for c in first[1:]]
        start = 100
        while start < total:  # a PLC with a buffer of 100 rows
            chunk = await plc.read(job, period, start, 100)
            assert chunk[0] == total
            for col, more in zip(columns, chunk[1:], strict=True):
                col.extend(more)
            start += 100
        return duration, total, columns

    duration, total, columns = _run(_with_client(body, served))
    # The same rows as the csp export of the same scenario planned by the command line.
    result, exported = tmp_path / "result.json", tmp_path / "sp.csv"
    assert main(["plan", str(EXAMPLES / f"{name}.json"), "--out", str(result), "--quiet"]) == 0
    argv = ["export", str(result), "--to", "csp", "--period", str(period), "--out", str(exported)]
    assert main([*argv, "--quiet"]) == 0
    with exported.open() as f:
        rows = list(csv.reader(f))[1:]
    dof = 3 if name != "default" else 2
    assert total == len(rows)
    np.testing.assert_array_equal(columns[0], [float(r[0]) for r in rows])
    for j in range(3):
        expect = [float(r[1 + j]) for r in rows] if j < dof else []
        np.testing.assert_array_equal(columns[1 + j], expect)
    doc = json.loads(result.read_text())
    assert duration == pytest.approx(doc.get("cycle_time_s") or doc["trajectory"]["duration"])


def test_bad_input_is_a_status_and_the_server_still_serves(served):
    default = (EXAMPLES / "default.json").read_text()
    unknown = json.loads(default)
    unknown["colour"] = "red"

    async def body(plc):
        out = []
        for text in ("{", json.dumps(unknown), json.dumps(NO_PATH)):
            out.append(await plc.plan(text))
            assert await plc.var("State") == "error"
        out.append(await plc.plan(default))
        with pytest.raises(ua.UaStatusCodeError):
            await plc.read(999, 0.004, 0, 10)
        with pytest.raises(ua.UaStatusCodeError):
            await plc.read(out[-1][3], 0.0, 0, 10)
        out.append(await plc.plan(default))
        return out, await plc.var("LastStatus"), await plc.var("LastMessage")

    (bad_json, bad_key, no_path, ok, again), last, message = _run(_with_client(body, served))
    assert bad_json[0] == 2 and bad_json[1].startswith("ScenarioJson: not JSON")
    assert bad_key[0] == 2 and "colour" in bad_key[1] and "\n" not in bad_key[1]
    assert no_path[0] == 3 and no_path[1].startswith("no path: ")
    assert ok[0] == 0 and again[0] == 0 and again[3] == ok[3] + 1
    assert (last, message) == (0, "certified")


def test_a_second_request_while_planning_is_told_busy(served):
    cycle = (EXAMPLES / "cycle_standard.json").read_text()
    default = (EXAMPLES / "default.json").read_text()

    async def body(plc):
        # A second client (another connection, as a second PLC would be) asks while the first
        # plans; then polls the state until the first one's plan is done.
        first = asyncio.create_task(plc.plan(cycle))
        async with _client(plc.port) as other:
            second = await _Plc(other).setup()
            while await second.var("State") != "planning":
                await asyncio.sleep(0.01)
            busy = await second.plan(default)
            done = await first
            state = await second.var("State")
            after = await second.plan(default)
        return busy, done, state, after

    busy, done, state, after = _run(_with_client(body, served))
    assert busy[0] == 4 and busy[1].startswith("busy") and busy[3] == 0
    assert done[0] == 0 and state == "ready" and after[0] == 0


def test_a_remote_bind_needs_allow_remote(capsys):
    with pytest.raises(UsageError, match="--allow-remote"):
        PlanningServer(ServeOptions(host="0.0.0.0"))
    with pytest.raises(UsageError, match="--users"):  # a remote server nobody may call
        PlanningServer(ServeOptions(host="0.0.0.0", allow_remote=True))
    assert main(["serve", "--host", "192.168.1.20"]) == 2
    err = capsys.readouterr().err
    assert "--allow-remote" in err and err.count("\n") == 1


def test_with_allow_remote_an_anonymous_client_may_read_but_not_call():
    options = ServeOptions(allow_remote=True, users={"plc": "s3cret"})
    default = (EXAMPLES / "default.json").read_text()

    async def anonymous(plc):
        state = await plc.var("State")
        with pytest.raises(ua.UaStatusCodeError):
            await plc.plan(default)
        return state

    assert _run(_with_server(anonymous, options)) == "idle"

    async def named(plc):
        return await plc.plan(default)

    assert _run(_with_server(named, options, user=("plc", "s3cret")))[0] == 0
    with pytest.raises(ua.UaError):
        _run(_with_server(named, options, user=("plc", "wrong")))
    # --anonymous opens the methods to anonymous sessions again.
    opened = ServeOptions(allow_remote=True, anonymous=True)
    assert _run(_with_server(named, opened))[0] == 0


def _key_pair(folder, name, uri):
    from asyncua.crypto.cert_gen import setup_self_signed_certificate
    from cryptography.x509.oid import ExtendedKeyUsageOID

    key, cert = folder / f"{name}-key.pem", folder / f"{name}-cert.der"
    use = [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
    asyncio.run(
        setup_self_signed_certificate(key, cert, uri, "localhost", use, {"commonName": name})
    )
    return cert, key


def test_an_encrypted_endpoint_with_a_certificate(tmp_path):
    from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256

    cert, key = _key_pair(tmp_path, "server", "urn:scara-tpp:server")
    ccert, ckey = _key_pair(tmp_path, "client", "urn:scara-tpp:client")
    port = free_port()
    options = ServeOptions(
        port=port, allow_remote=True, certificate=cert, private_key=key, users={"plc": "pw"}
    )
    default = (EXAMPLES / "default.json").read_text()

    async def body():
        async with PlanningServer(options):
            # No endpoint without security: a plain client is turned away.
            with pytest.raises(Exception):  # noqa: B017 - asyncua raises several kinds
                async with _client(port, ("plc", "pw")) as plain:
                    await _Plc(plain).setup()
            client = _client(port, ("plc", "pw"))
            client.application_uri = "urn:scara-tpp:client"
            await client.set_security(SecurityPolicyBasic256Sha256, str(ccert), str(ckey))
            async with client:
                plc = await _Plc(client).setup()
                return await plc.plan(default)

    assert _run(body())[0] == 0


def test_replan_a_planned_job_in_a_changed_cell(served, tmp_path):
    """Replan gives a new job whose set-points are those of ``scara-tpp replan``'s result; a
    wall too close to stop is ``unavoidable`` (status 1, naming it); an unknown job is bad
    input."""
    from tests.replan.conftest import ring
    from tests.replan.test_replan import ACROSS

    scenario = json.loads((EXAMPLES / "default.json").read_text())
    across = dict(scenario, obstacles=[*scenario["obstacles"], ACROSS])
    shut = dict(scenario, obstacles=[*scenario["obstacles"], *ring(0.42, 0.33, 0.06)])
    period = 0.004

    async def body(plc):
        _, _, _, job = await plc.plan(json.dumps(scenario))
        replan = f"{plc.idx}:Replan"
        status, message, outcome, new = await plc.obj.call_method(
            replan, _u32(job), json.dumps(across), 0.2
        )
        assert (status, outcome) == (0, "continued") and new > job, message
        assert await plc.var("LastJob") == new
        total = (await plc.read(new, period, 0, 1))[0]
        rows = await plc.read(new, period, 0, total)
        late = await plc.obj.call_method(replan, _u32(job), json.dumps(shut), 0.8)
        unknown = await plc.obj.call_method(replan, _u32(9999), json.dumps(across), 0.2)
        return total, rows, late, unknown

    total, rows, late, unknown = _run(_with_client(body, served))
    assert late[0] == 1 and late[2] == "unavoidable" and late[3] == 0
    assert late[1].startswith("unavoidable: tool meets wall_")
    assert unknown[0] == 2 and "Job" in unknown[1]
    # The command line's replan of the same motion, exported at the same period.
    result, cell, new = tmp_path / "r.json", tmp_path / "cell.json", tmp_path / "new.json"
    cell.write_text(json.dumps(across))
    assert main(["plan", str(EXAMPLES / "default.json"), "--out", str(result), "--quiet"]) == 0
    argv = ["replan", str(result), str(cell), "--at", "0.2", "--out", str(new), "--quiet"]
    assert main(argv) == 0
    exported = tmp_path / "sp.csv"
    argv = ["export", str(new), "--to", "csp", "--period", str(period), "--out", str(exported)]
    assert main([*argv, "--quiet"]) == 0
    with exported.open() as f:
        expect = list(csv.reader(f))[1:]
    assert total == len(expect)
    np.testing.assert_array_equal(rows[1], [float(r[0]) for r in expect])
    for j in range(2):
        np.testing.assert_array_equal(rows[2 + j], [float(r[1 + j]) for r in expect])
