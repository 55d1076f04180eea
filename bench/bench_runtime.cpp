// The runtime's benchmark (issue 4, "Benchmarks"): model 3 run by Ossicle against the
// baseline a researcher would otherwise use, SciPy and numpy on the same equations
// (bench/scipy_runtime.py, run as a subprocess in the same run):
//  1. transient: 100 ms of the published linear equations of model 3 (thesis section
//     4.3.4, corrected coefficients, joint terms off) driven by a 1 kHz tone at 100 dB
//     SPL, tolerance 1e-9 abs and rel; Ossicle's dopri5 (runtime::simulate) against
//     solve_ivp RK45 and DOP853. Every run's error is measured against a reference
//     (Ossicle's dopri5 at 1e-13) on the same output grid, and Ossicle is also run over
//     a range of tolerances, so that speed can be compared at equal accuracy. The
//     generated nonlinear model 3 (joint terms off) is timed as an extra line;
//  2. sweep: 10,000 log-spaced frequencies 100 Hz – 10 kHz of the same equations by
//     frequency_response ("direct", "modal", "auto") against numpy.linalg.solve on the
//     stacked (10000, n, n) system, with the largest relative difference of the two.
// Everything printed is a median; nothing about time is asserted.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "drive.hpp"
#include "frequency.hpp"
#include "inputs.hpp"
#include "linear.hpp"
#include "registry.hpp"
#include "transient.hpp"
#include "version.hpp"

namespace {
using namespace ossicle::runtime;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// CPU seconds of this process: less affected than wall time by the other processes
// of a shared machine (the Python side reports its own, time.process_time()).
double cpu_now() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The 1-minute load average: the machine is shared, and the numbers mean less when
// other processes compete for the cores.
std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one;
  in >> one;
  return one.empty() ? "unknown" : one;
}

// Parameters with every named one set to zero; names that do not exist are an error,
// so that a renamed parameter cannot silently leave the joint switched on.
std::vector<double> joint_terms_off(const Dynamics& model, const std::vector<std::string>& names) {
  std::vector<double> p = model.parameter_defaults();
  for (const auto& name : names) {
    const auto& all = model.parameter_names();
    const auto it = std::find(all.begin(), all.end(), name);
    if (it == all.end())
      throw std::invalid_argument("bench_runtime: model " + model.info().name + " has no parameter " + name);
    p[static_cast<size_t>(it - all.begin())] = 0.0;
  }
  return p;
}

// Samples of the state (q, u), sample-major: x[k][i].
using Samples = std::vector<std::vector<double>>;
Samples samples_of(const TransientResult& r) {
  Samples x(r.t.size());
  const size_t n = static_cast<size_t>(r.n);
  for (size_t k = 0; k < r.t.size(); ++k) {
    x[k].assign(r.q.begin() + static_cast<long>(k * n), r.q.begin() + static_cast<long>((k + 1) * n));
    x[k].insert(x[k].end(), r.u.begin() + static_cast<long>(k * n), r.u.begin() + static_cast<long>((k + 1) * n));
  }
  return x;
}

// The error of a run against the reference: for each state component its largest
// deviation over the samples relative to its largest magnitude in the reference (the
// coordinates differ by orders of magnitude: z11 is ~1e-7 mm, z4 ~1e-4 mm), then the
// worst component. NaN when the grids differ.
double state_error(const Samples& x, const Samples& reference) {
  if (x.size() != reference.size() || x.empty() || x[0].size() != reference[0].size()) return NAN;
  double worst = 0;
  for (size_t i = 0; i < reference[0].size(); ++i) {
    double scale = 0, deviation = 0;
    for (size_t k = 0; k < reference.size(); ++k) {
      scale = std::max(scale, std::abs(reference[k][i]));
      deviation = std::max(deviation, std::abs(x[k][i] - reference[k][i]));
    }
    if (scale > 0) worst = std::max(worst, deviation / scale);
  }
  return worst;
}

struct TransientRow {
  std::string solver;
  double tol = 0, seconds = NAN, cpu = NAN, error = NAN;
  long steps = -1, rhs = -1;
};

// Median wall time of `repeats` calls of simulate (the whole call: setup, integration,
// dense output onto the grid, recording), with the last run's counts and error.
TransientRow time_simulate(const std::string& solver, const Dynamics& model, const std::vector<double>& p,
                           const Drive& drive, TransientOptions o, double tol, int repeats,
                           const Samples& reference) {
  o.abs_tol = o.rel_tol = tol;
  TransientRow row{solver, tol};
  std::vector<double> times, cpu;
  TransientResult r;
  for (int k = 0; k < repeats; ++k) {
    const auto t0 = Clock::now();
    const double c0 = cpu_now();
    r = simulate(model, p, drive, o);
    times.push_back(since(t0));
    cpu.push_back(cpu_now() - c0);
  }
  row.seconds = median(times);
  row.cpu = median(cpu);
  row.steps = r.steps;
  row.rhs = r.rhs_evaluations;
  row.error = state_error(samples_of(r), reference);
  return row;
}

void print_transient_row(const TransientRow& r, const std::string& ratio, const std::string& cpu_ratio,
                         const std::string& equal) {
  const std::string steps = r.steps >= 0 ? std::to_string(r.steps) : "-";
  std::printf("  %-30s %6.0e %9.1f %9.1f %7s %8ld %8.1e %6s %6s %8s\n", r.solver.c_str(), r.tol, r.seconds * 1e3,
              r.cpu * 1e3, steps.c_str(), r.rhs, r.error, ratio.c_str(), cpu_ratio.c_str(), equal.c_str());
}

std::string ratio_text(double x) {
  if (!std::isfinite(x)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.0fx", x);
  return b;
}

struct Options {
  std::string python = "/usr/bin/python3";
  int transient_repeats = 5, sweep_repeats = 20, points = 10000;
  double duration = 100, output_step = 0.1, tol = 1e-9, reference_tol = 1e-13;
  bool baseline = true;
};

// Runs bench/scipy_runtime.py; an empty object when it could not run at all.
nlohmann::json run_baseline(const Options& o, const std::string& toml, double amplitude_pa) {
  const std::string dir = "/tmp/ossicle_bench_runtime_" + std::to_string(::getpid());
  std::system(("mkdir -p " + dir).c_str());
  const std::string out = dir + "/out.json", err = dir + "/err.txt";
  std::ostringstream cmd;
  cmd.precision(17);
  cmd << o.python << " " OSSICLE_SOURCE_DIR "/bench/scipy_runtime.py --toml " << toml << " --duration "
      << o.duration << " --output-step " << o.output_step << " --tone-hz 1000 --amplitude-pa " << amplitude_pa
      << " --tol " << o.tol << " --repeats " << o.transient_repeats << " --sweep-points " << o.points
      << " --sweep-repeats " << o.sweep_repeats << " --from 100 --to 10000 > " << out << " 2> " << err;
  const int rc = std::system(cmd.str().c_str());
  nlohmann::json j;
  try {
    std::ifstream in(out);
    in >> j;
  } catch (const std::exception&) {
    std::ifstream e(err);
    std::string text((std::istreambuf_iterator<char>(e)), std::istreambuf_iterator<char>());
    std::printf("\n  baseline: %s did not run (exit %d): %s\n", o.python.c_str(), rc,
                text.substr(0, 400).c_str());
    j = nlohmann::json::object();
  }
  std::system(("rm -rf " + dir).c_str());
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string("0"); };
    if (a == "--python") o.python = next();
    else if (a == "--no-baseline") o.baseline = false;
    else if (a == "--transient-repeats") o.transient_repeats = std::max(1, std::stoi(next()));
    else if (a == "--sweep-repeats") o.sweep_repeats = std::max(1, std::stoi(next()));
    else if (a == "--points") o.points = std::max(2, std::stoi(next()));
    else {
      std::cout << "usage: bench_runtime [--python /usr/bin/python3] [--no-baseline]\n"
                   "                     [--transient-repeats 5] [--sweep-repeats 20] [--points 10000]\n";
      return a == "--help" ? 0 : 2;
    }
  }
  const std::string load_start = load_average();
  std::printf("Ossicle %s runtime benchmark: model 3, medians (transient %d runs, sweep %d runs)\n",
              OSSICLE_VERSION, o.transient_repeats, o.sweep_repeats);
  std::printf("machine: %u hardware threads, load average %s at the start; other processes may be\n"
              "running, so absolute times are noisy (ratios are measured in the same run)\n\n",
              std::thread::hardware_concurrency(), load_start.c_str());

  // the published linear equations, the joint terms of [joint.*] switched off
  const auto published = open_model("published:model_3");
  const std::vector<double> p_pub =
      joint_terms_off(*published, {"Mo_z8", "kappa_z8", "Mo_z9", "kappa_z9", "Mo_z10", "kappa_z10"});
  const auto tone = make_tone("1000Hz@100dB");
  const double amplitude_pa = parse_tone_amplitude_pa("100dB");
  const Drive drive = make_drive(*published, tone.get());
  TransientOptions to;
  to.duration = o.duration;
  to.output_step = o.output_step;
  to.progress = false;

  // 1. transient
  std::printf("1. Transient: %.0f ms, tone 1 kHz at 100 dB SPL (%.3f Pa), %zu output samples\n"
              "   published equations of model 3 (corrected, joint terms off), n = %d\n",
              o.duration, amplitude_pa, static_cast<size_t>(std::lround(o.duration / o.output_step)) + 1,
              published->n());
  TransientOptions ref_options = to;
  ref_options.abs_tol = ref_options.rel_tol = o.reference_tol;
  const auto t_ref = Clock::now();
  const TransientResult reference_run = simulate(*published, p_pub, drive, ref_options);
  const double reference_s = since(t_ref);
  const Samples reference = samples_of(reference_run);
  const TransientRow ours = time_simulate("Ossicle dopri5", *published, p_pub, drive, to, o.tol,
                                          o.transient_repeats, reference);
  // Ossicle's work-precision curve, for the comparison at equal accuracy below
  std::vector<TransientRow> curve;
  for (double tol : {1e-7, 1e-8, 1e-10, 1e-11, 1e-12})
    curve.push_back(time_simulate("Ossicle dopri5", *published, p_pub, drive, to, tol, 3, reference));
  curve.push_back(ours);

  // the generated nonlinear model 3, joint stiffness and rupture torques off
  const auto generated = open_model("middle_ear_model_3");
  const std::vector<double> p_gen =
      joint_terms_off(*generated, {"kappa8", "kappa9", "kappa10", "Mo8", "Mo9", "Mo10"});
  const Drive drive_gen = make_drive(*generated, tone.get());
  const Samples reference_gen = samples_of(simulate(*generated, p_gen, drive_gen, ref_options));
  const TransientRow gen = time_simulate("Ossicle dopri5, generated (*)", *generated, p_gen, drive_gen, to,
                                         o.tol, o.transient_repeats, reference_gen);

  // 2. sweep (Ossicle's side; the baseline's comes with the transient's below)
  const LinearSystem sys = linear_system(*published, p_pub);
  const std::vector<ResponseOutput> all_outputs = response_outputs(*published, p_pub);
  const std::vector<ResponseOutput> coordinates(all_outputs.begin(), all_outputs.begin() + published->n());
  const std::vector<double> f_hz = frequency_grid(100, 10000, o.points, true);
  struct SweepRow {
    std::string label, method;
    double seconds = NAN, cpu = NAN;
    FrequencyResponse last;
  };
  std::vector<SweepRow> sweeps;
  struct SweepCase {
    std::string label, method;
    const std::vector<ResponseOutput>* outputs;
  };
  const std::vector<SweepCase> cases = {{"direct", "direct", &all_outputs},
                                        {"modal", "modal", &all_outputs},
                                        {"auto (the default)", "auto", &all_outputs},
                                        {"direct, coordinates only", "direct", &coordinates},
                                        {"modal, coordinates only", "modal", &coordinates}};
  for (const auto& [label, method, outs] : cases) {
    SweepRow row;
    row.label = label;
    row.method = method;
    std::vector<double> times, cpu;
    for (int k = 0; k < o.sweep_repeats; ++k) {
      const auto t0 = Clock::now();
      const double c0 = cpu_now();
      row.last = frequency_response(*published, sys, drive, *outs, f_hz, method);
      times.push_back(since(t0));
      cpu.push_back(cpu_now() - c0);
    }
    row.seconds = median(times);
    row.cpu = median(cpu);
    sweeps.push_back(std::move(row));
  }

  // the baseline, measured now, in the same run
  nlohmann::json base = o.baseline ? run_baseline(o, published->info().source, amplitude_pa) : nlohmann::json::object();
  const bool have_numpy = base.contains("numpy") && !base["numpy"].is_null();
  const bool have_scipy = base.contains("scipy") && !base["scipy"].is_null();
  if (o.baseline && base.contains("missing"))
    std::printf("\n  baseline: %s is missing (%s); only Ossicle's numbers are printed for it\n",
                have_numpy ? "SciPy" : "numpy", base["missing"].get<std::string>().c_str());

  std::printf("\n  reference: Ossicle dopri5 at %.0e abs/rel, %ld steps, %.0f ms\n", o.reference_tol,
              reference_run.steps, reference_s * 1e3);
  std::printf("  %-30s %6s %9s %9s %7s %8s %8s %6s %6s %8s\n", "solver", "tol", "wall ms", "cpu ms", "steps",
              "f evals", "error", "ratio", "cpu", "@acc");
  print_transient_row(ours, "1x", "1x", "");
  for (const char* method : {"RK45", "DOP853"}) {
    if (!have_scipy || !base["transient"].contains(method)) {
      std::printf("  %-30s %7.0e %11s\n", (std::string("SciPy solve_ivp ") + method).c_str(), o.tol,
                  have_scipy ? "failed" : "not run (no SciPy)");
      continue;
    }
    const auto& m = base["transient"][method];
    TransientRow row{std::string("SciPy solve_ivp ") + method, o.tol};
    row.seconds = m["median_s"];
    row.cpu = m.value("cpu_s", NAN);
    row.rhs = m["nfev"];
    row.error = state_error(m["x"].get<Samples>(), reference);
    // at equal accuracy: the fastest Ossicle run of the curve at least as accurate
    double fastest = NAN;
    for (const auto& c : curve)
      if (c.error <= row.error && !(c.seconds >= fastest)) fastest = c.seconds;
    print_transient_row(row, ratio_text(row.seconds / ours.seconds), ratio_text(row.cpu / ours.cpu),
                        ratio_text(row.seconds / fastest));
  }
  print_transient_row(gen, "", "", "");
  std::printf("\n  Ossicle's work-precision curve (median of 3 runs each):\n");
  std::sort(curve.begin(), curve.end(), [](const TransientRow& a, const TransientRow& b) { return a.tol > b.tol; });
  for (const auto& c : curve)
    std::printf("    tol %7.0e: %9.1f ms (cpu %7.1f ms), %7ld steps, error %8.1e\n", c.tol, c.seconds * 1e3,
                c.cpu * 1e3, c.steps, c.error);
  std::printf(
      "\n  error: worst over the state components of max|x - x_ref| / max|x_ref| on the output grid\n"
      "  (x = q and u). ratio, cpu: SciPy's median wall (cpu) time / Ossicle's at the same tolerance;\n"
      "  @acc: SciPy's median wall time / that of the fastest Ossicle run of the curve below whose\n"
      "  error is no larger than SciPy's (speed at equal or better accuracy).\n"
      "  f evals: right-hand-side evaluations. Ossicle's state also carries the input work and the\n"
      "  dissipated energy (2 more components under error control). SciPy's right-hand side is\n"
      "  x' = A x + e p(t) with A = [[0, I], [-M^-1 K, -M^-1 C]] precomputed (numpy), M the\n"
      "  symmetric matrix of the printed M's upper triangle, as Ossicle's Cholesky factor reads it.\n"
      "  (*) generated nonlinear model 3 (middle_ear_model_3, kappa8..10 = Mo8..10 = 0), against its\n"
      "  own reference at %.0e; not the same equations as the rows above.\n",
      o.reference_tol);

  // 2. sweep
  std::printf("\n2. Sweep: %d frequencies, 100 Hz - 10 kHz (log), published model 3, %zu outputs\n",
              o.points, all_outputs.size());
  const bool have_sweep = have_numpy && base.contains("sweep");
  const double numpy_s = have_sweep ? base["sweep"]["median_s"].get<double>() : NAN;
  const double numpy_cpu = have_sweep ? base["sweep"].value("cpu_s", NAN) : NAN;
  std::printf("  %-34s %9s %9s %9s %9s %9s\n", "method", "wall ms", "cpu ms", "vs direct", "vs numpy", "cpu");
  for (const auto& s : sweeps) {
    const std::string label = s.label + (s.method == "auto" ? " -> " + s.last.method : "");
    std::printf("  %-34s %9.2f %9.2f %9s %9s %9s\n", label.c_str(), s.seconds * 1e3, s.cpu * 1e3,
                ratio_text(sweeps[0].seconds / s.seconds).c_str(), ratio_text(numpy_s / s.seconds).c_str(),
                ratio_text(numpy_cpu / s.cpu).c_str());
  }
  if (have_sweep) {
    std::printf("  %-34s %9.2f %9.2f\n", ("numpy " + base["numpy"].get<std::string>() + " linalg.solve").c_str(),
                numpy_s * 1e3, numpy_cpu * 1e3);
    // agreement: numpy's X (per Pa) against Ossicle's coordinate outputs, element by element
    const auto re = base["sweep"]["re"].get<std::vector<std::vector<double>>>();
    const auto im = base["sweep"]["im"].get<std::vector<std::vector<double>>>();
    for (const auto& s : sweeps) {
      if (s.label.find("coordinates") == std::string::npos && s.label != "direct" && s.label != "modal") continue;
      double worst = 0;
      for (size_t j = 0; j < re.size() && j < static_cast<size_t>(s.last.H.cols()); ++j)
        for (size_t i = 0; i < re[j].size(); ++i) {
          const std::complex<double> x(re[j][i], im[j][i]);
          worst = std::max(worst, std::abs(s.last.H(static_cast<long>(i), static_cast<long>(j)) - x) / std::abs(x));
        }
      std::printf("  max relative difference, %s vs numpy: %.1e\n", s.label.c_str(), worst);
    }
  } else {
    std::printf("  numpy: not run\n");
  }
  std::printf(
      "\n  Ossicle's time is that of one frequency_response call (the linear system and the\n"
      "  outputs' gradients are built once, outside; so are numpy's M, C, K). The outputs are\n"
      "  every coordinate, speed and probe (what `ossicle freq` computes), or the coordinates\n"
      "  alone (what numpy's solve returns). vs direct: direct's median / this one's; vs numpy:\n"
      "  numpy's median wall (cpu) time / this one's.\n"
      "  modal discrepancy (checked against direct solves at 16 frequencies): %.1e\n",
      sweeps[1].last.modal_discrepancy);
  std::printf("\nload average %s at the start, %s at the end\n", load_start.c_str(), load_average().c_str());
  return 0;
}
