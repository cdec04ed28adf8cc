"""The offline procedural planner behind the ``builtin`` model spec (see :mod:`.planner`)."""

from freemotion.agents.builtin.catalog import (
           MOTIONS,
           STYLES,
           CatalogueError,
           catalogue_text,
           recognise,
)
from freemotion.agents.builtin.planner import BuiltinPlanner, builtin_factory
from freemotion.llm import register_backend

register_backend("builtin", builtin_factory, usage="builtin")

__all__ = ["BuiltinPlanner", "CatalogueError", "MOTIONS", "STYLES", "catalogue_text",
           "recognise"]
