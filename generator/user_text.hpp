// The text of a model file that reaches generated C++: what the reader accepts, and how
// the emitter writes it.
//
// Model files are exchanged between researchers, and the runtime compiles and loads what
// the generator emits from them, so no text of a model file may become code. Two layers:
//  - the reader refuses names that cannot be C++ identifiers where the emitted code makes
//    them identifiers, and free text (descriptions, units) holding control characters,
//    invalid UTF-8 or more than a sane length (name_problem, free_text_problem);
//  - the emitter writes every user text through as_comment or as_string_literal, which
//    are safe for any bytes whatsoever (the System API can be fed text no file held).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace ossicle {

namespace text_limits {
constexpr std::size_t max_description = 1000;  // bytes of one description
constexpr std::size_t max_unit = 100;          // bytes of one unit
constexpr std::size_t max_path = 4096;         // bytes of a model file's name (PATH_MAX)
}  // namespace text_limits

// What a name is used for in the emitted code: the model's name becomes a namespace
// (ossicle::models::<name>), a C symbol (ossicle_model_<name>) and file names; a
// parameter's name an accessor of struct Parameters. Every other name is only data.
enum class NameUse { model, parameter, other };

// Why `name` (already an [A-Za-z_][A-Za-z0-9_]* identifier) cannot be used as `use`, as
// a sentence starting with the name quoted; "" if it can.
std::string name_problem(std::string_view name, NameUse use);

// Why `text` cannot be a one-line free text of at most `max_bytes` bytes: a control
// character (C0, DEL or C1: newline, tab and CR included: every such field is one line),
// invalid UTF-8, or its length. "" if it can.
std::string free_text_problem(std::string_view text, std::size_t max_bytes);

// `text` to follow "// " on one line: valid UTF-8 as it is; control characters, invalid
// bytes and '\' as \xNN (so no byte can end the comment or splice the next line into it),
// and the second '?' of "??" as \x3F (no trigraph, wherever trigraphs are still read).
std::string as_comment(std::string_view text);

// `text` as a C/C++ string literal, quotes included, holding exactly its bytes: every
// byte outside printable ASCII, '"', '\' and '?' as a three-digit octal escape (\012),
// which no following character can extend (a hex escape would take a following digit).
std::string as_string_literal(std::string_view text);

}  // namespace ossicle
