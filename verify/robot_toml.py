"""Load a pushrec ``robot.toml`` and resolve its URDF.

A robot description is a ``robot.toml`` naming a URDF (path relative to the
toml's folder) and four ``[[legs]]`` in the order LF, LH, RH, RF
(see /work/shared/spec/conventions.md).  The robots under ``verify/robots/``
use URDFs from the installed ``example-robot-data`` package: each such folder
holds a ``source.toml`` (``example_robot_data = "<pkg>/robots/<file>.urdf"``)
and :func:`materialize_urdf` copies the installed file next to the toml at
run time (the copies are git-ignored).

Shared by ``model_pin.py``, ``model_casadi.py`` and ``check_kernels.py``.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import shutil
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

VERIFY_DIR = Path(__file__).resolve().parent
REPO_DIR = VERIFY_DIR.parent
LEG_NAMES = ("LF", "LH", "RH", "RF")
# Support edges (i, j) in output order 41, 34, 23, 12; legs numbered 1..4.
EDGES = ((4, 1), (3, 4), (2, 3), (1, 2))
GRAVITY = (0.0, 0.0, -9.81)
# Stance sets (conventions, "Stance sets"): legs on the ground in cycle order.
STANCE_SETS = ("1234", "123", "124", "134", "234", "13", "24", "12", "14", "23", "34")
# Kernel name -> shape for an 18-DoF robot (4 legs x 3 joints).
KERNEL_SHAPES = {
    "M": (18, 18), "V": (18,), "G": (18,), "J": (12, 18), "Jdot_qd": (12,),
    "feet": (12,), "S": (18, 6), "L1": (4, 6), "L2": (4,),
}


def stance_mask(stance: str) -> tuple[bool, bool, bool, bool]:
    """``"123"`` -> ``(True, True, True, False)`` (leg order LF, LH, RH, RF)."""
    return tuple(str(leg) in stance for leg in range(1, 5))


def stance_edges(stance: str) -> tuple[tuple[int, int], ...]:
    """Support edges (i, j) of a stance set, legs 1..4, in the conventions'
    output order (s_m s_1), (s_{m-1} s_m), ..., (s_1 s_2); two feet give the
    segment both ways, (s_2 s_1), (s_1 s_2)."""
    s = sorted(int(c) for c in stance)
    m = len(s)
    return tuple((s[(m - 1 - e) % m], s[(m - e) % m]) for e in range(m))


def beta_columns(stance: str) -> list[int]:
    """Coordinates making up beta: the base (0..5), then each swing leg's joints."""
    mask = stance_mask(stance)
    return list(range(6)) + [6 + 3 * l + a for l in range(4) if not mask[l] for a in range(3)]


@dataclasses.dataclass(frozen=True)
class Leg:
    """One leg: its name, its three joint names (HAA, HFE, KFE) and foot link."""
    name: str
    joints: tuple[str, str, str]
    foot: str
    stance: tuple[float, float, float] | None
    foot_radius: float = 0.0


@dataclasses.dataclass(frozen=True)
class Robot:
    """A robot description: its name, toml path, URDF path and legs."""
    name: str
    toml_path: Path
    urdf_path: Path
    legs: tuple[Leg, ...]

    @property
    def joint_names(self) -> list[str]:
        """The 12 leg joint names in generalized-coordinate order."""
        return [j for leg in self.legs for j in leg.joints]

    @property
    def foot_radii(self) -> list[float]:
        """Ball radius of each foot, m, leg order (0 = point foot)."""
        return [leg.foot_radius for leg in self.legs]

    def with_foot_radius(self, radius: float) -> "Robot":
        """The same robot with every foot a ball of ``radius`` (m)."""
        legs = tuple(dataclasses.replace(leg, foot_radius=radius) for leg in self.legs)
        return dataclasses.replace(self, legs=legs)

    @property
    def foot_names(self) -> list[str]:
        """The 4 foot link names in leg order."""
        return [leg.foot for leg in self.legs]


def example_robot_data_dir() -> Path:
    """Folder of the installed example-robot-data robots (cmeel prefix)."""
    dist = importlib.metadata.distribution("example-robot-data")
    path = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    if not path.is_dir():
        raise FileNotFoundError(f"example-robot-data robots not found at {path}")
    return path


def materialize_urdf(toml_path: Path) -> None:
    """Copy the example-robot-data URDF named in ``source.toml`` beside the toml."""
    source = toml_path.parent / "source.toml"
    if not source.exists():
        return
    with open(source, "rb") as f:
        rel = tomllib.load(f)["example_robot_data"]
    with open(toml_path, "rb") as f:
        target = toml_path.parent / tomllib.load(f)["urdf"]
    src = example_robot_data_dir() / rel
    if not target.exists() or target.read_bytes() != src.read_bytes():
        shutil.copyfile(src, target)


def urdf_foot_sphere(urdf_path: Path, link: str) -> float | None:
    """Radius of the collision sphere of ``link`` centred on its frame, if any."""
    root = ET.parse(urdf_path).getroot()
    for elem in root.findall("link"):
        if elem.get("name") != link:
            continue
        for collision in elem.findall("collision"):
            sphere = collision.find("geometry/sphere")
            origin = collision.find("origin")
            xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
            if sphere is not None and all(abs(v) < 1e-12 for v in xyz):
                return float(sphere.get("radius"))
    return None


def load_robot(toml_path: str | Path) -> Robot:
    """Parse ``robot.toml`` (materializing its URDF if needed) into a :class:`Robot`."""
    toml_path = Path(toml_path).resolve()
    materialize_urdf(toml_path)
    with open(toml_path, "rb") as f:
        data = tomllib.load(f)
    urdf_path = (toml_path.parent / data["urdf"]).resolve()
    if not urdf_path.exists():
        raise FileNotFoundError(f"{toml_path}: URDF {urdf_path} does not exist")

    def radius(leg) -> float:
        # The leg's foot_radius, else the top level's, else the URDF sphere (conventions).
        for value in (leg.get("foot_radius"), data.get("foot_radius")):
            if value is not None:
                return float(value)
        return urdf_foot_sphere(urdf_path, leg["foot"]) or 0.0

    legs = tuple(
        Leg(name=leg["name"], joints=tuple(leg["joints"]), foot=leg["foot"],
            stance=tuple(leg["stance"]) if "stance" in leg else None, foot_radius=radius(leg))
        for leg in data["legs"])
    names = tuple(leg.name for leg in legs)
    if names != LEG_NAMES or any(len(leg.joints) != 3 for leg in legs):
        raise ValueError(f"{toml_path}: need legs {LEG_NAMES} with 3 joints each, got {names}")
    return Robot(name=toml_path.parent.name, toml_path=toml_path,
                 urdf_path=urdf_path, legs=legs)


def default_robot_tomls() -> list[Path]:
    """starleth18 plus every ``verify/robots/*/robot.toml``."""
    tomls = [REPO_DIR / "robots" / "starleth18" / "robot.toml"]
    tomls += sorted((VERIFY_DIR / "robots").glob("*/robot.toml"))
    return tomls
