"""Campaigns on a real Dask cluster: a `dask scheduler` and two `dask
worker` processes on 127.0.0.1, each worker in its own working directory,
none with PYTHONPATH (they import the installed package, python/pyproject.toml),
driven by the `auvsim` console script with `--scheduler`. The depth,
realistic and seabed campaigns give the local run's runs.csv byte for byte;
a worker killed mid-campaign loses no draw and repeats none (the results
depend only on (seed, index), so the file is again the local run's); a
scheduler without workers, or none at the address, is an error after
--timeout that names the cause. Every process started here is stopped here.

Workers that do not see the client's files are tested too: started in
mount namespaces where the checkout shows only the installed package, they
run every campaign from the archives and native hosts the tasks ship as
data (``auvsim.shipment``); so are workers whose namespace hides the
package itself, which the connection check (``campaign.worker_identity``
run on every worker) refuses with an error naming the cause. Retries of a failing task are tested on a local cluster in
tests/test_campaign.py."""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
DIST = ROOT / "dist"


def _env() -> dict:
    return {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A scheduler and ``n`` single-threaded workers without nannies (so
    that killing one kills it), logs in ``where``."""

    def __init__(self, where: Path, n: int = 2, hide: list[Path] | None = None,
                 package: bool = True):
        self.where = where
        self.procs: list[subprocess.Popen] = []
        self.logs: list = []
        # The scheduler picks its own port and writes its address to a file
        # the workers read: no port race.
        address_file = where / "scheduler.json"
        self.scheduler = self._start("scheduler", [str(BIN / "dask"), "scheduler", "--host",
                                                   "127.0.0.1", "--port", "0", "--no-dashboard",
                                                   "--scheduler-file", str(address_file)])
        try:
            self.address = self._scheduler_address(address_file)
        except BaseException:
            self.stop()
            raise
        worker = [str(BIN / "dask"), "worker", "--scheduler-file", str(address_file),
                  "--nthreads", "1", "--no-nanny", "--no-dashboard"]
        wrap = [] if hide is None else _hiding(hide, package, where / "namespace")
        self.workers = [self._start(f"worker{i}", wrap + worker + ["--name", f"w{i}"])
                        for i in range(n)]
        from dask.distributed import Client
        try:
            with Client(self.address, timeout=60) as client:
                if n:
                    client.wait_for_workers(n, timeout=60)
        except BaseException:
            self.stop()
            raise

    def _scheduler_address(self, address_file: Path) -> str:
        """The address the scheduler wrote, once the file is whole."""
        import json
        t0 = time.perf_counter()
        while True:
            assert self.scheduler.poll() is None, "the scheduler exited"
            assert time.perf_counter() - t0 < 60, "no scheduler address after 60 s"
            try:
                return json.loads(address_file.read_text())["address"]
            except (FileNotFoundError, ValueError, KeyError):
                time.sleep(0.05)

    def _start(self, name: str, cmd: list[str]) -> subprocess.Popen:
        cwd = self.where / name
        cwd.mkdir(parents=True, exist_ok=True)
        log = open(self.where / f"{name}.log", "w")  # the process writes it until stopped
        self.logs.append(log)
        p = subprocess.Popen(cmd, cwd=cwd, env=_env(), stdout=log, stderr=subprocess.STDOUT)
        self.procs.append(p)
        return p

    def stop(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for log in self.logs:
            log.close()


def _hiding(hidden: list[Path], package: bool, keep: Path) -> list[str]:
    """A command prefix that runs the command in a mount namespace of its
    own where the checkout shows nothing but the installed package (its
    ``python/`` folder, which the editable install imports, and the
    virtual environment; without ``package`` only the environment: dask
    runs, ``import auvsim`` fails), and each of ``hidden`` is an empty
    folder: the scheduler file and the worker's own folder (under
    ``hidden``'s parents, not hidden) stay visible. ``keep``: a folder of
    the test for the mount points."""
    venv = Path(sys.prefix)
    for d in ("python", "venv"):
        (keep / d).mkdir(parents=True, exist_ok=True)   # mount points, under the test's folder
    script = ['set -e',
              f'mount --bind "{ROOT / "python"}" "{keep / "python"}"',
              f'mount --bind "{venv}" "{keep / "venv"}"',
              f'mount -t tmpfs tmpfs "{ROOT}"',
              f'mkdir -p "{ROOT / "python"}" "{venv}"',
              f'mount --bind "{keep / "venv"}" "{venv}"']
    if package:
        script.append(f'mount --bind "{keep / "python"}" "{ROOT / "python"}"')
    script += [f'mount -t tmpfs tmpfs "{h}"' for h in hidden]
    script.append('exec "$@"')
    return ["unshare", "--mount", "sh", "-c", "\n".join(script), "hiding"]


def _auvsim(args: list[str], out: Path, cwd: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / "auvsim"), *args, "--no-progress", "--dist", str(DIST),
                             "--out", str(out)], cwd=cwd, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, **kw)


def _output(p: subprocess.Popen, timeout: float = 120) -> str:
    """``p``'s output once it ends; killed (and the test failed) after
    ``timeout`` seconds."""
    try:
        out, _ = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise
    return out


def _finish(p: subprocess.Popen, what: str) -> None:
    try:
        out, _ = p.communicate(timeout=600)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise
    assert p.returncode == 0, f"{what}: exit {p.returncode}\n{out[-3000:]}"


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    for tool in ("dask", "auvsim"):
        assert (BIN / tool).exists(), f"{BIN / tool} missing: run scripts/setup.sh"
    c = Cluster(tmp_path_factory.mktemp("cluster"))
    yield c
    c.stop()
    assert all(p.poll() is not None for p in c.procs)


CAMPAIGNS = {
    "depth": ["campaign", "--runs", "12", "--seed", "3", "--duration", "40", "--chunk", "3"],
    "realistic": ["campaign", "--runs", "12", "--seed", "3", "--realistic", "--chunk", "3"],
    "seabed": ["seabed-campaign", "--runs", "2", "--seed", "2"],
}


@pytest.mark.parametrize("mode", list(CAMPAIGNS))
def test_a_campaign_on_real_workers_is_the_local_run(mode, cluster, tmp_path):
    args = CAMPAIGNS[mode]
    remote, local = tmp_path / "remote", tmp_path / "local"
    _finish(_auvsim(args + ["--scheduler", cluster.address], remote, tmp_path), f"{mode} on the cluster")
    _finish(_auvsim(args + ["--workers", "2"], local, tmp_path), f"{mode} locally")
    assert (remote / "runs.csv").read_bytes() == (local / "runs.csv").read_bytes()


def _namespaces_allowed() -> bool:
    probe = ["unshare", "--mount", "sh", "-c", "mount -t tmpfs tmpfs /mnt"]
    return shutil.which("unshare") is not None and \
        subprocess.run(probe, capture_output=True).returncode == 0


def test_workers_that_see_only_the_installed_package(tmp_path):
    """Two workers in mount namespaces where the checkout holds only the
    installed package (no dist/, no target/, no scripts) and the client's
    --out folder is empty: the depth, realistic and seabed campaigns still
    give the local run's runs.csv byte for byte, because the tasks carry
    the archives and the native hosts as data (``auvsim.shipment``) and
    write the seabed files on the worker. The workers are first asked what
    they see, so that the test cannot pass with the hiding broken."""
    if not _namespaces_allowed():
        pytest.skip("unshare --mount with a tmpfs mount is not permitted here (needs root or "
                    "CAP_SYS_ADMIN): the hidden-checkout workers cannot be started")
    from dask.distributed import Client
    remote = tmp_path / "remote"
    remote.mkdir()
    probe = [str(DIST / "AuvPlant.fmu"), str(ROOT / "target"), str(ROOT / "scripts"),
             str(ROOT / "python" / "auvsim" / "campaign.py")]
    c = Cluster(tmp_path / "cluster", hide=[remote])
    try:
        (remote / "marker").write_text("the client's")
        with Client(c.address, timeout=60) as client:
            seen = client.run(lambda: [os.path.exists(p) for p in probe + [str(remote / "marker")]])
        assert len(seen) == 2 and all(v == [False, False, False, True, False]
                                      for v in seen.values()), seen
        for mode, args in CAMPAIGNS.items():
            _finish(_auvsim(args + ["--scheduler", c.address], remote / mode, tmp_path),
                    f"{mode} on the hidden-checkout workers")
            _finish(_auvsim(args + ["--workers", "2"], tmp_path / "local" / mode, tmp_path),
                    f"{mode} locally")
            assert (remote / mode / "runs.csv").read_bytes() == \
                (tmp_path / "local" / mode / "runs.csv").read_bytes(), mode
    finally:
        c.stop()


def test_workers_without_the_package_are_refused_in_time(tmp_path):
    """Workers that run dask but cannot import auvsim (their namespace hides
    the package): the campaign ends within about --timeout with the
    connection check's error naming the cause and the fix, not a hang."""
    if not _namespaces_allowed():
        pytest.skip("unshare --mount with a tmpfs mount is not permitted here (needs root or "
                    "CAP_SYS_ADMIN): the workers without the package cannot be started")
    c = Cluster(tmp_path / "cluster", hide=[], package=False)
    try:
        t0 = time.perf_counter()
        run = _auvsim(["campaign", "--runs", "4", "--scheduler", c.address, "--timeout", "10"],
                      tmp_path / "out", tmp_path)
        out = _output(run)
        assert run.returncode == 1, out
        assert f"Dask workers of {c.address} cannot run auvsim" in out, out
        assert "No module named 'auvsim'" in out and "install the package" in out, out
        assert time.perf_counter() - t0 < 60
    finally:
        c.stop()


def test_a_worker_killed_mid_campaign_loses_no_draw(tmp_path):
    # 40 draws, about 6 s on two idle workers: the kill comes once the
    # scheduler has tasks on a worker, and before the campaign ends (checked).
    from dask.distributed import Client
    args = ["seabed-campaign", "--runs", "40", "--seed", "5"]
    c = Cluster(tmp_path / "cluster")
    try:
        run = _auvsim(args + ["--scheduler", c.address], tmp_path / "remote", tmp_path)
        with Client(c.address, timeout=60) as watcher:
            t0 = time.perf_counter()
            while not any(watcher.processing().values()):
                assert run.poll() is None and time.perf_counter() - t0 < 120, "no task started"
                time.sleep(0.05)
        assert run.poll() is None, "the campaign ended before a worker could be killed"
        c.workers[0].kill()
        c.workers[0].wait()
        _finish(run, "the campaign with a killed worker")
    finally:
        c.stop()
    assert c.workers[1].returncode is not None
    _finish(_auvsim(args + ["--workers", "2"], tmp_path / "local", tmp_path), "locally")
    rows = (tmp_path / "remote" / "runs.csv").read_text().splitlines()[1:]
    assert sorted(int(r.split(",")[0]) for r in rows) == list(range(40)), "each draw once"
    assert (tmp_path / "remote" / "runs.csv").read_bytes() == \
        (tmp_path / "local" / "runs.csv").read_bytes()
    shutil.rmtree(tmp_path / "remote" / "seabeds", ignore_errors=True)


def test_a_cluster_without_workers_is_an_error_not_a_hang(tmp_path):
    """A scheduler with no worker, and an address nobody answers at: the
    campaign stops after --timeout with an error that names the cause."""
    c = Cluster(tmp_path / "cluster", n=0)
    try:
        t0 = time.perf_counter()
        run = _auvsim(["campaign", "--runs", "4", "--scheduler", c.address, "--timeout", "3"],
                      tmp_path / "none", tmp_path)
        out = _output(run)
        assert run.returncode == 1, out
        assert f"Dask scheduler {c.address}: no worker within 3 s" in out, out
        assert time.perf_counter() - t0 < 60
    finally:
        c.stop()
    nobody = f"tcp://127.0.0.1:{_free_port()}"
    run = _auvsim(["seabed-campaign", "--runs", "2", "--scheduler", nobody, "--timeout", "3"],
                  tmp_path / "nobody", tmp_path)
    out = _output(run)
    assert run.returncode == 1 and f"Dask scheduler {nobody}: no answer within 3 s" in out, out
