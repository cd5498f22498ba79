#!/usr/bin/env python3
"""One frame of robosuite 1.5.2's own offscreen render next to mjcontrol's, of the same scene and state.

robosuite's side: `robosuite.make("Lift", robots="Panda")` with an offscreen renderer (MUJOCO_GL=egl),
reset with a fixed seed, then `env.sim.render(W, H, camera_name=CAMERA)`: robosuite's own
`MjRenderContextOffscreen`, with the visibility its environment sets (`vopt.geomgroup[0] = 0`,
`geomgroup[1] = 1` for the default render_collision_mesh=False, render_visual_mesh=True) and the sites it
hides at reset (`visualize` with every setting off negates the alpha of each site of its robots,
grippers and objects).

mjcontrol's side: the scene robosuite built, `env.model.get_xml()` (robosuite's MJCF, meshes by absolute
path), run through `mjcontrol adapt` for MuJoCo 2.2.2, and the state, `env.sim.data.qpos` after the
reset, as a one-row trace; then `mjcontrol render --camera CAMERA` with its defaults (robosuite's groups
for a model with geoms in group 1) and once more with MuJoCo's default groups (`--geom-groups 0,1,2
--site-groups 0,1,2`, what mjcontrol drew before) for contrast. robosuite's frame is also drawn a second
time with its textures marked linear, as MuJoCo 2.2.2 reads every texture (MuJoCo 3.2+ takes some, such as
Lift's floor PNG, for sRGB and converts their texels to linear values), to show what is left once that is
taken out.

Prints and writes (to --out-dir, default /tmp/mjcontrol-robosuite-render) the three PNGs, a difference
image (4x), and the numbers: PSNR over RGB, mean absolute difference (0-255), the share of pixels that
differ by more than 16 in some channel (and their bounding box), over the whole frame, over the floor and
walls (robosuite's segmentation render says which pixels) and over the rest (robot, table, cube).

Two fixes so that robosuite 1.5.2 runs on mujoco 4.x, as in the other golden scripts: the joint
addresses robosuite's Robot takes from `get_joint_qpos_addr` / `get_joint_qvel_addr` (which assert on
the joint type under mujoco 4.x) compare the type as an int; `Controller.update()`'s `mj_fullM` call
takes mujoco 4.x's argument order.

Not run by CI; see scripts/golden/README.md. Needs a release build (`cargo build --release`) or
--mjcontrol PATH.

Usage:  MUJOCO_GL=egl python scripts/golden/robosuite_render.py [--out-dir DIR] [--width W] [--height H]
"""

import argparse
import os
import subprocess
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

import robosuite  # noqa: E402
import robosuite.controllers.parts.controller as controller_module  # noqa: E402
from robosuite.utils import binding_utils  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CAMERA = "frontview"
SEED = 0
DIFF_LEVEL = 16  # a pixel "differs" when some channel is more than this apart (of 255)


def _joint_addr(self, name, adr_field, sizes):
    """robosuite 1.5.2's get_joint_qpos_addr / get_joint_qvel_addr with the joint type compared as
    an int (under mujoco 4.x the enum comparison of its assertion fails)."""
    joint_id = self.joint_name2id(name)
    joint_type = int(self.jnt_type[joint_id])
    addr = int(getattr(self, adr_field)[joint_id])
    ndim = sizes.get(joint_type, 1)
    return addr if ndim == 1 else (addr, addr + ndim)


binding_utils.MjModel.get_joint_qpos_addr = lambda self, name: _joint_addr(
    self, name, "jnt_qposadr", {int(mujoco.mjtJoint.mjJNT_FREE): 7, int(mujoco.mjtJoint.mjJNT_BALL): 4}
)
binding_utils.MjModel.get_joint_qvel_addr = lambda self, name: _joint_addr(
    self, name, "jnt_dofadr", {int(mujoco.mjtJoint.mjJNT_FREE): 6, int(mujoco.mjtJoint.mjJNT_BALL): 3}
)


def _update_for_mujoco_4(self, force=False):
    """robosuite 1.5.2's Controller.update(), unchanged but for its one mj_fullM call (mujoco 4.x has
    no MjData.qM and takes mj_fullM(m, d, dst))."""
    if self.new_update or force:
        if not (self.lite_physics and not force):
            self.sim.forward()
        if self.ref_name is not None:
            self.update_reference_data()
        self.joint_pos = np.array(self.sim.data.qpos[self.qpos_index])
        self.joint_vel = np.array(self.sim.data.qvel[self.qvel_index])
        nv = self.sim.model.nv
        mass_matrix = np.ndarray(shape=(nv, nv), dtype=np.float64, order="C")
        mujoco.mj_fullM(self.sim.model._model, self.sim.data._data, mass_matrix)
        self.mass_matrix = mass_matrix[self.qvel_index, :][:, self.qvel_index]
        self.new_update = False


controller_module.Controller.update = _update_for_mujoco_4


def robosuite_frame(width, height):
    """robosuite's frame, its scene's XML and the state drawn."""
    env = robosuite.make(
        "Lift",
        robots="Panda",
        has_renderer=False,
        has_offscreen_renderer=True,
        use_camera_obs=False,
        seed=SEED,
    )
    env.reset()
    # Rows come bottom-up from mjr_readPixels (robosuite flips its camera observations itself).
    rgb = env.sim.render(width, height, camera_name=CAMERA)[::-1]
    return np.ascontiguousarray(rgb), env.model.get_xml(), env.sim.data.qpos.copy(), env


def robosuite_frame_linear_textures(env, width, height):
    """robosuite's frame again, its textures' pixels read as MuJoCo 2.2.2 reads them: MuJoCo 3.2+
    takes some textures for sRGB (`tex_colorspace`, e.g. Lift's floor PNG) and converts their texels
    to linear values when it uploads them; 2.2.2 uses the file's values as they are. Each texture is
    marked linear in robosuite's model and uploaded again to its render context."""
    model = env.sim.model._model
    model.tex_colorspace[:] = int(mujoco.mjtColorSpace.mjCOLORSPACE_LINEAR)
    for tex in range(model.ntex):
        env.sim._render_context_offscreen.upload_texture(tex)
    rgb = env.sim.render(width, height, camera_name=CAMERA)[::-1]
    return np.ascontiguousarray(rgb)


def arena_mask(env, width, height):
    """Where robosuite's frame shows the floor or a wall (robosuite's segmentation render: each
    pixel's object type and id)."""
    seg = env.sim.render(width, height, camera_name=CAMERA, segmentation=True)[::-1]
    model = env.sim.model._model
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(model.ngeom)]
    arena = np.zeros((height, width), dtype=bool)
    geom = seg[:, :, 0] == int(mujoco.mjtObj.mjOBJ_GEOM)
    for g, name in enumerate(names):
        if name == "floor" or name.startswith("wall"):
            arena |= geom & (seg[:, :, 1] == g)
    return arena


def write_trace(path, qpos, nv, nu):
    """A one-row mjcontrol trace (policy_step,substep,time,qpos_*,qvel_*,ctrl_*) holding qpos."""
    header = ["policy_step", "substep", "time"]
    header += [f"qpos_{i}" for i in range(len(qpos))]
    header += [f"qvel_{i}" for i in range(nv)] + [f"ctrl_{i}" for i in range(nu)]
    row = ["0", "0", "0"] + [repr(float(v)) for v in qpos] + ["0"] * (nv + nu)
    with open(path, "w") as f:
        f.write(",".join(header) + "\n" + ",".join(row) + "\n")


def run(cmd):
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{out.stdout}{out.stderr}")
    return out.stdout


def compare(a, b, mask=None):
    """PSNR (dB), mean absolute difference, share of differing pixels and their bounding box, over
    the pixels of `mask` (all when None)."""
    d = np.abs(a.astype(np.int32) - b.astype(np.int32))
    mask = np.ones(d.shape[:2], dtype=bool) if mask is None else mask
    picked = d[mask]
    mse = float(np.mean(picked.astype(np.float64) ** 2))
    psnr = float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)
    differs = (d.max(axis=2) > DIFF_LEVEL) & mask
    ys, xs = np.nonzero(differs)
    box = None if len(xs) == 0 else (int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max()))
    share = float(differs.sum() / mask.sum())
    return {"psnr": psnr, "mad": float(picked.mean()), "differing": share, "box": box, "diff": d}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default="/tmp/mjcontrol-robosuite-render")
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--height", type=int, default=384)
    ap.add_argument("--mjcontrol", default=os.path.join(REPO, "target", "release", "mjcontrol"))
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    path = lambda name: os.path.join(args.out_dir, name)  # noqa: E731

    rs, xml, qpos, env = robosuite_frame(args.width, args.height)
    Image.fromarray(rs).save(path("robosuite.png"))
    with open(path("lift.xml"), "w") as f:
        f.write(xml)
    m = env.sim.model._model
    write_trace(path("state.csv"), qpos, m.nv, m.nu)

    print(run([args.mjcontrol, "adapt", path("lift.xml"), path("lift_222.xml"), "--force"]).strip())
    frames = {}
    for name, extra in [
        ("mjcontrol", []),
        ("mjcontrol_mujoco_groups", ["--geom-groups", "0,1,2", "--site-groups", "0,1,2"]),
    ]:
        out = path(f"{name}.png")
        cmd = [args.mjcontrol, "render", "--model", path("lift_222.xml"), "--trace", path("state.csv")]
        cmd += ["--out", out, "--camera", CAMERA, "--width", str(args.width), "--height", str(args.height)]
        run(cmd + extra + ["--force"])
        frames[name] = np.asarray(Image.open(out).convert("RGB"))

    arena = arena_mask(env, args.width, args.height)
    rs_linear = robosuite_frame_linear_textures(env, args.width, args.height)
    Image.fromarray(rs_linear).save(path("robosuite_linear_textures.png"))

    print(f"robosuite {robosuite.__version__} (mujoco {mujoco.__version__}), Lift + Panda, seed {SEED}, "
          f"camera {CAMERA}, {args.width}x{args.height}")
    for ref_name, ref, name in [
        ("robosuite", rs, "mjcontrol"),
        ("robosuite", rs, "mjcontrol_mujoco_groups"),
        ("robosuite_linear_textures", rs_linear, "mjcontrol"),
    ]:
        for where, mask in [("whole frame", None), ("floor and walls", arena), ("the rest", ~arena)]:
            c = compare(ref, frames[name], mask)
            print(f"{ref_name} vs {name}, {where}: PSNR {c['psnr']:.2f} dB, mean abs diff "
                  f"{c['mad']:.2f}/255, {100 * c['differing']:.2f} % of its pixels differ by more than "
                  f"{DIFF_LEVEL} (bounding box x0,y0,x1,y1 = {c['box']})")
        diff = np.clip(c["diff"] * 4, 0, 255).astype(np.uint8)
        Image.fromarray(diff).save(path(f"diff_{ref_name}_{name}.png"))
    print(f"written to {args.out_dir}")


if __name__ == "__main__":
    main()
