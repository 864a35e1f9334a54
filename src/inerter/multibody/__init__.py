"""The multibody engine: the real mechanism in MuJoCo.

In the order data flows:

- `inerter.multibody.logs`: MuJoCo's warnings, caught instead of its log file;
- `inerter.multibody.mjcf`: the MJCF built from the hardware with `mujoco.MjSpec`, and the
  solver settings;
- `inerter.multibody.switching`: what a run switches (idle generators, ratchet pawls,
  clutch locks), indexed once, and the runs without clutch locks;
- `inerter.multibody.locks`: the clutch locks' decisions and the runs with them;
- `inerter.multibody.engine`: the compiled model, its stepping and measurement (`Multibody`);
- `inerter.multibody.model_folders`: the committed model folders (`load_model`);
- `inerter.multibody.part_meshes`: the parts' meshes (trimesh);
- `inerter.multibody.recording`: Rerun recordings of a run.
"""

__all__: list[str] = []  # the modules are the interface
