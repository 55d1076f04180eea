// The benchmark model: an N-link 3D chain, built in C++ through the model API (for
// models made by loops). Each link is a rigid body with a full inertia tensor, joined
// to the previous one by a spherical joint of three successive body-fixed rotations
// (z, y, x), its mass centre offset along and across the link, a torsional spring and
// damper on each angle, and gravity along −n3. bench/sympy_chain.py builds the same.
#pragma once

#include "model.hpp"

namespace ossicle {

ModelDef make_chain(int links);

}  // namespace ossicle
