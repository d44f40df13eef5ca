// Native Pinocchio timings of the quantities of pushrec's kernels for optimal
// control (issue 26), for side-by-side numbers with `cargo bench -p
// pushrec-generated --bench kernels`:
//
//   pinocchio_optimal_bench URDF [N_STATES]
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

static void run(const std::string &label, const std::string &urdf, const pin::Model::JointModel &root, int n) {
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
  int n = argc > 2 ? std::atoi(argv[2]) : 256;
  pin::JointModelComposite composite;
  composite.addJoint(pin::JointModelPX());
  composite.addJoint(pin::JointModelPY());
  composite.addJoint(pin::JointModelPZ());
  composite.addJoint(pin::JointModelRZ());
  composite.addJoint(pin::JointModelRY());
  composite.addJoint(pin::JointModelRX());
  run("composite", argv[1], composite, n);
  run("free-flyer", argv[1], pin::JointModelFreeFlyer(), n);
  return 0;
}
