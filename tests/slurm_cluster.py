"""A one-node Slurm cluster on loopback for the tests (Debian's ``slurm-wlm`` and ``munge``).

:func:`ensure_packages` installs the packages with apt where they are missing (as root) or
raises :class:`Unavailable` with the reason. :class:`SlurmCluster` starts ``munged``,
``slurmctld`` and ``slurmd`` in the foreground as children of this process, with every file
(config, munge key and socket, state, spool, logs, pid files) in its own directory — nothing
in ``/etc`` or ``/run`` is touched, and an installed cluster's daemons, if any, are left
alone. Clients (``sbatch``, ``squeue`` ...) find it through ``SLURM_CONF`` in
:attr:`SlurmCluster.env`. The daemons talk over 127.0.0.1 on ports free when it starts (they
listen on every interface whatever the config says; nothing here talks to another address).
:meth:`SlurmCluster.stop` cancels what is left in the queue and stops each daemon by its pid;
the daemons also get SIGTERM if this process dies first (``PR_SET_PDEATHSIG``).

Measured on the project's machines (2 cores, Debian 12, slurm-wlm 22.05): the apt install
takes about a minute, the cluster is idle 2-5 s after the start.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import pwd
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

PACKAGES = ("slurm-wlm", "munge")
DAEMONS = ("/usr/sbin/munged", "/usr/sbin/slurmctld", "/usr/sbin/slurmd")
CLIENTS = ("sbatch", "squeue", "sinfo", "scancel", "munge", "unmunge")
#: The test cluster's partition (``hydra.launcher.partition``) and node.
PARTITION = "manip"
NODE = "localhost"
#: How long an apt command may take, and how long the daemons may take to come up.
APT_TIMEOUT_S = 600
START_TIMEOUT_S = 60


class Unavailable(Exception):
    """This machine cannot run the test cluster; the message says why."""


def _installed() -> bool:
    return all(Path(d).exists() for d in DAEMONS) and all(shutil.which(c) for c in CLIENTS)


def ensure_packages() -> str:
    """Install ``slurm-wlm`` and ``munge`` with apt where missing; returns what was done.

    Raises :class:`Unavailable` where the cluster cannot run: not Linux, not root (its
    daemons need it, installed or not), no apt-get, or apt failed (its last lines are in the
    message).
    """
    if not sys.platform.startswith("linux"):
        raise Unavailable(f"the Slurm test cluster needs Linux, this is {sys.platform}")
    if os.geteuid() != 0:
        # slurmd runs as root (it starts jobs as their users), munged as the munge user.
        raise Unavailable(f"the Slurm test cluster needs root, this is uid {os.geteuid()}")
    if _installed():
        return "slurm-wlm and munge already installed"
    if shutil.which("apt-get") is None:
        raise Unavailable("slurm-wlm and munge are not installed, and there is no apt-get")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    # Another apt (an engineer's, unattended upgrades) may hold the lock for a while.
    install = [
        "apt-get", "-o", "DPkg::Lock::Timeout=300", "install", "-y", "-q",
        "--no-install-recommends", *PACKAGES,
    ]  # fmt: skip
    started = time.monotonic()
    done = _run(install, env)
    if done.returncode != 0:  # a fresh machine's package lists are empty or stale
        update = _run(["apt-get", "-o", "DPkg::Lock::Timeout=300", "update", "-q"], env)
        if update.returncode != 0:
            raise Unavailable(f"apt-get update failed: {_tail(update)}")
        done = _run(install, env)
    if done.returncode != 0:
        raise Unavailable(f"apt-get install {' '.join(PACKAGES)} failed: {_tail(done)}")
    if not _installed():
        raise Unavailable(f"apt-get installed {' '.join(PACKAGES)} but {DAEMONS} are not all there")
    return f"installed {' '.join(PACKAGES)} with apt in {time.monotonic() - started:.0f} s"


def _run(command: list[str], env: dict[str, str]) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(
            command, env=env, capture_output=True, text=True, timeout=APT_TIMEOUT_S, check=False
        )
    except subprocess.TimeoutExpired as error:
        raise Unavailable(f"{' '.join(command)} took more than {APT_TIMEOUT_S} s") from error


def _tail(done: subprocess.CompletedProcess, lines: int = 5) -> str:
    return " | ".join((done.stderr or done.stdout).strip().splitlines()[-lines:])


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _memory_mib() -> int:
    """MemAvailable of this machine, MiB."""
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) // 1024
    raise Unavailable("no MemAvailable in /proc/meminfo")


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the process that started it dies."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


class SlurmCluster:
    """munged + slurmctld + slurmd of one node, partition :data:`PARTITION`, under ``root``.

    Use as a context manager, or :meth:`start` then :meth:`stop` (in a ``finally``).
    """

    def __init__(self, root: Path) -> None:
        self.root = root
        self.conf = root / "slurm.conf"
        self.socket = root / "munge" / "munge.socket"
        self.cpus = os.cpu_count() or 1
        # Below what is free, so that every request the node accepts can be met.
        self.memory_mib = max(256, int(0.8 * _memory_mib()))
        self.env = {**os.environ, "SLURM_CONF": str(self.conf)}
        self.processes: dict[str, subprocess.Popen] = {}

    # -- configuration -------------------------------------------------------------------

    def _write_files(self) -> None:
        munge_user = pwd.getpwnam("munge")
        munge_dir = self.root / "munge"
        munge_dir.mkdir(mode=0o755)
        key = munge_dir / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        for path in (munge_dir, key):
            os.chown(path, munge_user.pw_uid, munge_user.pw_gid)
        for name in ("ctld", "d"):
            (self.root / name).mkdir()
        r = self.root
        self.conf.write_text(
            "\n".join(
                [
                    "ClusterName=manip-test",
                    f"SlurmctldHost={NODE}",
                    "SlurmctldAddr=127.0.0.1",
                    f"SlurmctldPort={_free_port()}",
                    f"SlurmdPort={_free_port()}",
                    "AuthType=auth/munge",
                    "CredType=cred/munge",
                    f"AuthInfo=socket={self.socket}",
                    "ProctrackType=proctrack/linuxproc",
                    "TaskPlugin=task/none",
                    "SelectType=select/cons_tres",
                    "SelectTypeParameters=CR_Core",
                    "ReturnToService=2",
                    "SlurmUser=root",
                    f"SlurmctldPidFile={r}/ctld.pid",
                    f"SlurmdPidFile={r}/d.pid",
                    f"SlurmdSpoolDir={r}/d",
                    f"StateSaveLocation={r}/ctld",
                    f"SlurmctldLogFile={r}/ctld.log",
                    f"SlurmdLogFile={r}/d.log",
                    # No accounting: no slurmdbd to run. sacct fails (submitit warns, see
                    # runner/callbacks.py) and jobs are followed by their result files.
                    "JobAcctGatherType=jobacct_gather/none",
                    "AccountingStorageType=accounting_storage/none",
                    "JobCompType=jobcomp/none",
                    "MpiDefault=none",
                    f"NodeName={NODE} NodeAddr=127.0.0.1 CPUs={self.cpus} "
                    f"RealMemory={self.memory_mib} State=UNKNOWN",
                    f"PartitionName={PARTITION} Nodes={NODE} Default=YES MaxTime=INFINITE State=UP",
                    "",
                ]
            )
        )

    # -- life cycle ----------------------------------------------------------------------

    def _spawn(self, name: str, command: list[str], **kwargs) -> None:
        with open(self.root / f"{name}.out", "wb") as log:  # the child keeps its own copy
            self.processes[name] = subprocess.Popen(
                command,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                env=self.env,
                preexec_fn=_die_with_parent,
                **kwargs,
            )

    def start(self) -> None:
        """Start the three daemons and wait until the node is idle (or raise, after stopping
        what was started)."""
        try:
            self._write_files()
            munge_dir = self.root / "munge"
            self._spawn(
                "munged",
                [
                    "/usr/sbin/munged",
                    "--foreground",
                    f"--socket={self.socket}",
                    f"--key-file={munge_dir / 'munge.key'}",
                    f"--pid-file={munge_dir / 'pid'}",
                    f"--log-file={munge_dir / 'log'}",
                    f"--seed-file={munge_dir / 'seed'}",
                ],
                user="munge",
                group="munge",
            )
            self._wait_for(self._munge_works, "munged to answer")
            self._spawn("slurmctld", ["/usr/sbin/slurmctld", "-D", "-f", str(self.conf)])
            self._spawn("slurmd", ["/usr/sbin/slurmd", "-D", "-N", NODE, "-f", str(self.conf)])
            self._wait_for(lambda: self.node_state() == "idle", "the node to be idle")
        except BaseException:
            self.stop()
            raise

    def _munge_works(self) -> bool:
        encoded = subprocess.run(
            ["munge", "-n", "-S", str(self.socket)], capture_output=True, timeout=10, check=False
        )
        if encoded.returncode != 0:
            return False
        decoded = subprocess.run(
            ["unmunge", "-S", str(self.socket)],
            input=encoded.stdout,
            capture_output=True,
            timeout=10,
            check=False,
        )
        return decoded.returncode == 0

    def _wait_for(self, condition, what: str) -> None:
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            for name, process in self.processes.items():
                if process.poll() is not None:
                    raise RuntimeError(
                        f"{name} exited with {process.returncode} waiting for {what}:\n"
                        + self.logs()
                    )
            if condition():
                return
            time.sleep(0.5)
        raise RuntimeError(f"waited {START_TIMEOUT_S} s for {what}:\n{self.logs()}")

    def stop(self) -> None:
        """Cancel every job left, then stop slurmd, slurmctld and munged by their pids."""
        if "slurmctld" in self.processes and self.processes["slurmctld"].poll() is None:
            with contextlib.suppress(subprocess.SubprocessError, OSError):
                self.client("scancel", f"--partition={PARTITION}", timeout=30)
                self.wait_until_queue_empty(timeout=30)
        self._stop_step_daemons()
        for name in ("slurmd", "slurmctld", "munged"):
            process = self.processes.get(name)
            if process is None or process.poll() is not None:
                continue
            process.send_signal(signal.SIGTERM)
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=20)

    def _stop_step_daemons(self, timeout: float = 15) -> None:
        """Wait for the ``slurmstepd`` of this cluster's jobs to exit (slurmd starts one per
        job step, detached; it lingers a second after its job); stop those left by pid."""
        deadline = time.monotonic() + timeout
        while (left := self.step_daemons()) and time.monotonic() < deadline:
            time.sleep(0.2)
        for pid in left:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)

    def step_daemons(self) -> list[int]:
        """Pids of the ``slurmstepd`` processes of this cluster: those writing to its slurmd
        log, which is in :attr:`root`."""
        found = []
        for proc in Path("/proc").iterdir():
            if not proc.name.isdigit():
                continue
            try:
                if (proc / "comm").read_text().strip() != "slurmstepd":
                    continue
                targets = [os.readlink(fd) for fd in (proc / "fd").iterdir()]
            except OSError:  # gone meanwhile
                continue
            if any(target.startswith(f"{self.root}/") for target in targets):
                found.append(int(proc.name))
        return found

    def running(self) -> list[str]:
        """The daemons still running (the step daemons of its jobs included)."""
        names = [name for name, p in self.processes.items() if p.poll() is None]
        return names + [f"slurmstepd {pid}" for pid in self.step_daemons()]

    def __enter__(self) -> SlurmCluster:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    # -- clients -------------------------------------------------------------------------

    def client(self, *command: str, timeout: float = 30) -> str:
        """A Slurm client command against this cluster; its stdout."""
        done = subprocess.run(
            command, env=self.env, capture_output=True, text=True, timeout=timeout, check=True
        )
        return done.stdout

    def node_state(self) -> str:
        try:
            return self.client("sinfo", "-h", "-p", PARTITION, "-o", "%t", timeout=10).strip()
        except (subprocess.SubprocessError, OSError):
            return ""

    def queue(self) -> list[str]:
        """``jobid state`` of every job in the queue (array tasks one line each)."""
        out = self.client("squeue", "-h", "-r", "-o", "%i %T", timeout=10)
        return [line for line in out.splitlines() if line.strip()]

    def wait_until_queue_empty(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while self.queue():
            if time.monotonic() > deadline:
                raise TimeoutError(f"jobs still queued after {timeout} s: {self.queue()}")
            time.sleep(0.5)

    def logs(self, lines: int = 15) -> str:
        parts = []
        for name in ("munged.out", "munge/log", "slurmctld.out", "ctld.log", "slurmd.out", "d.log"):
            path = self.root / name
            if path.exists():
                tail = path.read_text(errors="replace").splitlines()[-lines:]
                parts.append(f"--- {name}\n" + "\n".join(tail))
        return "\n".join(parts)


@contextlib.contextmanager
def running_cluster() -> Iterator[SlurmCluster]:
    """A started cluster in a fresh directory, stopped and removed on exit."""
    # Not pytest's tmp_path: its parents are root-only, and munged runs as the munge user.
    root = Path(tempfile.mkdtemp(prefix="manip-slurm-"))
    root.chmod(0o755)
    try:
        with SlurmCluster(root) as cluster:
            yield cluster
    finally:
        shutil.rmtree(root, ignore_errors=True)
