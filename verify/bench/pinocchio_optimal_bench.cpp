// Native Pinocchio timings of the quantities of pushrec's kernels for optimal
// control (issue 26), for side-by-side numbers with `cargo bench -p
// pushrec-generated --bench kernels`:
//
//   pinocchio_optimal_bench URDF [N_STATES]
//   pinocchio_optimal_bench URDF STATES JOINTS
//
// The second form (compare_optimal.py) reads the benchmark states (N, then N
// lines q[18] qd[18] in pushrec's coordinates) and converts them as
// pinocchio_codegen_bench.c does (composite: [x y z yaw pitch roll legs];
// free-flyer: quaternion of Rz(yaw) Ry(pitch) Rx(roll), v = qd as given), with
// a = v and tau = [0; 3 qd[0..12]] on the leg joints in coordinate order, the
// inputs generated/benches/kernels.rs gives ours and
// pinocchio_optimal_codegen_bench.c gives Pinocchio's generated code.
//
// Models: the composite root PX,PY,PZ,RZ,RY,RX (pushrec's coordinates) and
// the free-flyer root. States: N (default 256) random configurations within
// the joint limits (base position ±0.2 m, angles ±0.5 rad; the free-flyer's
// quaternion from pinocchio::randomConfiguration), velocities, accelerations
// and torques uniform in ±1 × (2 m/s, 10 rad/s; 20; 30 N·m). Each kernel is
// timed over the states in turn, in chunks of about 50 µs of calls, 15+ chunks
// for 0.5+ s; printed is the median ns per call over the chunks:
//   RESULT <model> <kernel> <ns_per_call>
// Kernels: rnea, computeMinverse, aba, computeRNEADerivatives, computeABADerivatives.
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Eigen::VectorXd;

struct Input {
  VectorXd q, v, a, tau;
};

static double median_ns(const std::function<void(const Input &)> &f, const std::vector<Input> &xs) {
  using clock = std::chrono::steady_clock;
  size_t next = 0;
  auto t0 = clock::now();
  for (const auto &x : xs) f(x);
  double est = std::chrono::duration<double, std::nano>(clock::now() - t0).count() / xs.size();
  size_t chunk = std::clamp<size_t>((size_t)(50000.0 / std::max(est, 1.0)), 8, xs.size());
  std::vector<double> per_call;
  auto start = clock::now();
  while (per_call.size() < 15 || std::chrono::duration<double>(clock::now() - start).count() < 0.5) {
    auto c0 = clock::now();
    for (size_t k = 0; k < chunk; ++k) {
      f(xs[next]);
      next = next + 1 == xs.size() ? 0 : next + 1;
    }
    per_call.push_back(std::chrono::duration<double, std::nano>(clock::now() - c0).count() / chunk);
  }
  std::sort(per_call.begin(), per_call.end());
  return per_call[per_call.size() / 2];
}

// Pushrec states (q, qd: 18 each) in the model's layout, as pinocchio_codegen_bench.c.
static std::vector<Input> convert_states(const pin::Model &model, bool composite,
                                         const std::vector<std::array<double, 36>> &raw,
                                         const std::vector<std::string> &joints) {
  std::vector<Input> xs;
  for (const auto &r : raw) {
    const double *q = r.data(), *qd = r.data() + 18;
    Input x;
    x.q = VectorXd::Zero(model.nq);
    x.v = VectorXd::Zero(model.nv);
    x.tau = VectorXd::Zero(model.nv);
    for (int j = 0; j < 12; ++j) {
      const auto &jm = model.joints[model.getJointId(joints[j])];
      x.q[jm.idx_q()] = q[6 + j];
      x.v[jm.idx_v()] = qd[6 + j];
      x.tau[jm.idx_v()] = 3.0 * qd[j];
    }
    const double roll = q[3], pitch = q[4], yaw = q[5];
    for (int k = 0; k < 3; ++k) x.q[k] = q[k], x.v[k] = qd[k];
    if (composite) {
      x.q[3] = yaw, x.q[4] = pitch, x.q[5] = roll;
      x.v[3] = qd[5], x.v[4] = qd[4], x.v[5] = qd[3];
    } else {
      const double cr = std::cos(roll / 2), sr = std::sin(roll / 2), cp = std::cos(pitch / 2),
                   sp = std::sin(pitch / 2), cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
      x.q[3] = sr * cp * cy - cr * sp * sy;
      x.q[4] = cr * sp * cy + sr * cp * sy;
      x.q[5] = cr * cp * sy - sr * sp * cy;
      x.q[6] = cr * cp * cy + sr * sp * sy;
      for (int k = 3; k < 6; ++k) x.v[k] = qd[k];
    }
    x.a = x.v;
    xs.push_back(x);
  }
  return xs;
}

static void run(const std::string &label, const std::string &urdf, const pin::Model::JointModel &root, int n,
                const std::vector<std::array<double, 36>> *raw = nullptr,
                const std::vector<std::string> *joints = nullptr) {
  pin::Model model;
  pin::urdf::buildModel(urdf, root, model);
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
  pin::Data data(model);
  std::srand(12345);
  auto uniform = [](double lo, double hi) { return lo + (hi - lo) * (std::rand() / (double)RAND_MAX); };
  VectorXd lower = model.lowerPositionLimit, upper = model.upperPositionLimit;
  std::vector<Input> xs;
  for (int k = 0; k < n; ++k) {
    Input x;
    for (int i = 0; i < model.nq; ++i) {
      if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || upper[i] - lower[i] > 10) {
        lower[i] = -0.5;
        upper[i] = 0.5;
      }
    }
    x.q = pin::randomConfiguration(model, lower, upper);
    x.v = VectorXd(model.nv);
    x.a = VectorXd(model.nv);
    x.tau = VectorXd(model.nv);
    for (int i = 0; i < model.nv; ++i) {
      x.v[i] = uniform(-1, 1) * (i < 3 ? 2.0 : 10.0);
      x.a[i] = uniform(-20, 20);
      x.tau[i] = i < 6 ? 0.0 : uniform(-30, 30);
    }
    xs.push_back(x);
  }
  if (raw) xs = convert_states(model, label == "composite", *raw, *joints);
  double sink = 0;
  auto report = [&](const char *name, const std::function<void(const Input &)> &f) {
    std::printf("RESULT %s %s %.1f\n", label.c_str(), name, median_ns(f, xs));
    std::fflush(stdout);
  };
  report("rnea", [&](const Input &x) { sink += pin::rnea(model, data, x.q, x.v, x.a)[0]; });
  report("computeMinverse", [&](const Input &x) { sink += pin::computeMinverse(model, data, x.q)(0, 0); });
  report("aba", [&](const Input &x) { sink += pin::aba(model, data, x.q, x.v, x.tau)[0]; });
  report("computeRNEADerivatives", [&](const Input &x) {
    pin::computeRNEADerivatives(model, data, x.q, x.v, x.a);
    sink += data.dtau_dq(0, 0);
  });
  report("computeABADerivatives", [&](const Input &x) {
    pin::computeABADerivatives(model, data, x.q, x.v, x.tau);
    sink += data.ddq_dq(0, 0);
  });
  if (sink == 12345.678) std::printf("%g\n", sink);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s URDF [N_STATES]\n", argv[0]);
    return 2;
  }
  std::vector<std::array<double, 36>> raw;
  std::vector<std::string> joints;
  int n = 256;
  if (argc > 3) {
    std::FILE *f = std::fopen(argv[2], "r");
    size_t count = 0;
    if (!f || std::fscanf(f, "%zu", &count) != 1) {
      std::fprintf(stderr, "cannot read %s\n", argv[2]);
      return 1;
    }
    raw.resize(count);
    for (auto &r : raw)
      for (double &v : r)
        if (std::fscanf(f, "%lf", &v) != 1) {
          std::fprintf(stderr, "truncated %s\n", argv[2]);
          return 1;
        }
    std::fclose(f);
    std::string s = argv[3], item;
    for (size_t a = 0, b; a <= s.size(); a = b + 1) {
      b = s.find(',', a);
      if (b == std::string::npos) b = s.size();
      joints.push_back(s.substr(a, b - a));
    }
    n = (int)count;
  } else if (argc > 2) {
    n = std::atoi(argv[2]);
  }
  pin::JointModelComposite composite;
  composite.addJoint(pin::JointModelPX());
  composite.addJoint(pin::JointModelPY());
  composite.addJoint(pin::JointModelPZ());
  composite.addJoint(pin::JointModelRZ());
  composite.addJoint(pin::JointModelRY());
  composite.addJoint(pin::JointModelRX());
  const auto *r = raw.empty() ? nullptr : &raw;
  const auto *j = raw.empty() ? nullptr : &joints;
  run("composite", argv[1], composite, n, r, j);
  run("free-flyer", argv[1], pin::JointModelFreeFlyer(), n, r, j);
  return 0;
}
