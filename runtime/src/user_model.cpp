#include "user_model.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "compiled.hpp"
#include "derivation.hpp"
#include "emit.hpp"
#include "errors.hpp"
#include "model_file.hpp"
#include "text_file.hpp"
#include "version.hpp"
#include "write_files.hpp"

#ifndef OSSICLE_CXX_COMPILER
#define OSSICLE_CXX_COMPILER "c++"
#endif

namespace ossicle::runtime {
namespace fs = std::filesystem;
namespace {

std::string last_action;

std::string read_text(const std::string& path) { return read_text_file(path, "model file"); }

std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string compiler() {
  if (const char* env = std::getenv("CXX"); env && *env) return env;
  return OSSICLE_CXX_COMPILER;
}

const char* const flags = "-std=c++17 -O2 -fPIC -shared";

}  // namespace

const std::string& last_user_model_action() { return last_action; }

std::string default_cache_directory() {
  if (const char* env = std::getenv("OSSICLE_CACHE_DIR"); env && *env) return env;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::string(xdg) + "/ossicle";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::string(home) + "/.cache/ossicle";
  return (fs::temp_directory_path() / "ossicle-cache").string();
}

std::unique_ptr<Dynamics> load_user_model(const std::string& path, const OpenOptions& options) {
  const std::string text = read_text(path);
  // Everything that changes the library goes into the key: the model text, the
  // generator, the ABI, the compiler and its flags.
  const std::string key = content_hash(text + "\n" + OSSICLE_VERSION + "\n" +
                                       std::to_string(OSSICLE_MODEL_ABI_VERSION) + "\n" +
                                       compiler() + " " + flags + "\n" + model_abi_header_text);
  const fs::path dir = fs::path(options.cache_dir.empty() ? default_cache_directory()
                                                          : options.cache_dir) / key;
  const fs::path library = dir / "model.so";
  const fs::path name_file = dir / "model.name";

  if (!fs::exists(library)) {
    // Generate: the same steps as ossicle-generate, Kane = Lagrange check included.
    ModelDef def;
    std::unique_ptr<System> system;
    try {
      def = read_model_file(path);
      system = std::make_unique<System>(def);
    } catch (const ModelError& e) {
      throw std::invalid_argument(e.what());
    }
    const System& sys = *system;
    Derivation d(sys);
    const CrossCheck check = cross_check(d, 20, 20261214u, true);
    if (!check.passed(1e-10))
      throw std::runtime_error(path + ": Kane's and Lagrange's equations disagree (mass matrix " +
                               std::to_string(check.max_relative_mass) + ", forcing " +
                               std::to_string(check.max_relative_forcing) + ")");
    EmitOptions eo;
    eo.generator_version = OSSICLE_VERSION;
    eo.source_name = fs::path(path).filename().string();
    const EmittedModel emitted = emit_model(d, linearize(d), eo);
    fs::create_directories(dir / "ossicle");
    const std::string base = (dir / sys.name()).string();
    write_files_atomically({{(dir / "ossicle" / "model_abi.h").string(), model_abi_header_text},
                            {base + ".hpp", emitted.header},
                            {base + ".cpp", emitted.source},
                            {base + ".eqs.txt", emitted.equations}});
    if (!options.quiet)
      std::fprintf(stderr, "ossicle: compiling model %s (%s); cached in %s\n", sys.name().c_str(),
                   path.c_str(), dir.c_str());
    // Compile to a private name, then rename: a concurrent run never loads half a file.
    const fs::path tmp = dir / ("model.so.tmp" + std::to_string(::getpid()));
    const fs::path log = dir / "compile.log";
    const std::string cmd = compiler() + " " + flags + " -I" + shell_quoted(dir.string()) + " " +
                            shell_quoted(base + ".cpp") + " -o " + shell_quoted(tmp.string()) +
                            " > " + shell_quoted(log.string()) + " 2>&1";
    const int rc = std::system(cmd.c_str());
    if (rc != 0) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("compiling the model failed (" + compiler() + ", exit status " +
                               std::to_string(rc) + ")\n  generated file: " + base + ".cpp\n" +
                               read_text(log.string()));
    }
    write_files_atomically({{name_file.string(), sys.name()}});
    fs::rename(tmp, library);
    last_action = "compiled";
  } else {
    last_action = "cached";
  }
  const std::string name = read_text(name_file.string());
  void* handle = ::dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle)
    throw std::runtime_error("cannot load " + library.string() + ": " + ::dlerror());
  std::shared_ptr<void> keep(handle, [](void* h) { ::dlclose(h); });
  using Entry = const ossicle_model* (*)();
  auto entry = reinterpret_cast<Entry>(::dlsym(handle, ("ossicle_model_" + name).c_str()));
  if (!entry)
    throw std::runtime_error(library.string() + ": no symbol ossicle_model_" + name);
  return std::make_unique<CompiledDynamics>(entry(), "user", path, keep);
}

}  // namespace ossicle::runtime
