// The loop probe (shared.h LoopProbe), where the device ends a shader invocation's loops once it
// has made a number of loop passes in all (vk::Context::loopPassLimit: llvmpipe, whose count is
// shared by every loop of the invocation and never reset). Called last in the invocation, it runs
// a loop of `passes` passes, a number the compiler cannot see: once the count is spent, every loop
// ends after its first pass, so a probe that ran fewer passes may follow a loop that was ended
// early, and counts its invocation. The includer defines LOOP_PROBE_BINDING.
layout(constant_id = 11) const bool kLoopProbe = false; // kSpecLoopProbe
layout(std430, binding = LOOP_PROBE_BINDING) buffer LoopProbeBuffer { LoopProbe loopProbe; };

void probeLoopPasses() {
  if (!kLoopProbe) return;
  uint passes = 0u;
  for (uint k = 0u; k < loopProbe.passes; ++k) ++passes;
  if (passes < loopProbe.passes) atomicAdd(loopProbe.cut, 1u);
}
