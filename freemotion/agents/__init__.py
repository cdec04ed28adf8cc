"""The MLLM agents: keyframe designer, keyframe animator, their prompts, parsers and session.

Importing this package registers the ``builtin`` model backend (the offline planner)::

    from freemotion.agents import generate_keyframes
    run = generate_keyframes("a person walks forward", llm="builtin", out_dir="runs/walk")
    run.poses, run.times_s

See ``docs/agents.md``.
"""

from freemotion.agents import builtin  # noqa: F401  (registers the "builtin" backend)
from freemotion.agents.animator import SubAnimator, extract_command
from freemotion.agents.coordinates import format_joint_coordinates, parse_joint_coordinates
from freemotion.agents.designer import AgentError, KeyframeDesigner
from freemotion.agents.session import (
    ABLATIONS,
    KeyframeRecord,
    KeyframeRun,
    KeyframeSettings,
    SessionError,
    generate_keyframes,
    generate_samples,
)
from freemotion.agents.spec import (
    DesignDone,
    DesignerOutputError,
    KeyframeSpec,
    PelvisMovement,
    PelvisRotation,
    parse_designer_output,
)

__all__ = ["ABLATIONS", "AgentError", "DesignDone", "DesignerOutputError", "KeyframeDesigner",
           "KeyframeRecord", "KeyframeRun", "KeyframeSettings", "KeyframeSpec", "PelvisMovement",
           "PelvisRotation", "SessionError", "SubAnimator", "extract_command",
           "format_joint_coordinates", "generate_keyframes", "generate_samples",
           "parse_designer_output", "parse_joint_coordinates"]
