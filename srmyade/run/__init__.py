"""Run stage: export self-contained YADE run directories and run them (direct shear, UCS)."""
from srmyade.run.dst import resume_dst, run_dst, run_ucs
from srmyade.run.estimate import estimate_run, format_estimate
from srmyade.run.export import export_dst, export_ucs, shear_velocity_from_inertial
from srmyade.run.materials import yade_materials

__all__ = ["export_dst", "export_ucs", "run_dst", "resume_dst", "run_ucs", "estimate_run",
           "format_estimate", "shear_velocity_from_inertial", "yade_materials", "run_yade"]


def __getattr__(name):  # the runner is the lead's module; import it lazily
    if name == "run_yade":
        from srmyade.run.yade_runner import run_yade
        return run_yade
    raise AttributeError(name)
