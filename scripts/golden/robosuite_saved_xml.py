"""Saves the MJCF that robosuite's environments hand to users, for trying
`mjcontrol adapt` on it by hand (not run by CI; the files name meshes by
absolute paths inside the installed robosuite, so they stay out of the repo).

    python3 -m venv /tmp/rsvenv
    /tmp/rsvenv/bin/pip install robosuite==1.5.2 mujoco
    /tmp/rsvenv/bin/python scripts/golden/robosuite_saved_xml.py --out-dir /tmp/saved
    for f in /tmp/saved/*.xml; do mjcontrol adapt "$f" "${f%.xml}_222.xml"; done

For each robot, two files: `<robot>_sim.xml` is `env.sim.model.get_xml()`
(MuJoCo's own writer, `mj_saveLastXML`, of the compiled model) and
`<robot>_model.xml` is `env.model.get_xml()` (robosuite's assembled MJCF).
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
from compare_robosuite import patch_robosuite_for_mujoco4  # noqa: E402

import robosuite  # noqa: E402

ROBOTS = ["Panda", "PandaOmron", "GR1", "Tiago", "SpotWithArm", "Sawyer", "Baxter"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", required=True)
    parser.add_argument("--robots", nargs="*", default=ROBOTS)
    args = parser.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    # robosuite 1.5.2 on mujoco 4.x: bench/compare_robosuite.py's in-memory fixes.
    patch_robosuite_for_mujoco4()
    for robot in args.robots:
        try:
            env = robosuite.make(
                "Lift" if robot not in ("Baxter",) else "TwoArmLift",
                robots=robot,
                has_renderer=False,
                has_offscreen_renderer=False,
                use_camera_obs=False,
            )
        except Exception as e:  # a robot this robosuite cannot build
            print(f"{robot}: not built: {type(e).__name__}: {e}")
            continue
        for kind, xml in [("sim", env.sim.model.get_xml()), ("model", env.model.get_xml())]:
            path = os.path.join(args.out_dir, f"{robot}_{kind}.xml")
            with open(path, "w") as f:
                f.write(xml)
            print(f"wrote {path}")
        env.close()


if __name__ == "__main__":
    main()
