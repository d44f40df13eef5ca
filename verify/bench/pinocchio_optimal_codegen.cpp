// Pinocchio's code generation (pinocchio/codegen/, CppADCodeGen) of the
// quantities of pushrec's kernels for optimal control (issue 26): writes one C
// function per kernel and root joint, as pinocchio_codegen.cpp does for M, V,
// G, J and Jdot qd.
//
//   pinocchio_optimal_codegen URDF JOINTS OUTDIR [KERNELS]
//
// URDF    robot description;
// JOINTS  comma-separated leg joint names in coordinate order (12);
// OUTDIR  folder for the sources;
// KERNELS comma-separated subset of the kernels below (default: all).
//
// Models: composite root PX,PY,PZ,RZ,RY,RX ("composite", pushrec's coordinates)
// and JointModelFreeFlyer ("freeflyer"). Every kernel is one of Pinocchio's own
// CodeGen classes; their outputs (Minv, dtau_dq, ...) are protected members
// filled only by evalFunction(), which the harness does not use: it calls the
// generated <model>_<kernel>_forward_zero(in, out, atomic) directly, so the
// outputs are read in the generated y layout given here. The subclasses below
// only switch off the Jacobian tape that CodeGenABA builds by default (forward
// evaluation is what is timed).
//
// Kernels (x input, y output; Pinocchio's layout):
//   minv             CodeGenMinv: x = q, y = upper triangle of M^-1 row by row (171)
//   aba              CodeGenABA: x = [q, v, tau], y = ddq (nv)
//   rnea_derivatives CodeGenRNEADerivatives: x = [q, v, a],
//                    y = dtau_dq, dtau_dv, dtau_da (each nv x nv, row-major)
//   aba_derivatives  CodeGenABADerivatives: x = [q, v, tau],
//                    y = dddq_dq, dddq_dv, dddq_dtau (each nv x nv, row-major)
//
// Also writes OUTDIR/layout.txt (as pinocchio_codegen) and OUTDIR/kernels.txt
// ("MODEL KERNEL n_in n_out seconds" per function; seconds = tape + C source).
#include <pinocchio/codegen/cppadcg.hpp>  // must come before the other Pinocchio headers

#include <pinocchio/codegen/cppadcg-algo.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Base = pin::CodeGenBase<double>;

static std::vector<std::string> split(const std::string &s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

// Pinocchio's CodeGenABA without the Jacobian of ddq (its default builds one).
struct CodeGenABAForward : pin::CodeGenABA<double> {
  CodeGenABAForward(const Model &model, const std::string &name)
      : pin::CodeGenABA<double>(model, name, name) {
    build_jacobian = false;
  }
};

static void generate(Base &gen, const std::string &dir) {
  gen.initLib();
  CppAD::cg::ModelLibraryCSourceGen<double> lib(gen.codeGenerator());
  CppAD::cg::SaveFilesModelLibraryProcessor<double>::saveLibrarySourcesTo(lib, dir);
}

static void generate_model(const std::string &label, const pin::Model &model,
                           const std::vector<std::string> &kernels, const std::string &out_dir,
                           std::ofstream &manifest) {
  auto want = [&](const std::string &k) {
    return std::find(kernels.begin(), kernels.end(), k) != kernels.end();
  };
  auto emit = [&](const std::string &kernel, Base &gen, double t_tape) {
    const auto t0 = std::chrono::steady_clock::now();
    generate(gen, out_dir + "/" + label + "_" + kernel);
    const double s =
        t_tape + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    manifest << label << " " << kernel << " " << gen.getInputDimension() << " "
             << gen.getOutputDimension() << " " << s << "\n";
    manifest.flush();
    std::cerr << "[codegen] " << label << " " << kernel << ": " << s << " s\n";
  };
  const std::string p = label + "_";
  using clock = std::chrono::steady_clock;
  auto since = [](clock::time_point t0) {
    return std::chrono::duration<double>(clock::now() - t0).count();
  };
  if (want("minv")) {
    auto t0 = clock::now();
    pin::CodeGenMinv<double> gen(model, p + "minv", p + "minv");
    emit("minv", gen, since(t0));
  }
  if (want("aba")) {
    auto t0 = clock::now();
    CodeGenABAForward gen(model, p + "aba");
    emit("aba", gen, since(t0));
  }
  if (want("rnea_derivatives")) {
    auto t0 = clock::now();
    pin::CodeGenRNEADerivatives<double> gen(model, p + "rnea_derivatives", p + "rnea_derivatives");
    emit("rnea_derivatives", gen, since(t0));
  }
  if (want("aba_derivatives")) {
    auto t0 = clock::now();
    pin::CodeGenABADerivatives<double> gen(model, p + "aba_derivatives", p + "aba_derivatives");
    emit("aba_derivatives", gen, since(t0));
  }
}

int main(int argc, char **argv) {
  if (argc != 4 && argc != 5) {
    std::cerr << "usage: " << argv[0] << " URDF JOINTS OUTDIR [KERNELS]\n";
    return 2;
  }
  const std::string urdf = argv[1], out_dir = argv[3];
  const auto joint_names = split(argv[2]);
  const auto kernels = split(argc == 5 ? argv[4] : "minv,aba,rnea_derivatives,aba_derivatives");
  if (joint_names.size() != 12) {
    std::cerr << "need 12 joints\n";
    return 2;
  }
  try {
    pin::JointModelComposite composite;
    composite.addJoint(pin::JointModelPX());
    composite.addJoint(pin::JointModelPY());
    composite.addJoint(pin::JointModelPZ());
    composite.addJoint(pin::JointModelRZ());
    composite.addJoint(pin::JointModelRY());
    composite.addJoint(pin::JointModelRX());
    const std::vector<std::pair<std::string, pin::Model::JointModel>> roots = {
        {"composite", pin::Model::JointModel(composite)},
        {"freeflyer", pin::Model::JointModel(pin::JointModelFreeFlyer())}};
    CppAD::cg::system::createFolder(out_dir);
    std::ofstream manifest(out_dir + "/kernels.txt"), layout(out_dir + "/layout.txt");
    for (const auto &[label, root] : roots) {
      pin::Model model;
      pin::urdf::buildModel(urdf, root, model);
      model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
      if (model.nv != 18) throw std::runtime_error(label + ": nv != 18");
      layout << label << " " << model.nq << " " << model.nv << "\n";
      for (const auto &n : joint_names) {
        if (!model.existJointName(n)) throw std::runtime_error("no joint " + n);
        const auto &jm = model.joints[model.getJointId(n)];
        layout << jm.idx_q() << " " << jm.idx_v() << "\n";
      }
      layout.flush();
      generate_model(label, model, kernels, out_dir, manifest);
    }
  } catch (const std::exception &e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
