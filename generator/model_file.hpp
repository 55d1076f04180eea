// Model files: the TOML form of a ModelDef (the schema: README.md, section "Model files";
// models written in it: models/triple_pendulum.toml and models/middle_ear/).
//
// This layer checks only what can be seen in the file itself: TOML syntax, the keys and
// value types of every table, required keys, one-of choices (a frame is a rotation or a
// translation, a spring has one measure, ...), identifiers, and duplicate names within
// one section. Everything that needs the whole model (unknown references, a parameter
// named like a coordinate, paths to N) is the engine's job, which is why every *Def and
// every Expression carries the file and line it came from.
#pragma once

#include <string>

#include "model.hpp"

namespace ossicle {

// The most entries one section ([[parameters]], [[bodies]], ...) may hold. The largest
// bundled model has about a hundred of any kind; the generator's and the compiler's work
// grows faster than linearly with the number of names (a model of 100,000 parameters took
// minutes), so a file with more is refused by the limit's name instead.
constexpr std::size_t max_section_entries = 1000;
// ... and coordinates at most as many as the benchmark chain may have links (--chain):
// the derivation's work grows with a power of their number (a thousand would derive
// for hours).
constexpr std::size_t max_coordinates = 100;

// Reads and parses a model file. ModelDef.source_file is `path` as given and
// ModelDef.source_text the bytes read. Throws ModelError ("file:line: message") on any
// syntactic or schema error, and ModelError at {path, 0} if the file cannot be read.
ModelDef read_model_file(const std::string& path);

// The same from text already in memory (tests, fuzzers, editors); `file_name` is used in
// locations and messages only. Any input either yields a ModelDef or throws ModelError.
ModelDef parse_model_text(const std::string& text, const std::string& file_name);

}  // namespace ossicle
