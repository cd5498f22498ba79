"""Quickstart: robosuite's default arm stack (OSC_POSE, as robosuite's
default_panda.json configures it) on the shipped 7-joint arm, a few policy
steps moving the hand down, one frame rendered and saved as a PNG.

    python python/examples/quickstart.py [OUT.png]
"""

import sys

import numpy as np

import mjcontrol

sim = mjcontrol.MjSim(mjcontrol.asset("arm7.xml"))
sim.reset_to_keyframe("home")
sim.forward()

# robosuite's OSC_POSE settings, on this arm's actuators and flange site.
config = mjcontrol.ControllerConfig.from_path(mjcontrol.asset("configs/arm_osc.json"))
control = config.build_loop(sim)
print(f"action: {control.action_dim} entries: {control.action_names}")

start = sim.site_pos("flange")
down = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])  # full scale: 5 cm per policy step
for _ in range(10):
    control.policy_step(sim, down)
sim.forward()
moved = sim.site_pos("flange") - start
print(f"after {sim.time:.2f} s the hand moved {moved.round(4)} m")

image = sim.render(320, 240)
out = sys.argv[1] if len(sys.argv) > 1 else "quickstart.png"
mjcontrol.write_png(out, image, overwrite=True)
print(f"wrote {out} ({image.shape[1]} x {image.shape[0]})")
