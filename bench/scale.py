#!/usr/bin/env python3
"""How cost grows on robosuite's PandaOmron Lift scene (issue 32's budgets), with the model's own
arena (<size njmax="5000" nconmax="5000"/>) and the fitted one (--arena fit).

Writes the scene (robosuite's `env.model.get_xml()` with a keyframe of the reset state, as
bench/compare_robosuite.py does) and POLICY_STEPS-row actions files, then measures, each a fresh
process:
  1. Batch of N environments (examples/scale_envs.rs), N in 1, 2, 8, 32, 64, both arenas:
     resident memory after the build and after STEPS policy steps, policy steps per second, on all
     cores. An own-arena run whose predicted memory exceeds half of MemAvailable is skipped.
  2. `mjcontrol rollout` of 32 episodes of 100 policy steps on 1 and on 2 threads, whole runs
     (start-up included), both arenas, warm model cache.
  3. Start-up: `mjcontrol replay` of a 1-row actions file, cold (MJCONTROL_MODEL_CACHE=off) and
     with a warm cache.
  4. A 1,000-episode rollout (2 threads, fitted arena): wall time and peak memory.
Needs python with robosuite 1.5.2 (e.g. /work/rs3/bin/python) and the release build
(`cargo build --release --bin mjcontrol --example scale_envs`). Prints markdown tables.

    python bench/scale.py [--quick] [--only=startup,batch,rollout,many]
"""

import json
import os
import resource
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "bench"))
MJCONTROL = os.path.join(REPO, "target", "release", "mjcontrol")
SCALE_ENVS = os.path.join(REPO, "target", "release", "examples", "scale_envs")
KEYFRAME = "robosuite_reset"
POLICY_STEPS = 100


def mem_available_mb():
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) / 1024
    return 0.0


def run(args, env=None):
    """Wall time, peak resident MB (of the child, from wait4) and stdout of one process."""
    start = time.perf_counter()
    child = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    out, err = child.communicate()
    wall = time.perf_counter() - start
    if child.returncode != 0:
        sys.exit(f"{' '.join(args)}: exit {child.returncode}: {err.decode()}")
    return wall, out.decode()


def peak_of(args, env=None):
    """Wall time, peak resident MB (VmHWM, through /usr/bin/time: wait4's ru_maxrss would count the
    forked Python before the exec) and CPU seconds (user + system) of one process."""
    with tempfile.NamedTemporaryFile("r") as report:
        start = time.perf_counter()
        child = subprocess.Popen(["/usr/bin/time", "-f", "%M %U %S", "-o", report.name, *args],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
        _, err = child.communicate()
        wall = time.perf_counter() - start
        if child.returncode != 0:
            sys.exit(f"{' '.join(args)}: {err.decode()}")
        kb, user, system = report.read().split()[-3:]
    return wall, int(kb) / 1024, float(user) + float(system)


def main():
    quick = "--quick" in sys.argv
    only = [a.split("=", 1)[1].split(",") for a in sys.argv if a.startswith("--only=")]
    wanted = (lambda part: part in only[0]) if only else (lambda part: True)
    import compare_robosuite as cr
    import mujoco

    if int(mujoco.__version__.split(".")[0]) >= 4:
        cr.patch_robosuite_for_mujoco4()
    env = cr.pandaomron_env()
    config = cr.pandaomron_config()
    with tempfile.TemporaryDirectory() as tmp:
        scene = os.path.join(tmp, "pandaomron_lift.xml")
        cr.write_scene(env, scene)
        episodes = 1000
        many = os.path.join(tmp, "episodes")
        os.mkdir(many)
        for e in range(episodes):
            rows = [cr.pandaomron_actions(k) for k in range(e * POLICY_STEPS, (e + 1) * POLICY_STEPS)]
            cr.write_actions(os.path.join(many, f"ep{e:04}.csv"), rows)
        thirty_two = os.path.join(tmp, "episodes32")
        os.mkdir(thirty_two)
        for e in range(32):
            os.link(os.path.join(many, f"ep{e:04}.csv"), os.path.join(thirty_two, f"ep{e:04}.csv"))
        one = os.path.join(tmp, "one.csv")
        cr.write_actions(one, [cr.pandaomron_actions(0)])
        first = os.path.join(many, "ep0000.csv")
        cache = dict(os.environ, MJCONTROL_MODEL_CACHE=os.path.join(tmp, "cache"))
        nocache = dict(os.environ, MJCONTROL_MODEL_CACHE="off")
        common = ["--model", scene, "--config", config, "--keyframe", KEYFRAME]

        # 3. Start-up (first, so that the cache is cold once; it also warms the cache).
        replay = [MJCONTROL, "replay", *common, "--actions", one, "--force"]
        print("## Start-up: `replay` of one policy step\n")
        print("| cache | arena | wall s | CPU s | peak MB |\n|---|---|---|---|---|")
        for label, environ in (("off", nocache), ("cold (compiles, stores)", cache), ("warm", cache),
                               ("warm", cache)):
            for arena in ("model", "njmax=200,nconmax=50,nstack=1048576"):
                trace = os.path.join(tmp, "one-trace.csv")
                wall, peak, cpu = peak_of(replay + ["--trace", trace, "--arena", arena], environ)
                print(f"| {label} | {arena} | {wall:.2f} | {cpu:.2f} | {peak:.0f} |")
                if label.startswith("cold"):
                    label = "warm"
        print()

        # 1. Batch of N environments.
        steps = 20 if quick else 100
        batch_sizes = (1, 2, 8, 32, 64) if wanted("batch") else ()
        if batch_sizes:
            print(f"## Batch of N environments ({steps} policy steps each, all cores)\n")
            print("| N | arena | arena sizes | build s | RSS after build MB | RSS after steps MB | "
                  "peak MB | policy steps/s |\n|---|---|---|---|---|---|---|---|")
        per_env_own = 300.0
        for n in batch_sizes:
            for arena in ("model", "fit"):
                if arena == "model" and n * per_env_own > 0.5 * mem_available_mb():
                    print(f"| {n} | model | (skipped: about {n * per_env_own / 1024:.1f} GB, "
                          f"beyond half of this machine's free memory) | | | | | |")
                    continue
                _, out = run([SCALE_ENVS, scene, config, KEYFRAME, first, str(n), arena, str(steps)], cache)
                r = json.loads(out)
                print(f"| {n} | {arena} | {r['arena']} | {r['build_s']:.2f} | {r['rss_built_mb']:.0f} | "
                      f"{r['rss_mb']:.0f} | {r['hwm_mb']:.0f} | {r['steps_per_s']:.0f} |")
        print()

        # 2. 32 episodes on 1 and 2 threads.
        if wanted("rollout"):
            print("## Rollout of 32 episodes of 100 policy steps (whole runs, warm cache)\n")
            print("| arena | 1 thread s | 2 threads s | speed-up | CPU s, 1 / 2 threads | peak MB, 1 / 2 threads |\n"
                  "|---|---|---|---|---|---|")
        for arena in ("model", "fit") if wanted("rollout") else ():
            walls, peaks, cpus = {}, {}, {}
            for threads in (1, 2):
                out = os.path.join(tmp, f"out32-{arena}-{threads}")
                args = [MJCONTROL, "rollout", *common, "--actions", thirty_two, "--out", out,
                        "--threads", str(threads), "--arena", arena]
                walls[threads], peaks[threads], cpus[threads] = peak_of(args, cache)
            print(f"| {arena} | {walls[1]:.2f} | {walls[2]:.2f} | {walls[1] / walls[2]:.2f}x | "
                  f"{cpus[1]:.2f} / {cpus[2]:.2f} | {peaks[1]:.0f} / {peaks[2]:.0f} |")
        print()

        # 4. 1,000 episodes.
        if not quick and wanted("many"):
            out = os.path.join(tmp, "out1000")
            args = [MJCONTROL, "rollout", *common, "--actions", many, "--out", out, "--threads", "2",
                    "--arena", "fit"]
            wall, peak, _ = peak_of(args, cache)
            print(f"## 1,000 episodes of 100 policy steps, 2 threads, --arena fit: {wall:.1f} s, "
                  f"peak {peak:.0f} MB\n")
            subprocess.run([MJCONTROL, "gather", out, "--actions", many], check=True)


if __name__ == "__main__":
    main()
