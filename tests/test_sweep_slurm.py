"""The SLURM path of ``verticalization sweep``: the job script dask-jobqueue generates from
the ``[slurm]`` options, and a real sweep through a one-node Slurm cluster that this module
starts itself (Debian's slurmctld, slurmd, slurm-client and munge, installed with apt if
missing; run as root with a generated slurm.conf; stopped at the end)."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from verticalization.cli.main import cli
from verticalization.sweeps.layout import read_point

pytest.importorskip("dask_jobqueue")

PACKAGES = ("slurmctld", "slurmd", "slurm-client", "munge")
BINARIES = ("slurmctld", "slurmd", "sbatch", "sinfo", "munged", "mungekey")


def test_job_script_carries_the_requested_options():
    from verticalization.sweeps.execute import slurm_cluster

    cluster = slurm_cluster({"partition": "short", "account": "biofilm", "walltime": "02:30:00",
                             "memory": "8GB", "cores": 4, "job_extra": ["--qos=low",
                                                                       "--constraint=skylake"]})
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    lines = [line.strip() for line in script.splitlines()]
    for want in ("#SBATCH -p short", "#SBATCH -A biofilm", "#SBATCH -t 02:30:00",
                 "#SBATCH --cpus-per-task=4", "#SBATCH --mem=8G", "#SBATCH --qos=low",
                 "#SBATCH --constraint=skylake"):
        assert want in lines, (want, script)
    launch = next(line for line in lines if "distributed.cli.dask_worker" in line)
    assert "--nworkers 4" in launch and "--nthreads 1" in launch  # one single-threaded
    # worker per core


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _install() -> str | None:
    """Install the Slurm packages with apt if a binary is missing; the reason if impossible."""
    if all(shutil.which(b) for b in BINARIES):
        return None
    if os.geteuid() != 0 or not shutil.which("apt-get"):
        return "Slurm is not installed and apt-get as root is not available to install it"
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for cmd in (["apt-get", "update", "-qq"],
                ["apt-get", "install", "-y", "-qq", "--no-install-recommends", *PACKAGES]):
        try:
            done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
        except subprocess.TimeoutExpired:
            return f"{' '.join(cmd[:2])} did not finish within 10 minutes"
        if done.returncode != 0:
            tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["?"]
            return f"`{' '.join(cmd[:3])}` failed: {tail[0]}"
    missing = [b for b in BINARIES if not shutil.which(b)]
    return f"apt installed {PACKAGES} but {missing} are missing" if missing else None


def _slurm_conf(d: Path, host: str, cpus: int, memory_mb: int) -> str:
    return f"""\
ClusterName=vztest
SlurmctldHost={host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={d}/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/builtin
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/slurmctld.log
SlurmdLogFile={d}/slurmd.log
SlurmctldPort={_free_port()}
SlurmdPort={_free_port()}
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN
PartitionName=main Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


def _stop(pid_file: Path) -> None:
    try:
        pid = int(pid_file.read_text().strip())
    except (OSError, ValueError):
        return
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            return
        for _ in range(50):
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                return
            time.sleep(0.1)


@pytest.fixture(scope="module")
def slurm(tmp_path_factory):
    reason = _install()
    if reason:
        pytest.skip(reason)
    d = tmp_path_factory.mktemp("slurm")
    (d / "state").mkdir()
    (d / "spool").mkdir()
    host = socket.gethostname().split(".")[0]
    cpus = os.cpu_count() or 1
    memory = int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20 * 0.8)
    conf = d / "slurm.conf"
    conf.write_text(_slurm_conf(d, host, cpus, memory))
    env = {**os.environ, "SLURM_CONF": str(conf)}
    pids = [d / "slurmd.pid", d / "slurmctld.pid", d / "munged.pid"]
    try:
        subprocess.run(["mungekey", "-c", "-k", str(d / "munge.key")], check=True)
        os.chmod(d / "munge.key", 0o600)
        subprocess.run(["munged", "--force", f"--socket={d}/munge.socket",
                        f"--key-file={d}/munge.key", f"--pid-file={d}/munged.pid",
                        f"--log-file={d}/munged.log", f"--seed-file={d}/munge.seed"],
                       check=True)
        subprocess.run(["slurmctld", "-f", str(conf)], check=True, env=env)
        subprocess.run(["slurmd", "-f", str(conf)], check=True, env=env)
        for _ in range(100):
            state = subprocess.run(["sinfo", "-h", "-o", "%t"], env=env, capture_output=True,
                                   text=True).stdout.strip()
            if state == "idle":
                break
            time.sleep(0.2)
        else:
            pytest.fail(f"the Slurm node did not become idle (state {state!r}); see {d}")
        os.environ["SLURM_CONF"] = str(conf)
        yield d
    finally:
        os.environ.pop("SLURM_CONF", None)
        subprocess.run(["scancel", "--full", "-u", "root"], env=env, capture_output=True)
        for pid in pids:
            _stop(pid)


def test_sweep_through_a_one_node_slurm_cluster(slurm, tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('preset = "paper"\n[run]\nt_end = "2h"\n[grid]\nl0 = [2.0]\n'
                    'seed = [1, 2]\n[slurm]\nwalltime = "00:10:00"\nmemory = "1GB"\n'
                    'interface = "lo"\n')
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["sweep", str(spec), "--out", str(out), "--scheduler",
                                      "slurm", "--jobs", "2", "--job-extra=--comment=vztest"])
    assert result.exit_code == 0, (result.output, result.exception)
    assert "2 done, 0 failed" in result.output
    ids = set()
    for seed in (1, 2):
        rec = read_point(out / f"l0=2_seed={seed}")
        assert rec["status"] == "done" and rec["slurm_job_id"], rec
        ids.add(rec["slurm_job_id"])
    logs = list((out / "slurm-logs").glob("*"))
    assert logs, "the jobs wrote no output into DIR/slurm-logs"
    assert all(i.isdigit() for i in ids)
