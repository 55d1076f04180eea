#include "derivation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "evaluator.hpp"

namespace ossicle {

using GiNaC::ex;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Derivation::Derivation(const System& sys) : sys_(sys) {
  auto t0 = std::chrono::steady_clock::now();
  elimination_ = eliminate_constraints(sys_);
  kinematics_ = std::make_unique<Kinematics>(sys_, program_, sys_.independent(),
                                             elimination_.values);
  energies_ = ossicle::energies(*kinematics_);
  loads_ = generalized_loads(*kinematics_);
  timings_.kinematics_s = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  kane_ = derive_kane(*kinematics_, energies_);
  timings_.kane_s = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  lagrange_ = derive_lagrange(*kinematics_, energies_);
  timings_.lagrange_s = seconds_since(t0);
}

Linearization linearize(Derivation& d) {
  Kinematics& k = d.kinematics();
  Program& p = d.program();
  const System& sys = d.system();
  const std::size_t n = d.size();
  Linearization lin;
  lin.n = n;
  lin.inputs = sys.inputs.size();
  ExMap rest;  // u = 0, inputs = 0, t = 0
  rest.emplace(sys.time, 0);
  for (std::size_t i = 0; i < n; ++i) rest.emplace(k.u(i), 0);
  for (const Input& in : sys.inputs) rest.emplace(in.symbol, 0);
  // The velocity terms Σ[i,lm] u_l u_m are quadratic in u, so neither they nor their
  // q-derivatives survive at u = 0: only the applied forces need differentiating (far
  // smaller kernels). With explicit time in the kinematics the velocity terms also hold
  // ∂/∂t parts that are not quadratic in u, and the whole F is differentiated.
  // (A frame turning at a steady rate has no t in its velocity terms, yet they hold
  // centrifugal and Coriolis parts that are not quadratic in u: ask the kinematics.)
  bool rheonomic = false;
  for (std::size_t f = 1; f < sys.frames.size(); ++f)
    rheonomic = rheonomic || k.resolved(sys.frames[f].amount).has(sys.time);
  for (const Point& pt : sys.points)
    for (const auto& [f, c] : pt.position.terms)
      for (const ex& x : c) rheonomic = rheonomic || k.resolved(x).has(sys.time);
  const auto& F = rheonomic ? d.kane().forcing : d.kane().applied;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      lin.M.push_back(d.kane().mass_matrix[i * n + j]);
      lin.K.push_back(p.substitute(p.define(-p.diff(F[i], k.q(j))), rest));
      lin.C.push_back(p.substitute(p.define(-p.diff(F[i], k.u(j))), rest));
    }
    for (const Input& in : sys.inputs)
      lin.B.push_back(p.substitute(p.diff(F[i], in.symbol), rest));
  }
  return lin;
}

bool is_zero_symbolically(const ex& e) {
  using namespace GiNaC;
  ex x = e.expand();
  if (x.is_zero()) return true;
  // sin(a), cos(a) → s_a, c_a, then reduce with c_a² = 1 − s_a²
  exmap to_symbols;
  std::vector<std::pair<symbol, symbol>> pairs;
  exset found;
  x.find(sin(wild()), found);
  x.find(cos(wild()), found);
  std::map<ex, std::pair<symbol, symbol>, ex_is_less> by_argument;
  for (const ex& f : found) {
    const ex a = f.op(0);
    if (by_argument.find(a) == by_argument.end())
      by_argument.emplace(a, std::make_pair(symbol("s"), symbol("c")));
  }
  for (const auto& [a, sc] : by_argument) {
    to_symbols[sin(a)] = sc.first;
    to_symbols[cos(a)] = sc.second;
  }
  x = x.subs(to_symbols).expand();
  for (const auto& [a, sc] : by_argument) {
    for (int pass = 0; pass < 8; ++pass) {
      const ex y = x.subs(pow(sc.second, 2) == 1 - pow(sc.first, 2), subs_options::algebraic).expand();
      if (y.is_equal(x)) break;
      x = y;
    }
  }
  return x.normal().is_zero();
}

CrossCheck cross_check(Derivation& d, int states, unsigned seed, bool try_symbolic) {
  const System& sys = d.system();
  Kinematics& k = d.kinematics();
  const std::size_t n = d.size();
  CrossCheck result;
  result.states = states;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Evaluator eval(d.program());
  auto relative = [](const std::vector<double>& a, const std::vector<double>& b) {
    double diff = 0, scale = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      diff = std::max(diff, std::fabs(a[i] - b[i]));
      scale = std::max({scale, std::fabs(a[i]), std::fabs(b[i])});
    }
    return scale > 0 ? diff / scale : diff;
  };
  for (int s = 0; s < states; ++s) {
    // random coordinates, speeds and inputs; parameters within ±20% of their defaults
    // (so that no accidental cancellation at round default values can hide an error)
    for (const Parameter& p : sys.parameters) eval.bind(p.symbol, p.value * (1 + 0.2 * unit(rng)));
    for (std::size_t i = 0; i < n; ++i) {
      eval.bind(k.q(i), sys.coordinates[static_cast<std::size_t>(k.generalized()[i])].reference + unit(rng));
      eval.bind(k.u(i), unit(rng));
      eval.bind(k.ud(i), unit(rng));
    }
    for (const Input& in : sys.inputs) eval.bind(in.symbol, unit(rng));
    eval.bind(sys.time, std::fabs(unit(rng)));
    std::vector<double> mk, ml, fk, fl, vk, vl;
    for (std::size_t i = 0; i < n * n; ++i) {
      mk.push_back(eval(d.kane().mass_matrix[i]));
      ml.push_back(eval(d.lagrange().mass_matrix[i]));
    }
    for (std::size_t i = 0; i < n; ++i) {
      fk.push_back(eval(d.kane().forcing[i]));
      fl.push_back(eval(d.lagrange().forcing[i]));
      vk.push_back(eval(d.kane().velocity_terms[i]));
      vl.push_back(eval(d.lagrange().velocity_terms[i]));
    }
    result.max_relative_mass = std::max(result.max_relative_mass, relative(mk, ml));
    result.max_relative_forcing = std::max(result.max_relative_forcing, relative(fk, fl));
    result.max_relative_velocity_terms =
        std::max(result.max_relative_velocity_terms, relative(vk, vl));
  }
  if (!try_symbolic) {
    result.symbolic = "skipped: not requested";
    return result;
  }
  std::vector<ex> all;
  for (std::size_t i = 0; i < n * n; ++i) all.push_back(d.kane().mass_matrix[i]);
  for (std::size_t i = 0; i < n; ++i) all.push_back(d.kane().forcing[i]);
  for (std::size_t i = 0; i < n * n; ++i) all.push_back(d.lagrange().mass_matrix[i]);
  for (std::size_t i = 0; i < n; ++i) all.push_back(d.lagrange().forcing[i]);
  const std::size_t size = d.program().closure(all).size();
  if (size > 500) {  // expanded, the expressions grow exponentially with the temporaries
    result.symbolic = "skipped: " + std::to_string(size) + " intermediate quantities (too large)";
    return result;
  }
  Program& p = d.program();
  for (std::size_t i = 0; i < n * n; ++i)
    if (!is_zero_symbolically(p.expand_temporaries(d.kane().mass_matrix[i] - d.lagrange().mass_matrix[i]))) {
      result.symbolic = "NONZERO";
      return result;
    }
  for (std::size_t i = 0; i < n; ++i)
    if (!is_zero_symbolically(p.expand_temporaries(d.kane().forcing[i] - d.lagrange().forcing[i]))) {
      result.symbolic = "NONZERO";
      return result;
    }
  result.symbolic = "zero";
  return result;
}

}  // namespace ossicle
