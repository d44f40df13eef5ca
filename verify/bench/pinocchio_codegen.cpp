// Pinocchio code generation (pinocchio/codegen/, CppADCodeGen) for the kernels
// pushrec generates: writes one C function per kernel and root joint.
//
//   pinocchio_codegen URDF FEET JOINTS OUTDIR
//
// URDF    robot description;
// FEET    comma-separated foot frame names in leg order (4);
// JOINTS  comma-separated leg joint names in coordinate order (12);
// OUTDIR  folder for the sources.
//
// The model is built twice, as in pinocchio_bench.cpp: with a composite root
// joint PX,PY,PZ,RZ,RY,RX ("composite") and with a JointModelFreeFlyer
// ("freeflyer"). Per model and kernel, the CppAD tape of the Pinocchio
// algorithm is recorded by a CodeGenBase subclass (Pinocchio's own
// CodeGenCRBA and CodeGenRNEA where one exists), initLib() generates the C
// source and CppADCodeGen's SaveFilesModelLibraryProcessor writes it to
// OUTDIR/<model>_<kernel>/; the harness (pinocchio_codegen_bench.c) calls the
// generated <model>_<kernel>_forward_zero(in, out, atomic) directly.
//
// Kernels (input x, output y, both in Pinocchio's own layout):
//   mass_matrix    CodeGenCRBA: x = q, y = upper triangle of M row by row (171)
//   coriolis       nonLinearEffects(q, v): x = [q, v], y = V + G (a fixed at 0)
//   coriolis_rnea  CodeGenRNEA: x = [q, v, a], y = rnea(q, v, a); timed with a = 0
//   gravity        computeGeneralizedGravity(q): x = q, y = G
//   foot_jacobian  computeJointJacobians(q) + 4 getFrameJacobian(LOCAL_WORLD_ALIGNED),
//                  translation rows: x = q, y = J (12 x nv, row-major)
//   foot_bias      forwardKinematics(q, v, 0) + 4 getFrameClassicalAcceleration
//                  (LOCAL_WORLD_ALIGNED), linear part: x = [q, v], y = Jdot qd (12)
//
// Also writes OUTDIR/layout.txt: per model "MODEL nq nv", then the 12 leg joints'
// idx_q and idx_v in coordinate order, and OUTDIR/kernels.txt: per function
// "MODEL KERNEL n_in n_out".
#include <pinocchio/codegen/cppadcg.hpp>  // must come before the other Pinocchio headers

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/codegen/cppadcg-algo.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <chrono>
#include <fstream>
#include <functional>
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

// A kernel with no ready CodeGen class: y = body(x) on the AD model.
struct CodeGenKernel : Base {
  using Body = std::function<void(ADModel &, ADData &, const ADVectorXs &, ADVectorXs &)>;
  Body body;

  CodeGenKernel(const Model &model, Eigen::Index n_in, Eigen::Index n_out, const std::string &name,
                Body body)
      : Base(model, n_in, n_out, name, name), body(std::move(body)) {
    build_jacobian = false;  // forward evaluation only
  }

  void buildMap() override {
    CppAD::Independent(ad_X);
    body(ad_model, ad_data, ad_X, ad_Y);
    ad_fun.Dependent(ad_X, ad_Y);
    ad_fun.optimize("no_compare_op");
  }
};

// Pinocchio's CodeGenRNEA without the Jacobian of tau.
struct CodeGenRNEAForward : pin::CodeGenRNEA<double> {
  CodeGenRNEAForward(const Model &model, const std::string &name)
      : pin::CodeGenRNEA<double>(model, name, name) {
    build_jacobian = false;
  }
};

// initLib() and write the generated sources to dir.
static void generate(Base &gen, const std::string &dir) {
  gen.initLib();
  CppAD::cg::ModelLibraryCSourceGen<double> lib(gen.codeGenerator());
  CppAD::cg::SaveFilesModelLibraryProcessor<double>::saveLibrarySourcesTo(lib, dir);
}

static void generate_model(const std::string &label, const pin::Model &model,
                           const std::vector<pin::FrameIndex> &feet, const std::string &out_dir,
                           std::ofstream &manifest) {
  const Eigen::Index nq = model.nq, nv = model.nv;
  auto emit = [&](const std::string &kernel, Base &gen) {
    const auto t0 = std::chrono::steady_clock::now();
    generate(gen, out_dir + "/" + label + "_" + kernel);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    manifest << label << " " << kernel << " " << gen.getInputDimension() << " "
             << gen.getOutputDimension() << "\n";
    std::cerr << "[codegen] " << label << " " << kernel << ": " << s << " s\n";
  };
  const std::string prefix = label + "_";
  {
    pin::CodeGenCRBA<double> gen(model, prefix + "mass_matrix", prefix + "mass_matrix");
    emit("mass_matrix", gen);
  }
  {
    CodeGenKernel gen(model, nq + nv, nv, prefix + "coriolis",
                      [nq, nv](auto &m, auto &d, const auto &x, auto &y) {
                        y = pin::nonLinearEffects(m, d, x.head(nq), x.segment(nq, nv));
                      });
    emit("coriolis", gen);
  }
  {
    CodeGenRNEAForward gen(model, prefix + "coriolis_rnea");
    emit("coriolis_rnea", gen);
  }
  {
    CodeGenKernel gen(model, nq, nv, prefix + "gravity",
                      [](auto &m, auto &d, const auto &x, auto &y) {
                        y = pin::computeGeneralizedGravity(m, d, x);
                      });
    emit("gravity", gen);
  }
  {
    CodeGenKernel gen(
        model, nq, 12 * nv, prefix + "foot_jacobian",
        [feet, nv](auto &m, auto &d, const auto &x, auto &y) {
          using ADData = std::remove_reference_t<decltype(d)>;
          pin::computeJointJacobians(m, d, x);
          typename ADData::Matrix6x J6 = ADData::Matrix6x::Zero(6, nv);
          for (int i = 0; i < 4; ++i) {
            J6.setZero();
            pin::getFrameJacobian(m, d, feet[i], pin::LOCAL_WORLD_ALIGNED, J6);
            for (int r = 0; r < 3; ++r)
              for (Eigen::Index c = 0; c < nv; ++c) y[(3 * i + r) * nv + c] = J6(r, c);
          }
        });
    emit("foot_jacobian", gen);
  }
  {
    CodeGenKernel gen(
        model, nq + nv, 12, prefix + "foot_bias",
        [feet, nq, nv](auto &m, auto &d, const auto &x, auto &y) {
          using ADVector = std::remove_cv_t<std::remove_reference_t<decltype(x)>>;
          const ADVector zero = ADVector::Zero(nv);
          pin::forwardKinematics(m, d, x.head(nq), x.segment(nq, nv), zero);
          for (int i = 0; i < 4; ++i)
            y.segment(3 * i, 3) =
                pin::getFrameClassicalAcceleration(m, d, feet[i], pin::LOCAL_WORLD_ALIGNED).linear();
        });
    emit("foot_bias", gen);
  }
}

int main(int argc, char **argv) {
  if (argc != 5) {
    std::cerr << "usage: " << argv[0] << " URDF FEET JOINTS OUTDIR\n";
    return 2;
  }
  const std::string urdf = argv[1], out_dir = argv[4];
  const auto foot_names = split(argv[2]), joint_names = split(argv[3]);
  if (foot_names.size() != 4 || joint_names.size() != 12) {
    std::cerr << "need 4 feet and 12 joints\n";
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
      std::vector<pin::FrameIndex> feet;
      for (const auto &n : foot_names) {
        if (!model.existFrame(n)) throw std::runtime_error("no frame " + n);
        feet.push_back(model.getFrameId(n));
      }
      layout << label << " " << model.nq << " " << model.nv << "\n";
      for (const auto &n : joint_names) {
        if (!model.existJointName(n)) throw std::runtime_error("no joint " + n);
        const auto &jm = model.joints[model.getJointId(n)];
        layout << jm.idx_q() << " " << jm.idx_v() << "\n";
      }
      generate_model(label, model, feet, out_dir, manifest);
    }
  } catch (const std::exception &e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
