"""Physical constants, and defaults that a light module reads from a heavy one, each defined once."""

__all__ = ["DEFAULT_FPS", "G", "MESH_FILE_TYPES"]

G: float = 9.80665  # standard acceleration of gravity [m/s^2] (3rd CGPM, 1901): "0.5g" in a motion, weights
# Frames per simulated second of a Rerun recording (`inerter.multibody.recording.record`, whose
# module imports Rerun, and `inerter simulate --fps`, whose parser does not) [1/s].
DEFAULT_FPS: float = 60.0
# The CAD file types of the part meshes (`inerter.multibody.part_meshes.export_meshes`, whose module
# imports trimesh, and `inerter meshes --format`), the first the default.
MESH_FILE_TYPES: tuple[str, ...] = ("stl", "glb")
