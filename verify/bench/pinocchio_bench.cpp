// Timing harness for Pinocchio on the kernels pushrec generates.
//
//   pinocchio_bench URDF STATES FEET JOINTS [MIN_SECONDS [MIN_BATCHES]]
//   pinocchio_bench URDF STATES FEET JOINTS --dump OUT
//
// URDF    robot description;
// STATES  text file: first line N, then N lines of 36 numbers q[18] qd[18] in
//         the project's coordinates (q = [x y z roll pitch yaw, legs LF LH RH RF]);
// FEET    comma-separated foot frame names in leg order (4);
// JOINTS  comma-separated leg joint names in coordinate order (12).
//
// The model is built twice: with a composite root joint PX,PY,PZ,RZ,RY,RX (the
// project's coordinates, q = [x y z yaw pitch roll ...], v = dq/dt) and with a
// JointModelFreeFlyer (q has a quaternion; states are converted for timing
// only). For each model and kernel, the states are evaluated in turn (cycling)
// in timed chunks of about 50 us of calls (at least 8, at most N calls); chunks
// repeat for at least MIN_SECONDS (default 0.5) and MIN_BATCHES chunks (default
// 15); the median over chunks of ns per call is printed as
//   RESULT <model> <kernel> <ns_per_call> <batches> <calls>
// Kernels (closest Pinocchio equivalents of pushrec's):
//   mass_matrix   crba (upper triangle, as Pinocchio fills it)
//   coriolis      nonLinearEffects (V + G)
//   gravity       computeGeneralizedGravity
//   foot_jacobian computeJointJacobians + 4 getFrameJacobian (LOCAL_WORLD_ALIGNED)
//   foot_bias     forwardKinematics(q, v, 0) + 4 getFrameClassicalAcceleration
//   stance_map    forwardKinematics(q, v, 0) + computeJointJacobians + 4 foot
//                 Jacobians and classical accelerations + four 3x3 solves (S, c)
//   edge_rows     stance_map + CoM frames of every body with mass (position,
//                 Jacobian, classical acceleration) + L1, L2 (as verify/model_pin.py)
//   all           crba + computeGeneralizedGravity + nonLinearEffects + the
//                 edge_rows computation above (kinematics, feet, S, c, CoM terms, L1, L2)
//   all_computeAllTerms  computeAllTerms (M, nle, g, J, bias accelerations, and
//                 centroidal terms and energy besides) + the edge_rows post-processing
// With --dump, no timing: each kernel is called once per state and what it
// computed is written as "<model> <kernel> <state> <output>=v,v,... ..." (outputs
// in Pinocchio's layout: M upper triangle row by row, nle, g, J 12 x nv
// row-major, bias 12; S 18 x 6 row-major and c with rows in coordinate order
// (base in the model's order, then the legs), L1 4 x 6, L2 4), for
// verify/bench/check_outputs.py to compare with Python Pinocchio.
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

static std::vector<std::string> split(const std::string &s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

struct State {
  VectorXd q, v;  // in the bench model's own layout
};

// Edge (i, j) pairs, legs 1..4, in output order 41, 34, 23, 12.
static const int EDGES[4][2] = {{4, 1}, {3, 4}, {2, 3}, {1, 2}};

struct Bench {
  std::string label;
  pin::Model model;
  pin::Data data;
  std::vector<pin::FrameIndex> feet, coms;
  std::vector<double> masses;
  std::vector<int> leg_cols;  // idx_v of the 12 leg joints in coordinate order
  std::vector<State> states;
  // Work arrays.
  pin::Data::Matrix6x J6;
  MatrixXd J;      // 12 x nv, feet
  VectorXd bias;   // 12
  MatrixXd S;      // nv x 6 (rows in coordinate order: base 0..5, legs)
  VectorXd c;
  std::vector<MatrixXd> Jc;  // K of 3 x nv
  std::vector<Vector3d> pc, ac;
  Eigen::Matrix<double, 4, 6> L1;
  Eigen::Vector4d L2;
  VectorXd zero;  // nv zeros (qdd = 0)
  std::vector<Eigen::Matrix<double, 3, 6>> A;  // CoM accelerations a_k = A_k beta_dd + b_k
  std::vector<Vector3d> b;
  double sink = 0;

  Bench(const std::string &label, const std::string &urdf, const pin::Model::JointModel &root,
        const std::vector<std::string> &foot_names, const std::vector<std::string> &joint_names)
      : label(label) {
    pin::urdf::buildModel(urdf, root, model);
    model.gravity.linear(Vector3d(0, 0, -9.81));
    for (const auto &n : foot_names) {
      if (!model.existFrame(n)) throw std::runtime_error("no frame " + n);
      feet.push_back(model.getFrameId(n));
    }
    for (const auto &n : joint_names) {
      if (!model.existJointName(n)) throw std::runtime_error("no joint " + n);
      leg_cols.push_back(model.joints[model.getJointId(n)].idx_v());
    }
    for (pin::JointIndex i = 1; i < (pin::JointIndex)model.njoints; ++i) {
      const auto &inertia = model.inertias[i];
      if (inertia.mass() > 0) {
        pin::SE3 placement(Matrix3d::Identity(), inertia.lever());
        coms.push_back(model.addFrame(
            pin::Frame("com_" + model.names[i], i, 0, placement, pin::OP_FRAME)));
        masses.push_back(inertia.mass());
      }
    }
    data = pin::Data(model);
    J6 = pin::Data::Matrix6x::Zero(6, model.nv);
    J = MatrixXd::Zero(12, model.nv);
    bias = VectorXd::Zero(12);
    S = MatrixXd::Zero(18, 6);
    c = VectorXd::Zero(18);
    Jc.assign(coms.size(), MatrixXd::Zero(3, model.nv));
    pc.resize(coms.size());
    ac.resize(coms.size());
    A.resize(coms.size());
    b.resize(coms.size());
    zero = VectorXd::Zero(model.nv);
  }

  // Foot (or CoM) Jacobian rows and classical acceleration; assumes data.oMi,
  // data.J (computeJointJacobians) and data.v, data.a (qdd = 0) are current.
  void point_terms(pin::FrameIndex f, Eigen::Ref<MatrixXd> jac, Vector3d &acc, Vector3d *pos) {
    J6.setZero();
    pin::getFrameJacobian(model, data, f, pin::LOCAL_WORLD_ALIGNED, J6);
    jac = J6.topRows<3>();
    acc = pin::getFrameClassicalAcceleration(model, data, f, pin::LOCAL_WORLD_ALIGNED).linear();
    if (pos) {
      const auto &frame = model.frames[f];
      *pos = data.oMi[frame.parentJoint].act(frame.placement.translation());
    }
  }

  // S and c from J and bias (kinematics already done).
  void stance_from_feet() {
    S.setZero();
    c.setZero();
    S.topRows<6>().setIdentity();
    for (int i = 0; i < 4; ++i) {
      Matrix3d JL;
      Eigen::Matrix<double, 3, 6> Jb = J.block<3, 6>(3 * i, 0);
      for (int k = 0; k < 3; ++k) JL.col(k) = J.block<3, 1>(3 * i, leg_cols[3 * i + k]);
      Matrix3d inv = JL.inverse();
      S.block<3, 6>(6 + 3 * i, 0).noalias() = -inv * Jb;
      c.segment<3>(6 + 3 * i).noalias() = -inv * bias.segment<3>(3 * i);
    }
  }

  void feet_terms(std::array<Vector3d, 4> *pos) {
    for (int i = 0; i < 4; ++i) {
      Vector3d acc;
      point_terms(feet[i], J.middleRows<3>(3 * i), acc, pos ? &(*pos)[i] : nullptr);
      bias.segment<3>(3 * i) = acc;
    }
  }

  // L1, L2 from the feet (pos), S, c and the CoM terms.
  void edges_from_terms(const std::array<Vector3d, 4> &P) {
    const Vector3d g(0, 0, -9.81);
    // Columns of a CoM Jacobian in coordinate order: base 0..5, then legs.
    L1.setZero();
    L2.setZero();
    const size_t K = coms.size();
    for (size_t k = 0; k < K; ++k) {
      A[k] = Jc[k].leftCols<6>();  // times the identity block of S
      b[k] = ac[k];
      for (int j = 0; j < 12; ++j) {
        A[k].noalias() += Jc[k].col(leg_cols[j]) * S.row(6 + j);
        b[k] += Jc[k].col(leg_cols[j]) * c(6 + j);
      }
    }
    for (int row = 0; row < 4; ++row) {
      const Vector3d &Pi = P[EDGES[row][0] - 1], &Pj = P[EDGES[row][1] - 1];
      const Vector3d e = (Pi - Pj).normalized();
      for (size_t k = 0; k < K; ++k) {
        const Vector3d w = e.cross(pc[k] - Pj) * masses[k];
        L1.row(row).noalias() -= w.transpose() * A[k];
        L2(row) += w.dot(g - b[k]);
      }
    }
  }

  void com_terms() {
    for (size_t k = 0; k < coms.size(); ++k) point_terms(coms[k], Jc[k], ac[k], &pc[k]);
  }

  void kin_qv0(const State &s) {
    pin::forwardKinematics(model, data, s.q, s.v, zero);
    pin::computeJointJacobians(model, data);
  }

  std::function<void(const State &)> kernel(const std::string &name) {
    if (name == "mass_matrix")
      return [this](const State &s) { sink += pin::crba(model, data, s.q)(0, 0); };
    if (name == "coriolis")
      return [this](const State &s) { sink += pin::nonLinearEffects(model, data, s.q, s.v)(0); };
    if (name == "gravity")
      return [this](const State &s) { sink += pin::computeGeneralizedGravity(model, data, s.q)(2); };
    if (name == "foot_jacobian")
      return [this](const State &s) {
        pin::computeJointJacobians(model, data, s.q);
        for (int i = 0; i < 4; ++i) {
          J6.setZero();
          pin::getFrameJacobian(model, data, feet[i], pin::LOCAL_WORLD_ALIGNED, J6);
          J.middleRows<3>(3 * i) = J6.topRows<3>();
        }
        sink += J(0, 0);
      };
    if (name == "foot_bias")
      return [this](const State &s) {
        pin::forwardKinematics(model, data, s.q, s.v, zero);
        for (int i = 0; i < 4; ++i)
          bias.segment<3>(3 * i) =
              pin::getFrameClassicalAcceleration(model, data, feet[i], pin::LOCAL_WORLD_ALIGNED).linear();
        sink += bias(0);
      };
    if (name == "stance_map")
      return [this](const State &s) {
        kin_qv0(s);
        feet_terms(nullptr);
        stance_from_feet();
        sink += S(6, 0) + c(6);
      };
    if (name == "edge_rows")
      return [this](const State &s) {
        kin_qv0(s);
        std::array<Vector3d, 4> P;
        feet_terms(&P);
        stance_from_feet();
        com_terms();
        edges_from_terms(P);
        sink += L1(0, 0) + L2(0);
      };
    if (name == "all")
      return [this](const State &s) {
        sink += pin::crba(model, data, s.q)(0, 0);
        sink += pin::computeGeneralizedGravity(model, data, s.q)(2);
        sink += pin::nonLinearEffects(model, data, s.q, s.v)(0);
        kin_qv0(s);
        std::array<Vector3d, 4> P;
        feet_terms(&P);
        stance_from_feet();
        com_terms();
        edges_from_terms(P);
        sink += L1(0, 0) + L2(0);
      };
    if (name == "all_computeAllTerms")
      return [this](const State &s) {
        pin::computeAllTerms(model, data, s.q, s.v);
        std::array<Vector3d, 4> P;
        feet_terms(&P);
        stance_from_feet();
        com_terms();
        edges_from_terms(P);
        sink += data.M(0, 0) + data.nle(0) + data.g(2) + L1(0, 0) + L2(0);
      };
    throw std::runtime_error("unknown kernel " + name);
  }

  // What kernel `name` computed, as "output=v,v,..." fields.
  std::string outputs(const std::string &name) {
    std::ostringstream os;
    os.precision(17);
    auto put = [&os](const char *label, const auto &m, bool upper = false) {
      os << " " << label << "=";
      bool first = true;
      for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = upper ? i : 0; j < m.cols(); ++j) {
          os << (first ? "" : ",") << m(i, j);
          first = false;
        }
    };
    const bool all = name == "all" || name == "all_computeAllTerms";
    if (name == "mass_matrix" || all) put("M", data.M, true);
    if (name == "coriolis" || all) put("nle", data.nle);
    if (name == "gravity" || all) put("g", data.g);
    if (name == "foot_jacobian" || name == "stance_map" || name == "edge_rows" || all) put("J", J);
    if (name == "foot_bias" || name == "stance_map" || name == "edge_rows" || all) put("bias", bias);
    if (name == "stance_map" || name == "edge_rows" || all) put("S", S), put("c", c);
    if (name == "edge_rows" || all) put("L1", L1), put("L2", L2);
    return os.str();
  }
};

static std::vector<std::pair<VectorXd, VectorXd>> read_states(const std::string &path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  size_t n;
  in >> n;
  std::vector<std::pair<VectorXd, VectorXd>> out(n, {VectorXd(18), VectorXd(18)});
  for (auto &s : out) {
    for (int k = 0; k < 18; ++k) in >> s.first(k);
    for (int k = 0; k < 18; ++k) in >> s.second(k);
  }
  if (!in) throw std::runtime_error(path + ": truncated");
  return out;
}

// Wall time one timed chunk of calls aims at: short enough that most chunks are
// not preempted on a loaded machine (the median over chunks then ignores the
// preempted ones), long enough for the clock. Same as generated/benches/kernels.rs.
static const double CHUNK_NS = 50000.0;

static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv) {
  if (argc < 5) {
    std::cerr << "usage: " << argv[0] << " URDF STATES FEET JOINTS [MIN_SECONDS [MIN_BATCHES]]\n";
    return 2;
  }
  const std::string urdf = argv[1];
  const bool dump = argc > 6 && std::string(argv[5]) == "--dump";
  const double min_seconds = argc > 5 ? std::atof(argv[5]) : 0.5;
  const int min_batches = argc > 6 ? std::atoi(argv[6]) : 15;
  const auto foot_names = split(argv[3]), joint_names = split(argv[4]);
  if (foot_names.size() != 4 || joint_names.size() != 12) {
    std::cerr << "need 4 feet and 12 joints\n";
    return 2;
  }
  try {
    const auto raw = read_states(argv[2]);
    pin::JointModelComposite composite;
    composite.addJoint(pin::JointModelPX());
    composite.addJoint(pin::JointModelPY());
    composite.addJoint(pin::JointModelPZ());
    composite.addJoint(pin::JointModelRZ());
    composite.addJoint(pin::JointModelRY());
    composite.addJoint(pin::JointModelRX());
    std::vector<Bench *> benches = {
        new Bench("composite", urdf, pin::Model::JointModel(composite), foot_names, joint_names),
        new Bench("freeflyer", urdf, pin::Model::JointModel(pin::JointModelFreeFlyer()), foot_names,
                  joint_names)};
    for (Bench *b : benches) {
      const pin::Model &m = b->model;
      if (m.nv != 18) throw std::runtime_error(b->label + ": nv != 18");
      for (const auto &r : raw) {
        State s{VectorXd::Zero(m.nq), VectorXd::Zero(m.nv)};
        // Leg joints by name; base by the model's layout.
        for (int j = 0; j < 12; ++j) {
          const auto &jm = m.joints[m.getJointId(joint_names[j])];
          s.q(jm.idx_q()) = r.first(6 + j);
          s.v(jm.idx_v()) = r.second(6 + j);
        }
        const double roll = r.first(3), pitch = r.first(4), yaw = r.first(5);
        s.q.head<3>() = r.first.head<3>();
        s.v.head<3>() = r.second.head<3>();
        if (b->label == "composite") {
          s.q(3) = yaw, s.q(4) = pitch, s.q(5) = roll;
          s.v(3) = r.second(5), s.v(4) = r.second(4), s.v(5) = r.second(3);
        } else {  // quaternion of Rz(yaw) Ry(pitch) Rx(roll); v = qd as given (local base velocity)
          Eigen::Quaterniond quat = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(pitch, Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(roll, Vector3d::UnitX());
          s.q.segment<4>(3) = quat.coeffs();  // x y z w, Pinocchio's order
          s.v.segment<3>(3) = r.second.segment<3>(3);
        }
        b->states.push_back(s);
      }
    }
    const char *names[] = {"mass_matrix", "coriolis", "gravity", "foot_jacobian",
                           "foot_bias", "stance_map", "edge_rows", "all", "all_computeAllTerms"};
    if (dump) {
      std::ofstream out(argv[6]);
      if (!out) throw std::runtime_error(std::string("cannot write ") + argv[6]);
      for (const char *name : names)
        for (Bench *b : benches) {
          auto f = b->kernel(name);
          for (size_t i = 0; i < b->states.size(); ++i) {
            f(b->states[i]);
            out << b->label << " " << name << " " << i << b->outputs(name) << "\n";
          }
        }
      return 0;
    }
    using clock = std::chrono::steady_clock;
    for (const char *name : names) {
      for (Bench *b : benches) {
        auto f = b->kernel(name);
        const auto &st = b->states;
        const size_t n = st.size();
        // Warm-up over every state; the chunk length aims at CHUNK_NS per chunk.
        const auto w0 = clock::now();
        for (const auto &s : st) f(s);
        const double est = std::chrono::duration<double, std::nano>(clock::now() - w0).count() / n;
        const size_t chunk = std::max<size_t>(8, std::min<size_t>(std::max<size_t>(n, 8),
                                                  (size_t)std::llround(CHUNK_NS / std::max(est, 1.0))));
        std::vector<double> per_call;
        size_t next = 0, calls = 0;
        const auto start = clock::now();
        while ((int)per_call.size() < min_batches ||
               std::chrono::duration<double>(clock::now() - start).count() < min_seconds) {
          const auto t0 = clock::now();
          for (size_t k = 0; k < chunk; ++k) {
            f(st[next]);
            next = next + 1 == n ? 0 : next + 1;
          }
          const auto t1 = clock::now();
          per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / chunk);
          calls += chunk;
        }
        std::printf("RESULT %s %s %.2f %zu %zu\n", b->label.c_str(), name, median(per_call),
                    per_call.size(), calls);
        std::fflush(stdout);
      }
    }
    double sink = 0;
    for (Bench *b : benches) sink += b->sink;
    std::fprintf(stderr, "checksum %g\n", sink);
  } catch (const std::exception &e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
