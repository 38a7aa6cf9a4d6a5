// Pinocchio's C++ timings for the same calls as benches/benches/rbd.rs, on the same URDF and the
// same state (q: neutral, then 0.3 * ((i * 7 % 11) / 11 - 0.5) for entry i >= 7; v and a as there).
// Built and run by scripts/bench_pinocchio.sh (not by CI): prints the minimum and median time per
// call over many batches, in microseconds, one line per call.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

namespace pin = pinocchio;

static void time_call(const std::string& name, const std::function<void()>& f) {
  const int batches = 200, per_batch = 200;
  std::vector<double> us;
  for (int b = 0; b < batches; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < per_batch; ++k) f();
    auto t1 = std::chrono::steady_clock::now();
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / per_batch);
  }
  std::sort(us.begin(), us.end());
  std::printf("pinocchio/%-16s min %7.3f us  median %7.3f us\n", name.c_str(), us.front(),
              us[us.size() / 2]);
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s ROBOT.urdf FRAME\n", argv[0]);
    return 2;
  }
  pin::Model model;
  pin::urdf::buildModel(argv[1], pin::JointModelFreeFlyer(), model);
  pin::Data data(model);
  Eigen::VectorXd q = pin::neutral(model);
  for (int i = 7; i < model.nq; ++i) q[i] = 0.3 * (double((i * 7) % 11) / 11.0 - 0.5);
  Eigen::VectorXd v(model.nv), a(model.nv);
  for (int i = 0; i < model.nv; ++i) {
    v[i] = 0.1 * (double(i % 5) - 2.0);
    a[i] = 0.2 * (double(i % 3) - 1.0);
  }
  const pin::FrameIndex frame = model.getFrameId(argv[2]);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv);
  std::printf("%s: nq %d, nv %d, frame %s\n", argv[1], model.nq, model.nv, argv[2]);
  time_call("crba", [&] { pin::crba(model, data, q, pin::Convention::WORLD); });
  time_call("rnea", [&] { pin::rnea(model, data, q, v, a); });
  time_call("nle", [&] { pin::nonLinearEffects(model, data, q, v); });
  time_call("com_jacobian", [&] { pin::jacobianCenterOfMass(model, data, q); });
  time_call("frame_jacobian", [&] {
    J.setZero();
    pin::computeFrameJacobian(model, data, q, frame, pin::LOCAL_WORLD_ALIGNED, J);
  });
  return 0;
}
