"""Pictures of a test: re-run it recording poses, render with pybullet's
TinyRenderer (software, headless) and write a GIF plus its last frame.

The simulation is deterministic, so the re-run is the test that was judged.
Rendering uses a separate engine client holding only visual boxes; colours
are the project palette (dissect.render.draw.piece_color). +z is up; the camera
looks at the assembly from azimuth 35 deg, 25 deg above the horizon.
"""

from __future__ import annotations

import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .model import FormModel
from .scenarios import TestSpec, corners, run
from .world import quat_from_matrix


@contextmanager
def quiet():
    """Silence the C library: pybullet prints its build time on stderr and
    URDF warnings on stdout (which would corrupt `--json` output)."""

    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


_PB = []


def pybullet():
    """The pybullet module, imported once (quietly)."""
    if not _PB:
        with quiet():
            import pybullet as pb
        _PB.append(pb)
    return _PB[0]


SIZE = (400, 300)  # per view
YAWS = (35, 215)  # two views from opposite sides: a piece can slide out of either


def _visual_urdf(boxes_mm, centre_mm, rgba, name) -> str:
    vis = []
    for lo, hi in boxes_mm:
        c = (lo + hi) / 2 - centre_mm
        s = hi - lo
        vis.append(
            f'<visual><origin xyz="{c[0]:.6g} {c[1]:.6g} {c[2]:.6g}"/>'
            f'<geometry><box size="{s[0]:.6g} {s[1]:.6g} {s[2]:.6g}"/></geometry>'
            f'<material name="m{name}"><color rgba="{rgba[0]:.4g} {rgba[1]:.4g} {rgba[2]:.4g} 1"/></material>'
            f"</visual>"
        )
    inertial = (
        '<inertial><origin xyz="0 0 0"/><mass value="0"/>'
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>'
    )
    return "\n".join(
        [
            '<?xml version="1.0"?>',
            f'<robot name="{name}">',
            f'<link name="{name}">',
            inertial,
            *vis,
            "</link>",
            "</robot>",
            "",
        ]
    )


def render_frames(model: FormModel, spec: TestSpec, frames: list, caption: str = "") -> list:
    """PIL images of recorded frames (poses: pid -> (R, t_mm))."""
    from PIL import Image, ImageDraw, ImageFont

    from dissect.render.draw import font_path, piece_color

    pb = pybullet()
    c = pb.connect(pb.DIRECT)
    tmp = tempfile.mkdtemp(prefix="dissect-render-")
    v = model.voxel_mm
    try:
        ids = {}
        for b in model.bodies:
            boxes = [(lo * v, hi * v) for lo, hi in b.boxes]
            rgba = [x / 255 for x in piece_color(b.pid)]
            path = os.path.join(tmp, f"v{b.pid}.urdf")
            Path(path).write_text(_visual_urdf(boxes, np.zeros(3), rgba, f"piece{b.pid}"))
            with quiet():
                ids[b.pid] = pb.loadURDF(path, useFixedBase=True, physicsClientId=c)
        ext = (corners(model).max(0) - corners(model).min(0)) * v
        span = float(np.linalg.norm(ext))
        ground = (
            "table"
            if spec.kind in ("shake-table", "tilt-table")
            else ("floor" if spec.kind.startswith("drop") else None)
        )
        gid = None
        if ground:
            g = 4 * span
            path = os.path.join(tmp, "ground.urdf")
            rgba = (0.55, 0.45, 0.35) if ground == "table" else (0.82, 0.82, 0.85)
            Path(path).write_text(
                _visual_urdf(
                    [(np.array([-g, -g, -4.0]), np.array([g, g, 0.0]))], np.zeros(3), rgba, "ground"
                )
            )
            with quiet():
                gid = pb.loadURDF(path, useFixedBase=True, physicsClientId=c)
        proj = pb.computeProjectionMatrixFOV(
            fov=35,
            aspect=SIZE[0] / SIZE[1],
            nearVal=span * 0.2,
            farVal=span * 20,
            physicsClientId=c,
        )
        try:
            font = ImageFont.truetype(font_path(), 14)
        except Exception:  # no font file: PIL's default bitmap font
            font = ImageFont.load_default()
        images = []
        for fr in frames:
            centre = np.zeros(3)
            for b in model.bodies:
                R, t = fr["poses"][b.pid]
                pb.resetBasePositionAndOrientation(
                    ids[b.pid], t.tolist(), quat_from_matrix(R), physicsClientId=c
                )
                centre += R @ (b.mass.centroid * v) + t
            centre /= len(model.bodies)
            if gid is not None and fr.get("extra") is not None:  # the moving table
                pos, _ = fr["extra"]
                pb.resetBasePositionAndOrientation(
                    gid, [pos[0], pos[1], pos[2] + 10.0], [0, 0, 0, 1], physicsClientId=c
                )
            img = Image.new("RGB", (SIZE[0] * len(YAWS), SIZE[1]))
            for k, yaw in enumerate(YAWS):
                view = pb.computeViewMatrixFromYawPitchRoll(
                    cameraTargetPosition=centre.tolist(),
                    distance=span * 2.2,
                    yaw=yaw,
                    pitch=-25,
                    roll=0,
                    upAxisIndex=2,
                    physicsClientId=c,
                )
                w, h, rgb, _, _ = pb.getCameraImage(
                    SIZE[0], SIZE[1], view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=c
                )
                img.paste(
                    Image.fromarray(np.reshape(np.asarray(rgb, np.uint8), (h, w, 4))[:, :, :3]),
                    (k * SIZE[0], 0),
                )
            draw = ImageDraw.Draw(img)
            draw.text(
                (8, 6),
                f"{model.name}  {spec.name}  t = {fr['t']:.2f} s",
                fill=(20, 20, 20),
                font=font,
            )
            if caption and fr is frames[-1]:
                draw.text((8, SIZE[1] - 22), caption, fill=(150, 20, 20), font=font)
            images.append(img)
        return images
    finally:
        pb.disconnect(physicsClientId=c)
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)


def write_worst(out_dir: Path, model: FormModel, spec: TestSpec, caption: str = "") -> dict:
    """Re-run `spec` with recording; write worst.gif and worst_final.png."""
    out = run(model, spec, record=True)
    images = render_frames(model, spec, out.frames, caption)
    out_dir.mkdir(parents=True, exist_ok=True)
    gif = out_dir / "worst.gif"
    png = out_dir / "worst_final.png"
    from .scenarios import FRAME_DT_S

    images[0].save(
        gif,
        save_all=True,
        append_images=images[1:],
        duration=int(FRAME_DT_S * 1000),
        loop=0,
        optimize=False,
    )
    images[-1].save(png)
    return {
        "form": model.name,
        "test": spec.name,
        "gif": gif.name,
        "final_png": png.name,
        "frames": len(images),
    }
