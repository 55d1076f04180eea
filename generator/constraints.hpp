// Holonomic constraints h(q) = 0 and the elimination of dependent coordinates
// (thesis §3.2.2: (r_0C2)·n2 = h2 and (r_0C2)·n3 = h3 eliminate the stapes angles Q1, Q2).
// A constraint linear in its dependent coordinates is solved exactly; otherwise the
// dependent coordinates are expanded in a Taylor series of the independent ones about
// the reference configuration, to the constraint's stated order (the thesis expands to
// third order). Which method was used is reported.
#pragma once

#include <ginac/ginac.h>

#include <string>
#include <vector>

#include "system.hpp"

namespace ossicle {

struct Elimination {
  GiNaC::exmap values;              // dependent coordinate symbol → expression in the others
  std::vector<int> dependent;       // coordinate indices, in the order of `values`' report
  std::vector<std::string> report;  // one line per dependent coordinate
};

// Throws ModelError when a constraint is not satisfied at the reference configuration
// or does not determine its coordinates there.
Elimination eliminate_constraints(const System& sys);

}  // namespace ossicle
