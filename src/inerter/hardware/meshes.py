"""The gear meshes' contact law, derived from the hardware: each mesh's stiffness along its
line of action, the reduced mass of its two meshing bodies and its damping (`mesh_modes`).

Both engines take a compliant mesh's spring and damper from here, so that the multibody
model's mesh springs (`inerter.multibody.mjcf`) and the reduced engine's lumped contact
(`inerter.reduced.imperfect`) are the same numbers.
"""

from __future__ import annotations

import dataclasses
import math

from inerter.errors import InputError
from inerter.hardware.description import ClutchKind, FrameKind, Hardware

__all__ = ["MeshMode", "mesh_modes"]


@dataclasses.dataclass(frozen=True)
class MeshMode:
    """One compliant mesh's own vibration, the two meshing bodies on the mesh spring.

    Attributes:
        name: `<chain>_mesh<j>`.
        stiffness: k = c_gamma b [N/m] along the line of action.
        mass: m_e, reduced mass of the driver and driven bodies at the line of action [kg].
        damping: c = 2 zeta_mesh sqrt(k m_e) [N s/m].
    """

    name: str
    stiffness: float
    mass: float
    damping: float

    @property
    def period(self) -> float:
        """2 pi sqrt(m_e / k) [s]."""
        return 2.0 * math.pi * math.sqrt(self.mass / self.stiffness)


def mesh_modes(hardware: Hardware, *, only_backlash: bool = False) -> list[MeshMode]:
    """The compliant meshes' modes, each as if its neighbours were held: the rack mesh
    between the storey (and on a flexible frame the frame with all it carries, their real
    masses) and the driven pinion's body; gear j - pinion j+1 between the two shaft bodies
    (inertia over radius squared). With `only_backlash`, only the meshes with play (those
    that are compliant when the others are rigid). Raises InputError where a meshing body
    has no inertia."""
    modes = []
    for chain in hardware.chains:
        one_way = chain.clutch is ClutchKind.ONE_WAY
        for j, stage in enumerate(chain.stages):
            if only_backlash and stage.backlash == 0.0:
                continue
            name = f"{chain.name}_mesh{j + 1}"
            if j == 0:
                driven = stage.pinion_inertia if one_way else stage.shaft_total_inertia
                driver_inv = 1.0 / hardware.storey.mass
                if hardware.frame.kind is FrameKind.FLEXIBLE:
                    # the pinion's bearings ride on the frame, which the rack mesh shakes too
                    driver_inv += 1.0 / hardware.mass_on_frame
            else:
                previous = chain.stages[j - 1]
                held = previous.shaft_total_inertia - (previous.pinion_inertia if one_way and j == 1 else 0.0)
                driver_inv = previous.gear_radius**2 / held
                driven = stage.shaft_total_inertia
            if driven <= 0.0:
                raise InputError(
                    f"chain '{chain.name}' stage[{j}]: a compliant mesh needs the driven pinion's inertia; "
                    "give pinion_mass > 0 (or use rigid meshes)"
                )
            mass = 1.0 / (driver_inv + stage.pinion_radius**2 / driven)
            k = stage.mesh_stiffness_total
            modes.append(MeshMode(name, k, mass, 2.0 * stage.mesh_damping_ratio * math.sqrt(k * mass)))
    return modes
