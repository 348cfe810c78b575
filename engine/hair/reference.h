// The CPU reference of the GPU step: the same algorithms as shaders/simulate*.glsl, line for line,
// in double precision (with the GPU's float inputs), so a test can compare the two after any
// number of steps: DFTL/FTL, PBD Gauss-Seidel, PBD Jacobi and XPBD, the sphere collisions and the
// guards (teleport and non-finite resets).
#pragma once
#include "scene.h"
#include "strands.h"

#include <glm/glm.hpp>

#include <vector>

namespace hair {

struct ReferenceState {
  std::vector<glm::dvec3> positions;  // simulation space
  std::vector<glm::dvec3> velocities; // the solver's stored velocity (DFTL's is not the realized one)
  std::vector<glm::dvec3> tangents;
  uint32_t resets = 0;                // strands put back to rest by a guard, over all steps
};

ReferenceState referenceInitialState(const StrandSet& set);
// One substep; `colliders` (head space) move with the step's head transform, as on the GPU.
// `threads` > 1 splits the strands over that many threads (the CPU baseline of `strands bench`).
void referenceStep(ReferenceState& state, const StrandSet& set, const StepInput& step,
                   const std::vector<SphereCollider>& colliders, uint32_t threads = 1);

} // namespace hair
