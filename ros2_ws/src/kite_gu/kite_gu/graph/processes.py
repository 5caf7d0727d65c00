"""The node processes of one run, owned the way a launch system owns them.

:class:`Graph` starts processes (each with its log file, optionally under a prefix such as
``ip netns exec NAME env ROS_STATIC_PEERS=...``), kills, stops (SIGSTOP/SIGCONT) and restarts
single ones (the process faults), stops all at once or one group, and collects exit codes. It
is a context manager: leaving the ``with`` block by any path (return, exception, SIGINT or
SIGTERM turned into :class:`Interrupted` by :func:`interrupt_on_signals`) stops every process it
started, and only those, by PID; a launcher killed outright (SIGKILL: no block is left) has its
processes sent SIGTERM by the kernel (their parent-death signal, on Linux).

The processes are named; a name starts once (a restart keeps it). Nothing here imports rclpy:
waiting for the DDS graph is :mod:`kite_gu.graph.observe`.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

STOP_TIMEOUT_S = 10.0
"""wall seconds a process has after SIGTERM before it is killed"""

_PR_SET_PDEATHSIG = 1  # linux/prctl.h
try:
    _prctl = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):  # not Linux: the processes outlive a killed launcher
    _prctl = None


def _child_setup(own_group: bool, launcher: int):
    """What a started process does between fork and exec: its own process group (unless it
    has its own session already), and SIGTERM when the launcher dies. A launcher ended by
    SIGKILL (a test's timeout, the OOM killer) runs no cleanup of its own; without this its
    nodes went on flying in its ROS domain (found 2026-12-25: the next test of the same
    pytest worker shared the domain with them). ``launcher`` is checked after the prctl: a
    launcher that died before it was set has no death left to signal. The signal comes when
    the starting *thread* ends, so a Graph's processes are started from a thread that outlives
    them (the launchers' main thread, the monitor's restarts included)."""

    def setup() -> None:
        if own_group:
            os.setpgrp()
        if _prctl is not None:
            _prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
            if os.getppid() != launcher:
                os.kill(os.getpid(), signal.SIGTERM)

    return setup


PACKAGE = "kite_gu"


class Interrupted(Exception):
    """SIGINT or SIGTERM reached the launcher (``signum`` says which)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


_deferred = {"depth": 0, "noted": []}
"""the open :func:`signals_deferred` blocks (any thread) and the signals noted meanwhile"""
_deferred_lock = threading.RLock()
"""taken by those blocks and by the handler (which runs in the main thread, maybe inside one)"""


def _interrupt(signum, _frame):
    with _deferred_lock:
        if _deferred["depth"]:
            _deferred["noted"].append(signum)
            return
    raise Interrupted(signum)


@contextlib.contextmanager
def interrupt_on_signals() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM raise :class:`Interrupted` (so every ``finally``
    and ``with`` cleans up), except within a :func:`signals_deferred` block; the previous
    handlers come back afterwards. Main thread only (as ``signal.signal``)."""
    old = {s: signal.signal(s, _interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Within the block (in any thread, nested or not) the SIGINT and SIGTERM that
    :func:`interrupt_on_signals` turns into :class:`Interrupted` are only noted; when the
    outermost block ends, the first one noted is raised: as :class:`Interrupted` in the main
    thread, else sent again to this process (the main thread's handler raises it).

    For what must not be cut short at an arbitrary bytecode: a process forked but not yet held
    by its :class:`Graph` (which would then never stop it; seen as a flight's node outliving
    its SIGTERMed launcher), a stop half done, a namespace teardown."""
    with _deferred_lock:
        _deferred["depth"] += 1
    try:
        yield
    finally:
        with _deferred_lock:
            _deferred["depth"] -= 1
            noted = _deferred["noted"]
            pending = noted[0] if noted and _deferred["depth"] == 0 else None
            if pending is not None:
                noted.clear()
        if pending is not None:
            if threading.current_thread() is threading.main_thread():
                raise Interrupted(pending)
            signal.raise_signal(pending)


ISOLATION = ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID")
"""what keeps a run's DDS traffic to itself: discovery on this machine, a domain of its own"""

SHM = "shm"
UDP = "udp"
AUTO = "auto"
TRANSPORTS = (AUTO, SHM, UDP)
"""the node processes' transports: ``shm``, what the rmw sets up for discovery on this machine
(``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: shared memory, and UDPv4 for discovery and as
the fallback); ``udp``, UDPv4 on 127.0.0.1 only, no shared memory (the Fast DDS profile
``config/fastdds_loopback_udp.xml``, :func:`transport_env`); ``auto``, ``udp`` for a run that
kills a node (:func:`resolve_transport`), else ``shm``. Why ``udp`` then: Fast DDS 2.14's shared
memory can stop delivering to a process for good once a peer that was writing to it is
SIGKILLed (docs/faults.md, "A killed node and the shared-memory transport")."""

PROFILE_VAR = "FASTRTPS_DEFAULT_PROFILES_FILE"
LOOPBACK_UDP_PROFILE = "fastdds_loopback_udp.xml"
"""the profile of the ``udp`` transport, in the package's ``share/kite_gu/config``"""


def resolve_transport(transport: str, kills: bool) -> str:
    """``shm`` or ``udp`` for ``transport`` (one of :data:`TRANSPORTS`); ``kills``: the run
    SIGKILLs a node (a ``kill:`` process fault). Raises ``ValueError`` on another name."""
    if transport not in TRANSPORTS:
        raise ValueError(f"transport: expected one of {', '.join(TRANSPORTS)}, got {transport!r}")
    if transport == AUTO:
        return UDP if kills else SHM
    return transport


def loopback_udp_profile() -> Path:
    """The installed Fast DDS profile of the ``udp`` transport."""
    from ament_index_python.packages import get_package_share_directory

    path = Path(get_package_share_directory(PACKAGE)) / "config" / LOOPBACK_UDP_PROFILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing (is the package built?)")
    return path


def transport_env(transport: str, env: Mapping[str, str]) -> dict:
    """``env`` with the node processes' variables of ``transport`` (``shm`` or ``udp``, as
    :func:`resolve_transport` gives): for ``udp`` the profile and
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` (under ``LOCALHOST`` the rmw adds its
    shared memory to any profile's transports; under ``SYSTEM_DEFAULT`` it takes the profile
    as it is, which keeps every socket on 127.0.0.1). Raises ``ValueError`` when ``env``
    names a Fast DDS profile of its own for ``udp``: one file is read, so the two would have
    to be merged by hand."""
    out = dict(env)
    if transport == SHM:
        return out
    if transport != UDP:
        raise ValueError(f"transport: expected {SHM} or {UDP}, got {transport!r}")
    profile = str(loopback_udp_profile())
    own = out.get(PROFILE_VAR)
    if own and Path(own).resolve() != Path(profile).resolve():
        raise ValueError(
            f"the udp transport sets {PROFILE_VAR} to {profile}, and this environment names "
            f"{own}: merge the two profiles into one file and set it, or use the shm transport"
        )
    out[PROFILE_VAR] = profile
    out["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
    return out


def isolated_env(
    domain: int | None = None, env: Mapping[str, str] | None = None, transport: str = SHM
) -> dict:
    """The environment of a run (the one definition the scripts, the jobs and the tests use):
    discovery on this machine only (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, or the
    loopback-UDP profile for ``transport="udp"``: :func:`transport_env`), the domain
    ``domain``, else ``ROS_DOMAIN_ID`` if set, else one from this process's id; unbuffered
    Python output. ``env`` defaults to this process's environment, which is not changed."""
    out = dict(os.environ if env is None else env)
    out["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    out.pop("ROS_LOCALHOST_ONLY", None)  # the deprecated switch, which would override the range
    if domain is not None:
        out["ROS_DOMAIN_ID"] = str(int(domain))
    elif not out.get("ROS_DOMAIN_ID"):
        out["ROS_DOMAIN_ID"] = str(os.getpid() % 100 + 1)
    out["PYTHONUNBUFFERED"] = "1"
    return transport_env(transport, out)


def launcher_env(env: Mapping[str, str]) -> dict:
    """The environment of the launcher's own participants (its monitor's process, observers)
    in the run of ``env``: this process's, in the run's domain, with discovery on this machine
    (``LOCALHOST``, whatever the nodes' transport; see :func:`join`)."""
    out = dict(os.environ)
    out["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
    out["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    out.pop("ROS_LOCALHOST_ONLY", None)
    out["PYTHONUNBUFFERED"] = "1"
    return out


def join(env: Mapping[str, str]) -> None:
    """Put this process in the run of ``env``: the launcher's own participants (observer,
    monitor) must be in the same domain as its nodes, with discovery on this machine. They
    take ``LOCALHOST`` whatever the nodes' transport: a process reads its Fast DDS profile
    once, at its first participant, so a launcher flying runs of both transports could not
    follow the second; a ``LOCALHOST`` participant meets a loopback-UDP one over UDP."""
    own = launcher_env(env)
    for k in ISOLATION:
        os.environ[k] = own[k]
    os.environ.pop("ROS_LOCALHOST_ONLY", None)


def node_command(name: str) -> list[str]:
    """The command that runs node executable ``name`` of the package: ``ros2 run`` where a
    ``ros2`` command exists, else the installed executable (what ``ros2 run`` would exec)."""
    if shutil.which("ros2"):
        return ["ros2", "run", PACKAGE, name]
    from ament_index_python.packages import get_package_prefix

    exe = Path(get_package_prefix(PACKAGE)) / "lib" / PACKAGE / name
    if not os.access(exe, os.X_OK):
        raise FileNotFoundError(f"{exe} is not an executable (is the package built?)")
    return [str(exe)]


def python_command(module: str) -> list[str]:
    """``python -m module`` with this interpreter."""
    return [sys.executable, "-m", module]


@dataclass
class Process:
    """One started process: what ran it, where it logs, how it ended."""

    name: str
    argv: list[str]
    log: Path | None
    group: str = ""
    prefix: list[str] = field(default_factory=list)
    env: dict[str, str] | None = None
    base_env: dict[str, str] | None = None
    """the environment instead of the graph's (``env`` then on top of it)"""
    pipes: bool = False
    """stdin and stdout are pipes to the launcher (stderr alone goes to the log)"""
    popen: subprocess.Popen | None = None
    started: float = 0.0
    """wall time (``time.time()``) of the start"""
    restarts: int = 0
    stopped: bool = False
    """SIGSTOPped (a fault) and not continued yet"""
    earlier: list[subprocess.Popen] = field(default_factory=list)
    """the processes of this name before a restart"""

    @property
    def pid(self) -> int:
        return self.popen.pid if self.popen else -1

    def running(self) -> bool:
        return self.popen is not None and self.popen.poll() is None

    @property
    def returncode(self) -> int | None:
        return None if self.popen is None else self.popen.poll()


class Graph:
    """The processes of one run (see the module docstring).

    Parameters
    ----------
    logs : Path or None
        directory of the log files (``<name>.log``, stdout and stderr); None: no logs
    env : mapping, optional
        the environment of every process (default: this process's)
    say : callable, optional
        where the launcher's own lines go (default: stderr with a ``[graph]`` prefix)
    new_session : bool, optional
        each process in a session of its own, else (default) in a process group of its own
        within the launcher's session, as a shell script's background jobs were. Either way a
        Ctrl-C on the terminal reaches only the launcher. On Linux a session is also a
        scheduling group (autogroup: a loaded machine's CPU is shared between sessions first),
        so in their own sessions the run's processes together get more of it, each as much as
        any other session; the default keeps them in the launcher's group, sharing its part.
    node_args : sequence of str, optional
        ``--ros-args`` every node started by :meth:`start_node` gets first (a ground unit's
        namespace: :func:`kite_gu.ros.interface.namespace_args`)
    """

    def __init__(
        self,
        logs: Path | None,
        env: Mapping[str, str] | None = None,
        say=None,
        new_session: bool = False,
        node_args: Sequence[str] = (),
    ):
        self.new_session = new_session
        self.node_args = list(node_args)
        self.logs = Path(logs) if logs is not None else None
        if self.logs is not None:
            self.logs.mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ if env is None else env)
        self.procs: dict[str, Process] = {}
        self.say = say or (lambda text: print(f"[graph] {text}", file=sys.stderr, flush=True))

    # ------------------------------------------------------------------------- starting
    def start(
        self,
        name: str,
        argv: Sequence[str],
        *,
        group: str = "",
        prefix: Sequence[str] = (),
        env: Mapping[str, str] | None = None,
        log: str | None = None,
        base_env: Mapping[str, str] | None = None,
        pipes: bool = False,
    ) -> Process:
        """Start ``prefix + argv`` as process ``name`` (its log ``<log or name>.log``), in the
        graph's environment (or ``base_env``) updated with ``env``; with ``pipes`` its stdin
        and stdout are pipes (``popen.stdin``, ``popen.stdout``), its stderr the log."""
        if name in self.procs:
            raise ValueError(f"a process named {name!r} was started already")
        log_path = None if self.logs is None else self.logs / f"{log or name}.log"
        p = Process(
            name,
            list(argv),
            log_path,
            group,
            list(prefix),
            dict(env) if env else None,
            base_env=dict(base_env) if base_env is not None else None,
            pipes=pipes,
        )
        with signals_deferred():  # held from its fork on
            self._spawn(p, append=False)
            self.procs[name] = p
        return p

    def start_node(
        self,
        name: str,
        ros_args: Sequence[str] = (),
        *,
        args: Sequence[str] = (),
        group: str = "",
        prefix: Sequence[str] = (),
        env: Mapping[str, str] | None = None,
        executable: str | None = None,
    ) -> Process:
        """Start node executable ``executable or name`` with ``args`` then ``--ros-args``."""
        argv = [*node_command(executable or name), *args]
        ros_args = [*self.node_args, *ros_args]
        if ros_args:
            argv += ["--ros-args", *ros_args]
        return self.start(name, argv, group=group, prefix=prefix, env=env)

    def _spawn(self, p: Process, append: bool) -> None:
        env = dict(self.env if p.base_env is None else p.base_env)
        env.update(p.env or {})
        env.setdefault("PYTHONUNBUFFERED", "1")
        out = subprocess.DEVNULL
        if p.log is not None:
            out = open(p.log, "ab" if append else "wb")  # noqa: SIM115 (closed below)
        try:
            p.popen = subprocess.Popen(
                [*p.prefix, *p.argv],
                stdin=subprocess.PIPE if p.pipes else subprocess.DEVNULL,
                stdout=subprocess.PIPE if p.pipes else out,
                stderr=out if p.pipes else subprocess.STDOUT,
                env=env,
                # its own process group: a Ctrl-C on the terminal reaches the launcher only,
                # which then stops everything in order; SIGTERM if the launcher is killed
                start_new_session=self.new_session,
                preexec_fn=_child_setup(not self.new_session, os.getpid()),
            )
        finally:
            if out is not subprocess.DEVNULL:
                out.close()
        p.started = time.time()
        p.stopped = False

    # ----------------------------------------------------------------------- inspecting
    def __getitem__(self, name: str) -> Process:
        return self.procs[name]

    def __contains__(self, name: str) -> bool:
        return name in self.procs

    def pids(self) -> dict[str, int]:
        """``{name: pid}`` of the processes running now."""
        return {n: p.pid for n, p in self.procs.items() if p.running()}

    def exited(self) -> dict[str, int]:
        """``{name: exit code}`` of the processes that ended (of their latest start)."""
        return {n: p.returncode for n, p in self.procs.items() if p.returncode is not None}

    def wait(self, name: str, timeout: float | None = None) -> int:
        """Wait for process ``name`` to end; its exit code (TimeoutExpired after ``timeout``)."""
        return self.procs[name].popen.wait(timeout)

    # ------------------------------------------------------------------------ faults
    def kill(self, name: str) -> int:
        """SIGKILL to ``name`` (a process fault); its PID."""
        p = self.procs[name]
        p.popen.send_signal(signal.SIGKILL)
        p.popen.wait()
        return p.pid

    def suspend(self, name: str) -> int:
        p = self.procs[name]
        p.popen.send_signal(signal.SIGSTOP)
        p.stopped = True
        return p.pid

    def resume(self, name: str) -> int:
        p = self.procs[name]
        p.popen.send_signal(signal.SIGCONT)
        p.stopped = False
        return p.pid

    def restart(self, name: str, extra_args: Sequence[str] = ()) -> Process:
        """Start ``name`` again with its command line plus ``extra_args`` (the log appends)."""
        p = self.procs[name]
        if p.running():
            raise RuntimeError(f"{name} (pid {p.pid}) is still running")
        base = p.argv
        with signals_deferred():  # held from its fork on
            p.earlier.append(p.popen)
            p.argv = [*base, *extra_args]
            try:
                self._spawn(p, append=True)
            finally:
                p.argv = base
            p.restarts += 1
        return p

    # ----------------------------------------------------------------------- stopping
    def stop(
        self,
        names: Iterable[str] | None = None,
        *,
        last: Iterable[str] = (),
        source: Iterable[str] = (),
        settle: float = 0.0,
        timeout: float = STOP_TIMEOUT_S,
        group: str | None = None,
    ) -> dict[str, int]:
        """Stop processes: SIGCONT and SIGTERM to all of them at once (one stopping alone
        would leave the others without input long enough for their watchdogs to report it),
        then to those in ``last`` (e.g. the recorder, which must hear everything the others
        said); SIGKILL for any still running ``timeout`` s after its SIGTERM.

        ``source`` (e.g. a real-time sim_node, which steps on its own timer) get their SIGTERM
        ``settle`` wall seconds before the others (far below any input watchdog), so the
        samples it sent last are answered before the nodes answering them stop.
        ``names`` (default: every process, or those of ``group``) selects what to stop.
        Returns ``{name: exit code}`` of the stopped ones; a nonzero code other than the
        SIGTERM one (-15) is reported through ``say`` with the log's path. A SIGINT or
        SIGTERM meanwhile is raised after the last one is reaped (:func:`signals_deferred`).
        """
        if names is None:
            names = [n for n, p in self.procs.items() if group is None or p.group == group]
        names = [n for n in names if n in self.procs]
        last = [n for n in last if n in names]
        source = set(source)
        first = [n for n in names if n not in last]
        codes: dict[str, int] = {}
        with signals_deferred():  # a signal meanwhile is raised once all are reaped
            for batch in (first, last):
                ahead = [n for n in batch if n in source]
                for n in ahead:
                    self._terminate(self.procs[n])
                if ahead and settle > 0.0:
                    time.sleep(settle)
                for n in batch:
                    if n not in ahead:
                        self._terminate(self.procs[n])
                for n in batch:
                    codes[n] = self._reap(self.procs[n], timeout)
        return codes

    def _terminate(self, p: Process) -> None:
        if not p.running():
            return
        with contextlib.suppress(ProcessLookupError):
            p.popen.send_signal(signal.SIGCONT)  # a node a fault stopped must hear the TERM
            p.popen.send_signal(signal.SIGTERM)
        p.stopped = False

    def _reap(self, p: Process, timeout: float) -> int:
        for old in p.earlier:
            if old.poll() is None:
                old.kill()
            old.wait()
        try:
            rc = p.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.say(f"{p.name} did not stop on SIGTERM within {timeout:g} s; killing it")
            p.popen.kill()
            rc = p.popen.wait()
        if rc not in (0, -signal.SIGTERM):
            where = f" (log: {p.log})" if p.log else ""
            self.say(f"{p.name} exited with code {rc}{where}")
        return rc

    def close(self) -> None:
        """Stop everything still running (idempotent; the ``with`` block's exit)."""
        if any(p.running() for p in self.procs.values()):
            self.stop()

    def __enter__(self) -> Graph:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
