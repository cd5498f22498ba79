"""The examples run, and train_reach's return improves."""

import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(script, *args, cwd):
    done = subprocess.run([sys.executable, EXAMPLES / script, *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_quickstart(tmp_path):
    out = run("quickstart.py", "frame.png", cwd=tmp_path)
    assert "wrote frame.png" in out
    assert (tmp_path / "frame.png").read_bytes()[:4] == b"\x89PNG"


def test_train_reach_improves(tmp_path):
    out = run("train_reach.py", "8", cwd=tmp_path)
    returns = [float(line.split("mean return")[1].split(",")[0])
               for line in out.splitlines() if line.startswith("iteration")]
    assert len(returns) == 8
    # The mean return of the last iterations beats the first by far.
    assert returns[-1] > returns[0] + 5, returns
