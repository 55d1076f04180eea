// The final results of a sweep, from every point's record in index order:
//
//   <name>.csv         index, the point's coordinates, ok (1/0), the outputs — the same
//                      bytes whatever the threads, ranks or interruptions (compare these)
//   <name>.timing.csv  index, wall seconds, rank, thread: how this run went (differs)
//   <name>.json        the metadata (model, parameters, the sweep, failed points with
//                      their errors, sensitivity indices, run facts such as wall time)
//   <name>.sobol.csv   first-order and total Sobol' indices with their intervals
//                      (sampling method sobol_indices)
//   <name>.h5          with --hdf5: the columns of the CSV and the timing file as
//                      datasets, status and error as strings, the metadata attribute
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "output.hpp"
#include "sampling.hpp"
#include "sweep_points.hpp"

namespace ossicle::runtime {

struct SensitivityResult {
  std::string output;
  bool computed = false;
  std::string note;  // why not, when not
  SobolIndices indices;
};

struct SweepResults {
  Table results, timing;
  std::vector<std::string> status, errors;  // per point
  size_t failed = 0;
  std::vector<SensitivityResult> sensitivity;
  nlohmann::json description;  // the sweep's part of the metadata
};

// `finished` must hold every point of the evaluator's sweep.
SweepResults assemble_results(const SweepEvaluator& evaluator, const std::map<size_t, PointResult>& finished);

std::string sensitivity_csv(const SweepResults& r, const SweepPlan& plan);

}  // namespace ossicle::runtime
