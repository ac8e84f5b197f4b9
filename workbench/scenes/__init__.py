"""Scene files: schema, validation, presets and overrides."""

from .load import Scene, list_presets, load_scene, parse_override, scene_from_mapping
from .validate import Problem, SceneError

__all__ = ["Scene", "SceneError", "Problem", "list_presets", "load_scene", "parse_override",
           "scene_from_mapping"]
