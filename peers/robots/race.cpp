// The race's C++ side (peers/robots/race.py compiles and runs it):
// Pinocchio's ABA and MuJoCo's mj_forward in C++, ns per call, best of 7
// rounds over 64 states cycled.
//
//   race pin MODEL.txt STATES.txt     Pinocchio 4.1 (header templates
//                                     instantiated here: no explicit
//                                     instantiation from the library)
//   race mujoco MODEL.mjb STATES.txt  MuJoCo (contacts, limits, damping,
//                                     springs and friction loss off)
//
// MODEL.txt (written by race.py from pin.buildModelFromXML): one line per
// joint, `parent type ax ay az R(9, row-major) p(3) m c(3) I(9)`, type
// one of RX RY RZ RU (revolute about the unit axis ax ay az) PX PY PZ PU.
// STATES.txt: one line `q(nv) v(nv) tau(nv)` per state in the tool's own
// joint order. Prints one JSON object: ns per forward dynamics, and for
// Pinocchio ns per computeABADerivatives and per forward-difference
// Jacobian of ABA in (q, v) (2 nv + 1 calls); the accelerations at the
// states, for the agreement check.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "pinocchio/algorithm/aba-derivatives.hpp"
#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/multibody.hpp"

#include <mujoco/mujoco.h>

using Clock = std::chrono::steady_clock;
static volatile double sink;

template <class F> double best_ns(long calls, F f) {
  double best = 1e300;
  for (int r = 0; r < 7; ++r) {
    auto t0 = Clock::now();
    for (long k = 0; k < calls; ++k) f(k);
    double ns = std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / calls;
    if (ns < best) best = ns;
  }
  return best;
}

static std::vector<std::vector<double>> read_states(const char* path) {
  std::vector<std::vector<double>> out;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    std::istringstream s(line);
    std::vector<double> v;
    double x;
    while (s >> x) v.push_back(x);
    if (!v.empty()) out.push_back(v);
  }
  return out;
}

static void print_vec(const double* a, int n) {
  std::printf("[");
  for (int i = 0; i < n; ++i) std::printf("%s%.17g", i ? ", " : "", a[i]);
  std::printf("]");
}

static int run_pinocchio(const char* model_path, const char* states_path) {
  using namespace pinocchio;
  Model model;
  std::ifstream f(model_path);
  std::string line;
  int id = 0;
  while (std::getline(f, line)) {
    std::istringstream s(line);
    int parent;
    std::string type;
    double ax[3], R[9], p[3], m, c[3], I[9];
    s >> parent >> type;
    for (double& v : ax) s >> v;
    for (double& v : R) s >> v;
    for (double& v : p) s >> v;
    s >> m;
    for (double& v : c) s >> v;
    for (double& v : I) s >> v;
    if (!s) continue;
    Eigen::Matrix3d Rm;
    Rm << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
    SE3 placement(Rm, Eigen::Vector3d(p[0], p[1], p[2]));
    Eigen::Vector3d axis(ax[0], ax[1], ax[2]);
    std::string name = "j" + std::to_string(++id);
    JointIndex j;
    if (type == "RX") j = model.addJoint(parent, JointModelRX(), placement, name);
    else if (type == "RY") j = model.addJoint(parent, JointModelRY(), placement, name);
    else if (type == "RZ") j = model.addJoint(parent, JointModelRZ(), placement, name);
    else if (type == "RU") j = model.addJoint(parent, JointModelRevoluteUnaligned(axis), placement, name);
    else if (type == "PX") j = model.addJoint(parent, JointModelPX(), placement, name);
    else if (type == "PY") j = model.addJoint(parent, JointModelPY(), placement, name);
    else if (type == "PZ") j = model.addJoint(parent, JointModelPZ(), placement, name);
    else if (type == "PU") j = model.addJoint(parent, JointModelPrismaticUnaligned(axis), placement, name);
    else { std::fprintf(stderr, "unknown joint type %s\n", type.c_str()); return 2; }
    Eigen::Matrix3d Im;
    Im << I[0], I[1], I[2], I[3], I[4], I[5], I[6], I[7], I[8];
    model.appendBodyToJoint(j, Inertia(m, Eigen::Vector3d(c[0], c[1], c[2]), Im), SE3::Identity());
  }
  Data data(model);
  const int nv = model.nv;
  auto states = read_states(states_path);
  std::vector<Eigen::VectorXd> q, v, tau;
  for (auto& s : states) {
    q.push_back(Eigen::Map<Eigen::VectorXd>(s.data(), nv));
    v.push_back(Eigen::Map<Eigen::VectorXd>(s.data() + nv, nv));
    tau.push_back(Eigen::Map<Eigen::VectorXd>(s.data() + 2 * nv, nv));
  }
  const long ns = states.size();
  long calls = 200000 / nv;
  double t_aba = best_ns(calls, [&](long k) {
    long i = k % ns;
    aba(model, data, q[i], v[i], tau[i]);
    sink = data.ddq[0];
  });
  double t_der = best_ns(calls / 10, [&](long k) {
    long i = k % ns;
    computeABADerivatives(model, data, q[i], v[i], tau[i]);
    sink = data.ddq_dq(0, 0);
  });
  Eigen::MatrixXd J(nv, 2 * nv);
  double t_fd = best_ns(calls / (2 * nv + 1), [&](long k) {
    long i = k % ns;
    Eigen::VectorXd a0 = aba(model, data, q[i], v[i], tau[i]);
    Eigen::VectorXd y = q[i], w = v[i];
    for (int c = 0; c < nv; ++c) {
      double h = 1e-7 * (1.0 + std::abs(y[c]));
      y[c] += h;
      J.col(c) = (aba(model, data, y, w, tau[i]) - a0) / h;
      y[c] = q[i][c];
    }
    for (int c = 0; c < nv; ++c) {
      double h = 1e-7 * (1.0 + std::abs(w[c]));
      w[c] += h;
      J.col(nv + c) = (aba(model, data, y, w, tau[i]) - a0) / h;
      w[c] = v[i][c];
    }
    sink = J(0, 0);
  });
  std::printf("{\"tool\": \"pinocchio\", \"nv\": %d, \"aba_ns\": %.1f, \"aba_derivatives_ns\": %.1f, \"fd_aba_jacobian_ns\": %.1f, \"accelerations\": [",
              nv, t_aba, t_der, t_fd);
  for (long i = 0; i < ns; ++i) {
    aba(model, data, q[i], v[i], tau[i]);
    if (i) std::printf(", ");
    print_vec(data.ddq.data(), nv);
  }
  std::printf("]}\n");
  return 0;
}

static int run_mujoco(const char* mjb, const char* states_path) {
  // the compiled model, binary (MJCF text would round its numbers)
  mjModel* m = mj_loadModel(mjb, nullptr);
  if (!m) { std::fprintf(stderr, "mujoco: cannot load %s\n", mjb); return 2; }
  m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT | mjDSBL_LIMIT | mjDSBL_EQUALITY |
                         mjDSBL_FRICTIONLOSS | mjDSBL_SPRING | mjDSBL_DAMPER | mjDSBL_SENSOR;
  for (int i = 0; i < m->nv; ++i) { m->dof_damping[i] = 0; m->dof_armature[i] = 0; m->dof_frictionloss[i] = 0; }
  mjData* d = mj_makeData(m);
  const int nv = m->nv;
  auto states = read_states(states_path);
  const long ns = states.size();
  long calls = 200000 / nv;
  auto set = [&](long i) {
    const auto& s = states[i];
    mju_copy(d->qpos, s.data(), nv);
    mju_copy(d->qvel, s.data() + nv, nv);
    mju_copy(d->qfrc_applied, s.data() + 2 * nv, nv);
  };
  double t = best_ns(calls, [&](long k) {
    set(k % ns);
    mj_forward(m, d);
    sink = d->qacc[0];
  });
  std::printf("{\"tool\": \"mujoco\", \"nv\": %d, \"mj_forward_ns\": %.1f, \"accelerations\": [", nv, t);
  for (long i = 0; i < ns; ++i) {
    set(i);
    mj_forward(m, d);
    if (i) std::printf(", ");
    print_vec(d->qacc, nv);
  }
  std::printf("]}\n");
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "pin") return run_pinocchio(argv[2], argv[3]);
  if (argc == 4 && std::string(argv[1]) == "mujoco") return run_mujoco(argv[2], argv[3]);
  std::fprintf(stderr, "usage: race pin MODEL.txt STATES.txt | race mujoco MODEL.mjb STATES.txt\n");
  return 2;
}
