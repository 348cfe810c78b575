// GPU timestamps: a query pool per frame in flight, read after that frame's fence, converted to
// milliseconds with timestampPeriod and masked to the queue's valid bits.
#pragma once
#include "context.h"

#include <cstdint>
#include <vector>

namespace vk {

struct TimestampPool {
  VkQueryPool pool = VK_NULL_HANDLE;
  uint32_t capacity = 0;
};

TimestampPool createTimestampPool(const Context& context, uint32_t capacity);
void destroyTimestampPool(const Context& context, TimestampPool& pool);
void resetTimestamps(VkCommandBuffer cmd, const TimestampPool& pool);
void writeTimestamp(VkCommandBuffer cmd, const TimestampPool& pool, uint32_t index, VkPipelineStageFlags2 stage);
// Reads `count` timestamps (waiting for them) and returns them in milliseconds since an arbitrary origin.
std::vector<double> readTimestampsMs(const Context& context, const TimestampPool& pool, uint32_t count);

} // namespace vk
