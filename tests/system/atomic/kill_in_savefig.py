"""Runs a plotting script as if killed while writing a picture: Figure.savefig is wrapped so
that its Nth call writes its file, cuts it to half its size and sends SIGKILL to the process.
Usage: kill_in_savefig.py N SCRIPT [ARGS...]"""
import os
import runpy
import signal
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402

kill_at = int(sys.argv[1])
script = sys.argv[2]
original = matplotlib.figure.Figure.savefig
calls = 0


def savefig(self, fname, *args, **kwargs):
    global calls
    calls += 1
    original(self, fname, *args, **kwargs)
    if calls == kill_at:
        os.truncate(fname, os.path.getsize(fname) // 2)
        print(f"kill_in_savefig: SIGKILL in savefig #{calls}, {fname} half written", file=sys.stderr)
        os.kill(os.getpid(), signal.SIGKILL)


matplotlib.figure.Figure.savefig = savefig
sys.argv = [script] + sys.argv[3:]
runpy.run_path(script, run_name="__main__")
