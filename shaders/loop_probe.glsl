// The loop probe (shared.h LoopProbe), where the device ends a shader invocation's loops once it
// has made a number of loop passes in all (vk::Context::loopPassLimit: llvmpipe, whose count is
// shared by every loop of the invocation and never reset). Called last in the invocation, it runs
// a loop of `passes` passes, a number the compiler cannot see: once the count is spent, every loop
// ends after its first pass, so a probe that ran fewer passes may follow a loop that was ended
// early, and counts its invocation. The includer defines LOOP_PROBE_BINDING. The trip count is read
// once: llvmpipe loads a storage buffer lane by lane, so a read in the loop's test cost a loop over
// the 8 lanes at every pass, which was 12% of the rendering where segments are many and tiny (one
// invocation each).
layout(constant_id = 11) const bool kLoopProbe = false; // kSpecLoopProbe
layout(std430, binding = LOOP_PROBE_BINDING) buffer LoopProbeBuffer { LoopProbe loopProbe; };

void probeLoopPasses() {
  if (!kLoopProbe) return;
  uint trip = loopProbe.passes, passes = 0u;
  for (uint k = 0u; k < trip; ++k) ++passes;
  if (passes < trip) atomicAdd(loopProbe.cut, 1u);
}
