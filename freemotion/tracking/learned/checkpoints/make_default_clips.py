"""Make the training clips of the default checkpoint (a provenance script, not a module).

Run it with a ``freemotion`` that has both the agents package (builtin planner) and the motion
package (interpolation) on ``PYTHONPATH`` (the tracking package itself never imports ``agents``)::

    PYTHONPATH=CHECKOUT python freemotion/tracking/learned/checkpoints/make_default_clips.py OUT

(for the shipped checkpoint: a copy of the ``agents`` branch at fbba096 with ``freemotion/motion``
of the ``motion`` branch at 056383e.)

It writes one interpolated clip (20 fps) per motion of the builtin planner's catalogue (first
variant, neutral style): keyframe poses from ``PostureBuilder`` (as the builtin planner's
animator places them) interpolated by :func:`freemotion.motion.interpolate.interpolate_keyframes`,
with a standing first keyframe of 0.5 s so every clip starts at rest.
"""

import sys
from pathlib import Path

from freemotion.agents.builtin.catalog import MOTIONS
from freemotion.agents.builtin.posture import PostureBuilder
from freemotion.body.pose import Pose
from freemotion.motion.interpolate import interpolate_keyframes


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    builder = PostureBuilder()
    for m in MOTIONS:
        steps = m.variants[0]
        prev = Pose.standing()
        poses, intervals, heading = [prev], [], 0.0
        for s in steps:
            pose = builder.build(s.posture, prev, heading)
            heading += s.posture.yaw
            poses.append(pose)
            intervals.append(max(float(s.interval_s), 0.1))
            prev = pose
        intervals = [0.5] + intervals[1:] if len(intervals) else intervals
        clip = interpolate_keyframes(poses, intervals, meta={"name": m.name.replace(" ", "_"),
                                                              "source": "builtin catalogue"})
        path = out / f"{clip.meta['name']}.npz"
        clip.save(path)
        print(path, clip.num_frames)


if __name__ == "__main__":
    main(Path(sys.argv[1]))
