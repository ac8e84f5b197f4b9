"""Running LIGGGHTS: launch profiles, job directories, process monitoring."""

from .errors import LiggghtsError, LostAtomsError, RunError, RunTimeout, UnstableRunError
from .job import Job, plan_job, run_job, run_scene
from .profiles import MpiProfile, SerialProfile, liggghts_version, profile_for

__all__ = ["Job", "plan_job", "run_job", "run_scene", "SerialProfile", "MpiProfile",
           "profile_for", "liggghts_version", "RunError", "LiggghtsError", "LostAtomsError",
           "UnstableRunError", "RunTimeout"]
