# SPDX-License-Identifier: BSD-3-Clause
"""What the trial orchestrator (alandr.tools.run_trials) and its workers (alandr.nodes.trial_worker) share, ROS-free:
the line protocol between them, master ports held until a master listens on them, and stopping process trees.

Protocol: the orchestrator starts `python -m alandr.nodes.trial_worker CFG_JSON`; the worker prints PROTOCOL_PREFIX
+ 'READY' once its stack is up (or + 'ERROR text'), then reads one seed per stdin line and answers each with
PROTOCOL_PREFIX + 'RESULT ' + a TrialRecord as JSON (plus "restart": true when the stack must be replaced); 'quit'
or EOF ends it. Everything else on its stdout is log text.
"""
import os
import signal
import socket
import subprocess
import time

PROTOCOL_PREFIX = '@@'


class PortReservation:
    """A free TCP port on 127.0.0.1 held (bound, not listening, SO_REUSEADDR) until release().

    While it is held no bind to port 0 on this machine gets it (another job's reservation, a node's ephemeral
    XML-RPC or TCPROS port, tools/with_free_master.sh) and a plain bind to it fails, but a server that sets
    SO_REUSEADDR, as rosmaster's XML-RPC server does, can still bind and listen on it. So the port cannot be taken
    between choosing it and the master listening on it; keep it until then.

    >>> with PortReservation() as r:
    ...     1024 < r.port < 65536
    True
    """

    def __init__(self, host='127.0.0.1'):
        self.sock = socket.socket()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((host, 0))
        self.port = self.sock.getsockname()[1]

    def release(self):
        if self.sock is not None:
            self.sock.close()
            self.sock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def descendants(pid):
    """PIDs of every process below pid (from /proc; roslaunch starts its nodes in their own sessions, so killing a
    process group is not enough)."""
    children = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat') as f:
                stat = f.read()
            ppid = int(stat[stat.rindex(')') + 2:].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def alive(pid):
    """pid runs (exists and is not a zombie)."""
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().split(')')[-1].split()[0] != 'Z'
    except OSError:
        return False


def kill_tree(proc, first_signal=signal.SIGINT, grace_s=20.0):
    """Stop a process and everything below it: first_signal to the root, then SIGKILL to whatever is left."""
    if proc is None:
        return
    tree = descendants(proc.pid)
    if proc.poll() is None:
        try:
            proc.send_signal(first_signal)
        except OSError:
            pass
        try:
            proc.wait(grace_s)
        except subprocess.TimeoutExpired:
            pass
    if proc.poll() is None:
        tree += descendants(proc.pid)
        proc.kill()
    deadline = time.monotonic() + 5.0      # roslaunch escalates SIGINT -> SIGTERM -> SIGKILL on its own nodes
    while any(alive(pid) for pid in tree) and time.monotonic() < deadline:
        time.sleep(0.1)
    for pid in tree:
        if alive(pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
    try:
        proc.wait(5.0)
    except subprocess.TimeoutExpired:
        pass
