// The first-order form of the equations of motion, x = (q, u[, W, D]), x' = (u, M⁻¹F[,
// Q·u, 2R]), and its Jacobian — what the integrators call at every step. Every buffer
// is allocated in the constructor: the right-hand side and the Jacobian neither
// allocate nor throw (tests/runtime/test_transient.cpp counts).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <boost/numeric/ublas/matrix.hpp>
#include <boost/numeric/ublas/vector.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "drive.hpp"
#include "dynamics.hpp"

namespace ossicle::runtime {

using State = std::vector<double>;
using UblasState = boost::numeric::ublas::vector<double>;
using UblasMatrix = boost::numeric::ublas::matrix<double>;

// A mass matrix that is not positive definite marks the run as failed and gives NaN,
// which the caller turns into an error.
class StateSpace {
 public:
  // bookkeeping: carry W and D; time_state: carry t as the last state, x' = 1 (see
  // jacobian() for why the stiff integrator needs it)
  StateSpace(const Dynamics& model, const double* p, const Drive& drive, bool bookkeeping,
             bool time_state = false)
      : model_(model), p_(p), drive_(drive), n_(model.n()), bookkeeping_(bookkeeping), time_state_(time_state),
        M_(n_, n_), Mfull_(n_, n_), F_(n_), a_(n_), Jq_(n_, n_), Ju_(n_, n_), in_(static_cast<size_t>(std::max(1, model.n_inputs()))),
        Q_(static_cast<size_t>(n_)) {}

  int size() const { return 2 * n_ + (bookkeeping_ ? 2 : 0) + (time_state_ ? 1 : 0); }
  long evaluations() const { return evaluations_; }
  long jacobians() const { return jacobians_; }
  bool failed() const { return failed_; }

  template <class In, class Out>
  void rhs(const In& x, Out& dxdt, double t) noexcept {
    ++evaluations_;
    if (time_state_) {
      t = x[static_cast<size_t>(2 * n_)];
      dxdt[static_cast<size_t>(2 * n_)] = 1.0;
    }
    const double* q = &x[0];
    const double* u = &x[static_cast<size_t>(n_)];
    accelerations(t, q, u);
    for (int i = 0; i < n_; ++i) {
      dxdt[static_cast<size_t>(i)] = u[i];
      dxdt[static_cast<size_t>(n_ + i)] = F_(i);
    }
    if (bookkeeping_) {
      drive_.inputs(t, in_.data());
      model_.applied_loads(t, q, u, p_, in_.data(), Q_.data());
      double power = 0;
      for (int i = 0; i < n_; ++i) power += Q_[static_cast<size_t>(i)] * u[i];
      dxdt[static_cast<size_t>(2 * n_)] = power;
      dxdt[static_cast<size_t>(2 * n_ + 1)] = 2 * model_.rayleigh_function(t, q, u, p_);
    }
  }
  void operator()(const State& x, State& dxdt, double t) noexcept { rhs(x, dxdt, t); }

  // J = ∂f/∂x = [[0, I], [M⁻¹ Jq, M⁻¹ Ju]] with Jq = ∂(F − M a)/∂q at a = M⁻¹F, and
  // ∂f/∂t by a central difference in t (t enters only through the input).
  //
  // With time_state, t is the last state and ∂f/∂t its column of J, and dfdt is zero:
  // Boost.Odeint's rosenbrock4 (Boost 1.74) loses accuracy on non-autonomous problems —
  // on a forced oscillator its global error falls only as √tol with an exact dfdt,
  // but as tol once the problem is made autonomous (measured: 2e-5 against 2e-9 at
  // 1e-10; see tests/runtime/test_transient.cpp).
  void jacobian(const UblasState& x, UblasMatrix& J, double t, UblasState& dfdt) noexcept {
    ++jacobians_;
    if (time_state_) t = x[static_cast<size_t>(2 * n_)];
    const double* q = &x[0];
    const double* u = &x[static_cast<size_t>(n_)];
    const int N = n_;
    const int S = 2 * N + (time_state_ ? 1 : 0);
    for (int i = 0; i < S; ++i)
      for (int j = 0; j < S; ++j) J(i, j) = (i < N && j == i + N) ? 1.0 : 0.0;
    accelerations(t, q, u);  // F_ holds a = M⁻¹F, M_ its Cholesky factor
    a_ = F_;
    if (model_.has_residual_jacobian()) {
      drive_.inputs(t, in_.data());
      // row-major kernels into column-major storage: Jq_ holds Jqᵀ
      model_.residual_jacobian(t, q, u, p_, in_.data(), a_.data(), Jq_.data(), Ju_.data());
      Jq_.transposeInPlace();
      Ju_.transposeInPlace();
    } else {
      finite_difference_jacobian(t, q, u);
    }
    // M_ holds a factor from the calls above: factor M at (t, q) afresh
    model_.mass_matrix(t, q, p_, M_.data());
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(M_);
    llt.solveInPlace(Jq_);
    llt.solveInPlace(Ju_);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        J(N + i, j) = Jq_(i, j);
        J(N + i, N + j) = Ju_(i, j);
      }
    // ∂f/∂t
    const double h = 1e-6 * std::max(1.0, std::abs(t));
    accelerations(t + h, q, u);
    Eigen::VectorXd& plus = F_;
    for (int i = 0; i < N; ++i) dfdt[static_cast<size_t>(N + i)] = plus(i);
    accelerations(t - h, q, u);
    for (int i = 0; i < N; ++i) {
      dfdt[static_cast<size_t>(i)] = 0.0;
      dfdt[static_cast<size_t>(N + i)] = (dfdt[static_cast<size_t>(N + i)] - F_(i)) / (2 * h);
    }
    if (time_state_) {
      for (int i = 0; i < 2 * N; ++i) {
        J(i, 2 * N) = dfdt[static_cast<size_t>(i)];
        dfdt[static_cast<size_t>(i)] = 0.0;
      }
      dfdt[static_cast<size_t>(2 * N)] = 0.0;
    }
  }

 private:
  // F_ ← M⁻¹ F at (t, q, u); M_ ← its Cholesky factor (in place, no allocation)
  void accelerations(double t, const double* q, const double* u) noexcept {
    drive_.inputs(t, in_.data());
    model_.mass_matrix(t, q, p_, M_.data());  // symmetric: row- or column-major alike
    model_.forcing(t, q, u, p_, in_.data(), F_.data());
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(M_);
    if (llt.info() != Eigen::Success) {
      failed_ = true;
      F_.setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    llt.solveInPlace(F_);
  }

  // for models without a generated Jacobian: central differences of the accelerations,
  // written as Jq = M ∂a/∂q and Ju = M ∂a/∂u so that the caller's M⁻¹ undoes it
  void finite_difference_jacobian(double t, const double* q0, const double* u0) noexcept {
    const int N = n_;
    double* q = const_cast<double*>(q0);  // restored below; x is the integrator's copy
    double* u = const_cast<double*>(u0);
    for (int pass = 0; pass < 2; ++pass) {
      double* v = pass == 0 ? q : u;
      Eigen::MatrixXd& J = pass == 0 ? Jq_ : Ju_;
      for (int j = 0; j < N; ++j) {
        const double saved = v[j];
        const double h = 1e-6 * std::max(1.0, std::abs(saved));
        v[j] = saved + h;
        accelerations(t, q, u);
        J.col(j) = F_;
        v[j] = saved - h;
        accelerations(t, q, u);
        J.col(j) -= F_;
        J.col(j) /= 2 * h;
        v[j] = saved;
      }
    }
    model_.mass_matrix(t, q, p_, Mfull_.data());
    Jq_ = Mfull_ * Jq_;  // a product into a temporary: acceptable in this fallback,
    Ju_ = Mfull_ * Ju_;  // which is not the generated-Jacobian path
  }

  const Dynamics& model_;
  const double* p_;
  const Drive& drive_;
  int n_;
  bool bookkeeping_, time_state_;
  Eigen::MatrixXd M_, Mfull_;
  Eigen::VectorXd F_, a_;
  Eigen::MatrixXd Jq_, Ju_;
  std::vector<double> in_, Q_;
  long evaluations_ = 0, jacobians_ = 0;
  bool failed_ = false;
};

}  // namespace ossicle::runtime
