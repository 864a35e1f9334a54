"""The paper's inerter made imperfect: the storey and the chain's rotational mass M_R joined
through the reflected play of its meshes, with the bearings' drag and damping and the
teeth's friction, solved event by event.

The lumped model (`ImperfectInerter.from_hardware`), a single chain without a clutch on a
rigid frame, in the coordinates of the rack (u the storey's drift, y the chain's rack
travel, delta = u - y):

    m (u'' + ag) = -k u - c u' - f,                       (the storey, eq 15 with f for M_R u'')
    Q_1(y'', y') =  f,                                    (the chain)
    f = k_c (delta - g/2) + c_c delta'   for delta >  g/2,
    f = k_c (delta + g/2) + c_c delta'   for delta < -g/2, and 0 in between,

with g the play of every mesh reflected to the rack (`Chain.reflected_backlash`) and k_c,
c_c the contact law: the meshes with play, whose `mesh_stiffness` and `mesh_damping_ratio`
(`inerter.hardware.meshes.mesh_modes`) reflected to the rack, k (rho_j n_j)^2, act in
series. Q_1 is what the chain needs at the rack (`ImperfectInerter.loads`): from its last
shaft back, shaft j (inertance b_j = I_j n_j^2, damping c_j n_j^2, drag tau_j n_j sign(y'),
n_j = |d theta_j / du|) with what the shafts after it need is the load L_j of mesh j, which
passes it as L_j / eta_j where the rack drives it (L_j y' > 0) and L_j eta_j where the
chain gives power back (eta_j from the tooth friction, `Chain.mesh_efficiencies`). Where
the chain sticks (y' = 0 and |f| no more than its breakaway force sum_j tau_j n_j /
(eta_1 ... eta_j)) it holds still. Without play the meshes are rigid, y = u, and storey
and chain move as one.

Between events every mode is linear with ag linear in time, so the state over any part of
a step is exact (the matrix exponential of the system augmented with ag, its slope and a
constant); a gap closing or opening, a stick, a slip and a mesh's power changing direction
are located as the roots of their switching functions, which are watched at substeps of
1/16 of the fastest mode's period.

Where the lumping holds: play in one mesh (or in several with rigid shafts between, whose
gaps then close together). Play in two meshes with an inertia between them lets the gaps
open at different times; the lumped gap is then their sum and the inertias between are
lumped into M_R, so the model is an approximation there (the multibody engine is not).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

from inerter.errors import InputError, NumericalError
from inerter.hardware.description import ClutchKind, Configuration, FrameKind, GeneratorMode, Hardware
from inerter.hardware.meshes import mesh_modes
from inerter.motions.base import GroundMotion
from inerter.motions.records import Record
from inerter.reduced.exact import interpolation_step
from inerter.reduced.imperfect_kernel import ModeTables, run_one
from inerter.response import Channel, Engine, Response
from inerter.sampling import time_grid

__all__ = ["ImperfectInerter", "InputGrid", "MAX_EVENTS", "fastest_rate", "input_grid", "mode_tables", "simulate_imperfect"]

# Substeps per period of the fastest oscillatory mode, where switching functions are watched.
SUBSTEPS_PER_PERIOD = 16
# How closely an analytic pulse joined by straight lines follows itself, per its peak.
INPUT_TOLERANCE = 1e-8
# The most events a run may locate before it is refused (stick-slip chatter, Zeno).
MAX_EVENTS = 1_000_000


@dataclasses.dataclass(frozen=True)
class ImperfectInerter:
    """The lumped imperfect inerter of the module docstring, every number from the hardware.

    Attributes:
        m, k, c: the storey's mass [kg], stiffness [N/m], damping [N s/m].
        b: (n_stages,) each shaft's inertance at the rack, I_j n_j^2 [kg] (they sum to M_R).
        c_shaft: (n_stages,) each shaft's bearing (and always-on generator) damping at the
            rack, c_j n_j^2 [N s/m].
        drag: (n_stages,) each shaft's bearing drag at the rack, tau_j n_j [N].
        eta: (n_stages,) each mesh's efficiency (`Chain.mesh_efficiencies`) [-].
        gap: g, the play reflected to the rack [m] (0: rigid meshes, y = u).
        k_c, c_c: the contact's stiffness [N/m] and damping [N s/m] at the rack.
    """

    m: float
    k: float
    c: float
    b: tuple[float, ...]
    c_shaft: tuple[float, ...]
    drag: tuple[float, ...]
    eta: tuple[float, ...]
    gap: float
    k_c: float
    c_c: float

    @classmethod
    def from_hardware(cls, hardware: Hardware) -> "ImperfectInerter":
        """The lumped model of `hardware`: one chain without a clutch on a rigid frame."""
        if hardware.configuration is not Configuration.SINGLE or len(hardware.chains) != 1:
            raise InputError("chains: the imperfect reduced model takes one chain without a clutch "
                             f"(this hardware's configuration is '{hardware.configuration.value}' with "
                             f"{len(hardware.chains)} chains)")
        if hardware.frame.kind is not FrameKind.RIGID:
            raise InputError("frame.kind = 'flexible': the imperfect reduced model takes a rigid frame")
        chain = hardware.chains[0]
        if chain.clutch is not ClutchKind.NONE:
            raise InputError(f"chain '{chain.name}'.clutch: the imperfect reduced model takes no clutch")
        storey = hardware.storey
        n = chain.shaft_speed_ratios
        generator = chain.generator is GeneratorMode.ALWAYS
        b = tuple(float(s.shaft_total_inertia * r**2) for s, r in zip(chain.stages, n))
        c_shaft = tuple(float((s.bearing_damping + (s.generator_damping if generator else 0.0)) * r**2)
                        for s, r in zip(chain.stages, n))
        drag = tuple(float(s.bearing_drag * r) for s, r in zip(chain.stages, n))
        gap = chain.reflected_backlash
        k_c = c_c = 0.0
        if gap > 0.0:
            modes = {mode.name: mode for mode in mesh_modes(hardware, only_backlash=True)}
            compliance = damping_compliance = 0.0
            for j, (stage, ratio) in enumerate(zip(chain.stages, n)):
                mode = modes.get(f"{chain.name}_mesh{j + 1}")
                if mode is None:
                    continue
                reflect = (stage.pinion_radius * ratio) ** 2  # pitch travel of mesh j per rack travel, squared
                compliance += 1.0 / (mode.stiffness * reflect)
                if mode.damping > 0.0:
                    damping_compliance += 1.0 / (mode.damping * reflect)
            k_c = 1.0 / compliance
            c_c = 1.0 / damping_compliance if damping_compliance > 0.0 else 0.0
        return cls(storey.mass, storey.stiffness, storey.damping, b, c_shaft, drag,
                   tuple(float(e) for e in chain.mesh_efficiencies), gap, k_c, c_c)

    @property
    def rigid(self) -> bool:
        """No play and no contact law: the chain moves with the storey (two states). A
        contact stiffness without play (`inerter.identify`'s model at g = 0) keeps four."""
        return self.gap == 0.0 and self.k_c == 0.0

    @property
    def M(self) -> float:  # noqa: N802 (the paper's M_R)
        """M_R, the chain's rotational mass at the rack [kg]."""
        return float(sum(self.b))

    @property
    def F_c(self) -> float:  # noqa: N802
        """The bearings' drag at the rack, F_c = sum_j tau_j n_j [N]."""
        return float(sum(self.drag))

    @property
    def friction(self) -> bool:
        """Whether a mesh loses power to tooth friction."""
        return any(e < 1.0 for e in self.eta)

    @property
    def breakaway(self) -> float:
        """The force at the rack that starts the chain from rest against its drags, each
        passed through the meshes before it, sum_j tau_j n_j / (eta_1 ... eta_j) [N]."""
        return float(np.sum(np.array(self.drag) / np.cumprod(self.eta)))

    def loads(self, flow: tuple[int, ...], slip: int) -> tuple[np.ndarray, np.ndarray]:
        """The chain's force at the rack Q_1 = B a + C w + D, and each mesh's load L_j (what
        shaft j and those after it take, at the rack), as coefficients of (a, w, 1): (3,) and
        (n_stages, 3), for the chain's acceleration a [m/s^2] and speed w [m/s] at the rack,
        sliding in the sense `slip`, with each mesh's power flowing in (+1: the rack drives
        it, its load is L / eta) or out (-1: L eta) per `flow` (() without tooth friction)."""
        q = np.zeros(3)
        loads = np.zeros((len(self.b), 3))
        for j in reversed(range(len(self.b))):
            loads[j] = np.array([self.b[j], self.c_shaft[j], slip * self.drag[j]]) + q
            if flow:
                q = loads[j] / self.eta[j] if flow[j] > 0 else loads[j] * self.eta[j]
            else:
                q = loads[j]
        return q, loads


@dataclasses.dataclass(frozen=True)
class _Mode:
    contact: int  # -1, 0, +1: which flank is in contact (0: in the gap)
    slip: int  # -1, +1: the sense the chain slides in; 0: it sticks (or no drag)
    flow: tuple[int, ...] = ()  # per mesh, +1 where the rack drives it, -1 where it gives power back


class _Solver:
    """The modes' augmented matrices and switching functions, z = [x, ag, ag', 1]."""

    def __init__(self, model: ImperfectInerter) -> None:
        self.p = model
        self.n = 2 if model.rigid else 4
        self.drags = model.F_c > 0.0
        self.cache: dict[tuple[_Mode, float], np.ndarray] = {}
        self.matrices: dict[_Mode, np.ndarray] = {}
        flows = [()]
        if model.friction:
            flows = [tuple(1 if (i >> j) & 1 else -1 for j in range(len(model.b))) for i in range(2 ** len(model.b))]
        self.flows = flows

    def modes(self) -> list[_Mode]:
        """Every mode the model can be in."""
        contacts = (0,) if self.p.rigid else (-1, 0, 1)
        slips = (-1, 0, 1) if self.drags else (0,)
        return [_Mode(c, s, f) for c in contacts for s in slips for f in self.flows]

    def stuck(self, mode: _Mode) -> bool:
        return self.drags and mode.slip == 0

    def matrix(self, mode: _Mode) -> np.ndarray:
        """M of z' = M z in `mode`."""
        if mode in self.matrices:
            return self.matrices[mode]
        p, n = self.p, self.n
        M = np.zeros((n + 3, n + 3))
        ag, slope, one = n, n + 1, n + 2
        M[ag, slope] = 1.0
        (B, C, D), _ = p.loads(mode.flow, mode.slip)
        if p.rigid:  # x = [u, u']: the chain moves with the storey, Q_1 = B u'' + C u' + D
            if not self.stuck(mode):
                mass = p.m + B
                M[0, 1] = 1.0
                M[1, 0] = -p.k / mass
                M[1, 1] = -(p.c + C) / mass
                M[1, ag] = -p.m / mass
                M[1, one] = -D / mass
            # stuck: u and u' = 0 stay
        else:  # x = [u, u', y, y']: the contact force f drives the chain, Q_1 = f
            M[0, 1] = 1.0
            M[1, ag] = -1.0
            M[1, 0] = -p.k / p.m
            M[1, 1] = -p.c / p.m
            f = np.zeros(n + 3)
            if mode.contact != 0:  # f = k_c (u - y - s g/2) + c_c (u' - y')
                f[0], f[2], f[1], f[3] = p.k_c, -p.k_c, p.c_c, -p.c_c
                f[one] = -mode.contact * p.k_c * 0.5 * p.gap
                M[1] -= f / p.m
            if not self.stuck(mode):
                M[2, 3] = 1.0
                M[3] = f / B
                M[3, 3] -= C / B
                M[3, one] -= D / B
        self.matrices[mode] = M
        return M

    def propagator(self, mode: _Mode, tau: float) -> np.ndarray:
        key = (mode, tau)
        out = self.cache.get(key)
        if out is None:
            out = expm(self.matrix(mode) * tau)
            if len(self.cache) < 256:
                self.cache[key] = out
        return out

    def chain_motion(self, mode: _Mode, z: np.ndarray) -> tuple[float, float]:
        """The chain's acceleration and speed at the rack, (a [m/s^2], w [m/s]), at z."""
        row = 1 if self.p.rigid else 3
        return float(self.matrix(mode)[row] @ z), float(z[row])

    def contact_force(self, mode: _Mode, z: np.ndarray) -> float:
        """f [N] at z in `mode`: what the rack pushes into the chain (rigid: Q_1)."""
        p = self.p
        if p.rigid:
            if self.stuck(mode):  # the drag holds what the storey's spring and the ground ask
                return -(p.k * z[0] + p.m * z[2])
            (B, C, D), _ = p.loads(mode.flow, mode.slip)
            a, w = self.chain_motion(mode, z)
            return B * a + C * w + D
        if mode.contact == 0:
            return 0.0
        return p.k_c * (z[0] - z[2] - mode.contact * 0.5 * p.gap) + p.c_c * (z[1] - z[3])

    def mesh_loads(self, mode: _Mode, z: np.ndarray) -> np.ndarray:
        """Each mesh's load L_j at z [N], (n_stages,)."""
        a, w = self.chain_motion(mode, z)
        _, loads = self.p.loads(mode.flow, mode.slip)
        return loads @ np.array([a, w, 1.0])

    def switching(self, mode: _Mode, z: np.ndarray) -> np.ndarray:
        """The switching functions of `mode` at z, each positive while the mode holds."""
        p = self.p
        out = []
        if not p.rigid:
            delta = z[0] - z[2]
            half = 0.5 * p.gap
            if mode.contact == 0:
                out += [half - delta, delta + half]  # inside the gap
            else:
                out.append(mode.contact * delta - half)  # still pressed
        _, w = self.chain_motion(mode, z)
        if self.drags:
            if mode.slip != 0:
                out.append(mode.slip * w)
            else:
                f = self.contact_force(mode, z)
                out += [p.breakaway - f, p.breakaway + f]
        if mode.flow and not self.stuck(mode):  # each mesh's power keeps its direction
            out += list(np.array(mode.flow) * self.mesh_loads(mode, z) * w)
        return np.array(out)

    def _flow(self, contact: int, slip: int, z: np.ndarray) -> tuple[int, ...]:
        """The power directions that are consistent at z: each mesh's load times the chain's
        speed (its acceleration where it is at rest) has the sign of its flow."""
        if not self.flows[0]:
            return ()
        fallback = self.flows[-1]
        for flow in self.flows:
            mode = _Mode(contact, slip, flow)
            a, w = self.chain_motion(mode, z)
            sense = w if w != 0.0 else a
            if sense == 0.0:
                return fallback
            if np.all(np.array(flow) * self.mesh_loads(mode, z) * sense >= 0.0):
                return flow
        return fallback

    def next_mode(self, mode: _Mode, z: np.ndarray) -> _Mode:
        """The mode that holds just after an event at z, from `mode`."""
        p = self.p
        contact = mode.contact
        if not p.rigid:
            delta = z[0] - z[2]
            rate = z[1] - z[3]
            half = 0.5 * p.gap
            if mode.contact == 0:
                if delta >= half * (1.0 - 1e-12) and rate > 0.0:
                    contact = 1
                elif delta <= -half * (1.0 - 1e-12) and rate < 0.0:
                    contact = -1
            elif mode.contact * rate <= 0.0 and abs(abs(delta) - half) <= 1e-9 * max(half, 1e-300):
                contact = 0
        slip = mode.slip
        if self.drags:
            f = self.contact_force(_Mode(contact, 0, mode.flow), z)
            w = z[1] if p.rigid else z[3]
            if mode.slip != 0:
                if mode.slip * w <= 0.0:  # came to rest: stick, or slide back
                    slip = 0 if abs(f) <= p.breakaway else int(np.sign(f))
            elif abs(f) > p.breakaway:
                slip = int(np.sign(f))
        return _Mode(contact, slip, self._flow(contact, slip, z) if not (self.drags and slip == 0) else mode.flow)


def mode_tables(model: ImperfectInerter, hs: float) -> ModeTables:
    """The compiled kernel's tables of `model`'s modes (`ModeTables`), exact maps over a
    substep of `hs` [s]."""
    solver = _Solver(model)
    n_flows = len(solver.flows)
    n_aug = solver.n + 3
    n_modes = 9 * n_flows
    stages = len(model.b)
    M = np.zeros((n_modes, n_aug, n_aug))
    E = np.zeros((n_modes, n_aug, n_aug))
    force = np.zeros((n_modes, n_aug))
    storey_acc = np.zeros((n_modes, n_aug))
    chain_acc = np.zeros((n_modes, n_aug))
    loads = np.zeros((n_modes, stages, n_aug))
    for mode in solver.modes():
        i = ((mode.contact + 1) * 3 + mode.slip + 1) * n_flows + (solver.flows.index(mode.flow))
        M[i] = solver.matrix(mode)
        E[i] = expm(M[i] * hs)
        storey_acc[i] = M[i][1]
        row = 1 if model.rigid else 3
        chain_acc[i] = M[i][row]
        (B, C, D), mesh = model.loads(mode.flow, mode.slip)
        unit = np.zeros(n_aug)
        unit[n_aug - 1] = 1.0
        w = np.zeros(n_aug)
        w[row] = 1.0
        for j in range(stages):
            loads[i, j] = mesh[j, 0] * chain_acc[i] + mesh[j, 1] * w + mesh[j, 2] * unit
        if model.rigid:
            if solver.stuck(mode):
                force[i, 0], force[i, solver.n] = -model.k, -model.m
            else:
                force[i] = B * chain_acc[i] + C * w + D * unit
        elif mode.contact != 0:
            force[i, 0], force[i, 2], force[i, 1], force[i, 3] = model.k_c, -model.k_c, model.c_c, -model.c_c
            force[i, n_aug - 1] = -mode.contact * model.k_c * 0.5 * model.gap
    flows = np.array(solver.flows, dtype=float) if solver.flows[0] else np.zeros((1, stages))
    scalars = np.array([1.0 if model.rigid else 0.0, 0.5 * model.gap, model.breakaway,
                        1.0 if solver.drags else 0.0, 1.0 if model.friction else 0.0, float(solver.n)])
    return ModeTables(M, E, force, storey_acc, chain_acc, loads, flows, scalars)


class InputGrid(NamedTuple):
    """The input of a run as its kernel takes it.

    Attributes:
        t_out: (n,) the output times [s].
        ag: (m,) the ground acceleration at the input samples [m/s^2], linear between them.
        counts: (m,) substeps of `hs` from sample i - 1 to sample i (counts[0] unused).
        out_at: (m,) the output index of each input sample, -1 for none.
        hs: the substep [s].
    """

    t_out: np.ndarray
    ag: np.ndarray
    counts: np.ndarray
    out_at: np.ndarray
    hs: float


def input_grid(hardware: Hardware, motion: GroundMotion, rate: float, *, duration: float | None = None,
               dt: float | None = None, tolerance: float | None = None, fine: float | None = None) -> InputGrid:
    """The samples a run steps through: the output grid (`inerter.sampling.time_grid`),
    split, while the motion lasts, into input steps on which ag is linear (a record's own;
    a pulse's within `tolerance` of its peak, INPUT_TOLERANCE by default), each in
    substeps of at most 1/SUBSTEPS_PER_PERIOD of the period 2 pi / `rate` [1/s] of the
    fastest mode. `fine` [s], if given, is a pulse's input step (`interpolation_step`),
    computed once for runs that share the motion."""
    t_out = time_grid(hardware, motion, duration, dt)
    step = t_out[1] - t_out[0]
    if isinstance(motion, Record):  # exact between the record's samples
        fine = motion.time_step
    elif fine is None:  # a pulse joined by straight lines within the tolerance of its peak
        fine = interpolation_step(motion, tolerance=INPUT_TOLERANCE if tolerance is None else tolerance)
    pieces = max(1, int(math.ceil(step / fine - 1e-9)))
    h = step / pieces
    sub = max(1, int(math.ceil(h * rate / (2.0 * math.pi) * SUBSTEPS_PER_PERIOD)))
    hs = h / sub
    start, end = (0.0, t_out[-1]) if isinstance(motion, Record) else (motion.start_time, motion.end_time)
    inside = (t_out[1:] > start) & (t_out[:-1] < end)  # output steps while the motion lasts
    per_step = np.where(inside, pieces, 1)
    n_in = 1 + int(per_step.sum())
    counts = np.zeros(n_in, dtype=np.int64)
    out_at = np.full(n_in, -1, dtype=np.int64)
    times = np.zeros(n_in)
    out_at[0] = 0
    i = 1
    for k, count in enumerate(per_step):
        times[i:i + count] = t_out[k] + np.arange(1, count + 1) * (step / count)
        counts[i:i + count] = sub * pieces // count
        i += count
        out_at[i - 1] = k + 1
    times[out_at >= 0] = t_out
    return InputGrid(t_out, np.asarray(motion.acceleration(times), dtype=float), counts, out_at, hs)


def fastest_rate(model: ImperfectInerter) -> float:
    """The largest |eigenvalue| over the model's modes [1/s]."""
    solver = _Solver(model)
    rates = []
    for candidate in solver.modes():
        lam = np.linalg.eigvals(solver.matrix(candidate)[:solver.n, :solver.n])
        rates.append(np.max(np.abs(lam)) if lam.size else 0.0)
    return float(max(rates))


def _reference(solver: _Solver, grid: InputGrid) -> tuple[np.ndarray, int]:
    """The reference loop in Python: (the histories (n_out, 8) [u, u', u'', ag, f, y,
    contact, stuck], the events located), through the input of `grid`."""
    model = solver.p
    n = solver.n
    z = np.zeros(n + 3)
    z[n + 2] = 1.0
    mode = _Mode(0, 0, solver.flows[-1])
    out = np.zeros((len(grid.t_out), 8))
    events = 0
    ag_in, hs = grid.ag, grid.hs

    def record(k: int) -> None:
        acc = solver.matrix(mode)[1] @ z
        y = z[0] if model.rigid else z[2]
        out[k] = [z[0], z[1], acc, z[n], solver.contact_force(mode, z), y, mode.contact,
                  1.0 if solver.stuck(mode) else 0.0]

    z[n] = ag_in[0]
    record(0)
    for i in range(1, len(ag_in)):
        z[n] = ag_in[i - 1]
        z[n + 1] = (ag_in[i] - ag_in[i - 1]) / (grid.counts[i] * hs)
        for _ in range(grid.counts[i]):
            left = hs
            while left > 0.0:
                nxt = solver.propagator(mode, left) @ z
                g_end = solver.switching(mode, nxt)
                if g_end.size == 0 or np.all(g_end >= 0.0):  # strictly: 0 throughout (coasting free) is no event
                    z = nxt
                    break
                # the first root of a switching function inside the substep, on its crossed side
                g0 = solver.switching(mode, z)
                tau = left
                for q in np.flatnonzero(g_end < 0.0):
                    def fun(s, q=q):
                        return solver.switching(mode, expm(solver.matrix(mode) * s) @ z)[q]
                    if g0[q] <= 0.0:
                        tau = 0.0
                        break
                    if fun(tau) > 0.0:
                        continue  # it crosses after an earlier root
                    lo, hi = 0.0, tau
                    while True:
                        mid = 0.5 * (lo + hi)
                        if mid <= lo or mid >= hi:
                            break
                        lo, hi = (mid, hi) if fun(mid) > 0.0 else (lo, mid)
                    tau = hi
                z = expm(solver.matrix(mode) * tau) @ z if tau > 0.0 else z
                left -= tau
                new = solver.next_mode(mode, z)
                events += 1
                if events > MAX_EVENTS:
                    raise NumericalError(f"the imperfect inerter located more than {MAX_EVENTS} events "
                                         "(stick-slip chatter); lower the drag or raise dt")
                if new == mode:  # a root on the boundary that changes nothing: step past it
                    if left > 0.0:
                        z = expm(solver.matrix(mode) * left) @ z
                    break
                mode = new
                if solver.stuck(mode):  # a sticking chain holds still exactly
                    z[1 if model.rigid else 3] = 0.0
        z[n] = ag_in[i]
        if grid.out_at[i] >= 0:
            record(int(grid.out_at[i]))
    return out, events


def simulate_imperfect(hardware: Hardware, motion: GroundMotion, *, duration: float | None = None,
                       dt: float | None = None, compiled: bool = True) -> Response:
    """The imperfect inerter's response to `motion` from rest, at t = 0, dt, 2 dt, ... (the
    default grid of `inerter.sampling.time_grid`), with ag linear between input samples
    (a record's own; a pulse's within INPUT_TOLERANCE of its peak).

    With `compiled` (the default) by the numba kernel of `inerter.reduced.imperfect_kernel`;
    else by the reference loop in Python here (the same modes and events, tested equal).

    Channels beside u, u', u'', ag and F1 (the contact force, what the rack pushes into the
    chain): `chain_travel` y [m], `gap` delta = u - y [m], `contact` (-1, 0, +1), `stuck`
    (1 where the chain sticks).
    """
    model = ImperfectInerter.from_hardware(hardware)
    solver = _Solver(model)
    grid = input_grid(hardware, motion, fastest_rate(model), duration=duration, dt=dt)
    t_out = grid.t_out
    if compiled:
        tables = mode_tables(model, grid.hs)
        out = np.zeros((len(t_out), 8))
        counters = np.zeros(2, dtype=np.int64)
        run_one(*tables, grid.ag, grid.counts, grid.out_at, grid.hs, np.zeros(5), out, counters)
        if counters[1]:
            raise NumericalError(f"the imperfect inerter located more than {MAX_EVENTS} events (stick-slip chatter); "
                                 "lower the drag or raise dt")
        events = int(counters[0])
    else:
        out, events = _reference(solver, grid)
    if not np.all(np.isfinite(out)):
        raise NumericalError("the imperfect inerter's response is not finite; check the hardware and motion")
    channels = (
        Channel("chain_travel", "m", "y, the chain's travel at the rack (its flywheels' turn times the rack's "
                "radius ratio)", out[:, 5]),
        Channel("gap", "m", "delta = u - y, the rack's travel within the reflected play", out[:, 0] - out[:, 5]),
        Channel("contact", "-", "which flank carries the rack's force: +1, -1, or 0 in the gap", out[:, 6]),
        Channel("stuck", "-", "1 where the bearings' drag holds the chain still", out[:, 7]),
    )
    return Response(t_out, out[:, 0], out[:, 1], out[:, 2], out[:, 3], out[:, 4], "imperfect inerter (lumped)",
                    Engine.REDUCED, hardware, motion.label, switches=events, extra=channels)
