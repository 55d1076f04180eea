// Results: a CSV table per analysis with a JSON metadata file beside it (model, its
// content hash, parameters, inputs, tolerances, tool version, the columns), and plots.
// Everything a run produces is written at the end, each file to a temporary name first
// and renamed into place, so an interrupted or failed run never leaves a truncated or
// half-updated result.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dynamics.hpp"

namespace ossicle::runtime {

struct Column {
  std::string name, unit, description;
};

// A table of numbers by column, stored column-major.
class Table {
 public:
  int add_column(Column c);
  void reserve(size_t rows);
  std::vector<double>& column(int k) { return data_[static_cast<size_t>(k)]; }
  const std::vector<double>& column(int k) const { return data_[static_cast<size_t>(k)]; }
  int find(const std::string& name) const;  // -1 if absent
  const std::vector<Column>& columns() const { return columns_; }
  size_t rows() const { return data_.empty() ? 0 : data_.front().size(); }
  // RFC-4180 CSV with a header of "name [unit]"; numbers with 17 significant digits
  std::string csv() const;
  nlohmann::json describe_columns() const;

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<double>> data_;
};

// The metadata common to every result.
nlohmann::json metadata(const Dynamics& model, const std::vector<double>& parameters,
                        const std::vector<std::string>& parameter_sources,
                        const std::string& analysis, const std::string& command_line);

class ResultSet {
 public:
  // dir is created when the results are written; `stem` names the files (stem.csv, ...)
  ResultSet(std::string dir, std::string stem);
  std::string path(const std::string& suffix) const;  // dir/stem<suffix>
  void add(const std::string& suffix, std::string content);
  // add a file that already exists (a rendered plot at a temporary path): moved in by
  // rename at commit
  void add_rendered(const std::string& temporary, const std::string& suffix);
  // writes everything atomically; returns the paths written
  std::vector<std::string> commit();
  const std::string& directory() const { return dir_; }
  // a scratch directory for rendering, removed with the ResultSet
  const std::string& scratch();
  ~ResultSet();

 private:
  std::string dir_, stem_, scratch_;
  std::vector<std::pair<std::string, std::string>> files_;
  std::vector<std::pair<std::string, std::string>> rendered_;
};

}  // namespace ossicle::runtime
