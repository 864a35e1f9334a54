"""Hashes of what the package computes, to hold a redesign to "the same bits".

Three families, each a SHA-256 of the float64 bytes of every array in a fixed order:

- ``paper/<file>``: every CSV that `inerter paper` writes (Figs. 4, 5, 6 with its multibody
  twin, and 8, and the findings), the file's comment lines left out (they say when and with
  what it ran); the README's paper command is run once by `tests/test_readme.py`, which
  compares them;
- ``simulate/<model>/<engine>``: `inerter.simulate` of every hardware file in ``models/``
  under the Fig. 6 Ricker pulse with each engine, every channel;
- ``spectrum/elcentro``: `inerter.response_spectrum` of the bundled El Centro record for five
  designs on 40 periods, its Sd, Sa and frame force.

The hashes hold for one set of library versions (bits move with numpy, scipy, numba and
MuJoCo), so the file records them beside the hashes. ``python -m tools.output_hashes``
prints the hashes; ``--write`` stores them in ``tests/data/output_hashes.json``.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import json
import pathlib
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
STORED = ROOT / "tests" / "data" / "output_hashes.json"
# the libraries whose versions decide the bits
LIBRARIES = ("numpy", "scipy", "numba", "mujoco")
MOTION = "ricker:ap=0.5g,Tp=0.5,t0=1.5"


def versions() -> dict[str, str]:
    """The installed versions of `LIBRARIES`."""
    return {name: importlib.metadata.version(name) for name in LIBRARIES}


def _digest(arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(np.asarray(a, dtype=np.float64))
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _csv_digest(path: pathlib.Path) -> str:
    """The hash of a CSV's header and rows (its comment lines say when it ran)."""
    lines = [line for line in path.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    return hashlib.sha256("\n".join(lines).encode()).hexdigest()


def paper_hashes(folder: pathlib.Path | None = None) -> dict[str, str]:
    """`paper/<file>` -> hash, of every CSV in `folder`, as `inerter paper` wrote it (by
    default: `inerter paper` run now, as the README's command runs it)."""
    if folder is not None:
        folder = pathlib.Path(folder)
        return {f"paper/{p.relative_to(folder).as_posix()}": _csv_digest(p) for p in sorted(folder.rglob("*.csv"))}
    from inerter.paper.reproduce import reproduce

    with tempfile.TemporaryDirectory() as out:
        reproduce(pathlib.Path(out), log=lambda line: None)
        return paper_hashes(pathlib.Path(out))


def simulate_hashes() -> dict[str, str]:
    """`simulate/<model>/<engine>` -> hash of every channel, each model in models/."""
    import inerter

    out = {}
    for path in sorted((ROOT / "models").glob("*/*.toml")):
        hardware = inerter.load_hardware(path)
        for engine in ("reduced", "mujoco"):
            r = inerter.simulate(hardware, MOTION, engine=engine)
            out[f"simulate/{path.stem}/{engine}"] = _digest([r.t] + [c.values for c in r.channels])
    return out


def spectrum_hashes() -> dict[str, str]:
    """`spectrum/elcentro` -> hash of Sd, Sa and frame force for five designs."""
    import inerter

    designs = [inerter.parse_design(d) for d in ("bare", "inerter:sigma=1", "pair:sigma=1", "damper:zeta_d=0.2",
                                                 "flexible:sigma=1,lambda=0.02,tau=0.01")]
    s = inerter.response_spectrum(inerter.bundled_record("RSN6_IMPVALL.I_I-ELC180-hor1.AT2"),
                                  np.geomspace(0.05, 10.0, 40), designs=designs)
    return {"spectrum/elcentro": _digest([s.periods, s.sd, s.sa_total, s.frame_force])}


def compute(*, paper: bool = True) -> dict[str, str]:
    """Every hash (the paper's left out when `paper` is False), sorted by name."""
    hashes = {**simulate_hashes(), **spectrum_hashes(), **(paper_hashes() if paper else {})}
    return dict(sorted(hashes.items()))


def stored() -> dict:
    """The stored file: {"versions": {...}, "hashes": {...}}."""
    return json.loads(STORED.read_text(encoding="utf-8"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tools.output_hashes", description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help=f"store them in {STORED.relative_to(ROOT)}")
    args = parser.parse_args(argv)
    hashes = compute()
    for name, value in hashes.items():
        print(f"{value[:16]}  {name}")
    if args.write:
        STORED.write_text(json.dumps({"versions": versions(), "hashes": hashes}, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
