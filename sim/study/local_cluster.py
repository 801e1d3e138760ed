"""A Ray cluster of several nodes on this one machine, started with `ray start` as on a real
cluster: for trying `robmot study --executor ray --address`, the slow cluster test and
benchmarks/bench_study_cluster.py.

    with LocalCluster(nodes=2) as cluster:        # ray start --head ..., ray start --address ...
        cluster.wait_for_nodes(2)
        ... robmot study S --out D --executor ray --address {cluster.address}
        cluster.kill_node(1)                      # SIGKILL the second node's raylet and workers

Each node gets its own ports (free ones, picked at start) and one CPU by default; all of them
share one short temporary folder (Ray's `--temp-dir`, its sockets must fit in 107 bytes), so
stop() ends exactly the processes this cluster started (every process whose command line
names that folder), by pid: `ray stop` would end every Ray process of the machine, other
users' clusters too. The nodes run the Python of this process with this checkout first on
PYTHONPATH, so their workers import the same package.
"""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sim.base.errors import UserError

REPO_ROOT = Path(__file__).resolve().parents[2]
# the `ray` command of this Python (no reliance on PATH)
RAY_CLI = (sys.executable, "-c", "import sys; from ray.scripts.scripts import main; "
                                 "sys.argv[0] = 'ray'; sys.exit(main())")
# per-node ports `ray start` takes; worker ports get a range of WORKER_PORTS each
NODE_PORTS = ("node-manager-port", "object-manager-port", "dashboard-agent-listen-port",
              "dashboard-agent-grpc-port", "runtime-env-agent-port", "metrics-export-port")
WORKER_PORTS = 40
# `ray start` gives a node 30 s to register with the head (fixed in Ray 2.61): on a loaded
# machine that can pass, and the cluster is then started again from scratch
START_ATTEMPTS = 3


def _free_ports(n: int) -> list[int]:
    socks, ports = [], []
    try:
        for _ in range(n):
            s = socket.socket()
            s.bind(("127.0.0.1", 0))
            socks.append(s)
            ports.append(s.getsockname()[1])
    finally:
        for s in socks:
            s.close()
    return ports


def _free_range(n: int, taken: set[int]) -> int:
    """The first port of n consecutive free ports (20000-60000), none of them in `taken`."""
    for base in range(20000 + os.getpid() % 200 * 100, 60000, n):
        ports = range(base, base + n)
        if taken.isdisjoint(ports) and all(_is_free(p) for p in ports):
            return base
    raise UserError("no free range of ports for Ray workers between 20000 and 60000")


def _is_free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _processes() -> dict[int, tuple[int, list[bytes]]]:
    """pid -> (parent pid, command line) of every process (Linux /proc)."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/cmdline", "rb") as fh:
                cmd = fh.read().split(b"\0")
            with open(f"/proc/{d}/stat") as fh:
                ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue                      # gone meanwhile
        out[int(d)] = (ppid, cmd)
    return out


def _descendants(procs: dict, roots: set[int]) -> set[int]:
    tree = set(roots)
    while new := {p for p, (pp, _) in procs.items() if pp in tree} - tree:
        tree |= new
    return tree - set(roots)


class LocalCluster:
    def __init__(self, nodes: int = 2, cpus_per_node: int = 1, env: dict | None = None,
                 object_store_bytes: int = 200_000_000):
        if nodes < 1:
            raise UserError(f"LocalCluster: nodes must be >= 1, got {nodes}")
        self.nodes, self.cpus = nodes, cpus_per_node
        self.object_store = object_store_bytes
        self.env = {**os.environ, **(env or {}), "RAY_USAGE_STATS_ENABLED": "0",
                    "PYTHONPATH": os.pathsep.join(
                        [str(REPO_ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(
                            os.pathsep) if p])}
        self.temp_dir: str | None = None
        self.address: str | None = None
        self.node_manager_ports: list[int] = []

    def __enter__(self) -> LocalCluster:
        for attempt in range(1, START_ATTEMPTS + 1):
            try:
                self.start()
                return self
            except UserError as exc:
                self.stop()
                if attempt == START_ATTEMPTS:
                    raise
                print(f"LocalCluster: start {attempt} of {START_ATTEMPTS} failed, again "
                      f"({str(exc).splitlines()[-1]})", file=sys.stderr)
            except BaseException:
                self.stop()
                raise
        raise AssertionError("unreachable")

    def __exit__(self, *exc) -> bool:
        self.stop()
        return False

    def start(self) -> None:
        self.temp_dir = tempfile.mkdtemp(prefix="rmray", dir="/tmp")
        self.node_manager_ports = []
        taken: set[int] = set()
        for i in range(self.nodes):
            ports = _free_ports(len(NODE_PORTS) + (2 if i == 0 else 0))
            taken |= set(ports)
            base = _free_range(WORKER_PORTS, taken)
            taken |= set(range(base, base + WORKER_PORTS))
            args = [f"--{name}={port}" for name, port in zip(NODE_PORTS, ports, strict=False)]
            args += [f"--min-worker-port={base}", f"--max-worker-port={base + WORKER_PORTS - 1}",
                     f"--num-cpus={self.cpus}", f"--object-store-memory={self.object_store}",
                     "--disable-usage-stats"]
            if i == 0:
                gcs, dash = ports[-2:]
                args = ["--head", f"--port={gcs}", "--include-dashboard=false",
                        f"--dashboard-port={dash}", f"--temp-dir={self.temp_dir}"] + args
                self.address = f"127.0.0.1:{gcs}"
            else:
                args = [f"--address={self.address}"] + args
            args.insert(0, "--node-ip-address=127.0.0.1")
            self._ray("start", *args)
            self.node_manager_ports.append(ports[0])

    def _ray(self, *args: str, timeout: float = 300) -> str:
        proc = subprocess.run([*RAY_CLI, *args], env=self.env, capture_output=True, text=True,
                              timeout=timeout)
        if proc.returncode != 0:
            raise UserError(f"ray {' '.join(args[:2])} ... failed (exit {proc.returncode}):\n"
                            f"{proc.stderr[-2000:]}")
        return proc.stdout

    def alive_nodes(self) -> int:
        """Nodes `ray status` lists as active."""
        out = self._ray("status", f"--address={self.address}", timeout=120)
        active = out.split("Active:", 1)[-1].split("Pending:", 1)[0]
        return sum(1 for line in active.splitlines() if "node_" in line)

    def wait_for_nodes(self, n: int, timeout: float = 120) -> None:
        end = time.monotonic() + timeout
        while (got := self.alive_nodes()) != n:
            if time.monotonic() > end:
                raise UserError(f"ray status: {got} active nodes after {timeout:.0f} s, "
                                f"expected {n}")
            time.sleep(2)

    def _ours(self) -> set[int]:
        """Every process whose command line names our folder, and their descendants (Ray
        renames its workers 'ray::IDLE', without the folder)."""
        mark = (self.temp_dir or "\0").encode()
        procs = _processes()
        ours = {p for p, (_, cmd) in procs.items() if any(mark in a for a in cmd)}
        return (ours | _descendants(procs, ours)) - {os.getpid()}

    def kill_node(self, i: int) -> list[int]:
        """SIGKILL node i's raylet and everything it started (its workers and agents): the
        node dies as a machine that lost power would. The pids killed."""
        port = f"--node_manager_port={self.node_manager_ports[i]}".encode()
        procs = _processes()
        tree = {p for p, (_, cmd) in procs.items()
                if cmd and cmd[0].endswith(b"raylet") and port in cmd}
        if len(tree) != 1:
            raise UserError(f"node {i}: expected one raylet with {port.decode()}, found "
                            f"{len(tree)}")
        tree |= _descendants(procs, tree)
        for p in tree:
            try:
                os.kill(p, signal.SIGKILL)
            except ProcessLookupError:
                pass
        return sorted(tree)

    def stop(self) -> None:
        """End every process of this cluster (by pid) and remove its folder."""
        if self.temp_dir is None:
            return
        for sig in (signal.SIGTERM, signal.SIGKILL):
            ours = self._ours()
            for p in ours:
                try:
                    os.kill(p, sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + 10
            while self._ours() and time.monotonic() < end:
                time.sleep(0.2)
        shutil.rmtree(self.temp_dir, ignore_errors=True)
        self.temp_dir = None
