# SPDX-License-Identifier: BSD-3-Clause
"""The scheduler files around run_trials --shard / --merge, without ROS: the trials are run by the real orchestrator
with a stand-in worker that answers each seed at once.

tools/slurm_trials.sh on a one-node Slurm started here from Debian's slurmctld, slurmd and munge (tools/
debian-packages.txt; skipped without them or without root): the array's tasks run the shards, the merge job after
them writes the run, whose trials are those of a single run of the seeds. tools/k8s_trials.yaml: the Indexed Job's
pod command, run by bash with a stand-in rosrun, gives shards 1/N..N/N and maps the exit statuses as it says."""
import json
import os
import pathlib
import pwd
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import pytest
import yaml

from alandr.trials.shards import shard_seeds

TOP = pathlib.Path(__file__).resolve().parents[2]
WORKER = '''import json, sys
print("@@READY", flush=True)
for line in sys.stdin:
    if line.strip() in ("", "quit"):
        break
    seed = int(line)
    fail = seed % 3 == 0
    print("@@RESULT " + json.dumps({"seed": seed, "success": not fail, "reason": "Grasp: no blob" if fail else "",
                                    "task_success": not fail, "sim_s": 100.0 + seed, "wall_s": 1.0,
                                    "state_durations": {"Grasp": 10.0 + seed}}), flush=True)
'''
RUN_TRIALS = '''import json, os, sys
from alandr.tools import run_trials
run_trials.Job.worker_command = staticmethod(lambda cfg: [sys.executable, os.environ["FAKE_WORKER"], json.dumps(cfg)])
sys.exit(run_trials.main())
'''


def _stand_ins(folder):
    (folder / 'worker.py').write_text(WORKER)
    (folder / 'run_trials.py').write_text(RUN_TRIALS)
    path = os.pathsep.join(p for p in (str(TOP / 'src'), os.environ.get('PYTHONPATH')) if p)
    return {'FAKE_WORKER': str(folder / 'worker.py'), 'PYTHONPATH': path,
            'RUN_TRIALS': f'{sys.executable} {folder / "run_trials.py"}'}


def _free_port():
    s = socket.socket()
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _stop(pid_file):
    try:
        pid = int(pid_file.read_text())
    except (OSError, ValueError):
        return
    try:
        os.kill(pid, signal.SIGTERM)
    except OSError:
        return
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except OSError:
            return
        time.sleep(0.1)
    os.kill(pid, signal.SIGKILL)


@pytest.fixture
def slurm():
    """(environment with SLURM_CONF, folder) of a one-node Slurm of this machine, stopped afterwards."""
    tools = ('munged', 'mungekey', 'slurmctld', 'slurmd', 'sbatch', 'sinfo', 'squeue', 'runuser')
    missing = [t for t in tools if not shutil.which(t, path=os.environ.get('PATH', '') + ':/usr/sbin:/sbin')]
    if missing:
        pytest.skip(f'no {", ".join(missing)}: install slurmctld slurmd munge (tools/debian-packages.txt)')
    if os.geteuid() != 0:
        pytest.skip('a one-node Slurm needs root (slurmd, munged as the munge user)')
    try:
        munge_user = pwd.getpwnam('munge')
    except KeyError:
        pytest.skip('no munge user (the munge package makes it)')
    sbin = lambda name: shutil.which(name, path=os.environ.get('PATH', '') + ':/usr/sbin:/sbin')   # noqa: E731
    base = pathlib.Path(tempfile.mkdtemp(prefix='alandr_slurm_'))
    base.chmod(0o755)                   # munged runs as munge and must reach its folder
    munge = base / 'munge'
    munge.mkdir()
    os.chown(munge, munge_user.pw_uid, munge_user.pw_gid)
    munge.chmod(0o755)                  # munged: the socket folder must be searchable by all
    for sub in ('state', 'spool', 'log'):
        (base / sub).mkdir()
    host = socket.gethostname().split('.')[0]
    conf = base / 'slurm.conf'
    conf.write_text('\n'.join([
        'ClusterName=alandrtest', f'SlurmctldHost={host}(127.0.0.1)', f'SlurmctldPort={_free_port()}',
        f'SlurmdPort={_free_port()}', 'SlurmUser=root', 'SlurmdUser=root', 'AuthType=auth/munge',
        f'AuthInfo=socket={munge}/munge.socket', f'StateSaveLocation={base}/state', f'SlurmdSpoolDir={base}/spool',
        f'SlurmctldPidFile={base}/slurmctld.pid', f'SlurmdPidFile={base}/slurmd.pid',
        f'SlurmctldLogFile={base}/log/slurmctld.log', f'SlurmdLogFile={base}/log/slurmd.log',
        'ProctrackType=proctrack/linuxproc', 'TaskPlugin=task/none', 'SelectType=select/cons_tres',
        'SelectTypeParameters=CR_CPU', 'MpiDefault=none', 'JobAcctGatherType=jobacct_gather/none',
        'AccountingStorageType=accounting_storage/none', 'ReturnToService=2', 'SchedulerParameters=sched_interval=1',
        f'NodeName={host} NodeAddr=127.0.0.1 CPUs={os.cpu_count()} State=UNKNOWN',
        'PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP', '']))
    version = subprocess.run([sbin('slurmd'), '-V'], stdout=subprocess.PIPE, text=True).stdout.split()[-1]
    if tuple(int(v) for v in version.split('.')[:2]) >= (24, 5):
        # No cgroup use at all (Slurm 24.05 and later; 22.05 has no such value and needs none without cgroup
        # plugins): a chroot or container may have no cgroup file system, and slurmd 24 would not start.
        (base / 'cgroup.conf').write_text('CgroupPlugin=disabled\n')
    env = dict(os.environ, SLURM_CONF=str(conf))
    as_munge = ['runuser', '-u', 'munge', '--']
    try:
        subprocess.run(as_munge + [sbin('mungekey'), '--create', f'--keyfile={munge}/munge.key'], check=True)
        subprocess.run(as_munge + [sbin('munged'), f'--socket={munge}/munge.socket', f'--key-file={munge}/munge.key',
                                   f'--pid-file={munge}/munged.pid', f'--seed-file={munge}/munged.seed',
                                   f'--log-file={munge}/munged.log'], check=True)
        subprocess.run([sbin('slurmctld'), '-f', str(conf)], check=True, env=env)
        subprocess.run([sbin('slurmd'), '-f', str(conf)], check=True, env=env)
        deadline = time.monotonic() + 60.0
        while 'idle' not in subprocess.run(['sinfo', '-h', '-o', '%T'], env=env, stdout=subprocess.PIPE,
                                           stderr=subprocess.DEVNULL, text=True).stdout:
            assert time.monotonic() < deadline, 'the one-node Slurm did not come up within 60 s: ' + ''.join(
                p.read_text() for p in (base / 'log').glob('*.log'))
            time.sleep(0.2)
        yield env, base
    finally:
        for pid_file in (base / 'slurmd.pid', base / 'slurmctld.pid', munge / 'munged.pid'):
            _stop(pid_file)
        shutil.rmtree(base, ignore_errors=True)


def _gone(env, job):
    out = subprocess.run(['squeue', '-h', '-j', job], env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                         text=True).stdout
    return not out.strip()


def test_slurm_array_runs_the_shards_and_the_merge_after_them(slurm, tmp_path):
    env, base = slurm
    env = dict(env, SBATCH_ARGS='--cpus-per-task=1', **_stand_ins(base))
    out = tmp_path / 'out'
    args = ['--world', 'worlds/scene1.yaml', '--trials', '8', '--seed', '1', '--plots', '0']
    t0 = time.monotonic()
    submitted = subprocess.run(['bash', str(TOP / 'tools' / 'slurm_trials.sh'), '3', str(out)] + args, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
    assert submitted.returncode == 0, submitted.stdout
    merge_job = submitted.stdout.split('merge job ')[1].split(':')[0]
    while not _gone(env, merge_job):
        assert time.monotonic() - t0 < 180.0, 'Slurm jobs still queued or running after 180 s'
        time.sleep(0.5)
    logs = '\n'.join(f'== {p.name}\n{p.read_text()}' for p in sorted(out.glob('slurm-*.out')))
    assert (out / 'merged' / 'results.json').exists(), logs
    for k in (1, 2, 3):
        shard = json.loads((out / f'shard_{k}' / 'results.json').read_text())
        assert shard['shard'] == {'index': k, 'count': 3, 'trials': 8}
        assert [t['seed'] for t in shard['per_trial']] == shard_seeds(1, 8, k, 3)
    merged = json.loads((out / 'merged' / 'results.json').read_text())
    assert (merged['trials'], merged['planned'], merged['complete'], merged['jobs']) == (8, 8, True, 3), logs
    assert 'shard' not in merged and 'WARNING' not in logs
    # the same seeds in one run here
    single = subprocess.run(env['RUN_TRIALS'].split() + args + ['--out', str(tmp_path / 'single')], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120)
    assert single.returncode == 1, single.stdout          # seeds 3 and 6 fail
    single = json.loads((tmp_path / 'single' / 'results.json').read_text())
    when = ('jobs', 'started_utc', 'updated_utc', 'run_wall_s')
    assert {k: v for k, v in merged.items() if k not in when} == {k: v for k, v in single.items() if k not in when}


def _k8s_jobs():
    trials, merge = yaml.safe_load_all((TOP / 'tools' / 'k8s_trials.yaml').read_text())
    return trials, merge


def _pod_script(job, tmp_path, status, **env):
    """Run a Job's container command in bash with a stand-in rosrun (prints its arguments, exits with `status`)."""
    container = job['spec']['template']['spec']['containers'][0]
    assert container['command'] == ['bash', '-c']
    script = container['args'][0]
    assert script.startswith('source /ws/devel/setup.bash\n')
    fake = tmp_path / 'bin'
    fake.mkdir(exist_ok=True)
    (fake / 'rosrun').write_text('#!/bin/sh\necho "$@"\nexit "${FAKE_STATUS}"\n')
    (fake / 'rosrun').chmod(0o755)
    variables = {v['name']: v['value'] for v in container.get('env', [])}
    run_env = dict(os.environ, PATH=f'{fake}:{os.environ["PATH"]}', FAKE_STATUS=str(status), **variables, **env)
    proc = subprocess.run(['bash', '-c', script.replace('source /ws/devel/setup.bash', ':', 1)], env=run_env,
                          stdout=subprocess.PIPE, text=True, timeout=30)
    return proc.returncode, proc.stdout.split()


def test_k8s_indexed_job_runs_shards_1_to_n_and_maps_exit_statuses(tmp_path):
    trials, merge = _k8s_jobs()
    spec = trials['spec']
    shards = int({v['name']: v['value'] for v in spec['template']['spec']['containers'][0]['env']}['SHARDS'])
    assert spec['completionMode'] == 'Indexed' and spec['completions'] == spec['parallelism'] == shards
    seen = []
    for index in range(shards):
        status, argv = _pod_script(trials, tmp_path, 0, JOB_COMPLETION_INDEX=str(index))
        assert status == 0 and argv[:3] == ['alandr', 'run_trials', '--shard']
        assert argv[4:7] == ['--out', f'/results/shard_{index + 1}', '--resume'] and '--trials' in argv
        seen.append(argv[3])
    assert seen == [f'{k}/{shards}' for k in range(1, shards + 1)]
    rules = spec['podFailurePolicy']['rules']
    assert rules == [{'action': 'FailJob', 'onExitCodes': {'operator': 'In', 'values': [2]}}]
    for job in (trials, merge):
        for status, reported in ((1, 0), (2, 2), (130, 130)):     # a failed trial is not a failed pod
            assert _pod_script(job, tmp_path, status, JOB_COMPLETION_INDEX='0')[0] == reported
    assert merge['spec']['suspend'] is True
    status, argv = _pod_script(merge, tmp_path, 0)
    assert argv[:3] == ['alandr', 'run_trials', '--merge'] and argv[-2:] == ['--out', '/results/merged']
