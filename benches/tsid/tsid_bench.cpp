// TSID's step (InverseDynamicsFormulationAccForce::computeProblemData, then eiquadprog's
// SolverHQuadProgFast::solve) on Talos, timed natively: the problem of benches/tsid/compare.py and
// of `cargo bench -p benches --bench wbc -- talos` (two 6D sole contacts, CoM and posture tasks,
// then a third contact at the right wrist's tool frame). Built and run by scripts/bench_tsid.sh.
//
//   tsid_bench TALOS_URDF
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <pinocchio/multibody/joint/joint-free-flyer.hpp>
#include <tsid/contacts/contact-6d.hpp>
#include <tsid/formulations/inverse-dynamics-formulation-acc-force.hpp>
#include <tsid/robots/robot-wrapper.hpp>
#include <tsid/solvers/solver-HQP-eiquadprog-fast.hpp>
#include <tsid/tasks/task-com-equality.hpp>
#include <tsid/tasks/task-joint-posture.hpp>
#include <tsid/trajectories/trajectory-base.hpp>

using namespace tsid;

static const double HX = 0.1, HY = 0.065, PALM = 0.03;

static Eigen::Matrix3Xd rectangle(double hx, double hy) {
  Eigen::Matrix3Xd p(3, 4);
  p << hx, -hx, -hx, hx, hy, hy, -hy, -hy, 0, 0, 0, 0;
  return p;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: tsid_bench TALOS_URDF\n");
    return 2;
  }
  robots::RobotWrapper robot(argv[1], std::vector<std::string>(), pinocchio::JointModelFreeFlyer(), false);
  const pinocchio::Model& model = robot.model();
  // The same standing state as compare.py: knees bent, right elbow bent, soles at z = 0.
  Eigen::VectorXd q = pinocchio::neutral(model);
  auto set = [&](const std::string& joint, double value) {
    q[model.joints[model.getJointId(joint)].idx_q()] = value;
  };
  for (const std::string side : {"left", "right"}) {
    set("leg_" + side + "_3_joint", -0.4);
    set("leg_" + side + "_4_joint", 0.8);
    set("leg_" + side + "_5_joint", -0.4);
  }
  set("arm_right_4_joint", -1.2);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(robot.nv());
  for (int hand = 0; hand < 2; ++hand) {
    InverseDynamicsFormulationAccForce form("tsid", robot, false);
    form.computeProblemData(0.0, q, v);
    const pinocchio::Data& data = form.data();
    double sole_z = robot.framePosition(data, model.getFrameId("left_sole_link")).translation()[2];
    Eigen::VectorXd qs = q;
    qs[2] -= sole_z;
    form.computeProblemData(0.0, qs, v);
    std::vector<std::string> frames = {"left_sole_link", "right_sole_link"};
    if (hand) frames.push_back("wrist_right_ft_tool_link");
    std::vector<std::unique_ptr<contacts::Contact6d>> cs;
    for (const auto& f : frames) {
      bool palm = f == "wrist_right_ft_tool_link";
      cs.emplace_back(new contacts::Contact6d("contact_" + f, robot, f,
                                              palm ? rectangle(PALM, PALM) : rectangle(HX, HY),
                                              Eigen::Vector3d::UnitZ(), 0.7, 1.0, 2000.0));
      cs.back()->Kp(10.0 * Eigen::VectorXd::Ones(6));
      cs.back()->Kd(2.0 * std::sqrt(10.0) * Eigen::VectorXd::Ones(6));
      cs.back()->setReference(robot.framePosition(data, model.getFrameId(f)));
      form.addRigidContact(*cs.back(), 1e-5);
    }
    tasks::TaskComEquality com("task-com", robot);
    com.Kp(3.0 * Eigen::VectorXd::Ones(3));
    com.Kd(2.0 * std::sqrt(3.0) * Eigen::VectorXd::Ones(3));
    form.addMotionTask(com, 1.0, 1, 0.0);
    tasks::TaskJointPosture posture("task-posture", robot);
    posture.Kp(10.0 * Eigen::VectorXd::Ones(robot.nv() - 6));
    posture.Kd(2.0 * std::sqrt(10.0) * Eigen::VectorXd::Ones(robot.nv() - 6));
    form.addMotionTask(posture, 0.1, 1, 0.0);
    trajectories::TrajectorySample com_ref(3);
    com_ref.setValue(robot.com(data) + Eigen::Vector3d(0.01, 0.0, 0.0));
    com.setReference(com_ref);
    trajectories::TrajectorySample post_ref(robot.nv() - 6);
    post_ref.setValue(qs.tail(robot.nv() - 6));
    posture.setReference(post_ref);
    solvers::SolverHQuadProgFast solver("eiquadprog");
    solver.resize(form.nVar(), form.nEq(), form.nIn());
    std::vector<double> t;
    for (int i = 0; i < 2200; ++i) {
      auto t0 = std::chrono::steady_clock::now();
      const solvers::HQPData& problem = form.computeProblemData(0.0, qs, v);
      const solvers::HQPOutput& sol = solver.solve(problem);
      auto t1 = std::chrono::steady_clock::now();
      if (sol.status != solvers::HQP_STATUS_OPTIMAL) {
        std::fprintf(stderr, "TSID QP status %d\n", sol.status);
        return 1;
      }
      if (i >= 200) t.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    std::sort(t.begin(), t.end());
    std::printf("tsid/step/talos/%d_contacts   min %8.1f us  median %8.1f us  (%d variables)\n",
                2 + hand, t.front(), t[t.size() / 2], form.nVar());
  }
  return 0;
}
