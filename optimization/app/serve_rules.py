"""The planning server's options and who may do what (:mod:`optimization.app.serve`): the
loopback rule, the users file, the checks of the options, and the permission rules."""

from __future__ import annotations

import ipaddress
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from optimization.app.usage import UsageError

__all__ = ["ServeOptions", "check_options", "is_loopback", "read_users", "rules"]


@dataclass
class ServeOptions:
    host: str = "127.0.0.1"
    port: int = 4840
    allow_remote: bool = False
    anonymous: bool = False
    certificate: Path | None = None
    private_key: Path | None = None
    users: dict[str, str] = field(default_factory=dict)


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (``localhost``, 127.0.0.0/8, ``::1``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def read_users(path: str) -> dict[str, str]:
    """``name:password`` lines (blank lines and ``#`` comments skipped)."""
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"--users: cannot read {path} ({exc})") from None
    users = {}
    for number, line in enumerate(lines, 1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        name, sep, password = text.partition(":")
        if not sep or not name or not password:
            raise UsageError(f"--users: {path} line {number}: expected name:password")
        users[name] = password
    return users


def check_options(options: ServeOptions) -> None:
    """The security rules (module docstring); a refusal is a UsageError (exit 2)."""
    if not is_loopback(options.host) and not options.allow_remote:
        raise UsageError(
            f"--host: {options.host} is not a loopback address: listening there needs "
            "--allow-remote"
        )
    if options.allow_remote and not options.anonymous and not options.users:
        raise UsageError(
            "--allow-remote: anonymous sessions may not call the methods then: give --users "
            "(or --anonymous to let them)"
        )
    if (options.certificate is None) != (options.private_key is None):
        raise UsageError("--certificate: needs --private-key, and the other way round")
    for option, path in (
        ("--certificate", options.certificate),
        ("--private-key", options.private_key),
    ):
        if path is not None and not Path(path).is_file():
            raise UsageError(f"{option}: no such file {path}")
    if not 0 < options.port < 65536:
        raise UsageError(f"--port: must be 1 to 65535, got {options.port}")


def rules() -> Any:
    """Who may do what: :class:`_Rules` on asyncua's base class (imported only when serving)."""
    from asyncua.crypto.permission_rules import SimpleRoleRuleset

    class Rules(_Rules, SimpleRoleRuleset):
        pass

    return Rules()


class _Rules:
    """Who may do what: named users and admitted anonymous sessions everything a client does;
    anonymous sessions that are not admitted may browse and read, not call or write."""

    def __init__(self) -> None:
        from asyncua import ua
        from asyncua.crypto.permission_rules import ADMIN_TYPES, USER_TYPES, UserRole

        users = {ua.NodeId(ua.Int32(t)) for t in USER_TYPES}
        closed = {
            ua.NodeId(ua.Int32(ua.ObjectIds.CallRequest_Encoding_DefaultBinary)),
            ua.NodeId(ua.Int32(ua.ObjectIds.WriteRequest_Encoding_DefaultBinary)),
        }
        self._permission_dict = {
            UserRole.Admin: users | {ua.NodeId(ua.Int32(t)) for t in ADMIN_TYPES},
            UserRole.User: users,
            UserRole.Anonymous: users - closed,
        }

    def check_validity(self, user: Any, action_type_id: Any, body: Any) -> bool:
        return action_type_id in self._permission_dict[user.role]
