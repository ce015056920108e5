"""Where the work runs: this machine's processes (``local``) or a Ray cluster (``ray``).

A :class:`Backend` names the choice; :func:`use_backend` makes it the one that the runners
(:func:`oi.runners.train.train`, the tabular runs of :mod:`oi.experiments.runs`, the sweeps)
use when no backend is passed to them, and connects to Ray at most once for the whole block.

Ray is optional (``pip install 'oi[ray]'``) and imported only here and in the ``ray_*`` runners.
Every Ray instance this module starts binds the loopback address only (``127.0.0.1``, no
dashboard), so a ``--backend ray`` without ``--address`` never listens on the machine's network
address; it runs its workers at nice 0 like the local runners' processes (Ray's default, 15,
starves them on a busy machine). ``--address HOST:PORT`` joins a running cluster
(``ray start --head``); the port is probed with a plain TCP connection first, because
``ray.init`` itself waits for minutes on an address where nothing answers. Ray's workers' output
is not forwarded to the command's terminal (``log_to_driver=False``): it is in Ray's session
logs, and the command reports what matters (a lost worker, a failed task) in one line.
"""

from __future__ import annotations

import contextlib
import contextvars
import ipaddress
import logging
import os
import socket
from collections.abc import Iterator
from dataclasses import dataclass
from types import ModuleType

from oi.errors import ConfigError

#: The backends a command may name.
BACKENDS = ("local", "ray")
#: The address every Ray instance started here binds.
LOOPBACK = "127.0.0.1"
#: Seconds a TCP probe of ``--address`` waits before calling the address unreachable.
PROBE_TIMEOUT_S = 3.0
#: Environment variable that Ray (and so ``oi``) reads for the cluster address.
ADDRESS_ENV = "RAY_ADDRESS"
#: Ray's setting of its worker processes' niceness (read by a raylet when it starts).
WORKER_NICENESS_ENV = "RAY_worker_niceness"
#: What to install for the Ray backend.
INSTALL_HINT = "pip install 'oi[ray]'"


@dataclass(frozen=True)
class Backend:
    """Where to run.

    Attributes:
        name: ``"local"`` (this machine's processes) or ``"ray"``.
        address: ``HOST:PORT`` of a running Ray cluster's head (``ray`` only); None starts a
            single-node Ray instance on the loopback address for the duration of the command.
        num_cpus: CPUs of a Ray instance started here (None: the machine's).
    """

    name: str = "local"
    address: str | None = None
    num_cpus: int | None = None

    def __post_init__(self) -> None:
        if self.name not in BACKENDS:
            raise ConfigError(f"backend must be one of {BACKENDS}, got {self.name!r}")
        if self.address is not None:
            if self.name != "ray":
                raise ConfigError(f"--address {self.address!r} needs --backend ray")
            parse_address(self.address)

    @property
    def is_ray(self) -> bool:
        """Whether work goes to Ray."""
        return self.name == "ray"

    @classmethod
    def resolve(cls, name: str, address: str | None, *, environ: dict[str, str] | None = None,
                num_cpus: int | None = None) -> Backend:
        """The backend of a command: ``--backend`` and ``--address``, else ``RAY_ADDRESS``.

        ``RAY_ADDRESS`` is read only for ``--backend ray`` (a local command ignores it);
        ``auto`` or an empty value mean "start a local instance".
        """
        env = os.environ if environ is None else environ
        if name == "ray" and address is None:
            from_env = env.get(ADDRESS_ENV, "").strip()
            address = from_env if from_env and from_env != "auto" else None
        return cls(name, address, num_cpus)


LOCAL = Backend()

_CURRENT: contextvars.ContextVar[Backend] = contextvars.ContextVar("oi_backend", default=LOCAL)


def current_backend() -> Backend:
    """The backend set by the innermost :func:`use_backend` (``local`` outside any)."""
    return _CURRENT.get()


#: Shutdowns owed at the end of the innermost :func:`use_backend` block.
_SCOPE: contextvars.ContextVar[contextlib.ExitStack | None] = contextvars.ContextVar(
    "oi_backend_scope", default=None)


@contextlib.contextmanager
def use_backend(backend: Backend) -> Iterator[Backend]:
    """Make ``backend`` the default of the runners inside the block.

    Ray is connected lazily, by the first runner that needs it (:func:`ray_session`), and that
    session stays open for the rest of the block, so a command that trains two agents or runs a
    sweep connects once; it is closed at the block's end.
    """
    token = _CURRENT.set(backend)
    with contextlib.ExitStack() as stack:
        scope = _SCOPE.set(stack)
        try:
            yield backend
        finally:
            _SCOPE.reset(scope)
            _CURRENT.reset(token)


def require_ray() -> ModuleType:
    """The ``ray`` module.

    Raises:
        ConfigError: Ray is not installed (names the extra to install).
    """
    # Read by Ray when it is imported: without it a driver joining a cluster of several nodes on
    # one machine looks for the nodes on the machine's network address, and hangs.
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError:
        raise ConfigError(f"--backend ray needs Ray, which is not installed: {INSTALL_HINT}") from None
    return ray


def parse_address(text: str) -> tuple[str, int]:
    """``"HOST:PORT"`` -> ``(host, port)``.

    Raises:
        ConfigError: not of that form, or a port outside 1..65535.
    """
    host, sep, port_text = text.strip().rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port_text.isdigit():
        raise ConfigError(f"--address must be HOST:PORT (the head's `ray start --head --port`), got "
                          f"{text!r}")
    port = int(port_text)
    if not 0 < port < 65536:
        raise ConfigError(f"--address {text!r}: port {port} is outside 1..65535")
    return host, port


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine's loopback interface."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_reachable(address: str, timeout: float = PROBE_TIMEOUT_S) -> None:
    """Open (and close) a TCP connection to the head's port.

    Raises:
        ConfigError: nothing accepts a connection there within ``timeout`` seconds (one line,
            with how to start a cluster).
    """
    host, port = parse_address(address)
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except OSError as err:
        reason = "timed out" if isinstance(err, TimeoutError) else (err.strerror or type(err).__name__)
        raise ConfigError(f"no Ray cluster answers at --address {address!r} ({reason} after at most "
                          f"{timeout:g} s); start one with `ray start --head --port {port}` or fix "
                          "--address / RAY_ADDRESS") from None


#: Where the raylet's messages to a driver go instead of its stdout.
RAYLET_LOGGER = "oi.ray.raylet"


def quiet_raylet_messages() -> bool:
    """Keep the raylet's messages to this driver ("A worker died or was killed while executing a
    task ...", many lines) off its stdout: they go to the :data:`RAYLET_LOGGER` logger at INFO
    (silent unless the caller configures logging; the raylet's own log has them too).

    Ray's driver prints them from a thread of its own (``listen_error_messages``) straight to
    ``sys.stdout``, whatever ``log_to_driver`` says; its printing function is replaced for
    those messages only (every other message is printed as before). Where this Ray has no such
    function (another version), nothing changes.

    Returns:
        Whether the messages are kept off stdout.
    """
    try:
        from ray._private import worker as ray_worker
    except ImportError:  # pragma: no cover - a Ray without that module
        return False
    original = getattr(ray_worker, "print_to_stdstream", None)
    if original is None:
        return False
    if getattr(original, "oi_quiet", False):
        return True

    def routed(data: dict[str, object], *args: object, **kwargs: object) -> None:
        if data.get("pid") == "raylet" and not data.get("is_err"):
            for line in data.get("lines") or ():  # type: ignore[attr-defined]
                logging.getLogger(RAYLET_LOGGER).info("%s", line)
            return
        original(data, *args, **kwargs)

    routed.oi_quiet = True  # type: ignore[attr-defined]
    ray_worker.print_to_stdstream = routed
    return True


@contextlib.contextmanager
def ray_session(backend: Backend) -> Iterator[ModuleType]:
    """Connect to the backend's cluster, or start a loopback-only instance, for the block.

    A session that is already open (a test's cluster, an earlier runner of the same
    :func:`use_backend` block) is used as it is and left open; one opened here is closed at the
    end of the enclosing :func:`use_backend` block, or of this one outside any.

    Raises:
        ConfigError: Ray is missing, or ``backend.address`` is unreachable.
    """
    ray = require_ray()
    quiet_raylet_messages()
    if ray.is_initialized():
        yield ray
        return
    # Ray's workers' output (their prints, tracebacks of Tune's trial processes) would be printed
    # on this process's stdout and stderr, among the command's results: it stays in Ray's session
    # logs (/tmp/ray/session_latest/logs); what a user needs, the command says in one line.
    kwargs: dict[str, object] = {"logging_level": logging.WARNING, "log_to_driver": False}
    if backend.address is not None:
        check_reachable(backend.address)
        host, _ = parse_address(backend.address)
        if is_loopback(host):
            kwargs["_node_ip_address"] = LOOPBACK
        ray.init(address=backend.address, **kwargs)
    else:
        # Ray runs its workers at nice 15 by default: on a machine with other work (the A3C
        # learner itself, other jobs) they starve. Measured here under load: an actor took 196 s
        # to start and 0.8 s per gradient at nice 15, 6 s and 0.06 s at 0, the local runners'.
        os.environ.setdefault(WORKER_NICENESS_ENV, "0")
        ray.init(address="local", _node_ip_address=LOOPBACK, include_dashboard=False,
                 num_cpus=backend.num_cpus, **kwargs)
    scope = _SCOPE.get()
    if scope is not None:
        scope.callback(ray.shutdown)
        yield ray
        return
    try:
        yield ray
    finally:
        ray.shutdown()

