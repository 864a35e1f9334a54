"""Where every body and part of the mechanism sits at rest, computed once from the hardware.

The MJCF (`inerter.multibody.mjcf`) places its bodies and geoms from this, and the Rerun recording
(`inerter.multibody.recording`) its meshes, so the two pictures cannot drift apart (a test checks that
these rest poses equal MuJoCo's kinematics). Only the positions along the gear train carry
physics (each pinion meshes with the gear before it, at R_j + rho_{j+1}); the storey,
frame and ground sizes are for the picture. All positions in metres, in the frame of the
body named (x along the shaking, y along the shafts, z up).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from inerter.hardware.description import Hardware

__all__ = ["ChainPlaces", "Layout", "ShaftPlace", "layout"]

GROUND_HALF_SIZE = (2.0, 1.0, 0.05)  # [m]
STOREY_HALF_SIZE = (1.0, 0.6, 0.2)  # [m]
FRAME_HALF_SIZE = (0.1, 0.4, 0.5)  # [m], the support frame's post
STOREY_HEIGHT = 2.5  # storey body above the base [m]
FRAME_HEIGHT = 0.5  # frame body above the base [m]
CHAIN_SPACING = 0.8  # between the chains of a pair, along y [m]
RACK_HALF_LENGTH = 1.2  # [m]


@dataclasses.dataclass(frozen=True)
class ShaftPlace:
    """Shaft j of a chain: its body's position in the frame body, (3,) [m]; its pinion's
    and wheel's centres along the shaft from it [m]."""

    name: str
    pos: np.ndarray
    pinion_offset: float
    wheel_offset: float


@dataclasses.dataclass(frozen=True)
class ChainPlaces:
    """A chain: its rack's pitch line (centre of the rack's contact face, in the storey
    body, (3,) [m]), the rack's half sizes (3,) [m], and its shafts in order."""

    name: str
    rack_pitch_line: np.ndarray
    rack_half_size: np.ndarray
    shafts: tuple[ShaftPlace, ...]

    @property
    def rack_centre(self) -> np.ndarray:
        """The rack's box centre in the storey body, one module below its pitch line, (3,) [m]."""
        return self.rack_pitch_line - np.array([0.0, 0.0, self.rack_half_size[2]])


@dataclasses.dataclass(frozen=True)
class Layout:
    """The rest poses: base at the origin; storey and frame bodies above it; the chains."""

    ground_half_size: np.ndarray
    ground_centre: np.ndarray  # in the base body
    storey_pos: np.ndarray  # in the base body
    storey_half_size: np.ndarray
    frame_pos: np.ndarray  # in the base body
    frame_half_size: np.ndarray
    chains: tuple[ChainPlaces, ...]


def layout(hardware: Hardware) -> Layout:
    """The rest poses of `hardware`'s mechanism (see the module docstring)."""
    storey_pos = np.array([0.0, 0.0, STOREY_HEIGHT])
    frame_pos = np.array([0.0, 0.0, FRAME_HEIGHT])
    underside = STOREY_HEIGHT - STOREY_HALF_SIZE[2]  # the racks' pitch lines, in the base body
    chains = []
    for c, chain in enumerate(hardware.chains):
        first = chain.stages[0]
        # pinion 1's pitch circle touches the rack's pitch line, the storey's underside
        x, y, z = 0.0, CHAIN_SPACING * c, underside - FRAME_HEIGHT - first.pinion_radius
        shafts = []
        for j, stage in enumerate(chain.stages):
            shafts.append(ShaftPlace(f"{chain.name}_shaft{j + 1}", np.array([x, y, z]), -0.5 * stage.face_width,
                                     0.5 * stage.wheel_thickness))
            if j + 1 < len(chain.stages):
                x += stage.gear_radius + chain.stages[j + 1].pinion_radius  # the next pinion meshes with this gear
                y += stage.wheel_thickness
        chains.append(ChainPlaces(
            chain.name,
            rack_pitch_line=np.array([0.0, CHAIN_SPACING * c - 0.5 * first.face_width, -STOREY_HALF_SIZE[2]]),
            rack_half_size=np.array([RACK_HALF_LENGTH, 0.5 * first.face_width, first.module]),
            shafts=tuple(shafts)))
    return Layout(np.array(GROUND_HALF_SIZE), np.array([0.0, 0.0, -GROUND_HALF_SIZE[2]]), storey_pos,
                  np.array(STOREY_HALF_SIZE), frame_pos, np.array(FRAME_HALF_SIZE), tuple(chains))
