#include "output.hpp"

#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "version.hpp"
#include "write_files.hpp"

namespace ossicle::runtime {
namespace fs = std::filesystem;

int Table::add_column(Column c) {
  columns_.push_back(std::move(c));
  data_.emplace_back();
  if (data_.size() > 1) data_.back().reserve(data_.front().capacity());
  return static_cast<int>(columns_.size()) - 1;
}

void Table::reserve(size_t rows) {
  for (auto& d : data_) d.reserve(rows);
}

int Table::find(const std::string& name) const {
  for (size_t k = 0; k < columns_.size(); ++k)
    if (columns_[k].name == name) return static_cast<int>(k);
  return -1;
}

std::string Table::csv() const {
  std::string out;
  auto quoted = [](const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  for (size_t k = 0; k < columns_.size(); ++k) {
    if (k) out += ',';
    out += quoted(columns_[k].unit.empty() ? columns_[k].name
                                           : columns_[k].name + " [" + columns_[k].unit + "]");
  }
  out += '\n';
  char buffer[32];
  for (size_t r = 0; r < rows(); ++r) {
    for (size_t k = 0; k < columns_.size(); ++k) {
      if (k) out += ',';
      std::snprintf(buffer, sizeof buffer, "%.17g", data_[k][r]);
      out += buffer;
    }
    out += '\n';
  }
  return out;
}

nlohmann::json Table::describe_columns() const {
  nlohmann::json cols = nlohmann::json::array();
  for (const auto& c : columns_)
    cols.push_back({{"name", c.name}, {"unit", c.unit}, {"description", c.description}});
  return cols;
}

nlohmann::json metadata(const Dynamics& model, const std::vector<double>& parameters,
                        const std::vector<std::string>& parameter_sources,
                        const std::string& analysis, const std::string& command_line) {
  nlohmann::json j;
  j["tool"] = {{"name", "ossicle"}, {"version", OSSICLE_VERSION}};
  j["analysis"] = analysis;
  j["command"] = command_line;
  char when[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  j["created"] = when;
  const auto& info = model.info();
  j["model"] = {{"name", info.name},           {"kind", info.kind},
                {"description", info.description}, {"source", info.source},
                {"content_hash", info.content_hash}, {"units", info.units},
                {"generator_version", info.generator_version},
                {"coordinates", model.coordinate_names()}};
  nlohmann::json params = nlohmann::json::object();
  for (int i = 0; i < model.n_parameters(); ++i)
    params[model.parameter_names()[i]] = {
        {"value", parameters[i]},
        {"unit", model.parameter_units()[i]},
        {"source", i < static_cast<int>(parameter_sources.size()) ? parameter_sources[i] : "default"}};
  j["parameters"] = params;
  return j;
}

ResultSet::ResultSet(std::string dir, std::string stem) : dir_(std::move(dir)), stem_(std::move(stem)) {}

std::string ResultSet::path(const std::string& suffix) const {
  return (fs::path(dir_) / (stem_ + suffix)).string();
}

void ResultSet::add(const std::string& suffix, std::string content) {
  files_.emplace_back(path(suffix), std::move(content));
}

void ResultSet::add_rendered(const std::string& temporary, const std::string& suffix) {
  rendered_.emplace_back(temporary, path(suffix));
}

const std::string& ResultSet::scratch() {
  if (scratch_.empty()) {
    // mkdtemp's template: the name, then six characters it replaces
    std::string tmpl = (fs::temp_directory_path() / ("ossicle-plot-" + std::string(6, 'X'))).string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("cannot create a scratch directory");
    scratch_ = tmpl;
  }
  return scratch_;
}

std::vector<std::string> ResultSet::commit() {
  fs::create_directories(dir_);
  // Rendered files go to temporaries beside their targets first (a rename across file
  // systems is not atomic), then everything is renamed into place.
  std::vector<std::pair<std::string, std::string>> staged;
  for (const auto& [from, to] : rendered_) {
    const std::string tmp = to + ".tmp" + std::to_string(::getpid());
    fs::copy_file(from, tmp, fs::copy_options::overwrite_existing);
    staged.emplace_back(tmp, to);
  }
  write_files_atomically(files_);
  std::vector<std::string> written;
  for (const auto& f : files_) written.push_back(f.first);
  for (const auto& [tmp, to] : staged) {
    fs::rename(tmp, to);
    written.push_back(to);
  }
  files_.clear();
  rendered_.clear();
  return written;
}

ResultSet::~ResultSet() {
  if (!scratch_.empty()) {
    std::error_code ec;
    fs::remove_all(scratch_, ec);
  }
}

}  // namespace ossicle::runtime
