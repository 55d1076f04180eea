// Model files, from bytes to a resolved System: the TOML reader (model_file.cpp) and the
// engine's resolution and validation (system.cpp: names, GiNaC's parse of every
// expression, dimensions, paths to N and O, values at the defaults). Not the derivation,
// which is too slow per input to fuzz.
//
// The contract being checked: any input either gives a System or throws ModelError, the
// error that names file and line. Anything else escaping — another exception type (a
// std::out_of_range from unchecked indexing, a CLN arithmetic error, a std::bad_alloc
// from a size taken from the file), a crash, a sanitizer report, a hang or a blow-up in
// memory — is a bug: libFuzzer reports an uncaught exception as a crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "errors.hpp"
#include "model_file.hpp"
#include "system.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ossicle::ModelDef def = ossicle::parse_model_text(text, "fuzz.toml");
    const ossicle::System system(def);
  } catch (const ossicle::ModelError&) {
    // the expected failure for a bad model
  }
  return 0;
}
