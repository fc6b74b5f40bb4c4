"""Draws docs/grasp-types.png: the Panda holding one box by each of the six grasp types.

    python docs/grasp_types_picture.py [OUT.png]

Each panel is `geometry.render.render_scene` of a 5 x 5 x 12 cm box at (0.45, 0, 0) on the
table with the arm at an IK solution of the grasp type's nominal grasp, cropped to the hand.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from geometry.grasp_types import GRASP_ORDER
from geometry.grasps import nominal_grasp
from geometry.render import render_scene
from geometry.scene import Box, Pose, Scene, Surface
from geometry.world import World

BOX = Box("box", (0.05, 0.05, 0.12), (0.85, 0.2, 0.2, 1.0))
AT = Pose(0.45, 0.0, 0.06, 0.0)


def main(out: Path) -> None:
    scene = Scene(table=Surface("table", (0.0, 0.0, -0.025), (2.0, 2.0, 0.05)), boxes=(BOX,),
                  placements={"box": AT})
    fig = Figure(figsize=(9, 5), dpi=100)
    with World(scene) as world, tempfile.TemporaryDirectory() as tmp:
        for k, g in enumerate(GRASP_ORDER):
            pos, quat = nominal_grasp(BOX, AT, g).hand_pose(AT)
            q = world.robot.ik(pos, quat, np.random.default_rng(0), restarts=16)
            png = render_scene(scene, Path(tmp) / f"{g.value}.png", q, width=960, height=720)
            img = np.asarray(Image.open(png))[300:540, 352:672]
            ax = fig.add_subplot(2, 3, k + 1)
            ax.imshow(img)
            ax.set_title(g.value + ("" if q is not None else " (no IK)"), fontsize=11)
            ax.axis("off")
    fig.suptitle("the six grasp types, each at its nominal grasp (the robot stands at the "
                 "back left; +x points to the front right)", fontsize=10)
    fig.tight_layout()
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
    rgb.quantize(colors=128).save(out, optimize=True)  # a palette keeps the file small


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("grasp-types.png"))
