#include "emit.hpp"

#include <boost/uuid/detail/sha1.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "evaluator.hpp"

namespace ossicle {

using GiNaC::ex;

std::string content_hash(const std::string& text) {
  boost::uuids::detail::sha1 sha;
  sha.process_bytes(text.data(), text.size());
  boost::uuids::detail::sha1::digest_type digest;
  sha.get_digest(digest);
  std::ostringstream s;
  for (unsigned w : digest) s << std::hex << std::setw(8) << std::setfill('0') << w;
  return s.str();
}

namespace {

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

std::string text_of(const ex& e) {
  std::ostringstream s;
  s << e;
  return s.str();
}

// Prints one kernel: the temporaries it needs, the repeated subexpressions inside them
// (the CSE pass), and its outputs.
class KernelPrinter {
 public:
  KernelPrinter(Program& program, const std::vector<std::pair<ex, std::string>>& args,
                KernelStats& stats)
      : program_(program), stats_(stats) {
    for (const auto& [k, v] : args) args_.emplace(k, v);
  }

  std::string body(const std::vector<std::pair<std::string, ex>>& outputs) {
    std::vector<ex> roots;
    for (const auto& o : outputs) roots.push_back(o.second);
    const auto temps = program_.closure(roots);
    // a subexpression equal to a temporary's definition (derivatives make such copies,
    // e.g. d sin(q)/dq = cos(q)) is that temporary
    for (const std::size_t k : temps) definitions_.emplace(program_.temporary(k).definition, k);
    // count repeated non-trivial subexpressions over everything this kernel evaluates
    for (const std::size_t k : temps) {
      const ex& def = program_.temporary(k).definition;
      for (std::size_t i = 0; i < def.nops(); ++i) count(def.op(i));
    }
    for (const auto& o : outputs) count(o.second);
    std::ostringstream out;
    for (const std::size_t k : temps) {
      const std::string name = "x" + std::to_string(k);
      const ex& def = program_.temporary(k).definition;
      const std::string value = raw(def, out);
      out << "  const double " << name << " = " << value << ";\n";
      names_.emplace(program_.temporary(k).symbol, name);
      names_.emplace(def, name);
      ++stats_.statements;
    }
    for (const auto& [target, e] : outputs) {
      const std::string value = print(e, out);
      out << "  " << target << " = " << value << ";\n";
    }
    return out.str();
  }

 private:
  static bool leaf(const ex& e) {
    return GiNaC::is_a<GiNaC::symbol>(e) || GiNaC::is_a<GiNaC::numeric>(e) ||
           GiNaC::is_a<GiNaC::constant>(e);
  }
  void count(const ex& e) {
    if (leaf(e) || definitions_.count(e)) return;
    if (++counts_[e] > 1) return;  // its parts were counted with its first occurrence
    for (std::size_t i = 0; i < e.nops(); ++i) count(e.op(i));
  }

  // Prints e; a repeated subexpression is written once to `pre` as a local and then named.
  std::string print(const ex& e, std::ostringstream& pre) {
    if (!leaf(e)) {
      if (const auto n = names_.find(e); n != names_.end()) return n->second;
      const auto c = counts_.find(e);
      if (c != counts_.end() && c->second > 1) {
        const std::string value = raw(e, pre);
        const std::string name = "c" + std::to_string(cse_++);
        pre << "  const double " << name << " = " << value << ";\n";
        names_.emplace(e, name);
        ++stats_.statements;
        return name;
      }
    }
    return raw(e, pre);
  }

  // GiNaC orders the operands of a sum or a product by hash values seeded with the
  // addresses of type_info names (ginac/hash_seed.h), which move from run to run under
  // ASLR. The emitted code must not, so operands are printed in the order of a key made
  // of names and numbers only.
  const std::string& order_key(const ex& e) {
    using namespace GiNaC;
    if (const auto k = keys_.find(e); k != keys_.end()) return k->second;
    std::string key;
    if (is_a<add>(e) || is_a<mul>(e) || is_a<power>(e) || is_a<function>(e)) {
      std::vector<std::string> parts;
      for (std::size_t i = 0; i < e.nops(); ++i) parts.push_back(order_key(e.op(i)));
      if (is_a<add>(e) || is_a<mul>(e)) std::sort(parts.begin(), parts.end());
      key = is_a<add>(e)   ? "+("
            : is_a<mul>(e) ? "*("
            : is_a<power>(e) ? "^("
                             : ex_to<function>(e).get_name() + "(";
      for (std::size_t i = 0; i < parts.size(); ++i) key += (i ? "," : "") + parts[i];
      key += ")";
    } else {
      key = text_of(e);
    }
    return keys_.emplace(e, std::move(key)).first->second;
  }
  std::vector<ex> ordered_operands(const ex& e) {
    std::vector<ex> ops(e.begin(), e.end());
    std::stable_sort(ops.begin(), ops.end(),
                     [&](const ex& a, const ex& b) { return order_key(a) < order_key(b); });
    return ops;
  }

  std::string factor(const ex& e, std::ostringstream& pre) {
    const std::string s = print(e, pre);
    if (GiNaC::is_a<GiNaC::add>(e) && names_.find(e) == names_.end()) return "(" + s + ")";
    if (s[0] == '-') return "(" + s + ")";
    return s;
  }

  std::string raw(const ex& e, std::ostringstream& pre) {
    using namespace GiNaC;
    if (is_a<numeric>(e)) {
      const numeric& n = ex_to<numeric>(e);
      if (!n.is_real()) throw std::runtime_error("cannot emit the complex number " + text_of(e));
      return number(n.to_double());
    }
    if (is_a<constant>(e)) return number(ex_to<numeric>(e.evalf()).to_double());
    if (is_a<symbol>(e)) {
      if (const auto n = names_.find(e); n != names_.end()) return n->second;
      const auto a = args_.find(e);
      if (a == args_.end())
        throw std::runtime_error("cannot emit '" + ex_to<symbol>(e).get_name() +
                                 "': it is not an argument of this kernel");
      return a->second;
    }
    if (is_a<add>(e)) {
      std::string s;
      const std::vector<ex> ops = ordered_operands(e);
      for (std::size_t i = 0; i < ops.size(); ++i) {
        const ex& t = ops[i];
        bool negative = false;
        ex term = t;
        if (is_a<numeric>(t) && ex_to<numeric>(t).is_negative()) {
          negative = true;
          term = -t;
        } else if (is_a<mul>(t)) {
          const ex c = t.op(t.nops() - 1);
          if (is_a<numeric>(c) && ex_to<numeric>(c).is_negative()) {
            negative = true;
            term = -t;
          }
        }
        const std::string p = print(term, pre);
        if (i == 0) {
          s = negative ? "-" + (is_a<add>(term) ? "(" + p + ")" : p) : p;
        } else {
          s += negative ? " - " : " + ";
          s += (negative && is_a<add>(term) && names_.find(term) == names_.end()) ? "(" + p + ")" : p;
          ++stats_.additions;
        }
      }
      return s;
    }
    if (is_a<mul>(e)) {
      std::vector<std::string> num, den;
      double coefficient = 1;
      for (const ex& f : ordered_operands(e)) {
        if (is_a<numeric>(f)) {
          coefficient *= ex_to<numeric>(f).to_double();
        } else if (is_a<power>(f) && is_a<numeric>(f.op(1)) && ex_to<numeric>(f.op(1)).is_negative()) {
          den.push_back(factor(pow(f.op(0), -f.op(1)), pre));
        } else {
          num.push_back(factor(f, pre));
        }
      }
      std::string s;
      if (coefficient == -1 && !num.empty()) {
        s = "-";
      } else if (coefficient != 1 || num.empty()) {
        s = number(coefficient);
        if (!num.empty()) s += "*";
        if (!num.empty()) ++stats_.multiplications;
      }
      for (std::size_t i = 0; i < num.size(); ++i) {
        if (i) {
          s += "*";
          ++stats_.multiplications;
        }
        s += num[i];
      }
      if (!den.empty()) {
        s += "/";
        ++stats_.divisions;
        if (den.size() == 1) {
          s += den[0];
        } else {
          s += "(";
          for (std::size_t i = 0; i < den.size(); ++i) {
            if (i) {
              s += "*";
              ++stats_.multiplications;
            }
            s += den[i];
          }
          s += ")";
        }
      }
      return s;
    }
    if (is_a<power>(e)) {
      const ex& b = e.op(0);
      const ex& x = e.op(1);
      if (is_a<numeric>(x)) {
        const numeric n = ex_to<numeric>(x);
        if (n.is_integer() && n.is_positive() && n.to_long() <= 4) {
          const std::string base = factor(b, pre);
          std::string s = base;
          for (long i = 1; i < n.to_long(); ++i) {
            s += "*" + base;
            ++stats_.multiplications;
          }
          return "(" + s + ")";
        }
        if (n.is_integer() && n.is_negative()) {
          ++stats_.divisions;
          return "(1.0/" + factor(pow(b, -x), pre) + ")";
        }
        if (n == numeric(1, 2)) {
          ++stats_.calls;
          return "std::sqrt(" + print(b, pre) + ")";
        }
        if (n == numeric(-1, 2)) {
          ++stats_.calls;
          ++stats_.divisions;
          return "(1.0/std::sqrt(" + print(b, pre) + "))";
        }
      }
      ++stats_.calls;
      return "std::pow(" + print(b, pre) + ", " + print(x, pre) + ")";
    }
    if (is_a<function>(e)) {
      const std::string name = ex_to<function>(e).get_name();
      static const std::unordered_map<std::string, std::string> calls = {
          {"sin", "std::sin"},   {"cos", "std::cos"},   {"tan", "std::tan"},
          {"exp", "std::exp"},   {"log", "std::log"},   {"abs", "std::fabs"},
          {"asin", "std::asin"}, {"acos", "std::acos"}, {"atan", "std::atan"},
          {"sinh", "std::sinh"}, {"cosh", "std::cosh"}, {"tanh", "std::tanh"},
          {"csgn", "sign_of"},   {"step", "step_of"}};
      const auto it = calls.find(name);
      if (it == calls.end() || e.nops() != 1)
        throw std::runtime_error("cannot emit '" + text_of(e) + "': no C++ counterpart for " +
                                 name);
      ++stats_.calls;
      return it->second + "(" + print(e.op(0), pre) + ")";
    }
    throw std::runtime_error("cannot emit '" + text_of(e) +
                             "' (an unreduced derivative or another object with no C++ form)");
  }

  Program& program_;
  KernelStats& stats_;
  std::unordered_map<ex, std::string, std::hash<GiNaC::ex>, GiNaC::ex_is_equal> args_;
  std::unordered_map<ex, std::string, std::hash<GiNaC::ex>, GiNaC::ex_is_equal> names_;
  std::unordered_map<ex, int, std::hash<GiNaC::ex>, GiNaC::ex_is_equal> counts_;
  std::unordered_map<ex, std::size_t, std::hash<GiNaC::ex>, GiNaC::ex_is_equal> definitions_;
  std::unordered_map<ex, std::string, std::hash<GiNaC::ex>, GiNaC::ex_is_equal> keys_;
  int cse_ = 0;
};

std::string quoted(const std::string& s) {
  std::string r = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') r += '\\';
    r += c;
  }
  return r + "\"";
}

template <typename T, typename F>
std::string list(const std::vector<T>& v, F f) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + f(v[i]);
  return s;
}

}  // namespace

namespace {

enum Arg : unsigned { T = 1, Q = 2, U = 4, P = 8, IN = 16, A = 32 };

struct Kernel {
  std::string name;
  unsigned args;
  std::vector<std::pair<std::string, ex>> outputs;
  bool returns_value = false;  // a scalar: `return <outputs[0]>;`
  std::vector<std::string> out_arrays = {"out"};  // the output arguments, in order
  bool cold = false;           // called once per analysis: compiled unoptimized
};

std::string signature(const std::string& ret, const std::string& name, unsigned args,
                      const std::vector<std::string>& outs) {
  std::vector<std::string> a;
  if (args & T) a.push_back("[[maybe_unused]] double t");
  if (args & Q) a.push_back("[[maybe_unused]] const double* q");
  if (args & U) a.push_back("[[maybe_unused]] const double* u");
  if (args & P) a.push_back("[[maybe_unused]] const double* p");
  if (args & IN) a.push_back("[[maybe_unused]] const double* in");
  if (args & A) a.push_back("[[maybe_unused]] const double* a");
  for (const auto& o : outs) a.push_back("[[maybe_unused]] double* " + o);
  std::string s = ret + " " + name + "(";
  for (std::size_t i = 0; i < a.size(); ++i) s += (i ? ", " : "") + a[i];
  return s + ") noexcept";
}

// Stands for a value the kernel cannot compute from its arguments; printed as NAN.
const GiNaC::symbol& not_a_number() {
  static const GiNaC::symbol s("not_a_number");
  return s;
}

// True when e contains no symbol but the model's parameters (no coordinate, speed, time
// or input), i.e. when a kernel of p alone can evaluate it.
bool parameters_only(const ex& e, const System& sys) {
  if (GiNaC::is_a<GiNaC::symbol>(e))
    return std::any_of(sys.parameters.begin(), sys.parameters.end(),
                       [&](const Parameter& p) { return e.is_equal(p.symbol); });
  for (std::size_t i = 0; i < e.nops(); ++i)
    if (!parameters_only(e.op(i), sys)) return false;
  return true;
}

// Jq = ∂(F − M a)/∂q and Ju = ∂F/∂u (model_abi.h), through the program's forward-mode
// derivatives; the accelerations u̇ stand for the argument a. The residual is defined per
// row first so that each of its n derivatives along q_j is one chain-rule pass over
// temporaries shared by all rows (the memo of Program::diff), not n² separate ones.
std::vector<std::pair<std::string, ex>> residual_jacobian(Derivation& d) {
  Kinematics& k = d.kinematics();
  Program& program = d.program();
  const std::size_t n = d.size();
  const auto& M = d.kane().mass_matrix;
  const auto& F = d.kane().forcing;
  std::vector<std::pair<std::string, ex>> jq, ju;
  for (std::size_t i = 0; i < n; ++i) {
    ex residual = F[i];
    for (std::size_t l = 0; l < n; ++l) residual -= M[i * n + l] * k.ud(l);
    residual = program.define(residual);
    for (std::size_t j = 0; j < n; ++j) {
      const std::string at = "[" + std::to_string(i * n + j) + "]";
      jq.emplace_back("Jq" + at, program.diff(residual, k.q(j)));
      ju.emplace_back("Ju" + at, program.diff(F[i], k.u(j)));
    }
  }
  jq.insert(jq.end(), ju.begin(), ju.end());
  return jq;
}

}  // namespace

EmittedModel emit_model(Derivation& d, const Linearization& lin, const EmitOptions& options) {
  const System& sys = d.system();
  Kinematics& k = d.kinematics();
  Program& program = d.program();
  const std::size_t n = d.size();
  const std::string& name = sys.name();
  const std::string hash = content_hash(sys.definition().source_text);
  EmittedModel out;

  // the kernels and what they compute
  std::vector<Kernel> kernels;
  auto array = [](const std::string& a, const std::vector<ex>& v) {
    std::vector<std::pair<std::string, ex>> r;
    for (std::size_t i = 0; i < v.size(); ++i) r.emplace_back(a + "[" + std::to_string(i) + "]", v[i]);
    return r;
  };
  kernels.push_back({"mass_matrix", T | Q | P, array("M", d.kane().mass_matrix), false, {"M"}});
  kernels.push_back({"forcing", T | Q | U | P | IN, array("F", d.kane().forcing), false, {"F"}});
  kernels.push_back({"velocity_terms", T | Q | U | P, array("out", d.kane().velocity_terms)});
  kernels.push_back({"applied_loads", T | Q | U | P | IN, array("out", d.loads())});
  kernels.push_back({"kinetic_energy", T | Q | U | P, {{"", d.energies().kinetic}}, true, {}});
  kernels.push_back({"potential_energy", T | Q | P, {{"", d.energies().potential}}, true, {}});
  kernels.push_back({"rayleigh_function", T | Q | U | P, {{"", d.energies().rayleigh}}, true, {}});
  {
    Kernel lk{"linearized", Q | P, array("M", lin.M), false, {"M", "C", "K", "B"}, true};
    for (auto& o : array("C", lin.C)) lk.outputs.push_back(o);
    for (auto& o : array("K", lin.K)) lk.outputs.push_back(o);
    for (auto& o : array("B", lin.B)) lk.outputs.push_back(o);
    kernels.push_back(lk);
  }
  std::vector<ex> positions, velocities, omegas;
  for (std::size_t i = 0; i < sys.points.size(); ++i) {
    const Vec3& r = k.position(static_cast<int>(i));
    positions.insert(positions.end(), r.begin(), r.end());
    Vector v;
    v.terms.emplace_back(k.home(static_cast<int>(i)), k.velocity(static_cast<int>(i)));
    const Vec3 vn = k.express(v, 0);
    velocities.insert(velocities.end(), vn.begin(), vn.end());
  }
  for (const Body& b : sys.bodies) {
    Vector w;
    w.terms.emplace_back(sys.frames[static_cast<std::size_t>(b.frame)].orientation,
                         k.angular_velocity(b.frame));
    const Vec3 wn = k.express(w, 0);
    omegas.insert(omegas.end(), wn.begin(), wn.end());
  }
  kernels.push_back({"point_positions", T | Q | P, array("out", positions)});
  kernels.push_back({"point_velocities", T | Q | U | P, array("out", velocities)});
  kernels.push_back({"body_angular_velocities", T | Q | U | P, array("out", omegas)});
  std::vector<ex> dependent;
  for (const int c : d.elimination().dependent)
    dependent.push_back(program.define(d.elimination().values.at(sys.coordinates[static_cast<std::size_t>(c)].q)));
  kernels.push_back({"dependent_coordinates", Q | P, array("out", dependent)});
  const bool with_christoffel = static_cast<int>(n) <= options.christoffel_limit;
  if (with_christoffel)
    kernels.push_back({"christoffel", T | Q | P, array("out", christoffel_symbols(k, d.kane())),
                       false, {"out"}, true});
  // ABI version 3: after the version-2 entries, as in the table
  const bool with_jacobian = static_cast<int>(n) <= options.jacobian_limit;
  if (with_jacobian)
    kernels.push_back({"residual_jacobian", T | Q | U | P | IN | A, residual_jacobian(d), false,
                       {"Jq", "Ju"}});
  {
    std::vector<ex> masses;
    for (const Body& b : sys.bodies) {
      // Mat3 is row-major: xx, yy, zz on the diagonal, then xy, yz, zx
      const Mat3& I = b.inertia;
      masses.insert(masses.end(), {b.mass, I[0], I[4], I[8], I[1], I[5], I[2]});
    }
    for (const Particle& pt : sys.particles) masses.push_back(pt.mass);
    kernels.push_back({"mass_properties", P, array("out", masses)});
  }
  {
    // a coefficient of the state (a stiffening spring) cannot be judged from p alone
    std::vector<ex> coefficients;
    for (const auto* elements : {&sys.springs, &sys.dampers})
      for (const Element& e : *elements)
        coefficients.push_back(parameters_only(e.coefficient, sys) ? e.coefficient
                                                                   : ex(not_a_number()));
    kernels.push_back({"element_coefficients", P, array("out", coefficients)});
  }

  // the symbols each argument stands for
  std::vector<std::pair<ex, std::string>> args;
  args.emplace_back(sys.time, "t");
  for (std::size_t i = 0; i < n; ++i) {
    args.emplace_back(k.q(i), "q[" + std::to_string(i) + "]");
    args.emplace_back(k.u(i), "u[" + std::to_string(i) + "]");
  }
  for (std::size_t i = 0; i < sys.parameters.size(); ++i)
    args.emplace_back(sys.parameters[i].symbol, "p[" + std::to_string(i) + "]");
  for (std::size_t i = 0; i < sys.inputs.size(); ++i)
    args.emplace_back(sys.inputs[i].symbol, "in[" + std::to_string(i) + "]");
  for (std::size_t i = 0; i < n; ++i) args.emplace_back(k.ud(i), "a[" + std::to_string(i) + "]");
  args.emplace_back(not_a_number(), "NAN");

  const std::string banner =
      "// Generated by ossicle-generate " + options.generator_version + " from " +
      options.source_name + ".\n// Model '" + name + "', content hash (SHA-1) " + hash +
      ".\n// Do not edit: change the model file and regenerate.\n";

  // --- source ---
  std::ostringstream src;
  src << banner << "#include \"" << name << ".hpp\"\n\n#include <cmath>\n\n";
  src << "namespace ossicle::models::" << name << " {\nnamespace {\n"
      << "inline double sign_of(double x) noexcept { return (x > 0) - (x < 0); }\n"
      << "inline double step_of(double x) noexcept { return x > 0 ? 1.0 : (x < 0 ? 0.0 : 0.5); }\n"
      << "}  // namespace\n\n"
      << "// Kernels called once per analysis (linearization, Christoffel symbols) are large\n"
      << "// and cold: optimizing them costs minutes of compile time and saves microseconds.\n"
      << "// So is a residual Jacobian too long for the optimizer (see model_abi.h).\n"
      << "#if defined(__clang__)\n#define OSSICLE_COLD __attribute__((cold, optnone))\n"
      << "#elif defined(__GNUC__)\n#define OSSICLE_COLD __attribute__((cold, optimize(\"O0\")))\n"
      << "#else\n#define OSSICLE_COLD\n#endif\n\n";
  for (const Kernel& kern : kernels) {
    std::vector<std::pair<ex, std::string>> allowed;
    for (const auto& a : args) {
      const std::string& s = a.second;
      const bool ok = (s == "t" && (kern.args & T)) || (s[0] == 'q' && (kern.args & Q)) ||
                      (s[0] == 'u' && (kern.args & U)) || (s[0] == 'p' && (kern.args & P)) ||
                      (s.rfind("in[", 0) == 0 && (kern.args & IN)) ||
                      (s.rfind("a[", 0) == 0 && (kern.args & A)) || s == "NAN";
      if (ok) allowed.push_back(a);
    }
    KernelStats stats;
    stats.name = kern.name;
    KernelPrinter printer(program, allowed, stats);
    std::string body;
    try {
      body = kern.returns_value ? printer.body({{"const double result", kern.outputs[0].second}})
                                : printer.body(kern.outputs);
    } catch (const std::exception& e) {
      throw std::runtime_error("model '" + name + "', kernel " + kern.name + ": " + e.what());
    }
    // the runtime's stiff integrator calls the Jacobian once a step, so it is optimized
    // unless it is so long that optimizing it would cost minutes of compile time
    const bool cold = kern.cold || (kern.name == "residual_jacobian" &&
                                    stats.statements > options.hot_jacobian_statements);
    src << (cold ? "OSSICLE_COLD " : "")
        << signature(kern.returns_value ? "double" : "void", kern.name, kern.args, kern.out_arrays)
        << " {\n"
        << body;
    if (kern.returns_value) src << "  return result;\n";
    src << "}\n\n";
    out.stats.push_back(stats);
  }
  src << "}  // namespace ossicle::models::" << name << "\n\n";

  // the C table
  auto names = [](const auto& v) { return list(v, [](const auto& x) { return quoted(x.name); }); };
  std::vector<Coordinate> gen;
  for (std::size_t i = 0; i < n; ++i) gen.push_back(sys.coordinates[static_cast<std::size_t>(k.generalized()[i])]);
  std::vector<Coordinate> dep;
  for (const int c : d.elimination().dependent) dep.push_back(sys.coordinates[static_cast<std::size_t>(c)]);
  const std::string ns = "ossicle::models::" + name + "::";
  src << "namespace {\n";
  auto table = [&](const std::string& type, const std::string& var, const std::string& items,
                   std::size_t count) {
    if (count == 0) {
      src << "constexpr " << type << "* " << var << " = nullptr;\n";
    } else {
      src << "constexpr " << type << " " << var << "[] = {" << items << "};\n";
    }
  };
  table("const char*", "coordinate_names", names(gen), gen.size());
  table("const char*", "coordinate_units", list(gen, [](const Coordinate& c) { return quoted(c.unit); }), gen.size());
  table("double", "reference_coordinates", list(gen, [](const Coordinate& c) { return number(c.reference); }), gen.size());
  table("const char*", "parameter_names", names(sys.parameters), sys.parameters.size());
  table("const char*", "parameter_units", list(sys.parameters, [](const Parameter& p) { return quoted(p.unit); }), sys.parameters.size());
  table("double", "parameter_defaults", list(sys.parameters, [](const Parameter& p) { return number(p.value); }), sys.parameters.size());
  table("const char*", "input_names", names(sys.inputs), sys.inputs.size());
  table("const char*", "input_units", list(sys.inputs, [](const Input& i) { return quoted(i.unit); }), sys.inputs.size());
  table("const char*", "point_names", names(sys.points), sys.points.size());
  table("const char*", "body_names", names(sys.bodies), sys.bodies.size());
  table("int", "body_mass_centre", list(sys.bodies, [](const Body& b) { return std::to_string(b.mass_centre); }), sys.bodies.size());
  table("const char*", "dependent_names", names(dep), dep.size());
  table("const char*", "particle_names", names(sys.particles), sys.particles.size());
  table("const char*", "spring_names", names(sys.springs), sys.springs.size());
  table("const char*", "damper_names", names(sys.dampers), sys.dampers.size());
  src << "const ossicle_model table = {\n"
      << "    OSSICLE_MODEL_ABI_VERSION, " << quoted(name) << ",\n    "
      << quoted(sys.definition().description) << ",\n    " << quoted(hash) << ", "
      << quoted(options.generator_version) << ", " << quoted(sys.definition().units) << ",\n    "
      << n << ", " << sys.parameters.size() << ", " << sys.inputs.size() << ", " << sys.points.size()
      << ", " << sys.bodies.size() << ", " << dep.size() << ",\n"
      << "    coordinate_names, coordinate_units, reference_coordinates,\n"
      << "    parameter_names, parameter_units, parameter_defaults, input_names, input_units,\n"
      << "    point_names, body_names, body_mass_centre, dependent_names,\n";
  // the entry points in the table's order; a kernel too large to emit is a null pointer
  auto entry = [&](const std::string& kernel, bool emitted) {
    src << "    " << (emitted ? ns + kernel : std::string("nullptr")) << ",\n";
  };
  for (const char* v2 : {"mass_matrix", "forcing", "velocity_terms", "applied_loads",
                         "kinetic_energy", "potential_energy", "rayleigh_function", "linearized",
                         "point_positions", "point_velocities", "body_angular_velocities",
                         "dependent_coordinates"})
    entry(v2, true);
  entry("christoffel", with_christoffel);
  src << "    " << sys.particles.size() << ", " << sys.springs.size() << ", " << sys.dampers.size()
      << ",\n    particle_names, spring_names, damper_names,\n";
  entry("residual_jacobian", with_jacobian);
  entry("mass_properties", true);
  entry("element_coefficients", true);
  src << "};\n}  // namespace\n\n"
      << "const ossicle_model& " << ns << "model() noexcept { return table; }\n"
      << "extern \"C\" const ossicle_model* ossicle_model_" << name
      << "(void) { return &table; }\n";
  out.source = src.str();

  // --- header ---
  std::ostringstream hdr;
  hdr << banner << "#pragma once\n\n#include <array>\n\n#include \"ossicle/model_abi.h\"\n\n";
  hdr << "// " << sys.definition().description << "\n";
  hdr << "namespace ossicle::models::" << name << " {\n\n";
  hdr << "inline constexpr int n_coordinates = " << n << ";\n"
      << "inline constexpr int n_parameters = " << sys.parameters.size() << ";\n"
      << "inline constexpr int n_inputs = " << sys.inputs.size() << ";\n"
      << "inline constexpr int n_points = " << sys.points.size() << ";\n"
      << "inline constexpr int n_bodies = " << sys.bodies.size() << ";\n"
      << "inline constexpr int n_particles = " << sys.particles.size() << ";\n"
      << "inline constexpr int n_springs = " << sys.springs.size() << ";\n"
      << "inline constexpr int n_dampers = " << sys.dampers.size() << ";\n\n";
  hdr << "// q, u: " << list(gen, [](const Coordinate& c) { return c.name + " [" + c.unit + "]"; })
      << "\n";
  if (!sys.inputs.empty())
    hdr << "// in: " << list(sys.inputs, [](const Input& i) { return i.name + " [" + i.unit + "]"; }) << "\n";
  hdr << "// points (3 each, on N): " << list(sys.points, [](const Point& p) { return p.name; }) << "\n";
  if (!sys.bodies.empty())
    hdr << "// bodies (3 each, on N): " << list(sys.bodies, [](const Body& b) { return b.name; }) << "\n";
  hdr << "\n// The parameters, with their defaults; p = values.data() in the kernels.\n"
      << "struct Parameters {\n  std::array<double, " << std::max<std::size_t>(sys.parameters.size(), 1)
      << "> values{" << list(sys.parameters, [](const Parameter& p) { return number(p.value); }) << "};\n";
  for (std::size_t i = 0; i < sys.parameters.size(); ++i) {
    const Parameter& p = sys.parameters[i];
    hdr << "  double& " << p.name << "() { return values[" << i << "]; }  // " << p.unit
        << (p.description.empty() ? "" : " " + p.description) << "\n";
  }
  hdr << "  const double* data() const { return values.data(); }\n};\n\n";
  for (const Kernel& kern : kernels) {
    static const std::unordered_map<std::string, std::string> docs = {
        {"mass_matrix", "M(t, q): n×n, row-major"},
        {"forcing", "F(t, q, u, in), with M u' = F: n"},
        {"velocity_terms", "Σ_lm [i,lm] u_l u_m (thesis eq. 3.1), part of −F: n"},
        {"applied_loads", "generalized forces of the applied forces and torques: n"},
        {"kinetic_energy", "T"},
        {"potential_energy", "V (springs and gravity)"},
        {"rayleigh_function", "R (dampers)"},
        {"linearized", "about q0 (= q) with u = 0, in = 0, t = 0: M, C, K n×n; B n×n_inputs"},
        {"point_positions", "each point from O, on N: 3·n_points"},
        {"point_velocities", "each point's velocity in N, on N: 3·n_points"},
        {"body_angular_velocities", "each body's angular velocity, on N: 3·n_bodies"},
        {"dependent_coordinates", "the coordinates eliminated by constraints"},
        {"christoffel", "[i,lm] at (i*n + l)*n + m"},
        {"residual_jacobian", "Jq = ∂(F − M a)/∂q, Ju = ∂F/∂u at acceleration a: n×n each, row-major"},
        {"mass_properties",
         "per body m, Ixx, Iyy, Izz, Ixy, Iyz, Izx (about its mass centre, on its frame);\n"
         "// then each particle's mass: 7·n_bodies + n_particles"},
        {"element_coefficients",
         "each spring's stiffness, then each damper's damping (NaN: not from p alone)"}};
    std::string sig =
        signature(kern.returns_value ? "double" : "void", kern.name, kern.args, kern.out_arrays);
    for (std::size_t at; (at = sig.find("[[maybe_unused]] ")) != std::string::npos;)
      sig.erase(at, 17);
    hdr << "// " << docs.at(kern.name) << "\n" << sig << ";\n";
  }
  hdr << "\n// The model's table for the runtime (also as the C symbol ossicle_model_" << name
      << ").\nconst ossicle_model& model() noexcept;\n\n}  // namespace ossicle::models::" << name
      << "\n\nextern \"C\" const ossicle_model* ossicle_model_" << name << "(void);\n";
  out.header = hdr.str();
  out.equations = print_linear_equations(d, lin);
  return out;
}

std::string print_linear_equations(Derivation& d, const Linearization& lin) {
  const System& sys = d.system();
  Kinematics& k = d.kinematics();
  const std::size_t n = d.size();
  Evaluator eval(d.program());
  for (const Parameter& p : sys.parameters) eval.bind(p.symbol, p.value);
  for (std::size_t i = 0; i < n; ++i)
    eval.bind(k.q(i), sys.coordinates[static_cast<std::size_t>(k.generalized()[i])].reference);
  std::vector<std::string> label;
  for (std::size_t i = 0; i < n; ++i) label.push_back(sys.coordinates[static_cast<std::size_t>(k.generalized()[i])].name);
  // six significant digits, and never fewer than the thesis's three decimals
  auto coefficient = [](double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, std::fabs(v) >= 1000 ? "%.3f" : "%.6g", std::fabs(v));
    return std::string(buf);
  };
  auto terms = [&](const std::vector<ex>& row_major, std::size_t i, const std::string& prefix,
                   const std::string& suffix, bool first_signed) {
    std::string s;
    bool first = true;
    for (std::size_t j = 0; j < n; ++j) {
      const double v = eval(row_major[i * n + j]);
      if (v == 0 || std::fabs(v) < 1e-12) continue;
      if (first) {
        s += (v < 0 ? "-" : (first_signed ? "" : ""));
      } else {
        s += v < 0 ? " - " : " + ";
      }
      s += coefficient(v) + prefix + label[j] + suffix;
      first = false;
    }
    return s;
  };
  std::ostringstream out;
  out << "# " << sys.name() << ": the linearized equations about the reference configuration,\n"
      << "# at the default parameters, as the thesis prints them (section 4.3):\n"
      << "#   M<q> = sum_j m_ij u<q_j>t,   F<q> = -(sum_j k_ij q_j + sum_j c_ij u<q_j>)"
      << (sys.inputs.empty() ? "" : " + B in") << "\n"
      << "# with M u' + C u + K q = B in. Coefficients to 6 significant digits (at least 3\n"
      << "# decimals); the kernels hold them to full precision.\n";
  if (!d.elimination().report.empty()) {
    out << "# Dependent coordinates:\n";
    for (const auto& r : d.elimination().report) out << "#   " << r << "\n";
  }
  out << "\nGeneralised inertias\n\n";
  for (std::size_t i = 0; i < n; ++i)
    out << "M" << label[i] << " = " << terms(lin.M, i, "u", "t", false) << "\n";
  out << "\nGeneralised forces\n\n";
  for (std::size_t i = 0; i < n; ++i) {
    std::string inner = terms(lin.K, i, "", "", false);
    const std::string damping = terms(lin.C, i, "u", "", false);
    if (!damping.empty()) {
      if (!inner.empty()) inner += damping[0] == '-' ? " - " + damping.substr(1) : " + " + damping;
      else inner = damping;
    }
    out << "F" << label[i] << " = -(" << inner << ")";
    for (std::size_t j = 0; j < lin.inputs; ++j) {
      const double b = eval(lin.B[i * lin.inputs + j]);
      if (b != 0) out << (b < 0 ? " - " : " + ") << coefficient(b) << sys.inputs[j].name;
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace ossicle
