#include "sweep_stream.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "output.hpp"

namespace ossicle::runtime {
namespace {

constexpr const char* stream_format = "ossicle-sweep-stream/1";

nlohmann::json numbers(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) {
    if (std::isfinite(x)) a.push_back(x);
    else a.push_back(nullptr);
  }
  return a;
}

std::vector<double> read_numbers(const nlohmann::json& a) {
  std::vector<double> v;
  for (const auto& x : a) v.push_back(x.is_null() ? std::numeric_limits<double>::quiet_NaN() : x.get<double>());
  return v;
}

}  // namespace

StreamHeader stream_header(const SweepEvaluator& e) {
  StreamHeader h;
  h.sweep_hash = e.plan().text_hash;
  h.model_hash = e.model().info().content_hash;
  h.model_name = e.model().info().name;
  h.points = e.size();
  h.coordinates = e.plan().coordinate_names();
  for (const auto& c : e.output_columns()) h.outputs.push_back(c.name);
  return h;
}

StreamContents read_stream(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read the stream to resume from");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  StreamContents c;
  size_t pos = 0, line = 0;
  while (pos < s.size()) {
    const size_t end = s.find('\n', pos);
    ++line;
    const bool last = end == std::string::npos || end + 1 >= s.size();
    const std::string record = s.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    nlohmann::json j;
    bool parsed = end != std::string::npos;  // a line without its newline was cut short
    if (parsed) {
      j = nlohmann::json::parse(record, nullptr, false);
      parsed = !j.is_discarded() && j.is_object();
    }
    if (!parsed) {
      if (last && line > 1) {
        c.truncated = true;
        break;
      }
      throw std::runtime_error(path + ":" + std::to_string(line) + ": not a stream record (the stream is damaged)");
    }
    try {
      if (line == 1) {
        if (j.value("format", "") != stream_format)
          throw std::runtime_error("not an ossicle sweep stream (" + std::string(stream_format) + ")");
        c.header.sweep_hash = j.at("sweep").get<std::string>();
        c.header.model_hash = j.at("model").get<std::string>();
        c.header.model_name = j.at("model_name").get<std::string>();
        c.header.points = j.at("points").get<size_t>();
        c.header.coordinates = j.at("coordinates").get<std::vector<std::string>>();
        c.header.outputs = j.at("outputs").get<std::vector<std::string>>();
      } else {
        PointResult r;
        r.index = j.at("index").get<size_t>();
        r.ok = j.at("status").get<std::string>() == "ok";
        r.error = j.at("error").get<std::string>();
        r.wall_seconds = j.at("wall_seconds").get<double>();
        r.rank = j.at("rank").get<int>();
        r.thread = j.at("thread").get<int>();
        r.outputs = read_numbers(j.at("outputs"));
        if (r.index >= c.header.points || r.outputs.size() != c.header.outputs.size())
          throw std::runtime_error("record of point " + std::to_string(r.index) + " does not fit the header");
        c.finished.emplace(r.index, std::move(r));
      }
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ":" + std::to_string(line) + ": " + e.what());
    }
    pos = end + 1;
    c.valid_bytes = pos;
  }
  if (line == 0) throw std::runtime_error(path + ": the stream is empty");
  return c;
}

void check_same_sweep(const StreamHeader& d, const StreamHeader& e, const std::string& path) {
  auto refuse = [&](const std::string& what) {
    throw std::runtime_error(path + ": cannot resume: the stream is of another sweep (" + what +
                             "); remove it or run without --resume");
  };
  if (d.sweep_hash != e.sweep_hash) refuse("the sweep file's text differs: " + d.sweep_hash + " vs " + e.sweep_hash);
  if (d.model_hash != e.model_hash) refuse("model " + d.model_name + " " + d.model_hash + " vs " + e.model_name + " " + e.model_hash);
  if (d.points != e.points) refuse(std::to_string(d.points) + " points vs " + std::to_string(e.points));
  if (d.coordinates != e.coordinates || d.outputs != e.outputs) refuse("the columns differ");
}

StreamWriter::StreamWriter(const std::string& path, const StreamHeader& h, bool fresh, size_t valid_bytes) : path_(path) {
  if (!fresh) std::filesystem::resize_file(path, valid_bytes);  // drop a line cut short
  file_ = std::fopen(path.c_str(), fresh ? "wb" : "ab");
  if (!file_) throw std::runtime_error(path + ": cannot write the stream");
  if (fresh) {
    const nlohmann::json j = {{"format", stream_format}, {"sweep", h.sweep_hash}, {"model", h.model_hash},
                              {"model_name", h.model_name}, {"points", h.points}, {"coordinates", h.coordinates},
                              {"outputs", h.outputs}};
    const std::string line = json_text(j, -1) + "\n";
    if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0)
      throw std::runtime_error(path + ": cannot write the stream");
  }
}

StreamWriter::~StreamWriter() {
  if (file_) std::fclose(file_);
}

void StreamWriter::append(const PointResult& r, const std::vector<double>& coordinates) {
  const nlohmann::json j = {{"index", r.index}, {"coordinates", numbers(coordinates)}, {"status", r.ok ? "ok" : "failed"},
                            {"error", r.error}, {"wall_seconds", r.wall_seconds}, {"rank", r.rank},
                            {"thread", r.thread}, {"outputs", numbers(r.outputs)}};
  // invalid UTF-8 in an error message is escaped, not thrown on
  const std::string line = json_text(j, -1) + "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0)
    throw std::runtime_error(path_ + ": cannot append to the stream (disk full?)");
}

}  // namespace ossicle::runtime
