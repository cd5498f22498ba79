"""The rollouts of bench/dataset_vs_traces.sh: the same episodes into CSV
traces (--out) and into a robomimic dataset (--dataset, with robosuite's
usual proprioceptive observations), alternating, on the tabletop arm
(contacts) and the mobile manipulator, 2 threads."""

import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EPISODES = int(sys.argv[1]) if len(sys.argv) > 1 else 32
STEPS = int(sys.argv[2]) if len(sys.argv) > 2 else 200
ROUNDS = int(sys.argv[3]) if len(sys.argv) > 3 else 5
BIN = "target/release/mjcontrol"
SCENES = [
    ("arm7_tabletop.xml", "configs/arm.json", "home", 7,
     ["qpos", "qvel", "robot0_eef_pos=site_pos:flange", "robot0_eef_quat=site_quat:flange"]),
    ("mobile_manipulator.xml", "configs/mobile_manipulator.json", "home", 10,
     ["qpos", "qvel", "robot0_eef_pos=site_pos:robot0_flange",
      "robot0_eef_quat=site_quat:robot0_flange"]),
]


def run(args):
    start = time.perf_counter()
    subprocess.run([BIN, "rollout", *args, "--threads", "2", "--force"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main():
    work = Path(tempfile.mkdtemp(prefix="mjcontrol-dataset-bench-"))
    try:
        for model, config, key, dim, obs in SCENES:
            actions = work / "actions"
            shutil.rmtree(actions, ignore_errors=True)
            actions.mkdir()
            rng = random.Random(0)
            for k in range(EPISODES):
                rows = (",".join(f"{rng.uniform(-0.5, 0.5):.3f}" for _ in range(dim)) for _ in range(STEPS))
                (actions / f"ep{k:03}.csv").write_text("\n".join(rows) + "\n")
            common = ["--model", f"assets/{model}", "--config", f"assets/{config}",
                      "--keyframe", key, "--actions", str(actions)]
            traces, dataset = [], []
            for _ in range(ROUNDS):
                traces.append(run(common + ["--out", str(work / "traces")]))
                dataset.append(run(common + ["--dataset", str(work / "d.hdf5"), "--obs", *obs]))
            t, d = statistics.median(traces), statistics.median(dataset)
            size_t = sum(p.stat().st_size for p in (work / "traces").glob("*.csv"))
            size_d = (work / "d.hdf5").stat().st_size
            print(f"{model}: {EPISODES} episodes x {STEPS} policy steps, 2 threads, median of {ROUNDS}: "
                  f"traces {t:.3f} s ({size_t / 1e6:.1f} MB), dataset {d:.3f} s ({size_d / 1e6:.1f} MB): "
                  f"{100 * (d / t - 1):+.1f} % (budget +10 %)")
    finally:
        shutil.rmtree(work, ignore_errors=True)


main()
