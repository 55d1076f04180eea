#include "plot.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ossicle::runtime {
namespace fs = std::filesystem;

std::string gnuplot_quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string gnuplot_program() {
  static const std::string program = [] {
    std::string p = "gnuplot";
    if (const char* env = std::getenv("OSSICLE_GNUPLOT"); env && *env) p = env;
    const std::string probe = p + " --version > /dev/null 2>&1";
    return std::system(probe.c_str()) == 0 ? p : std::string();
  }();
  return program;
}

bool render_plot(ResultSet& results, const std::string& suffix, const std::string& data,
                 const std::string& body, int width, int height) {
  const std::string gnuplot = gnuplot_program();
  if (gnuplot.empty()) {
    std::fprintf(stderr, "ossicle: gnuplot not found; no plot %s (install gnuplot-nox)\n",
                 results.path(suffix + ".png").c_str());
    return false;
  }
  const fs::path dir = results.scratch();
  const std::string stem = "plot" + suffix;
  const fs::path data_file = dir / (stem + ".csv");
  {
    std::ofstream out(data_file);
    out << data;
  }
  const std::string shown_script = "# Rendered by ossicle; run with gnuplot -e 'DATA=\"" +
                                   fs::path(results.path(".csv")).filename().string() +
                                   "\"' " + fs::path(results.path(suffix + ".gp")).filename().string() +
                                   "\nif (!exists(\"DATA\")) DATA = " +
                                   gnuplot_quoted(fs::path(results.path(".csv")).filename().string()) +
                                   "\nset datafile separator comma\nset key autotitle columnhead\n" +
                                   "set terminal pngcairo size " + std::to_string(width) + "," +
                                   std::to_string(height) + " noenhanced font \",10\"\n" +
                                   "set output " + gnuplot_quoted(fs::path(results.path(suffix + ".png")).filename().string()) +
                                   "\n" + body;
  for (const char* format : {"png", "svg"}) {
    const fs::path script = dir / (stem + "." + format + ".gp");
    const fs::path image = dir / (stem + "." + format);
    {
      std::ofstream out(script);
      out << "DATA = " << gnuplot_quoted(data_file.string()) << "\n"
          << "set datafile separator comma\nset key autotitle columnhead\n";
      if (std::string(format) == "png")
        out << "set terminal pngcairo size " << width << "," << height << " noenhanced font \",10\"\n";
      else
        out << "set terminal svg size " << width << "," << height << " noenhanced font \"sans,10\"\n";
      out << "set output " << gnuplot_quoted(image.string()) << "\n" << body << "\nunset output\n";
    }
    const fs::path log = dir / (stem + ".log");
    const std::string cmd = gnuplot + " " + script.string() + " > " + log.string() + " 2>&1";
    if (std::system(cmd.c_str()) != 0 || !fs::exists(image) || fs::file_size(image) == 0) {
      std::ifstream in(log);
      std::ostringstream text;
      text << in.rdbuf();
      throw std::runtime_error("gnuplot failed on " + results.path(suffix + ".gp") + ":\n" + text.str());
    }
    results.add_rendered(image.string(), suffix + "." + format);
  }
  results.add(suffix + ".gp", shown_script);
  return true;
}

}  // namespace ossicle::runtime
