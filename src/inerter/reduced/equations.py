"""The paper's reduced models (Makris & Kampas 2016) as state spaces: which model describes
a hardware, its equations (eqs 15, 26-28, 38-46, 52-53) as x' = A x + b ag, and the frame's
and Maxwell damper's transfer functions (eqs 50-51)."""

from __future__ import annotations

import enum

import numpy as np

from inerter.errors import InputError, check_positive
from inerter.hardware.description import Configuration, FrameKind, Hardware
from inerter.response import Channel
from inerter.reduced.maps import StateSpace, Switched

__all__ = ['OUTPUTS', 'ReducedModel', 'check_model', 'default_model', 'extra_channels', 'frame_transfer', 'maxwell_time_constant', 'maxwell_transfer', 'state_size', 'state_space', 'switched_system']

class ReducedModel(enum.Enum):
    """The paper's reduced models, by the name the CLI uses."""

    SINGLE = "single"  # eq 15: one inerter on a rigid frame
    PAIR = "pair"  # eqs 26-27: ratcheted pair on a rigid frame
    DAMPER = "damper"  # eq 28: linear viscous damper (needs zeta_d)
    FLEXIBLE = "flexible"  # eqs 38-43: one inerter on a flexible frame
    FLEXIBLE_PAIR = "flexible-pair"  # eqs 52-53: ratcheted pair on a flexible frame
    MAXWELL = "maxwell"  # eqs 44-46: viscous damper on the flexible frame (needs zeta_d)

    @property
    def equations(self) -> str:
        return {
            ReducedModel.SINGLE: "eq 15",
            ReducedModel.PAIR: "eqs 26-27",
            ReducedModel.DAMPER: "eq 28",
            ReducedModel.FLEXIBLE: "eqs 38-43",
            ReducedModel.FLEXIBLE_PAIR: "eqs 52-53",
            ReducedModel.MAXWELL: "eqs 44-46",
        }[self]

    @property
    def frequency_equations(self) -> str:
        """The paper's frequency-domain form of the model (linear models only)."""
        return {
            ReducedModel.SINGLE: "eqs 49-50 (rigid)",
            ReducedModel.DAMPER: "eq 28 (frequency domain)",
            ReducedModel.FLEXIBLE: "eqs 49-50",
            ReducedModel.MAXWELL: "eq 51",
        }[self]

    @property
    def is_damper(self) -> bool:
        return self in (ReducedModel.DAMPER, ReducedModel.MAXWELL)

    @property
    def flexible(self) -> bool:
        """An inerter on the flexible frame (eqs 38-43, 52-53): the states [u, u', uf, w']."""
        return self in (ReducedModel.FLEXIBLE, ReducedModel.FLEXIBLE_PAIR)


def default_model(hardware: Hardware) -> ReducedModel:
    """The reduced model that describes `hardware` (its chains and frame)."""
    configuration = hardware.configuration
    flexible = hardware.frame.kind is FrameKind.FLEXIBLE
    if configuration is Configuration.PAIR:
        return ReducedModel.FLEXIBLE_PAIR if flexible else ReducedModel.PAIR
    if configuration in (Configuration.SINGLE, Configuration.BARE):
        return ReducedModel.FLEXIBLE if flexible and configuration is Configuration.SINGLE else ReducedModel.SINGLE
    _ = hardware.rotational_mass  # raises the InputError that says why no model fits
    raise AssertionError("unreachable")


def check_model(hardware: Hardware, model: ReducedModel, zeta_d: float | None) -> None:
    """Raises InputError unless `model` describes `hardware`: the dampers need `zeta_d` (their
    added damping ratio [-]), the Maxwell damper a flexible frame, the other models no zeta_d
    and the chains and frame they are written for."""
    flexible = hardware.frame.kind is FrameKind.FLEXIBLE
    if model.is_damper:
        if zeta_d is None:
            raise InputError(f"model '{model.value}': needs zeta_d, the added damping ratio (e.g. 0.2)")
        check_positive("zeta_d", zeta_d)
        if model is ReducedModel.MAXWELL and not flexible:
            raise InputError("model 'maxwell': needs a flexible frame (the damper's support, eq 44)")
        return
    if zeta_d is not None:
        raise InputError(f"zeta_d = {zeta_d:g}: only the damper models 'damper' and 'maxwell' take it")
    if not hardware.is_ideal:
        chain = next(c for c in hardware.chains if not c.is_ideal)
        raise InputError(
            f"chain '{chain.name}': has play, friction, drag or a compliant clutch, which the paper's "
            f"{model.equations} leave out (they describe the ideal device); the imperfect reduced model "
            "(inerter.reduced.imperfect, what inerter.simulate runs for such hardware) takes one chain without a "
            "clutch on a rigid frame, or simulate with engine 'mujoco'")
    wanted = default_model(hardware)
    if model is not wanted and not (
        hardware.configuration is Configuration.BARE and model is ReducedModel.SINGLE
    ):
        raise InputError(
            f"model '{model.value}': does not describe hardware '{hardware.name}' "
            f"({hardware.configuration.value} chains on a {hardware.frame.kind.value} frame); "
            f"allowed: '{wanted.value}', 'damper'" + (", 'maxwell'" if flexible else "")
        )
    for chain in hardware.chains:
        if any(s.generator_damping > 0.0 for s in chain.stages) and model in (
            ReducedModel.SINGLE, ReducedModel.FLEXIBLE
        ):
            raise InputError(
                f"chain '{chain.name}': generator_damping > 0, which the paper's eq 15 and eqs "
                "38-43 leave out; set it to 0 for the reduced engine, or simulate with `engine='mujoco'`"
            )


OUTPUTS = ("u", "v", "a", "total_acc", "frame_force", "frame_force_rate", "uf")


def maxwell_time_constant(hardware: Hardware, zeta_d: float) -> float:
    """tau = Cd / kf of the damper on the inerter's frame, Cd = 2 zeta_d w0 m (eq 46) [s]."""
    storey = hardware.storey
    return 2.0 * zeta_d * storey.omega0 * storey.mass / hardware.frame.stiffness


def frame_transfer(hardware: Hardware, omega: np.ndarray) -> np.ndarray:
    """F1 / (M_R u'') of the inerter on its frame in the frequency domain (eqs 38, 50):
    (1 + i w tau_f) / (1 + i w tau_f - lambda^2 w^2), 1 on a rigid frame; `omega` (n,)
    [rad/s] -> (n,) complex [-]."""
    w = np.asarray(omega, dtype=float)
    tau_f, lam = hardware.tau_f, hardware.lambda_
    return (1.0 + 1j * w * tau_f) / (1.0 + 1j * w * tau_f - lam**2 * w**2)


def maxwell_transfer(hardware: Hardware, zeta_d: float, omega: np.ndarray) -> np.ndarray:
    """Fd / (Cd u') of the Maxwell damper on the inerter's frame (eq 51): 1 / (1 + i w tau),
    tau = `maxwell_time_constant`; `omega` (n,) [rad/s] -> (n,) complex [-]."""
    return 1.0 / (1.0 + 1j * np.asarray(omega, dtype=float) * maxwell_time_constant(hardware, zeta_d))


def state_space(hardware: Hardware, model: ReducedModel, *, zeta_d: float | None = None,
                engaged: bool = True) -> StateSpace:
    """The reduced model as x' = A x + b ag, y = C x + d ag, per unit storey mass.

    States: [u, u'] (eqs 15, 26, 28); [u, u', Fd/m] (eqs 44-46); on a flexible frame
    [u, u', uf, s] (eqs 31-43), with uf the frame's deflection and s = u' - w' the storey's
    speed less w', the rack's speed on the frame (s = uf' while the chain is engaged).
    These states need no ag', so a step in ag (a record that does not start or end at
    zero) is exact: F1 = kf uf + cf s (eq 33) and M_R w'' = F1 (eq 35) are eq 38 before uf
    is eliminated. s rather than w' keeps F1 and F1' well conditioned on a stiff frame:
    with w', F1 = cf (u' - w') + kf uf cancels u' in cf u' (at lambda/T0 = 1e-5, 8 of 16
    digits lost in F1, all of them in F1'). `engaged` picks the mode of a ratcheted pair
    (eps of eq 26; F1 = 0 while free, eq 53). Outputs: `OUTPUTS`.
    """
    storey = hardware.storey
    w0, zeta = storey.omega0, storey.damping_ratio
    c0 = 2.0 * zeta * w0
    d_force = 0.0
    if model in (ReducedModel.FLEXIBLE, ReducedModel.FLEXIBLE_PAIR):
        sigma = hardware.sigma
        kf, cf = hardware.frame.stiffness / storey.mass, hardware.frame.damping / storey.mass
        if not engaged:  # eq 53: F1 = 0
            kf = cf = 0.0
        force = np.array([0.0, 0.0, kf, cf])  # F1/m = kf uf + cf s, eq 33
        A = np.zeros((4, 4))
        A[0, 1] = 1.0
        A[1] = np.array([-(w0**2), -c0, 0.0, 0.0]) - force  # eq 43
        if engaged:
            A[2] = [0.0, 0.0, 0.0, 1.0]  # uf' = s
        A[3] = A[1] - force / sigma  # s' = u'' - w'', eq 35: w'' = F1 / M_R
        b = np.array([0.0, -1.0, 0.0, -1.0])
    elif model is ReducedModel.MAXWELL:
        tau = maxwell_time_constant(hardware, zeta_d)
        A = np.array([[0.0, 1.0, 0.0], [-(w0**2), -c0, -1.0], [0.0, 2.0 * zeta_d * w0 / tau, -1.0 / tau]])  # eq 44
        b = np.array([0.0, -1.0, 0.0])
        force = np.array([0.0, 0.0, 1.0])
    elif model is ReducedModel.DAMPER:
        A = np.array([[0.0, 1.0], [-(w0**2), -(c0 + 2.0 * zeta_d * w0)]])  # eq 28
        b = np.array([0.0, -1.0])
        force = np.array([0.0, 2.0 * zeta_d * w0])
    else:
        sigma = hardware.sigma if (model is ReducedModel.SINGLE or engaged) else 0.0
        A = np.array([[0.0, 1.0], [-(w0**2), -c0]]) / (1.0 + sigma)  # eqs 15, 26
        A[0, 1] = 1.0
        b = np.array([0.0, -1.0 / (1.0 + sigma)])
        force, d_force = sigma * A[1], sigma * b[1]  # eqs 24-25: F1 = eps sigma m u''
    n = A.shape[0]
    C = np.zeros((len(OUTPUTS), n))
    d = np.zeros(len(OUTPUTS))
    C[0, 0] = 1.0
    C[1, 1] = 1.0
    C[2], d[2] = A[1], b[1]
    C[3], d[3] = A[1], b[1] + 1.0
    C[4], d[4] = force, d_force
    if model in (ReducedModel.FLEXIBLE, ReducedModel.FLEXIBLE_PAIR):
        C[5], d[5] = force @ A, force @ b  # F1'/m: it jumps where ag does (tau_f u''' of eq 38)
    if model is ReducedModel.FLEXIBLE:
        C[6, 2] = 1.0  # uf (a free chain of the pair leaves the idealised frame undefined, eq 53)
    return StateSpace(A, b, C, d)


def switched_system(hardware: Hardware, model: ReducedModel) -> Switched:
    """The ratcheted pair as a two-mode system (eqs 26-27 or 52-53)."""
    free = state_space(hardware, model, engaged=False)
    engaged = state_space(hardware, model, engaged=True)
    n = engaged.A.shape[0]
    Q = np.zeros((n, n))
    R = np.eye(n)
    if model is ReducedModel.FLEXIBLE_PAIR:
        Q[2, 2] = hardware.frame.stiffness / hardware.storey.mass  # kf uf^2 / 2 (massless frame)
        w = np.array([0.0, 1.0, 0.0, -1.0])  # w' = u' - s
        Q += hardware.sigma * np.outer(w, w)  # M_R w'^2 / 2
        R[2, 2] = 0.0  # takes hold with the frame relaxed (uf = 0) ...
        R[3, 3] = 0.0  # ... and its flywheels turning with the rack (w' = u', s = 0)
    else:
        Q[1, 1] = hardware.sigma  # M_R u'^2 / 2
    return Switched((free, engaged), Q, R, model is ReducedModel.FLEXIBLE_PAIR, model.equations)


def state_size(model: ReducedModel) -> int:
    """The number of states of `model`'s state space: 2 (u, u'), 3 (Maxwell) or 4 (flexible frame)."""
    return {ReducedModel.FLEXIBLE: 4, ReducedModel.FLEXIBLE_PAIR: 4, ReducedModel.MAXWELL: 3}.get(model, 2)


def extra_channels(model: ReducedModel, f1_rate: np.ndarray | None, harvested: np.ndarray | None,
              *, uf: np.ndarray | None = None) -> tuple[Channel, ...]:
    """The reduced engine's further channels: the frame deflection uf [m] under a single
    inerter on a flexible frame, F1' [N/s] on a flexible frame, the energy [J] a ratcheted
    pair's free chains leave behind (harvested by their generators)."""
    out = []
    if uf is not None:
        out.append(Channel("uf", "m", "frame deflection (eq 33: F1 = kf uf + cf uf')", uf))
    if f1_rate is not None:
        out.append(Channel("F1_rate", "N/s", "F1', the rate of the frame force (it jumps where ag does, eq 38)",
                           f1_rate))
    if harvested is not None:
        out.append(Channel("harvested_energy", "J", "energy of the chains' flywheels when they disengage, summed",
                           harvested))
    return tuple(out)
