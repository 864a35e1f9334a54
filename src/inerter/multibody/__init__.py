"""The multibody engine: the real mechanism in MuJoCo.

- `inerter.multibody.logs`: MuJoCo's warnings, caught instead of its log file;
- `inerter.multibody.mjcf`: the MJCF built from the hardware with `mujoco.MjSpec`, and the
  solver settings;
- `inerter.multibody.switching`: how a run switches clutches, pawls and idle generators;
- `inerter.multibody.engine`: the compiled model, its stepping and measurement (`Multibody`);
- `inerter.multibody.model_folders`: the committed model folders (`load_model`);
- `inerter.multibody.part_meshes`: the parts' meshes (trimesh);
- `inerter.multibody.recording`: Rerun recordings of a run.
"""

__all__: list[str] = []  # the modules are the interface
