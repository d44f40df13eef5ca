"""MuJoCo scene of a pushrec robot, generated with ``mujoco.MjSpec`` from the URDF.

Nothing here is hand-copied XML: the URDF named by ``robot.toml`` is parsed,
fixed joints are folded (a massless fixed child such as ``LF_FOOT`` becomes a
site plus the foot sphere), a massless link between two joints (the hip link
between HAA and HFE) is merged, both hinges being placed in the next body, and
the root link gets a free joint.  Meshes and URDF collision geometry are ignored:
the only collision geometry is one sphere per foot.

Scene settings (see ``SceneSettings``; measured in ``test_state.py``):

* timestep 0.5 ms, ``implicitfast`` integrator, Newton solver;
* ``cone = elliptic``, ``impratio = 10``;
* foot spheres *centred at the foot point*.  A robot with ball feet
  (``foot_radius`` in robot.toml or the URDF's foot sphere, see the
  conventions) gets spheres of its own radius and the floor through the origin:
  the model's contact point ``p - r n`` and MuJoCo's lowest sphere point are the
  same point.  A point-foot robot gets r = 0.001 m (``SceneSettings.foot_radius``
  overrides either) and the floor plane is offset by ``r_mujoco - r_model``
  along its normal, so the model's contact point of a touching foot lies
  exactly on the project's ground plane through the origin.  For point feet:  A sphere centred at the foot point transmits no moment about it,
  so the foot acts as a point contact at the foot point -- but it *rolls*: when
  the shank pitches by dtheta the sphere centre (the foot point) moves by
  r*dtheta without any slip.  With the r = 0.01 m of the notes that rolling
  alone is ~0.2 mm for a 50 N push (measured: 0.197 mm at r = 0.01, 0.039 mm at
  0.002, 0.020 mm at 0.001, identical with impratio 100, noslip or a 0.25 ms
  step), so r = 0.001 m is used and the foot-point displacement is a fair
  sliding measure (rolling <= r * shank rotation, 0.05 mm per 0.05 rad);
* an initial penetration of 5.4e-6 m (``initial_penetration``; the static
  penetration of the contact) so the contacts are active at the first step;
* rigid ground: solref (0.002, 1), solimp (0.99, 0.99, 0.001), condim 3,
  friction mu = the scenario's ``terrain.mu`` (MuJoCo combines geom frictions
  with max, both geoms get mu).  solimp 0.999 (the notes' value) holds a
  standing robot but *chatters* under a push: single ticks with a foot's
  contact force 0 followed by a ~190 N spike (82 such ticks in 2.5 s of case A,
  optimal law), and the feet then slide 7-10 mm; at 0.99 (also 0.98, 0.95)
  there are none and the feet move < 0.5 mm (0.995: 4 ticks, 0.8 mm; smaller
  timestep 0.25 ms or noslip did not cure 0.999);
* motors: one torque actuator per leg joint, in leg order (LF, LH, RH, RF;
  HAA, HFE, KFE), gear 1, ctrlrange +-effort from the URDF (30 N m);
* joint limits from the URDF (``compiler.degree = False``), no armature, no
  joint damping or friction;
* terrains: ``flat`` (plane through the origin), ``incline`` (the plane rotated
  about y by -incline so it rises along +x, same contact frame as
  runtime/src/terrain.rs), ``soft`` (see below).

Soft ground (``terrain.kind = "soft"``), per-foot spring-damper K, C along the
normal, tangential directions held by friction:

* default ``soft_model = "pad"`` -- exact.  Under each foot a pad body (a box)
  rides on a slide joint along the ground normal with joint stiffness K and
  joint damping C (spring reference: pad top on the ground plane).  The foot
  sphere touches the pad with the rigid contact above, so the normal force on
  the foot is K*depth + C*depth_rate of *that foot's* spring, exactly the
  project's model (runtime/src/sim/dynamics.rs ``add_springs``), unilateral
  because the foot can leave the pad.  The pad is fixed tangentially (slide
  joint only), so the tangential force is Coulomb friction with mu -- the
  project holds the tangential directions bilaterally; MuJoCo limits them by mu,
  which is what the sliding metric looks at.  Pad mass ``pad_mass`` (default
  0.05 kg) with gravity compensation, so it adds only 0.05 kg of inertia under
  each foot (spring-pad frequency sqrt(K/m) = 1414 rad/s, omega*dt = 0.71 at
  0.5 ms: stable).
* ``soft_model = "solref"`` -- the MuJoCo-native alternative, approximate.
  A floor plane with solref = (-k, -b) (direct mode).  MuJoCo's contact
  parameters are per *contact*, not per foot; a sphere on a plane makes one
  contact, so per contact = per foot here.  But direct-mode k, b are
  acceleration-level: the reference acceleration is a_ref = -b v - k d r, and
  the force is f = d (a_ref - a0) / A, A being the contact's inverse effective
  mass.  A force spring K [N/m] therefore maps to k = K*A, b = C*A, with A
  taken here as MuJoCo's ``body_invweight0`` of the shank (the diagonal
  approximation MuJoCo itself uses for R), and with d close to 1 the solver
  drives the contact to follow a_ref regardless of load, so the static sink is
  not m g / 4 / K.  Kept for comparison; the pad model is the one reported.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import xml.etree.ElementTree as ET
import sys
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
sys.path.insert(0, str(HERE.parent))
from robot_toml import load_robot as load_robot_toml  # noqa: E402
ROBOT_TOML = REPO / "robots" / "starleth18" / "robot.toml"
LEG_NAMES = ("LF", "LH", "RH", "RF")
GRAVITY = 9.81


# ----------------------------------------------------------------------------- URDF

def _floats(text: str | None, n: int = 3, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    v = np.array([float(x) for x in text.split()])
    assert v.size == n, text
    return v


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF rpy: R = Rz(y) Ry(p) Rx(r)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def mat_to_quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    return q


@dataclasses.dataclass
class Inertial:
    mass: float
    com: np.ndarray        # in the link frame
    inertia: np.ndarray    # 3x3 about the com, in the link frame


@dataclasses.dataclass
class Joint:
    name: str
    kind: str
    parent: str
    child: str
    R: np.ndarray
    p: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    effort: float


@dataclasses.dataclass
class Urdf:
    links: dict[str, Inertial | None]
    joints: dict[str, Joint]

    def child_joints(self, link: str) -> list[Joint]:
        return [j for j in self.joints.values() if j.parent == link]

    def root(self) -> str:
        children = {j.child for j in self.joints.values()}
        roots = [l for l in self.links if l not in children]
        assert len(roots) == 1, roots
        return roots[0]


def parse_urdf(path: Path) -> Urdf:
    tree = ET.parse(path).getroot()
    links: dict[str, Inertial | None] = {}
    for link in tree.findall("link"):
        inert = link.find("inertial")
        if inert is None:
            links[link.get("name")] = None
            continue
        origin = inert.find("origin")
        com = _floats(origin.get("xyz") if origin is not None else None)
        rot = rpy_matrix(_floats(origin.get("rpy") if origin is not None else None))
        m = float(inert.find("mass").get("value"))
        i = inert.find("inertia").attrib
        I = np.array([[float(i.get("ixx", 0)), float(i.get("ixy", 0)), float(i.get("ixz", 0))],
                      [float(i.get("ixy", 0)), float(i.get("iyy", 0)), float(i.get("iyz", 0))],
                      [float(i.get("ixz", 0)), float(i.get("iyz", 0)), float(i.get("izz", 0))]])
        links[link.get("name")] = Inertial(m, com, rot @ I @ rot.T)
    joints = {}
    for j in tree.findall("joint"):
        origin = j.find("origin")
        lim = j.find("limit")
        axis = j.find("axis")
        joints[j.get("name")] = Joint(
            name=j.get("name"), kind=j.get("type"),
            parent=j.find("parent").get("link"), child=j.find("child").get("link"),
            R=rpy_matrix(_floats(origin.get("rpy") if origin is not None else None)),
            p=_floats(origin.get("xyz") if origin is not None else None),
            axis=_floats(axis.get("xyz") if axis is not None else None, default=0.0) if axis is not None else np.array([1.0, 0, 0]),
            lower=float(lim.get("lower", 0)) if lim is not None else 0.0,
            upper=float(lim.get("upper", 0)) if lim is not None else 0.0,
            effort=float(lim.get("effort", 0)) if lim is not None else 0.0)
    return Urdf(links, joints)


# ----------------------------------------------------------------------------- robot / scenario

@dataclasses.dataclass(frozen=True)
class RobotInfo:
    toml_path: Path
    urdf_path: Path
    legs: tuple[tuple[str, tuple[str, str, str], str, tuple[float, float, float]], ...]
    foot_radii: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)   # m, the model's ball feet (0 = point)

    @property
    def joint_names(self) -> list[str]:
        return [j for leg in self.legs for j in leg[1]]

    @property
    def foot_names(self) -> list[str]:
        return [leg[2] for leg in self.legs]

    @property
    def stance(self) -> np.ndarray:
        return np.array([a for leg in self.legs for a in leg[3]])


def load_robot(toml_path: Path = ROBOT_TOML) -> RobotInfo:
    data = tomllib.loads(Path(toml_path).read_text())
    legs = tuple((l["name"], tuple(l["joints"]), l["foot"], tuple(l["stance"])) for l in data["legs"])
    assert tuple(l[0] for l in legs) == LEG_NAMES, legs
    radii = tuple(load_robot_toml(toml_path).foot_radii)
    return RobotInfo(Path(toml_path), Path(toml_path).parent / data["urdf"], legs, radii)


@dataclasses.dataclass
class Terrain:
    kind: str = "flat"
    mu: float = 0.25
    incline_deg: float = 0.0
    stiffness: float = 1e5
    damping: float = 50.0

    @property
    def frame(self) -> np.ndarray:
        """Columns: tangent 1 (up the slope), tangent 2 (+y), normal (runtime/src/terrain.rs)."""
        a = math.radians(self.incline_deg)
        s, c = math.sin(a), math.cos(a)
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])

    @property
    def normal(self) -> np.ndarray:
        return self.frame[:, 2]

    @property
    def base_pitch(self) -> float:
        return -math.radians(self.incline_deg)


def load_scenario(path: Path) -> dict:
    return tomllib.loads(Path(path).read_text())


def terrain_of(scenario: dict) -> Terrain:
    t = scenario["terrain"]
    return Terrain(kind=t["kind"], mu=float(t["mu"]), incline_deg=float(t.get("incline_deg", 0.0)),
                   stiffness=float(t.get("stiffness", 1e5)), damping=float(t.get("damping", 50.0)))


@dataclasses.dataclass
class SceneSettings:
    timestep: float = 0.0005
    foot_radius: float | None = None  # m; None: the robot's own, 0.001 for point feet
    solref: tuple[float, float] = (0.002, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.99, 0.99, 0.001, 0.5, 2.0)
    impratio: float = 10.0
    cone: str = "elliptic"
    integrator: str = "implicitfast"
    soft_model: str = "pad"          # "pad" (exact K, C per foot) or "solref" (direct mode)
    pad_mass: float = 0.05
    pad_half: float = 0.1           # half side of the pad box, m
    iterations: int = 100
    tolerance: float = 1e-10
    noslip_iterations: int = 0
    # Initial foot penetration, m: the static penetration of the rigid contact
    # (measured 5.4e-6 m at solimp 0.99; 5e-7 m at 0.999).  With the feet exactly touching, the first step has no
    # active contact; the holding torques then swing the light legs for one step
    # and the feet land with tangential speed and slide ~0.2 mm.
    initial_penetration: float = 5.4e-6


# ----------------------------------------------------------------------------- building

def sphere_radius(robot: RobotInfo, settings: SceneSettings) -> tuple[float, float]:
    """(MuJoCo foot sphere radius, floor offset along the normal), m: the robot's
    own radius and no offset for ball feet, else 0.001 m (or the setting) and an
    offset that puts the model's contact points on the project's plane."""
    model = set(robot.foot_radii)
    if len(model) != 1:
        raise ValueError(f"the scene needs one foot radius for all feet, robot has {robot.foot_radii}")
    model_r = model.pop()
    r = settings.foot_radius if settings.foot_radius is not None else (model_r or 0.001)
    return r, r - model_r


@dataclasses.dataclass
class Scene:
    model: mujoco.MjModel
    spec: mujoco.MjSpec
    robot: RobotInfo
    terrain: Terrain
    settings: SceneSettings
    base_body: int
    joint_qpos: np.ndarray      # qpos address of each leg joint, leg order
    joint_dof: np.ndarray       # dof address of each leg joint
    foot_sites: np.ndarray      # site id per foot
    foot_geoms: np.ndarray      # geom id per foot sphere
    pad_joints: np.ndarray      # slide joint ids of the soft pads (empty otherwise)
    total_mass: float


def build_scene(terrain: Terrain, robot: RobotInfo | None = None,
                settings: SceneSettings | None = None) -> Scene:
    robot = robot or load_robot()
    settings = settings or SceneSettings()
    urdf = parse_urdf(robot.urdf_path)
    spec = mujoco.MjSpec()
    spec.modelname = "pushrec_" + robot.urdf_path.stem
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    opt = spec.option
    opt.timestep = settings.timestep
    opt.gravity = [0.0, 0.0, -GRAVITY]
    opt.cone = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}[settings.cone]
    opt.impratio = settings.impratio
    opt.integrator = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                      "euler": mujoco.mjtIntegrator.mjINT_EULER,
                      "rk4": mujoco.mjtIntegrator.mjINT_RK4}[settings.integrator]
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.iterations = settings.iterations
    opt.tolerance = settings.tolerance
    opt.noslip_iterations = settings.noslip_iterations

    r, offset = sphere_radius(robot, settings)
    mu = terrain.mu
    friction = [mu, 0.005, 0.0001]
    foot_set = set(robot.foot_names)

    def set_inertial(body, inertial: Inertial | None):
        if inertial is None or inertial.mass <= 0.0:
            return
        body.mass = inertial.mass
        body.ipos = inertial.com
        I = inertial.inertia
        body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        body.explicitinertial = True

    def fold_fixed(link: str, into_body, R: np.ndarray, p: np.ndarray, inertial_acc: list):
        """Folds `link` (pose R, p in the body frame) and its fixed descendants into `into_body`."""
        inert = urdf.links[link]
        if inert is not None and inert.mass > 0:
            inertial_acc.append(Inertial(inert.mass, R @ inert.com + p, R @ inert.inertia @ R.T))
        if link in foot_set:
            site = into_body.add_site()
            site.name = link
            site.pos = p
            site.size = [0.005, 0, 0]
            g = into_body.add_geom()
            g.name = link + "_sphere"
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = [r, 0, 0]
            g.pos = p
            g.friction = friction
            g.solref = list(settings.solref)
            g.solimp = list(settings.solimp)
            g.condim = 3
            g.contype = 1
            g.conaffinity = 1
        for j in urdf.child_joints(link):
            if j.kind == "fixed":
                fold_fixed(j.child, into_body, R @ j.R, R @ j.p + p, inertial_acc)

    def moving_joints(link: str, R: np.ndarray = np.eye(3), p: np.ndarray = np.zeros(3)) -> list[Joint]:
        """The moving joints below `link` and its fixed descendants, each with its
        origin re-expressed in `link`'s frame (a fixed chain such as HyQ's
        base_link → trunk carries the legs)."""
        found = []
        for j in urdf.child_joints(link):
            if j.kind == "fixed":
                found += moving_joints(j.child, R @ j.R, R @ j.p + p)
            else:
                found.append(dataclasses.replace(j, R=R @ j.R, p=R @ j.p + p))
        return found

    def combine(parts: list[Inertial]) -> Inertial | None:
        if not parts:
            return None
        m = sum(x.mass for x in parts)
        c = sum(x.mass * x.com for x in parts) / m
        I = np.zeros((3, 3))
        for x in parts:
            d = x.com - c
            I += x.inertia + x.mass * (d @ d * np.eye(3) - np.outer(d, d))
        return Inertial(m, c, I)

    def add_link(link: str, parent_body, pending: list[Joint], R: np.ndarray, p: np.ndarray):
        """Adds `link` as a body, reached through the moving joints `pending` (outermost first)."""
        parts: list[Inertial] = []
        inert_here = urdf.links[link]
        moving_children = moving_joints(link)
        # Mass of this link and its fixed descendants (computed without adding sites yet).
        massless = (inert_here is None or inert_here.mass <= 0) and not any(
            urdf.links[j.child] is not None and urdf.links[j.child].mass > 0
            for j in urdf.child_joints(link) if j.kind == "fixed")
        if pending and massless and len(moving_children) == 1 and link not in foot_set:
            # Merge: carry the pending joints into the next body.
            j2 = moving_children[0]
            add_link(j2.child, parent_body, pending + [j2], R @ j2.R, R @ j2.p + p)
            return
        body = parent_body.add_body()
        body.name = link
        body.pos = p
        body.quat = mat_to_quat(R)
        # Pending joints: joint k sits at the frame T_k (relative to the parent
        # body); in this body's frame T_body = R, p its pose is T_body^-1 T_k.
        Tk_R, Tk_p = np.eye(3), np.zeros(3)
        for k, jn in enumerate(pending):
            Tk_p = Tk_R @ jn.p + Tk_p
            Tk_R = Tk_R @ jn.R
            jr = R.T @ Tk_R
            jp = R.T @ (Tk_p - p)
            joint = body.add_joint()
            joint.name = jn.name
            joint.type = {"revolute": mujoco.mjtJoint.mjJNT_HINGE, "continuous": mujoco.mjtJoint.mjJNT_HINGE,
                          "prismatic": mujoco.mjtJoint.mjJNT_SLIDE}[jn.kind]
            joint.axis = jr @ (jn.axis / np.linalg.norm(jn.axis))
            joint.pos = jp
            if jn.kind != "continuous" and jn.upper > jn.lower:
                joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                joint.range = [jn.lower, jn.upper]
            joint.armature = 0.0
        fold_fixed(link, body, np.eye(3), np.zeros(3), parts)
        inert = combine(parts)
        set_inertial(body, inert)
        for j in moving_children:
            add_link(j.child, body, [j], j.R, j.p)
        return body

    root = urdf.root()
    add_link(root, spec.worldbody, [], np.eye(3), np.zeros(3))
    base = spec.body(root)
    base.add_freejoint().name = "root"

    # Motors in leg order.
    for jname in robot.joint_names:
        a = spec.add_actuator()
        a.name = jname
        a.target = jname
        a.trntype = mujoco.mjtTrn.mjTRN_JOINT
        a.set_to_motor()
        a.gear = [1, 0, 0, 0, 0, 0]
        effort = urdf.joints[jname].effort
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.ctrlrange = [-effort, effort]

    # Ground.
    n = terrain.normal
    quat_ground = mat_to_quat(terrain.frame)
    if terrain.kind in ("flat", "incline") or (terrain.kind == "soft" and settings.soft_model == "solref"):
        g = spec.worldbody.add_geom()
        g.name = "floor"
        g.type = mujoco.mjtGeom.mjGEOM_PLANE
        g.size = [5, 5, 0.1]
        g.pos = -offset * n
        g.quat = quat_ground
        g.friction = friction
        g.condim = 3
        g.solimp = list(settings.solimp)
        g.solref = list(settings.solref)
        if terrain.kind == "soft":
            # Filled in after a first compile (needs the shank invweight), see below.
            pass
    elif terrain.kind != "soft":
        raise ValueError(f"unknown terrain kind {terrain.kind!r}")

    model = spec.compile()
    if terrain.kind == "soft":
        q0 = standing_qpos_guess(model, robot, terrain, settings)
        data = mujoco.MjData(model)
        data.qpos[:] = q0
        mujoco.mj_kinematics(model, data)
        feet = [data.site_xpos[model.site(f).id].copy() for f in robot.foot_names]
        if settings.soft_model == "pad":
            for fname, fp in zip(robot.foot_names, feet):
                pad = spec.worldbody.add_body()
                pad.name = fname + "_pad"
                # Pad top at -offset along n (contact point on the plane at zero spring deflection).
                on_plane = fp - (n @ fp) * n
                pad.pos = on_plane - (offset + 0.02) * n
                pad.quat = quat_ground
                pad.mass = settings.pad_mass
                pad.fullinertia = [1e-4, 1e-4, 1e-4, 0, 0, 0]
                pad.explicitinertial = True
                pad.gravcomp = 1.0
                sj = pad.add_joint()
                sj.name = fname + "_spring"
                sj.type = mujoco.mjtJoint.mjJNT_SLIDE
                sj.axis = [0, 0, 1]
                sj.stiffness = [terrain.stiffness, 0.0, 0.0]
                sj.damping = [terrain.damping, 0.0, 0.0]
                sj.springref = 0.0
                sj.armature = 0.0
                pg = pad.add_geom()
                pg.name = fname + "_padgeom"
                pg.type = mujoco.mjtGeom.mjGEOM_BOX
                pg.size = [settings.pad_half, settings.pad_half, 0.02]
                pg.friction = friction
                pg.condim = 3
                pg.solimp = list(settings.solimp)
                pg.solref = list(settings.solref)
                pg.contype = 2        # pads touch feet only, not each other
                pg.conaffinity = 1
        else:
            A = float(np.mean([model.body_invweight0[model.site_bodyid[model.site(f).id], 0]
                               for f in robot.foot_names]))
            floor = spec.geom("floor")
            floor.solref = [-terrain.stiffness * A, -terrain.damping * A]
            floor.solimp = [0.95, 0.95, 0.001, 0.5, 2.0]
            for f in robot.foot_names:
                spec.geom(f + "_sphere").solref = [-terrain.stiffness * A, -terrain.damping * A]
                spec.geom(f + "_sphere").solimp = [0.95, 0.95, 0.001, 0.5, 2.0]
        model = spec.compile()

    joint_qpos = np.array([model.jnt_qposadr[model.joint(j).id] for j in robot.joint_names])
    joint_dof = np.array([model.jnt_dofadr[model.joint(j).id] for j in robot.joint_names])
    foot_sites = np.array([model.site(f).id for f in robot.foot_names])
    foot_geoms = np.array([model.geom(f + "_sphere").id for f in robot.foot_names])
    pads = np.array([model.joint(f + "_spring").id for f in robot.foot_names]) \
        if terrain.kind == "soft" and settings.soft_model == "pad" else np.zeros(0, dtype=int)
    base_id = model.body(root).id
    total = float(sum(model.body_mass[b] for b in range(model.nbody)
                      if b != 0 and not model.body(b).name.endswith("_pad")))
    return Scene(model, spec, robot, terrain, settings, base_id, joint_qpos, joint_dof,
                 foot_sites, foot_geoms, pads, total)


def standing_q(model: mujoco.MjModel, robot: RobotInfo, terrain: Terrain,
               settings: SceneSettings) -> np.ndarray:
    """The project's nominal standing q (runtime/src/sim/standing.rs): stance joints,
    base pitched with the slope, x = y = 0, z such that the mean foot height along
    the normal is zero (minus the static spring sink m g / 4 / K on soft ground)."""
    from state import from_q  # local import: state imports scene
    q = np.zeros(18)
    q[4] = terrain.base_pitch
    q[6:] = robot.stance
    data = mujoco.MjData(model)
    joint_qpos = np.array([model.jnt_qposadr[model.joint(j).id] for j in robot.joint_names])
    data.qpos[:], _ = from_q(q, np.zeros(18), joint_qpos, model)
    mujoco.mj_kinematics(model, data)
    n = terrain.normal
    heights = [n @ data.site_xpos[model.site(f).id] - r
               for f, r in zip(robot.foot_names, robot.foot_radii)]
    mass = float(sum(model.body_mass[b] for b in range(1, model.nbody)
                     if not model.body(b).name.endswith("_pad")))
    sink = mass * GRAVITY / 4.0 / terrain.stiffness if terrain.kind == "soft" else 0.0
    sink += settings.initial_penetration
    q[2] = -(np.mean(heights) + sink) / n[2]
    return q


def standing_qpos_guess(model, robot, terrain, settings) -> np.ndarray:
    from state import from_q
    joint_qpos = np.array([model.jnt_qposadr[model.joint(j).id] for j in robot.joint_names])
    q = standing_q(model, robot, terrain, settings)
    return from_q(q, np.zeros(18), joint_qpos, model)[0]


def initial_state(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qpos, qvel) of the nominal stance at rest, feet on the ground
    (pads pre-compressed by their static share on soft ground)."""
    from state import from_q
    m = scene.model
    q = standing_q(m, scene.robot, scene.terrain, scene.settings)
    qpos, qvel = from_q(q, np.zeros(18), scene.joint_qpos, m)
    if scene.pad_joints.size:
        sink = scene.total_mass * GRAVITY / 4.0 / scene.terrain.stiffness
        for jid in scene.pad_joints:
            qpos[m.jnt_qposadr[jid]] = -sink
    return q, qpos, qvel


if __name__ == "__main__":
    import sys
    kind = sys.argv[1] if len(sys.argv) > 1 else "flat"
    t = Terrain(kind=kind, incline_deg=10.0 if kind == "incline" else 0.0)
    sc = build_scene(t)
    print(sc.spec.to_xml())
