"""A frame of a BEAR recording drawn from the recording alone: the bodies on
/scene placed by the frames on /tf at one time, the true one in grey and the
estimate's translucent copy, in the simulation's x–y plane (the swing plane).
What the guide shows as "the struck BEAR, estimated vs true", rendered by
test_mcap_picture.py so that it never goes stale.

    .venv/bin/python tests/python/mcap_picture.py RUN.mcap T_S OUT.png
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_protobuf.decoder import DecoderFactory  # noqa: E402


def rotation(q):
    """The 3×3 matrix of a foxglove Quaternion."""
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def read(path, t_ns):
    """The scene in force at `t_ns` and the frame tree of the /tf message at
    it: (entities, {child: (parent, R, p)})."""
    scene, frames = None, None
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, proto in reader.iter_decoded_messages(topics=["/scene", "/tf"], ending_at=t_ns):
            if channel.topic == "/scene":
                scene = list(proto.entities)
            elif message.log_time == t_ns:
                frames = {
                    x.child_frame_id: (x.parent_frame_id, rotation(x.rotation), np.array([x.translation.x, x.translation.y, x.translation.z]))
                    for x in proto.transforms
                }
    if scene is None or frames is None:
        raise ValueError(f"{path}: no scene or no frames at {t_ns} ns")
    return scene, frames


def in_sim(frames, frame):
    """`frame`'s pose in `sim`: (R, p) with x_sim = R·x + p."""
    R, p = np.eye(3), np.zeros(3)
    while frame != "sim":
        parent, r, t = frames[frame]
        R, p = r @ R, r @ p + t
        frame = parent
    return R, p


def shapes(path, t_s):
    """Every entity at `t_s` as (id, kind, centre in sim, R in sim, size,
    rgba), the estimate's and the truth's alike."""
    scene, frames = read(path, round(t_s * 1e9))
    out = []
    for e in scene:
        R, p = in_sim(frames, e.frame_id)
        for kind, prims in (("cube", e.cubes), ("sphere", e.spheres), ("cylinder", e.cylinders)):
            for prim in prims:
                o = prim.pose.position
                centre = R @ np.array([o.x, o.y, o.z]) + p
                size = np.array([prim.size.x, prim.size.y, prim.size.z])
                c = prim.color
                out.append((e.id, kind, centre, R @ rotation(prim.pose.orientation), size, (c.r, c.g, c.b, c.a)))
    return out


def outline(kind, centre, R, size):
    """The shape's outline in the x–y plane: a box's and a cylinder's as the
    rectangle of their cross-section (a cylinder along its z), a ball's as a
    circle (None: drawn as a Circle)."""
    if kind == "sphere":
        return None
    hx, hy, hz = size / 2
    corners = [(-hx, -hy, 0), (hx, -hy, 0), (hx, hy, 0), (-hx, hy, 0)]
    if kind == "cylinder":
        corners = [(-hx, 0, -hz), (hx, 0, -hz), (hx, 0, hz), (-hx, 0, hz)]
    return [(R @ np.array(c) + centre)[:2] for c in corners]


def render(path, t_s, out, title=None):
    """Draws the recording at `t_s` into `out` (PNG) and returns the
    shapes drawn."""
    drawn = shapes(path, t_s)
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    for _, kind, centre, R, size, rgba in sorted(drawn, key=lambda s: s[5][3], reverse=True):
        edge = tuple(0.6 * c for c in rgba[:3])
        if kind == "sphere":
            ax.add_patch(Circle(centre[:2], size[0] / 2, facecolor=rgba, edgecolor=edge))
        else:
            ax.add_patch(Polygon(outline(kind, centre, R, size), closed=True, facecolor=rgba, edgecolor=edge))
    # Framed on the robot: a striking ball that flew off is left outside.
    xs = [c[2][0] for c in drawn if not c[0].startswith("striker/")]
    ax.set_xlim(min(xs) - 0.8, max(xs) + 0.8)
    ax.set_ylim(-0.4, 1.4)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("height (m)")
    ax.set_title(title or f"{path} at {t_s} s: true (grey) and estimated (orange)")
    fig.tight_layout()
    fig.savefig(out, metadata={"Software": None})
    plt.close(fig)
    return drawn


if __name__ == "__main__":
    render(sys.argv[1], float(sys.argv[2]), sys.argv[3])
