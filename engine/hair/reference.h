// The CPU reference of the GPU step: the same algorithms as shaders/simulate*.glsl, line for line,
// in double precision (with the GPU's float inputs), so a test can compare the two after any
// number of steps: DFTL/FTL, PBD Gauss-Seidel, PBD Jacobi and XPBD, the sphere collisions and the
// guards (teleport and non-finite resets). The same code in float is the CPU baseline of `strands
// bench`, the step in the GPU's own precision.
#pragma once
#include "scene.h"
#include "strands.h"

#include <glm/glm.hpp>

#include <vector>

namespace hair {

template <typename Real> struct BasicReferenceState {
  std::vector<glm::vec<3, Real>> positions;  // simulation space
  std::vector<glm::vec<3, Real>> velocities; // the solver's stored velocity (DFTL's is not the realized one)
  std::vector<glm::vec<3, Real>> tangents;
  uint32_t resets = 0; // strands put back to rest by a guard, over all steps
};
using ReferenceState = BasicReferenceState<double>; // what the tests compare the GPU against

template <typename Real = double> BasicReferenceState<Real> referenceInitialState(const StrandSet& set);
// One substep; `colliders` (head space) move with the step's head transform, as on the GPU.
// `threads` > 1 splits the strands over that many threads (the CPU baseline of `strands bench`,
// which steps in float, the GPU's precision). Instantiated for double and float.
template <typename Real>
void referenceStep(BasicReferenceState<Real>& state, const StrandSet& set, const StepInput& step,
                   const std::vector<SphereCollider>& colliders, uint32_t threads = 1);

} // namespace hair
