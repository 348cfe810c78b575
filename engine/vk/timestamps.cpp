// Timestamp queries.
#include "timestamps.h"

#include "check.h"

namespace vk {

TimestampPool createTimestampPool(const Context& context, uint32_t capacity) {
  TimestampPool pool;
  pool.capacity = capacity;
  VkQueryPoolCreateInfo info = {VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  info.queryType = VK_QUERY_TYPE_TIMESTAMP;
  info.queryCount = capacity;
  VK_CHECK(vkCreateQueryPool(context.device, &info, nullptr, &pool.pool));
  return pool;
}

void destroyTimestampPool(const Context& context, TimestampPool& pool) {
  vkDestroyQueryPool(context.device, pool.pool, nullptr);
  pool = TimestampPool{};
}

void resetTimestamps(VkCommandBuffer cmd, const TimestampPool& pool) {
  vkCmdResetQueryPool(cmd, pool.pool, 0, pool.capacity);
}

void writeTimestamp(VkCommandBuffer cmd, const TimestampPool& pool, uint32_t index, VkPipelineStageFlags2 stage) {
  vkCmdWriteTimestamp2(cmd, stage, pool.pool, index);
}

std::vector<double> readTimestampsMs(const Context& context, const TimestampPool& pool, uint32_t count) {
  std::vector<uint64_t> ticks(count);
  VK_CHECK_QUERY(vkGetQueryPoolResults(context.device, pool.pool, 0, count, count * sizeof(uint64_t),
                                       ticks.data(), sizeof(uint64_t),
                                       VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  uint32_t validBits = context.timestampValidBits;
  uint64_t mask = validBits >= 64 ? ~0ull : (1ull << validBits) - 1;
  std::vector<double> milliseconds(count);
  for (uint32_t i = 0; i < count; ++i)
    milliseconds[i] = double(ticks[i] & mask) * context.properties.limits.timestampPeriod * 1e-6;
  return milliseconds;
}

} // namespace vk
