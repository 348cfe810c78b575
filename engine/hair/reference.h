// The CPU reference of the GPU step: the same DFTL algorithm as shaders/simulate.comp.glsl, line for
// line, in double precision, so a test can compare the two after any number of steps.
#pragma once
#include "scene.h"
#include "strands.h"

#include <glm/glm.hpp>

#include <vector>

namespace hair {

struct ReferenceState {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> velocities; // DFTL's stored velocity (not the realized one)
  std::vector<glm::dvec3> tangents;
};

ReferenceState referenceInitialState(const StrandSet& set);
// One substep; `colliders` (head space) move with the step's head transform, as on the GPU.
void referenceStep(ReferenceState& state, const StrandSet& set, const StepInput& step,
                   const std::vector<SphereCollider>& colliders);

} // namespace hair
