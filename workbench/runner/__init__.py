"""Running LIGGGHTS: launch profiles, job directories, process monitoring."""

from .errors import LiggghtsError, LostAtomsError, RunError, RunTimeout, UnstableRunError
from .extend import parse_target, run_to_target
from .job import Job, plan_job, run_job, run_scene
from .profiles import MpiProfile, SerialProfile, liggghts_version, profile_for

__all__ = ["Job", "plan_job", "run_job", "run_scene", "parse_target", "run_to_target",
           "SerialProfile", "MpiProfile", "profile_for", "liggghts_version", "RunError",
           "LiggghtsError", "LostAtomsError", "UnstableRunError", "RunTimeout"]
