"""Build the C/C++ benchmark harnesses of verify/bench/.

* ``pinocchio_bench`` from ``pinocchio_bench.cpp`` against the pin wheel in the
  venv (headers and libraries under ``site-packages/cmeel.prefix``; Eigen and
  urdfdom headers from Debian's libeigen3-dev and liburdfdom-headers-dev,
  installed with apt-get when missing and running as root);
* ``casadi_bench_<robot>`` from CasADi-generated C (verify/model_casadi.py);
* ``cg_<robot>/pinocchio_codegen_bench``: Pinocchio's code generation
  (``pinocchio_codegen.cpp`` against the pin wheel's ``pinocchio/codegen/``
  headers and the cmeel-cppad / cmeel-cppadcodegen wheels) writes C for the
  robot, which is compiled with gcc -O3 into ``pinocchio_codegen_bench.c``.

Outputs go to ``target/bench/`` of the workspace.  Run as a script to build
the Pinocchio harness only:  ``.venv/bin/python verify/bench/bench_build.py``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
VERIFY_DIR = BENCH_DIR.parent
REPO_DIR = VERIFY_DIR.parent
OUT_DIR = REPO_DIR / "target" / "bench"
sys.path.insert(0, str(VERIFY_DIR))

# From the wheel's lib/cmake/pinocchio/pinocchioTargets.cmake (INTERFACE_COMPILE_DEFINITIONS).
PIN_DEFINES = [
    "BOOST_MPL_LIMIT_LIST_SIZE=30", "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "BOOST_FUSION_INVOKE_MAX_ARITY=12",
    "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", "PINOCCHIO_WITH_URDFDOM",
    "PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3", "PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0",
    "PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0", "NDEBUG",
]
APT_PACKAGES = ["libeigen3-dev", "liburdfdom-headers-dev"]
EIGEN_DIR = Path("/usr/include/eigen3")
URDF_HEADERS = Path("/usr/include/urdf_model/model.h")


class ToolchainMissing(RuntimeError):
    """No C/C++ compiler on this machine."""


def cmeel_prefix() -> Path:
    """The venv's cmeel prefix (pin wheel's include/ and lib/)."""
    prefix = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
    if not (prefix / "include" / "pinocchio").is_dir():
        raise FileNotFoundError(f"Pinocchio headers not found under {prefix} (pip install pin)")
    return prefix


def compiler(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise ToolchainMissing(f"{name} not found on PATH")
    return path


def ensure_system_headers() -> None:
    """Eigen and urdfdom headers: apt-get install them if missing (root only)."""
    if EIGEN_DIR.is_dir() and URDF_HEADERS.exists():
        return
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        raise RuntimeError(f"missing {EIGEN_DIR} or {URDF_HEADERS}: "
                           f"apt-get install {' '.join(APT_PACKAGES)}")
    print(f"[build] apt-get install -y {' '.join(APT_PACKAGES)}", flush=True)
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    cmd = ["apt-get", "install", "-y", "--no-install-recommends", *APT_PACKAGES]
    if subprocess.run(cmd, env=env).returncode != 0:
        subprocess.run(["apt-get", "update"], env=env, check=True)
        subprocess.run(cmd, env=env, check=True)


def _stale(target: Path, sources: list[Path]) -> bool:
    return not target.exists() or any(s.stat().st_mtime > target.stat().st_mtime for s in sources)


PIN_LIBS = ["pinocchio_parsers", "pinocchio_default", "urdfdom_model", "boost_filesystem",
            "boost_serialization", "boost_system", "console_bridge"]


def _pin_cxx(src: Path, binary: Path, opt: str, extra_libs: list[str], force: bool) -> Path:
    """Compile and link one C++ file against the pin wheel (skipped when up to date)."""
    gxx = compiler("g++")
    prefix = cmeel_prefix()
    lib = prefix / "lib"
    # No -march=native: the wheel is built for baseline x86-64, and a different
    # Eigen alignment/vectorization ABI crashes the URDF-built Model.
    cmd = [gxx, opt, "-std=c++17", *[f"-D{d}" for d in PIN_DEFINES],
           "-isystem", str(prefix / "include"), "-isystem", str(EIGEN_DIR),
           str(src), "-o", str(binary), f"-L{lib}", f"-Wl,-rpath,{lib}",
           *[f"-l{name}" for name in PIN_LIBS + extra_libs]]
    cmd = [c for c in cmd if not c.startswith("-l") or _has_lib(lib, c[2:]) or c == "-ldl"]
    stamp = binary.with_suffix(".cmd")   # rebuild when the command changes
    if (not force and not _stale(binary, [src]) and stamp.exists()
            and stamp.read_text() == " ".join(cmd)):
        return binary
    ensure_system_headers()
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    print("[build] " + " ".join(cmd), flush=True)
    t0 = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"g++ failed on {src.name}:\n" + proc.stderr[-4000:])
    print(f"[build] {binary.name}: {time.monotonic() - t0:.0f} s", flush=True)
    stamp.write_text(" ".join(cmd))
    return binary


def build_pinocchio(force: bool = False) -> Path:
    """Compile pinocchio_bench (one to five minutes); returns the binary path."""
    return _pin_cxx(BENCH_DIR / "pinocchio_bench.cpp", OUT_DIR / "pinocchio_bench", "-O3", [],
                    force)


def build_optimal_native(force: bool = False) -> Path:
    """Compile pinocchio_optimal_bench (native computeMinverse, aba, the derivatives)."""
    return _pin_cxx(BENCH_DIR / "pinocchio_optimal_bench.cpp", OUT_DIR / "pinocchio_optimal_bench",
                    "-O3", [], force)


def build_cpu_clock() -> Path:
    """Compile cpu_clock.c (the calibrated clock loop)."""
    src, binary = BENCH_DIR / "cpu_clock.c", OUT_DIR / "cpu_clock"
    if _stale(binary, [src]):
        OUT_DIR.mkdir(parents=True, exist_ok=True)
        proc = subprocess.run([compiler("gcc"), "-O2", str(src), "-o", str(binary)],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError("gcc failed on cpu_clock.c:\n" + proc.stderr[-4000:])
    return binary


# --------------------------------------------------------------------------
# Pinocchio code generation
# --------------------------------------------------------------------------

CODEGEN_MODELS = ["composite", "freeflyer"]
CODEGEN_KERNELS = ["mass_matrix", "coriolis", "coriolis_rnea", "gravity", "foot_jacobian",
                   "foot_bias"]


def build_codegen_generator(force: bool = False) -> Path:
    """Compile pinocchio_codegen (the C source generator; a few minutes of heavy templates)."""
    return _pin_cxx(BENCH_DIR / "pinocchio_codegen.cpp", OUT_DIR / "pinocchio_codegen", "-O1",
                    ["cppad_lib", "dl"], force)


def build_codegen(robot, force: bool = False) -> tuple[Path, Path]:
    """Generate Pinocchio's C for robot and compile the harness (gcc -O3).

    Returns (binary, layout file).  Timings of each step are printed."""
    generator = build_codegen_generator(force)
    gcc = compiler("gcc")
    out_dir = OUT_DIR / f"cg_{robot.name}"
    layout = out_dir / "layout.txt"
    binary = out_dir / "pinocchio_codegen_bench"
    if force or _stale(layout, [generator, robot.urdf_path, robot.toml_path]):
        shutil.rmtree(out_dir, ignore_errors=True)
        cmd = [str(generator), str(robot.urdf_path), ",".join(robot.foot_names),
               ",".join(robot.joint_names), str(out_dir)]
        print("[build] " + " ".join(cmd), flush=True)
        t0 = time.monotonic()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError("pinocchio_codegen failed:\n" + proc.stderr[-4000:])
        print(f"[build] Pinocchio codegen for {robot.name}: {time.monotonic() - t0:.1f} s", flush=True)
    sources = [out_dir / f"{m}_{k}" / f"{m}_{k}_forward_zero.c"
               for m in CODEGEN_MODELS for k in CODEGEN_KERNELS]
    harness = BENCH_DIR / "pinocchio_codegen_bench.c"
    if force or _stale(binary, sources + [harness]):
        t0 = time.monotonic()
        objects = []
        for src in sources:
            obj = src.with_suffix(".o")
            proc = subprocess.run([gcc, "-O3", "-c", str(src), "-o", str(obj)],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(f"gcc failed on {src}:\n" + proc.stderr[-4000:])
            objects.append(str(obj))
        cmd = [gcc, "-O3", str(harness), *objects, "-o", str(binary), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError("gcc failed:\n" + proc.stderr[-4000:])
        print(f"[build] gcc -O3 of {len(sources)} generated files + harness: "
              f"{time.monotonic() - t0:.1f} s", flush=True)
    return binary, layout


OPTIMAL_CG_KERNELS = ["minv", "aba", "rnea_derivatives", "aba_derivatives"]


def build_optimal_codegen_generator(force: bool = False) -> Path:
    """Compile pinocchio_optimal_codegen (CodeGenMinv, CodeGenABA, CodeGen*Derivatives)."""
    return _pin_cxx(BENCH_DIR / "pinocchio_optimal_codegen.cpp",
                    OUT_DIR / "pinocchio_optimal_codegen", "-O1", ["cppad_lib", "dl"], force)


def build_optimal_codegen(robot, kernels: list[str] | None = None,
                          force: bool = False) -> tuple[Path, Path, dict]:
    """Generate Pinocchio's C of the optimal-control kernels for robot, compile it with
    gcc -O3 and link pinocchio_optimal_codegen_bench.c against it.

    Returns (binary, layout file, seconds per step: generation per model/kernel from
    kernels.txt, and gcc per generated file)."""
    kernels = kernels or OPTIMAL_CG_KERNELS
    generator = build_optimal_codegen_generator(force)
    gcc = compiler("gcc")
    out_dir = OUT_DIR / f"cg_optimal_{robot.name}"
    layout = out_dir / "layout.txt"
    stamp = out_dir / "kernels.arg"
    binary = out_dir / "pinocchio_optimal_codegen_bench"
    seconds: dict = {}
    if (force or _stale(layout, [generator, robot.urdf_path, robot.toml_path])
            or not stamp.exists() or stamp.read_text() != ",".join(kernels)):
        shutil.rmtree(out_dir, ignore_errors=True)
        cmd = [str(generator), str(robot.urdf_path), ",".join(robot.joint_names), str(out_dir),
               ",".join(kernels)]
        print("[build] " + " ".join(cmd), flush=True)
        t0 = time.monotonic()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError("pinocchio_optimal_codegen failed:\n" + proc.stderr[-4000:])
        print(proc.stderr, end="", flush=True)
        print(f"[build] Pinocchio optimal codegen for {robot.name}: "
              f"{time.monotonic() - t0:.1f} s", flush=True)
        stamp.write_text(",".join(kernels))
    for line in (out_dir / "kernels.txt").read_text().splitlines():
        m, k, _, _, s = line.split()
        seconds[f"generate {m} {k}"] = float(s)
    sources = [out_dir / f"{m}_{k}" / f"{m}_{k}_forward_zero.c"
               for m in CODEGEN_MODELS for k in kernels]
    harness = BENCH_DIR / "pinocchio_optimal_codegen_bench.c"
    times_file = out_dir / "gcc_seconds.txt"
    defines = [f"-DHAVE_{k.upper()}" for k in kernels]
    if force or _stale(binary, sources + [harness]):
        objects, lines = [], []
        for src in sources:
            obj = src.with_suffix(".o")
            t0 = time.monotonic()
            proc = subprocess.run([gcc, "-O3", "-c", str(src), "-o", str(obj)],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(f"gcc failed on {src}:\n" + proc.stderr[-4000:])
            dt = time.monotonic() - t0
            lines.append(f"{src.parent.name} {dt:.1f} {src.stat().st_size}")
            print(f"[build] gcc -O3 {src.name} ({src.stat().st_size / 1e6:.1f} MB): {dt:.1f} s",
                  flush=True)
            objects.append(str(obj))
        cmd = [gcc, "-O3", *defines, str(harness), *objects, "-o", str(binary), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError("gcc failed:\n" + proc.stderr[-4000:])
        times_file.write_text("\n".join(lines) + "\n")
    if times_file.exists():
        for line in times_file.read_text().splitlines():
            name, dt, size = line.split()
            seconds[f"gcc {name} ({int(size) / 1e6:.1f} MB of C)"] = float(dt)
    return binary, layout, seconds


def _has_lib(lib: Path, name: str) -> bool:
    return any(lib.glob(f"lib{name}.so*")) or any(lib.glob(f"lib{name}.a"))


# --------------------------------------------------------------------------
# CasADi
# --------------------------------------------------------------------------

CASADI_KERNELS = {
    # bench kernel name -> outputs of model_casadi.build_function
    "mass_matrix": ["M"], "coriolis": ["V"], "gravity": ["G"], "foot_jacobian": ["J"],
    "foot_bias": ["Jdot_qd"], "stance_map": ["S"], "edge_rows": ["L1", "L2"],
    "all": ["M", "V", "G", "J", "Jdot_qd", "feet", "S", "L1", "L2"],
}


def generate_casadi(robot, out_dir: Path) -> Path:
    """Write casadi_kernels.c (one C function per kernel) for robot; returns its path."""
    import casadi as ca
    from model_casadi import KERNELS, build_function

    full = build_function(robot)
    q, qd = ca.SX.sym("q", 18), ca.SX.sym("qd", 18)
    # Level ground (every normal world z), as the other implementations are timed.
    outputs = dict(zip(KERNELS, full(q, qd, ca.DM([0.0, 0.0, 1.0] * 4))))
    gen = ca.CodeGenerator("casadi_kernels.c", {"with_header": True, "casadi_real": "double"})
    for name, outs in CASADI_KERNELS.items():
        # Each kernel's own expression graph (only the nodes its outputs need),
        # with CasADi's common-subexpression elimination.
        gen.add(ca.Function(f"k_{name}", [q, qd], [outputs[o] for o in outs], {"cse": True}))
    out_dir.mkdir(parents=True, exist_ok=True)
    gen.generate(str(out_dir) + os.sep)
    return out_dir / "casadi_kernels.c"


def build_casadi(robot, force: bool = False) -> Path:
    """Generate the CasADi C for robot, compile it (gcc -O3) and link the harness."""
    gcc = compiler("gcc")
    out_dir = OUT_DIR / f"casadi_{robot.name}"
    c_file, obj = out_dir / "casadi_kernels.c", out_dir / "casadi_kernels.o"
    binary = out_dir / "casadi_bench"
    model_sources = [robot.urdf_path, robot.toml_path, VERIFY_DIR / "model_casadi.py"]
    stamp = out_dir / "casadi_kernels.cmd"   # regenerate when the settings change
    settings = f"{CASADI_KERNELS!r} cse=True gcc -O3"
    if (force or _stale(obj, model_sources) or not stamp.exists()
            or stamp.read_text() != settings):
        print(f"[build] CasADi C for {robot.name}", flush=True)
        generate_casadi(robot, out_dir)
        lines = sum(1 for _ in open(c_file))
        cmd = [gcc, "-O3", "-c", str(c_file), "-o", str(obj)]
        print("[build] " + " ".join(cmd) + f"  ({lines} generated lines; a few minutes)", flush=True)
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError("gcc failed:\n" + proc.stderr[-4000:])
        stamp.write_text(settings)
    harness = BENCH_DIR / "casadi_bench.c"
    if force or _stale(binary, [obj, harness]):
        cmd = [gcc, "-O3", "-I", str(out_dir), str(harness), str(obj), "-o", str(binary), "-lm"]
        print("[build] " + " ".join(cmd), flush=True)
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError("gcc failed:\n" + proc.stderr[-4000:])
    return binary


if __name__ == "__main__":
    print(build_pinocchio(force="--force" in sys.argv))
