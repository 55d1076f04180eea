// The linear equations about the reference configuration, M q'' + C q' + K q = B in,
// the basis of the frequency response and the modes. For a generated model they come
// from its `linearized` kernel (exact derivatives, symbolic), for the published
// equations they are the printed matrices; `exact` says which.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "dynamics.hpp"

namespace ossicle::runtime {

struct LinearSystem {
  int n = 0, inputs = 0;
  Eigen::MatrixXd M, C, K, B;
  bool exact = false;  // the model is linear: nothing was neglected
  std::string note;    // what the linearization leaves out, in words
};

LinearSystem linear_system(const Dynamics& model, const std::vector<double>& p);

}  // namespace ossicle::runtime
