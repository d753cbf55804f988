# SPDX-License-Identifier: BSD-3-Clause
"""rviz_snapshot: start rviz on a virtual screen (Xvfb, software OpenGL) and save what it shows as a PNG.

    rosrun alandr rviz_snapshot --config config/alandr.rviz --out FILE.png [--wait 10] [--size 1200x800]

It attaches to the running ROS system (ROS_MASTER_URI): a live stack or a `rosbag play --clock`. It waits --wait
seconds of wall time for rviz to receive data, grabs the whole virtual screen with ImageMagick's
`import -window root`, and stops rviz and Xvfb again. Exits non-zero with a message when no master is reachable,
Xvfb or rviz does not start, or the screenshot is blank.
"""
import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import time

import rosgraph


def free_display():
    """The first X display number with neither a lock file nor a socket."""
    for number in range(90, 200):
        if not os.path.exists(f'/tmp/.X{number}-lock') and not os.path.exists(f'/tmp/.X11-unix/X{number}'):
            return number
    raise RuntimeError('no free X display number between :90 and :199')


def wait_for_screen(display, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if os.path.exists(f'/tmp/.X11-unix/X{display}'):
            return True
        time.sleep(0.1)
    return False


def is_blank(png):
    """True when every pixel of the PNG has the same colour (ImageMagick reports one unique colour)."""
    out = subprocess.run(['identify', '-format', '%k', str(png)], stdout=subprocess.PIPE, text=True)
    return out.returncode != 0 or out.stdout.strip() in ('', '0', '1')


def snapshot(config, out, wait_s, size):
    for tool in ('Xvfb', 'rviz', 'import', 'identify'):
        if shutil.which(tool) is None:
            raise RuntimeError(f'{tool} is not installed (make deps installs xvfb, rviz and imagemagick)')
    if not rosgraph.is_master_online():
        raise RuntimeError(f'no ROS master at {rosgraph.get_master_uri()}: start the system (or a bag) first')
    if not pathlib.Path(config).is_file():
        raise RuntimeError(f'{config}: no such rviz config')
    display = free_display()
    env = dict(os.environ, DISPLAY=f':{display}', LIBGL_ALWAYS_SOFTWARE='1')
    xvfb = subprocess.Popen(['Xvfb', f':{display}', '-screen', '0', f'{size}x24', '-nolisten', 'tcp'],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rviz = None
    try:
        if not wait_for_screen(display):
            raise RuntimeError(f'Xvfb did not start on :{display}')
        width, height = size.split('x')
        rviz = subprocess.Popen(['rviz', '-d', str(config), '--fullscreen'], env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        print(f'rviz_snapshot: rviz on :{display} ({width}x{height}), waiting {wait_s:.0f} s for data', flush=True)
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            if rviz.poll() is not None:
                raise RuntimeError(f'rviz exited with status {rviz.returncode} before the snapshot')
            time.sleep(0.2)
        pathlib.Path(out).parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(['import', '-window', 'root', str(out)], env=env, check=True)
        if is_blank(out):
            raise RuntimeError(f'{out}: the screenshot is blank (rviz drew nothing)')
    finally:
        for proc in (rviz, xvfb):
            if proc is not None and proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    proc.kill()
    print(f'rviz_snapshot: wrote {out}')


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--config', required=True, help='rviz config file (.rviz)')
    parser.add_argument('--out', required=True, help='PNG file to write')
    parser.add_argument('--wait', type=float, default=10.0, help='seconds of wall time to let rviz collect data')
    parser.add_argument('--size', default='1200x800', help='virtual screen size, WIDTHxHEIGHT')
    args = parser.parse_args(argv)
    try:
        snapshot(args.config, args.out, args.wait, args.size)
    except (RuntimeError, subprocess.CalledProcessError) as err:
        print(f'rviz_snapshot: {err}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
