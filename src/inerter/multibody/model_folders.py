"""The committed models as data, one folder per device (the way MuJoCo Menagerie keeps them).

A model folder `models/<name>/` holds

- `<name>.toml`: the hardware file, written by `inerter design` (the command is its first line);
- `<name>.xml`: the MJCF that `inerter build` generates from it (again, the command is its
  first line), and possibly variants of it (`fig4-single-meshes.xml`: the same model with
  mesh visuals);
- `scene.xml`: a hand-written viewer scene that includes the MJCF and adds a light, a
  floor, a sky, a camera and a keyframe;
- `README.md`: the device, where its numbers come from, and what the XML leaves out.

The XML is the multibody model MuJoCo steps, but not everything the engine does with it.
During a run `inerter.multibody.engine.Multibody` switches, between chunks of `mujoco.rollout` or
(with clutch locks) between the steps of its own loop:

- idle generators (chains with `generator = "idle"`): the damping of the chain's shaft
  hinges (`dof_damping` [N m s/rad]) is the hardware's `generator_damping` while the
  generator is on and 0 while it is off, by `IdleRule` (by default on while the storey
  moves against the chain's sense). The XML holds them off (undamped hinges).
- ratchet pawls (one-way chains with `ratchet_teeth`): the clutch actuator's rate
  (`actuator_biasprm[2]`, -b [N m s/rad]) is b while the pawl sits on a tooth and 0 while
  it clicks over the teeth. The XML holds every pawl seated.
- clutch locks (one-way chains without `ratchet_teeth`, `ClutchModel.LOCK`, the default):
  the joint equality `<chain>_clutch`, theta_pinion = theta_1 + offset, is switched off
  (`data.eq_active`) when the torque it transmits in the chain's sense turns negative, and
  on again when the free pinion catches up, its offset (`eq_data[e, 0]` [rad]) rewritten to
  the shafts' relative angle and the velocities projected onto the locked motion. The XML
  holds every lock on, at offset 0.

It also drives the shaker (`ctrl[0]` = the ground acceleration [m/s^2]) and measures the
outputs. `load_model(folder)` gives that engine object for a folder, with its switching
attached; `model_folders(root)` lists the folders under a `models/` root.
"""

from __future__ import annotations

import os
import pathlib

from inerter.errors import InputError
from inerter.hardware.files import load_hardware
from inerter.multibody.mjcf import GearMesh, Idealisation, SolverSettings, choose_settings
from inerter.multibody.engine import IdleRule, Multibody

__all__ = ["load_model", "model_folders"]


def _hardware_file(folder: pathlib.Path) -> pathlib.Path:
    """The one hardware file (*.toml) of a model folder; InputError otherwise."""
    if not folder.is_dir():
        raise InputError(f"{folder}: not a folder; expected a model folder holding one hardware file (*.toml)")
    found = sorted(folder.glob("*.toml"))
    if len(found) != 1:
        what = "none" if not found else f"{len(found)} ({', '.join(p.name for p in found)})"
        raise InputError(f"{folder}: a model folder must hold exactly one hardware file (*.toml); found {what}")
    return found[0]


def model_folders(root: str | os.PathLike) -> list[pathlib.Path]:
    """The model folders under `root` (e.g. the repository's `models/`): its subfolders
    that hold a hardware file (*.toml), sorted by name.

    Raises:
        InputError: `root` is not a folder.
    """
    root = pathlib.Path(root)
    if not root.is_dir():
        raise InputError(f"{root}: not a folder; expected the folder of model folders (e.g. models/)")
    return sorted(p for p in root.iterdir() if p.is_dir() and any(p.glob("*.toml")))


def load_model(
    folder: str | os.PathLike,
    *,
    idealisation: Idealisation = Idealisation.HARDWARE,
    idle_rule: IdleRule = IdleRule.DIRECTION,
    gear_mesh: GearMesh = GearMesh.RIGID,
    max_step: float | None = None,
    settings: SolverSettings | None = None,
) -> Multibody:
    """The multibody engine of a model folder, with the switching the XML leaves out attached.

    The model is compiled from the folder's hardware file (as `simulate_mujoco` does), not
    read from its XML: the XML stores 6 significant digits, and holds idle generators off,
    ratchet pawls seated and clutch locks on. The returned `Multibody` switches all three
    during its runs
    (`Multibody.simulate`, `Multibody.step`), as described in the module docstring; with the
    defaults, `load_model(folder).simulate(motion, ...)` equals
    `simulate_mujoco(hardware, motion, ...)` for motions with `max_step` >= 5 times the
    default timestep, and for any motion when `max_step=motion.max_step` is passed.

    Args:
        folder: a model folder holding exactly one hardware file (*.toml).
        idealisation: HARDWARE (real masses, the XML's) or PAPER (massless frame and shaft
            translation, the reduced models' physics).
        idle_rule: when `idle` generators are switched on (`IdleRule`).
        gear_mesh: RIGID (equality constraints, the XML's) or COMPLIANT (mesh springs).
        max_step: the ground motion's own step [s]; the timestep is at most a fifth of it
            (`choose_settings`). None: the hardware's default timestep.
        settings: solver settings, instead of `choose_settings(hardware, max_step=...,
            gear_mesh=...)`; not together with `max_step`.

    Returns:
        The `Multibody` of the folder's hardware: `.model` is the compiled MjModel,
        `.hardware` the description, `.idle_generators`, `.ratchets` and `.locks` what it
        switches.

    Raises:
        InputError: the folder does not hold exactly one hardware file, the file is
            invalid, or both `max_step` and `settings` are given.
    """
    path = _hardware_file(pathlib.Path(folder))
    hardware = load_hardware(path)
    if settings is None:
        settings = choose_settings(hardware, max_step=max_step, gear_mesh=gear_mesh)
    elif max_step is not None:
        raise InputError(f"max_step = {max_step!r} with settings: give one of them (settings fix the timestep)")
    return Multibody.build(hardware, settings, idealisation, idle_rule, gear_mesh)
