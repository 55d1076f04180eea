// The exact solution of a linear model driven by a pure tone from rest, the reference
// of bench_runtime's transient: every method's error (Ossicle's and SciPy's) is
// measured against it.
//
// First-order form x' = A x + e sin(ωt), x = (q − q_ref, u), A = [[0, I], [−M⁻¹K, −M⁻¹C]],
// e = (0, M⁻¹ b a) for an input column b and amplitude a. With the steady state
// x_p(t) = Im(X e^{iωt}), X = (iωI − A)⁻¹ e (so x_p' = A x_p + e sin ωt), the solution
// from x(0) = 0 is x(t) = e^{At}(−x_p(0)) + x_p(t), and e^{At} = V e^{Λt} V⁻¹ from the
// eigendecomposition of A. That needs A diagonalizable with well-conditioned
// eigenvectors: the constructor measures both (eigen_residual, eigenvector_condition)
// so that the benchmark can print them, and residual() checks the result against the
// ODE itself by finite differences.
#pragma once

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <utility>
#include <vector>

#include "linear.hpp"

namespace ossicle::bench {

class ExactTone {
 public:
  using cd = std::complex<double>;

  // sys: the linear equations; input: which column of sys.B the tone drives, with
  // amplitude `amplitude` in that input's unit; omega in rad per model time unit;
  // offset: the state the deviation is added to (the reference coordinates, zero speeds).
  ExactTone(const runtime::LinearSystem& sys, int input, double amplitude, double omega, Eigen::VectorXd offset)
      : n_(sys.n), omega_(omega), offset_(std::move(offset)) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> mlu(sys.M);
    A_ = Eigen::MatrixXd::Zero(2 * n_, 2 * n_);
    A_.topRightCorner(n_, n_).setIdentity();
    A_.bottomLeftCorner(n_, n_) = -mlu.solve(sys.K);
    A_.bottomRightCorner(n_, n_) = -mlu.solve(sys.C);
    e_ = Eigen::VectorXd::Zero(2 * n_);
    e_.tail(n_) = mlu.solve(Eigen::VectorXd(sys.B.col(input) * amplitude));

    const Eigen::MatrixXcd shifted = cd(0, omega_) * Eigen::MatrixXcd::Identity(2 * n_, 2 * n_) - A_.cast<cd>();
    X_ = shifted.partialPivLu().solve(e_.cast<cd>());

    const Eigen::EigenSolver<Eigen::MatrixXd> eig(A_);
    lambda_ = eig.eigenvalues();
    V_ = eig.eigenvectors();
    eigen_residual = (A_.cast<cd>() * V_ - V_ * lambda_.asDiagonal()).cwiseAbs().maxCoeff() /
                     A_.cwiseAbs().maxCoeff();
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXcd>(V_).singularValues();
    eigenvector_condition = sv(0) / sv(sv.size() - 1);
    // the homogeneous part's modal coordinates: e^{At} h0 = V e^{Λt} c, V c = h0 = −x_p(0)
    c_ = V_.partialPivLu().solve(Eigen::VectorXcd(-X_.imag().cast<cd>()));
  }

  // the state (q, u) at model time t
  Eigen::VectorXd at(double t) const {
    const Eigen::VectorXcd modal = c_.cwiseProduct((lambda_ * t).array().exp().matrix());
    return offset_ + (V_ * modal).real() + (X_ * std::exp(cd(0, omega_ * t))).imag();
  }

  // sample-major: x[k][i] at times t[k]
  std::vector<std::vector<double>> on_grid(const std::vector<double>& t) const {
    std::vector<std::vector<double>> x;
    x.reserve(t.size());
    for (double tk : t) {
      const Eigen::VectorXd v = at(tk);
      x.emplace_back(v.data(), v.data() + v.size());
    }
    return x;
  }

  // How well at() satisfies x' = A x + e sin ωt: the fourth-order central difference of
  // at() (step h) against the right-hand side, for each component its largest deviation
  // over the times relative to its largest |x'|, then the worst component. Truncation
  // grows as h⁴, rounding as 1/h: on model 3, h = 1e-5 ms is the best step (measured
  // 1.3e-9, rounding-bound; 2.6e-8 at 1e-4 ms, 1.0e-8 at 1e-6 ms).
  double residual(const std::vector<double>& t, double h) const {
    Eigen::VectorXd deviation = Eigen::VectorXd::Zero(2 * n_), scale = deviation;
    for (double tk : t) {
      const Eigen::VectorXd fd = (at(tk - 2 * h) - 8 * at(tk - h) + 8 * at(tk + h) - at(tk + 2 * h)) / (12 * h);
      const Eigen::VectorXd rate = A_ * (at(tk) - offset_) + e_ * std::sin(omega_ * tk);
      deviation = deviation.cwiseMax((fd - rate).cwiseAbs());
      scale = scale.cwiseMax(rate.cwiseAbs());
    }
    double worst = 0;
    for (int i = 0; i < 2 * n_; ++i)
      if (scale(i) > 0) worst = std::max(worst, deviation(i) / scale(i));
    return worst;
  }

  const Eigen::VectorXcd& eigenvalues() const { return lambda_; }

  double eigen_residual = 0;         // max |A V − V Λ| / max |A|
  double eigenvector_condition = 0;  // 2-norm condition number of V

 private:
  int n_;
  double omega_;
  Eigen::VectorXd offset_, e_;
  Eigen::MatrixXd A_;
  Eigen::VectorXcd X_, lambda_, c_;
  Eigen::MatrixXcd V_;
};

}  // namespace ossicle::bench
