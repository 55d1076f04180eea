#include "model_file.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <map>
#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include "errors.hpp"
#include "user_text.hpp"

namespace ossicle {
namespace {

using KeyList = std::vector<std::string_view>;

std::string join(const KeyList& keys) {
  std::string out;
  for (std::string_view k : keys) {
    if (!out.empty()) out += ", ";
    out += k;
  }
  return out;
}

const char* type_name(const toml::node& node) {
  // Indexed by toml::node_type; the asserts catch a reordering in a future toml++.
  static constexpr const char* kNames[] = {"nothing", "table",   "array", "string", "integer",
                                           "float",   "boolean", "date",  "time",   "date-time"};
  static_assert(static_cast<int>(toml::node_type::string) == 3 &&
                static_cast<int>(toml::node_type::date_time) == 9);
  const auto i = static_cast<std::size_t>(node.type());
  return i < std::size(kNames) ? kNames[i] : "value";
}

bool is_identifier(std::string_view s) {
  auto start = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; };
  if (s.empty() || !start(s[0])) return false;
  for (char c : s) {
    if (!start(c) && !(c >= '0' && c <= '9')) return false;
  }
  return true;
}

// A user's text inside a message: quoted, control characters escaped and long text cut,
// so that whatever a file (or a fuzzer) holds, the message stays one readable line.
std::string show(std::string_view s, char quote) {
  constexpr std::size_t kMaxShown = 60;
  std::string out(1, quote);
  std::size_t shown = 0;
  auto escaped = [&](unsigned char u) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "\\x%02X", static_cast<unsigned>(u));
    out += buf;
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    const auto u = static_cast<unsigned char>(c);
    const bool continuation = (u & 0xC0) == 0x80;  // never cut a UTF-8 sequence
    if (shown >= kMaxShown && !continuation) {
      out += "...";
      break;
    }
    if (!continuation) ++shown;
    // a C1 control character, U+0080..U+009F, is 0xC2 then 0x80..0x9F in UTF-8
    const auto next = i + 1 < s.size() ? static_cast<unsigned char>(s[i + 1]) : 0u;
    if (u == 0xC2 && next >= 0x80 && next <= 0x9F) {
      escaped(u);
      escaped(static_cast<unsigned char>(next));
      ++i;
    } else if (c == quote || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7F) {
      escaped(u);
    } else {
      out += c;
    }
  }
  out += quote;
  return out;
}
std::string name_q(std::string_view s) { return show(s, '\''); }
std::string text_q(std::string_view s) { return show(s, '"'); }

// The shortest text that reads back as exactly `v`, in plain fixed notation: the engine's
// expression parser (like GiNaC's) reads numbers as [0-9.]+ and knows no exponents.
std::string number_text(double v) {
  char buf[512];  // the longest fixed double (the smallest subnormal) needs ~330
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed);
  if (res.ec != std::errc()) return std::to_string(v);  // unreachable for finite v
  return std::string(buf, res.ptr);
}

int line_of(const toml::source_region& region) {
  const auto line = region.begin.line;
  return line > static_cast<toml::source_index>(INT_MAX) ? INT_MAX : static_cast<int>(line);
}

// One TOML table being read, with the words that name it in messages:
//   subject: "frame 'A'"         -> "frame 'A' has no 'parent'", "'axis' of frame 'A' ..."
//   place:   "in [[frames]] 'A'" -> "unknown key 'parnet' in [[frames]] 'A'; ..."
class Table {
 public:
  Table(const std::string& file, const toml::table& table, std::string subject, std::string place,
        int fallback_line = 1)
      : file_(file), table_(table), subject_(std::move(subject)), place_(std::move(place)) {
    line_ = line_of(table.source());
    if (line_ <= 0) line_ = fallback_line;
  }

  const std::string& subject() const { return subject_; }
  SourceLocation where() const { return {file_, line_}; }
  SourceLocation where(const toml::node& node) const {
    const int line = line_of(node.source());
    return {file_, line > 0 ? line : line_};
  }

  [[noreturn]] void fail(const std::string& what) const { throw ModelError(where(), what); }
  [[noreturn]] void fail_at(const toml::node& node, const std::string& what) const {
    throw ModelError(where(node), what);
  }

  void check_keys(const KeyList& allowed) const {
    for (auto&& [key, value] : table_) {
      bool known = false;
      for (std::string_view a : allowed) known = known || key.str() == a;
      if (known) continue;
      const int line = line_of(key.source());
      throw ModelError(
          line > 0 ? SourceLocation{file_, line} : where(value),
          "unknown key " + name_q(key.str()) + " " + place_ + "; expected one of " + join(allowed));
    }
  }

  const toml::node* find(std::string_view key) const { return table_.get(key); }

  const toml::node& require(std::string_view key) const {
    const toml::node* node = find(key);
    if (!node) fail(subject_ + " has no '" + std::string(key) + "'");
    return *node;
  }

  [[noreturn]] void wrong(std::string_view key, const toml::node& node, const std::string& expected,
                          const std::string& got) const {
    fail_at(node,
            "'" + std::string(key) + "' of " + subject_ + " must be " + expected + "; got " + got);
  }

  std::string string_of(std::string_view key, const toml::node& node) const {
    const auto* s = node.as_string();
    if (!s) wrong(key, node, "a string", type_name(node));
    return s->get();
  }
  std::string req_string(std::string_view key) const { return string_of(key, require(key)); }

  // Free text (a description, a unit): one line of printable UTF-8 of sane length, as it
  // is copied into the generated code's comments and string tables (see user_text.hpp).
  std::string text_of(std::string_view key, const toml::node& node, std::size_t max_bytes) const {
    std::string s = string_of(key, node);
    if (const std::string problem = free_text_problem(s, max_bytes); !problem.empty())
      fail_at(node, "'" + std::string(key) + "' of " + subject_ + " " + text_q(s) +
                        " cannot be used: " + problem);
    return s;
  }
  std::string req_text(std::string_view key, std::size_t max_bytes) const {
    return text_of(key, require(key), max_bytes);
  }
  std::string opt_text(std::string_view key, std::size_t max_bytes) const {
    const toml::node* node = find(key);
    return node ? text_of(key, *node, max_bytes) : std::string();
  }

  std::string ident_of(std::string_view key, const toml::node& node) const {
    std::string s = string_of(key, node);
    if (!is_identifier(s)) wrong(key, node, "an identifier ([A-Za-z_][A-Za-z0-9_]*)", text_q(s));
    return s;
  }
  std::string req_ident(std::string_view key) const { return ident_of(key, require(key)); }
  std::string opt_ident(std::string_view key) const {
    const toml::node* node = find(key);
    return node ? ident_of(key, *node) : std::string();
  }

  // The name an entry defines: an identifier that the generated code can hold where it
  // puts it (user_text.hpp: no keyword, reserved name or macro).
  std::string req_name(NameUse use) const {
    std::string s = req_ident("name");
    if (const std::string problem = name_problem(s, use); !problem.empty())
      fail_at(require("name"), "the name of " + subject_ + " cannot be used: " + problem +
                                   "; choose another name");
    return s;
  }

  double number_of(std::string_view key, const toml::node& node) const {
    if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
    const auto* f = node.as_floating_point();
    if (!f) wrong(key, node, "a number", type_name(node));
    if (!std::isfinite(f->get())) wrong(key, node, "a finite number", non_finite_text(f->get()));
    return f->get();
  }
  double req_number(std::string_view key) const { return number_of(key, require(key)); }
  double opt_number(std::string_view key, double fallback) const {
    const toml::node* node = find(key);
    return node ? number_of(key, *node) : fallback;
  }

  // An integer in [lo, hi]; `expected` says so in words ("1, 2 or 3").
  int int_in(std::string_view key, const toml::node& node, std::int64_t lo, std::int64_t hi,
             const std::string& expected) const {
    const auto* i = node.as_integer();
    if (!i) wrong(key, node, expected, type_name(node));
    if (i->get() < lo || i->get() > hi) wrong(key, node, expected, std::to_string(i->get()));
    return static_cast<int>(i->get());
  }

  // Expressions may be written as strings or as plain TOML numbers (mass = 0.1).
  Expression expr_of(std::string_view key, const toml::node& node) const {
    std::string text;
    if (const auto* s = node.as_string()) {
      text = s->get();
      if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
        wrong(key, node, "an expression", "an empty string");
      }
    } else if (const auto* i = node.as_integer()) {
      text = std::to_string(i->get());
    } else if (const auto* f = node.as_floating_point()) {
      if (!std::isfinite(f->get())) {
        wrong(key, node, "a finite number", non_finite_text(f->get()));
      }
      text = number_text(f->get());
    } else {
      wrong(key, node, "an expression (a string or a number)", type_name(node));
    }
    return Expression(std::move(text), where(node));
  }
  Expression req_expr(std::string_view key) const { return expr_of(key, require(key)); }
  Expression opt_expr(std::string_view key) const {
    const toml::node* node = find(key);
    return node ? expr_of(key, *node) : Expression();
  }

  // A nested table such as a frame's rotation, checked against its keys.
  Table sub(std::string_view key, const std::string& subject, const KeyList& allowed) const {
    const toml::node& node = require(key);
    const auto* t = node.as_table();
    if (!t) wrong(key, node, "a table with keys " + join(allowed), type_name(node));
    Table result(file_, *t, subject, "in " + subject, line_);
    result.check_keys(allowed);
    return result;
  }

  // The line of the last of `keys` present: where a conflict between them becomes visible.
  SourceLocation last_of(const KeyList& keys) const {
    SourceLocation last = where();
    for (std::string_view k : keys) {
      if (const toml::node* node = find(k)) {
        SourceLocation w = where(*node);
        if (w.line > last.line) last = w;
      }
    }
    return last;
  }

 private:
  static std::string non_finite_text(double v) {
    if (std::isnan(v)) return "nan";
    return v > 0 ? "inf" : "-inf";
  }

  std::string file_;
  const toml::table& table_;
  std::string subject_;
  std::string place_;
  int line_ = 1;
};

// Reads one [[section]]: each entry as a Table named by its 'name' (or its position when the
// name is unusable), then reports names defined twice in the section.
template <typename Def, typename ReadEntry>
void read_section(const Table& root, std::string_view key, std::string_view noun,
                  std::vector<Def>& out, ReadEntry read_entry) {
  const toml::node* node = root.find(key);
  if (!node) return;
  const std::string k(key);
  const auto* array = node->as_array();
  if (!array) {
    root.fail_at(*node,
                 "'" + k + "' must be an array of tables ([[" + k + "]]); got " + type_name(*node));
  }
  const std::size_t max_entries = k == "coordinates" ? max_coordinates : max_section_entries;
  if (array->size() > max_entries)
    root.fail_at(*node, "'" + k + "' has " + std::to_string(array->size()) +
                            " entries; expected at most " + std::to_string(max_entries));
  const std::string file = root.where().file;
  std::map<std::string, SourceLocation> seen;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& element = *array->get(i);
    const std::string index = std::to_string(i + 1);
    const auto* t = element.as_table();
    if (!t) {
      root.fail_at(element,
                   "entry " + index + " of '" + k + "' must be a table; got " + type_name(element));
    }
    std::string subject = "[[" + k + "]] entry " + index;
    std::string place = "in " + subject;
    if (const toml::node* name = t->get("name")) {
      if (const auto* s = name->as_string(); s && is_identifier(s->get())) {
        subject = std::string(noun) + " '" + s->get() + "'";
        place = "in [[" + k + "]] '" + s->get() + "'";
      }
    }
    const int fallback_line = root.where(element).line;
    Def def = read_entry(Table(file, *t, std::move(subject), std::move(place), fallback_line));
    const auto [first, inserted] = seen.emplace(def.name, def.where);
    if (!inserted) {
      throw ModelError(def.where, "duplicate " + std::string(noun) + " '" + def.name +
                                      "' (first defined at " + first->second.str() + ")");
    }
    out.push_back(std::move(def));
  }
}

CoordinateDef read_coordinate(const Table& t) {
  t.check_keys({"name", "unit", "reference", "description"});
  CoordinateDef c;
  c.where = t.where();
  c.name = t.req_name(NameUse::other);
  c.unit = t.req_text("unit", text_limits::max_unit);
  c.reference = t.opt_number("reference", 0.0);
  c.description = t.opt_text("description", text_limits::max_description);
  return c;
}

ParameterDef read_parameter(const Table& t) {
  t.check_keys({"name", "value", "unit", "description"});
  ParameterDef p;
  p.where = t.where();
  p.name = t.req_name(NameUse::parameter);
  p.value = t.req_number("value");
  p.unit = t.opt_text("unit", text_limits::max_unit);
  p.description = t.opt_text("description", text_limits::max_description);
  return p;
}

InputDef read_input(const Table& t) {
  t.check_keys({"name", "unit", "description"});
  InputDef in;
  in.where = t.where();
  in.name = t.req_name(NameUse::other);
  in.unit = t.opt_text("unit", text_limits::max_unit);
  in.description = t.opt_text("description", text_limits::max_description);
  return in;
}

FrameDef read_frame(const Table& t) {
  t.check_keys({"name", "parent", "rotation", "translation", "origin"});
  FrameDef f;
  f.where = t.where();
  f.name = t.req_name(NameUse::other);
  f.parent = t.req_ident("parent");
  const bool rotation = t.find("rotation") != nullptr;
  const bool translation = t.find("translation") != nullptr;
  if (rotation && translation) {
    throw ModelError(t.last_of({"rotation", "translation"}),
                     t.subject() + " has both 'rotation' and 'translation'; expected exactly one");
  }
  if (!rotation && !translation) {
    t.fail(t.subject() + " has neither 'rotation' nor 'translation'; expected exactly one");
  }
  f.kind = rotation ? FrameDef::Kind::rotation : FrameDef::Kind::translation;
  const std::string kind = rotation ? "rotation" : "translation";
  const std::string amount = rotation ? "angle" : "distance";
  const Table m = t.sub(kind, "the " + kind + " of " + t.subject(), {"axis", amount});
  f.axis = m.int_in("axis", m.require("axis"), 1, 3, "1, 2 or 3");
  f.amount = m.req_expr(amount);
  f.origin = t.opt_ident("origin");
  if (translation && f.origin.empty()) {
    t.fail(t.subject() +
           " is a translation and has no 'origin'; expected the name of the point it places");
  }
  return f;
}

PointDef read_point(const Table& t) {
  t.check_keys({"name", "parent", "position", "description"});
  PointDef p;
  p.where = t.where();
  p.name = t.req_name(NameUse::other);
  p.parent = t.req_ident("parent");
  p.position = t.req_expr("position");
  p.description = t.opt_text("description", text_limits::max_description);
  return p;
}

BodyDef read_body(const Table& t) {
  t.check_keys({"name", "frame", "mass_centre", "mass", "inertia"});
  BodyDef b;
  b.where = t.where();
  b.name = t.req_name(NameUse::other);
  b.frame = t.req_ident("frame");
  b.mass_centre = t.req_ident("mass_centre");
  b.mass = t.req_expr("mass");
  // Same order as BodyDef::inertia. Products left out are zero (principal axes are the
  // common case); a body with no moment at all is almost certainly a typo.
  const KeyList kComponents = {"xx", "yy", "zz", "xy", "yz", "zx"};
  const Table in = t.sub("inertia", "the inertia of " + t.subject(), kComponents);
  for (std::size_t i = 0; i < kComponents.size(); ++i) {
    b.inertia[i] =
        in.find(kComponents[i]) ? in.req_expr(kComponents[i]) : Expression("0", in.where());
  }
  if (!in.find("xx") && !in.find("yy") && !in.find("zz")) {
    in.fail(in.subject() + " has none of xx, yy, zz; expected at least one moment of inertia");
  }
  return b;
}

ParticleDef read_particle(const Table& t) {
  t.check_keys({"name", "point", "mass"});
  ParticleDef p;
  p.where = t.where();
  p.name = t.req_name(NameUse::other);
  p.point = t.req_ident("point");
  p.mass = t.req_expr("mass");
  return p;
}

// Springs and dampers share everything but the name of their coefficient.
SpringDef read_spring(const Table& t, std::string_view coefficient) {
  const KeyList measures = {"expression", "displacement", "distance"};
  t.check_keys({"name", coefficient, "expression", "displacement", "distance"});
  SpringDef s;
  s.where = t.where();
  s.name = t.req_name(NameUse::other);
  s.coefficient = t.req_expr(coefficient);
  KeyList present;
  for (std::string_view m : measures) {
    if (t.find(m)) present.push_back(m);
  }
  if (present.empty()) {
    t.fail(t.subject() + " has no measure; expected exactly one of " + join(measures));
  }
  if (present.size() > 1) {
    throw ModelError(t.last_of(present), t.subject() + " has several measures (" + join(present) +
                                             "); expected exactly one of " + join(measures));
  }
  if (present[0] == "expression") {
    s.measure = SpringDef::Measure::expression;
    s.expression = t.req_expr("expression");
  } else if (present[0] == "displacement") {
    s.measure = SpringDef::Measure::displacement;
    const Table d =
        t.sub("displacement", "the displacement of " + t.subject(), {"from", "to", "along"});
    s.from = d.req_ident("from");
    s.to = d.req_ident("to");
    s.along = d.opt_expr("along");
  } else {
    s.measure = SpringDef::Measure::distance;
    const Table d =
        t.sub("distance", "the distance of " + t.subject(), {"from", "to", "free_length"});
    s.from = d.req_ident("from");
    s.to = d.req_ident("to");
    s.free_length = d.opt_expr("free_length");
  }
  return s;
}

ForceDef read_force(const Table& t) {
  t.check_keys({"name", "point", "vector"});
  ForceDef f;
  f.where = t.where();
  f.name = t.req_name(NameUse::other);
  f.point = t.req_ident("point");
  f.vector = t.req_expr("vector");
  return f;
}

TorqueDef read_torque(const Table& t) {
  t.check_keys({"name", "frame", "vector", "reaction_frame"});
  TorqueDef q;
  q.where = t.where();
  q.name = t.req_name(NameUse::other);
  q.frame = t.req_ident("frame");
  q.vector = t.req_expr("vector");
  q.reaction_frame = t.opt_ident("reaction_frame");
  return q;
}

ConstraintDef read_constraint(const Table& t) {
  t.check_keys({"name", "expression", "point", "along", "value", "eliminates", "order"});
  ConstraintDef c;
  c.where = t.where();
  c.name = t.req_name(NameUse::other);
  const KeyList point_form = {"point", "along", "value"};
  const bool has_expression = t.find("expression") != nullptr;
  bool has_point_form = false;
  for (std::string_view k : point_form) has_point_form = has_point_form || t.find(k);
  const std::string forms = "'expression' or the point form (point, along, value)";
  if (has_expression && has_point_form) {
    throw ModelError(t.last_of({"expression", "point", "along", "value"}),
                     t.subject() + " has both 'expression' and the point form; expected " + forms);
  }
  if (!has_expression && !has_point_form) {
    t.fail(t.subject() + " has neither 'expression' nor the point form; expected " + forms);
  }
  if (has_expression) {
    c.expression = t.req_expr("expression");
  } else {
    for (std::string_view k : point_form) {
      if (!t.find(k)) {
        t.fail(t.subject() + " has no '" + std::string(k) +
               "'; the point form needs all of point, along, value");
      }
    }
    c.point = t.req_ident("point");
    c.along = t.req_expr("along");
    c.value = t.req_expr("value");
  }

  const toml::node& elim = t.require("eliminates");
  if (elim.is_string()) {
    c.eliminates.push_back(t.ident_of("eliminates", elim));
  } else if (const auto* list = elim.as_array()) {
    if (list->empty()) t.wrong("eliminates", elim, "at least one coordinate", "an empty array");
    for (const toml::node& e : *list) {
      if (!e.is_string()) {
        t.wrong("eliminates", e, "a string or an array of strings",
                std::string(type_name(e)) + " in the array");
      }
      c.eliminates.push_back(t.ident_of("eliminates", e));
    }
  } else {
    t.wrong("eliminates", elim, "a string or an array of strings", type_name(elim));
  }

  if (const toml::node* order = t.find("order")) {
    c.order = t.int_in("order", *order, 1, INT_MAX, "a positive integer");
  }
  return c;
}

ModelDef read_model(const std::string& file, const toml::table& doc) {
  const KeyList sections = {"model",  "coordinates", "parameters",  "inputs",  "frames",
                            "points", "bodies",      "particles",   "springs", "dampers",
                            "forces", "torques",     "constraints", "gravity"};
  const Table root(file, doc, "the model file", "at the top level");
  root.check_keys(sections);

  ModelDef m;
  const toml::node* model = root.find("model");
  if (!model) {
    throw ModelError({file, 1}, "no [model] table; expected [model] with at least 'name'");
  }
  if (!model->is_table()) {
    root.fail_at(*model,
                 std::string("'model' must be a table ([model]); got ") + type_name(*model));
  }
  const Table header(file, *model->as_table(), "[model]", "in [model]");
  header.check_keys({"name", "description", "units"});
  m.name = header.req_ident("name");
  if (const std::string problem = name_problem(m.name, NameUse::model); !problem.empty())
    header.fail_at(header.require("name"), "the model's name cannot be used: " + problem +
                                               "; choose another name");
  m.description = header.opt_text("description", text_limits::max_description);
  if (const toml::node* units = header.find("units")) {
    m.units = header.string_of("units", *units);
    if (m.units != "mg-mm-ms" && m.units != "SI") {
      header.wrong("units", *units, "\"mg-mm-ms\" or \"SI\"", text_q(m.units));
    }
  }

  read_section(root, "coordinates", "coordinate", m.coordinates, read_coordinate);
  read_section(root, "parameters", "parameter", m.parameters, read_parameter);
  read_section(root, "inputs", "input", m.inputs, read_input);
  read_section(root, "frames", "frame", m.frames, read_frame);
  read_section(root, "points", "point", m.points, read_point);
  read_section(root, "bodies", "body", m.bodies, read_body);
  read_section(root, "particles", "particle", m.particles, read_particle);
  read_section(root, "springs", "spring", m.springs,
               [](const Table& t) { return read_spring(t, "stiffness"); });
  read_section(root, "dampers", "damper", m.dampers,
               [](const Table& t) { return read_spring(t, "damping"); });
  read_section(root, "forces", "force", m.forces, read_force);
  read_section(root, "torques", "torque", m.torques, read_torque);
  read_section(root, "constraints", "constraint", m.constraints, read_constraint);

  if (const toml::node* gravity = root.find("gravity")) {
    if (!gravity->is_table()) {
      root.fail_at(*gravity,
                   std::string("'gravity' must be a table ([gravity] with 'vector'); got ") +
                       type_name(*gravity));
    }
    const Table g(file, *gravity->as_table(), "[gravity]", "in [gravity]");
    g.check_keys({"vector"});
    m.gravity = g.req_expr("vector");
  }
  return m;
}

// The file's name is copied into every message and into the generated files' banners.
void check_file_name(const std::string& name) {
  if (const std::string problem = free_text_problem(name, text_limits::max_path); !problem.empty())
    throw ModelError({text_q(name), 0}, "cannot use this model file name: " + problem);
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

ModelDef parse_model_text(const std::string& text, const std::string& file_name) {
  check_file_name(file_name);
  toml::table doc;
#if TOML_EXCEPTIONS
  try {
    doc = toml::parse(std::string_view(text), std::string_view(file_name));
  } catch (const toml::parse_error& e) {
    throw ModelError({file_name, std::max(1, line_of(e.source()))},
                     "TOML syntax error: " + std::string(e.description()));
  }
#else
  toml::parse_result result = toml::parse(std::string_view(text), std::string_view(file_name));
  if (!result) {
    throw ModelError({file_name, std::max(1, line_of(result.error().source()))},
                     "TOML syntax error: " + std::string(result.error().description()));
  }
  doc = std::move(result).table();
#endif
  ModelDef m = read_model(file_name, doc);
  m.source_file = file_name;
  m.source_text = text;
  return m;
}

ModelDef read_model_file(const std::string& path) {
  check_file_name(path);
  errno = 0;
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f) {
    throw ModelError({path, 0}, "cannot read model file: " + std::string(std::strerror(errno)));
  }
  std::string text;
  char buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f.get())) > 0) text.append(buf, n);
  if (std::ferror(f.get())) {  // e.g. the path is a directory (EISDIR)
    throw ModelError({path, 0}, "cannot read model file: " + std::string(std::strerror(errno)));
  }
  return parse_model_text(text, path);
}

}  // namespace ossicle
