#include "driver/dispatch.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "driver/cube_layer.hpp"

namespace cubexr::driver {

XrResult fill_dispatch_table(PFN_xrGetInstanceProcAddr next_gipa, XrInstance instance,
                             bool timespec_enabled, DispatchTable& table) noexcept {
  table = DispatchTable{};
  if (next_gipa == nullptr) return XR_ERROR_INITIALIZATION_FAILED;
  // A failed look-up leaves the pointer null: the layer then forwards the next layer's own answer
  // for that name instead of intercepting it.
  const auto lookup = [&](const char* name, auto& pfn) {
    PFN_xrVoidFunction function = nullptr;
    if (XR_SUCCEEDED(next_gipa(instance, name, &function)) && function != nullptr) {
      pfn = reinterpret_cast<std::remove_reference_t<decltype(pfn)>>(function);
    }
  };
#define CUBEXR_LOOKUP(name) lookup(#name, table.name);
  CUBEXR_XR_CORE_FUNCTIONS(CUBEXR_LOOKUP)
  if (timespec_enabled) {
    CUBEXR_XR_LAYER_EXTENSION_FUNCTIONS(CUBEXR_LOOKUP)
  }
#undef CUBEXR_LOOKUP
  // The loader's terminator may answer xrGetInstanceProcAddr itself; the layer keeps the one it
  // was given, which is the entry to the rest of the chain.
  table.xrGetInstanceProcAddr = next_gipa;
  if (table.xrDestroyInstance == nullptr) return XR_ERROR_INITIALIZATION_FAILED;
  return XR_SUCCESS;
}

InstanceRecord::InstanceRecord() = default;
InstanceRecord::~InstanceRecord() = default;

Registry& Registry::get() {
  // Constructed on first use (the first negotiation), destroyed when the loader unloads the
  // library; never touched by static initialisation order.
  static Registry registry;
  return registry;
}

InstanceRecord* Registry::add_instance(std::unique_ptr<InstanceRecord> record) {
  InstanceRecord* raw = record.get();
  {
    std::lock_guard lock(records_mutex_);
    records_.push_back(std::move(record));
  }
  try {
    instances_.insert(raw->instance, raw);
  } catch (...) {
    std::lock_guard lock(records_mutex_);
    records_.pop_back();
    throw;
  }
  latest_.store(raw, std::memory_order_release);
  return raw;
}

namespace {

template <typename Map, typename Handle>
void drop_children(Map& map, const InstanceRecord* owner, std::vector<Handle>& scratch) noexcept {
  scratch.clear();
  try {
    map.for_each([&](Handle handle, InstanceRecord* record) {
      if (record == owner) scratch.push_back(handle);
    });
  } catch (...) {
    // Out of memory while collecting: erase what was collected; the rest stays mapped to a
    // record that is about to go, which a correct application never asks about again.
  }
  for (Handle handle : scratch) map.erase(handle);
}

}  // namespace

std::unique_ptr<InstanceRecord> Registry::remove_instance(XrInstance handle) noexcept {
  InstanceRecord* record = instances_.erase(handle);
  if (record == nullptr) return nullptr;
  std::vector<XrSession> sessions;
  std::vector<XrSpace> spaces;
  std::vector<XrActionSet> sets;
  std::vector<XrAction> actions;
  drop_children(sessions_, record, sessions);
  drop_children(spaces_, record, spaces);
  drop_children(action_sets_, record, sets);
  drop_children(actions_, record, actions);
  std::lock_guard lock(records_mutex_);
  const auto it = std::find_if(records_.begin(), records_.end(),
                               [&](const auto& owned) { return owned.get() == record; });
  if (it == records_.end()) return nullptr;
  std::unique_ptr<InstanceRecord> out = std::move(*it);
  records_.erase(it);
  if (latest_.load(std::memory_order_relaxed) == record) {
    latest_.store(records_.empty() ? nullptr : records_.back().get(), std::memory_order_release);
  }
  return out;
}

}  // namespace cubexr::driver
