#include "cli.hpp"

#include <cstdio>

#include "registry.hpp"

namespace ossicle::runtime::cli {

std::string command_line;

void add_model_arguments(CLI::App& app, ModelArguments& a) {
  app.add_option("model", a.model,
                 "a built-in model (see `ossicle models`), published:<id> for the equations the "
                 "thesis prints, or the path of a model file")
      ->required();
  app.add_option("assignments", a.assignments, "parameter overrides, name=value");
  app.add_option("--params", a.parameter_file, "a TOML file of parameter values (name = value)");
  app.add_flag("--as-printed", a.as_printed,
               "published equations: use the coefficients as printed, without the corrections "
               "of models/thesis/CORRECTIONS.md");
  app.add_option("--cache", a.cache_dir, "where compiled user models are kept (default: ~/.cache/ossicle)");
}

void add_output_arguments(CLI::App& app, OutputArguments& a) {
  app.add_option("--out", a.out_dir, "directory for the results (CSV, JSON, plots)")->capture_default_str();
  app.add_flag("--no-plot", a.no_plot, "write no plots");
  app.add_flag("--quiet,-q", a.quiet, "print nothing but errors");
}

OpenedModel open(const ModelArguments& a, bool quiet) {
  OpenOptions o;
  o.as_printed = a.as_printed;
  o.quiet = quiet;
  o.cache_dir = a.cache_dir;
  OpenedModel m;
  m.model = open_model(a.model, o);
  m.parameters = resolve_parameters(*m.model, a.parameter_file, a.assignments);
  return m;
}

void report_written(const std::vector<std::string>& paths, bool quiet) {
  if (quiet) return;
  for (const auto& p : paths) std::printf("wrote %s\n", p.c_str());
}

std::string stem_for(const Dynamics& model, const std::string& analysis) {
  std::string s = model.info().name;
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) c = '_';
  return s + "." + analysis;
}

}  // namespace ossicle::runtime::cli
