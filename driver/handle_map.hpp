// An OpenXR handle -> pointer map whose lookups take no lock (the application's frame loop calls
// xrSyncActions, xrGetActionState* and xrLocateSpace from any thread at any rate), while
// insertions and removals (handle creation and destruction: rare) are serialised by a mutex.
//
// Layout: an open-addressing table (linear probing, power-of-two capacity) of atomic key/value
// slots. A key of 0 marks a never-used slot (probing stops there), kTombstone a removed one
// (probing continues; an insertion reuses it). When used + removed slots pass half the capacity
// the writer builds a new table and publishes it with one atomic store; lookups that still probe
// the old table finish there safely, so an old table is freed only once no lookup is in flight
// (a count of readers, checked by the writers and at destruction).
//
// Lookups of a handle that is being destroyed at the same moment may return the old value or
// nothing: OpenXR requires the application to synchronise a handle's destruction with its uses,
// so that is never a correct program's question.
#pragma once

#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <type_traits>
#include <vector>

namespace cubexr::driver {

template <typename Handle, typename T>
class HandleMap {
 public:
  static_assert(sizeof(Handle) == sizeof(uint64_t), "OpenXR handles are 64-bit");

  struct Params {
    // Slots of the first table (a power of two). 16 holds the handful of instances, sessions and
    // spaces of a usual application without a rebuild.
    size_t initial_capacity = 16;
  };

  HandleMap() : HandleMap(Params{}) {}
  explicit HandleMap(const Params& params)
      : table_(
            new Table(std::bit_ceil(params.initial_capacity < 4 ? 4 : params.initial_capacity))) {}
  ~HandleMap() { delete table_.load(); }
  HandleMap(const HandleMap&) = delete;
  HandleMap& operator=(const HandleMap&) = delete;

  // Any thread; lock-free and allocation-free. nullptr when the handle is not in the map.
  T* find(Handle handle) const noexcept {
    const uint64_t key = to_key(handle);
    if (key == kEmpty || key == kTombstone) return nullptr;
    ReaderScope scope(readers_);
    const Table* table = table_.load(std::memory_order_seq_cst);
    const size_t mask = table->capacity - 1;
    for (size_t i = hash(key) & mask, n = 0; n < table->capacity; i = (i + 1) & mask, ++n) {
      const uint64_t slot_key = table->slots[i].key.load(std::memory_order_acquire);
      if (slot_key == key) return table->slots[i].value.load(std::memory_order_acquire);
      if (slot_key == kEmpty) return nullptr;
    }
    return nullptr;
  }

  // Inserts or replaces. A null handle or a null value is ignored (returns false). May throw
  // std::bad_alloc when the table grows.
  bool insert(Handle handle, T* value) {
    const uint64_t key = to_key(handle);
    if (key == kEmpty || key == kTombstone || value == nullptr) return false;
    std::lock_guard lock(write_mutex_);
    Table* table = table_.load(std::memory_order_relaxed);
    if (Slot* slot = find_slot(*table, key)) {
      slot->value.store(value, std::memory_order_release);
      return true;
    }
    if ((table->used + 1) * 2 > table->capacity) table = rebuild(live_ + 1);
    place(*table, key, value);
    ++live_;
    free_retired();
    return true;
  }

  // Removes the handle; returns its value (nullptr if it was not there).
  T* erase(Handle handle) noexcept {
    const uint64_t key = to_key(handle);
    if (key == kEmpty || key == kTombstone) return nullptr;
    std::lock_guard lock(write_mutex_);
    Slot* slot = find_slot(*table_.load(std::memory_order_relaxed), key);
    if (slot == nullptr) return nullptr;
    T* old = slot->value.exchange(nullptr, std::memory_order_acq_rel);
    slot->key.store(kTombstone, std::memory_order_release);
    --live_;
    free_retired();
    return old;
  }

  // Writers' view (under the write lock): every entry, e.g. to drop an instance's children.
  template <typename F>
  void for_each(F&& f) const {
    std::lock_guard lock(write_mutex_);
    const Table* table = table_.load(std::memory_order_relaxed);
    for (size_t i = 0; i < table->capacity; ++i) {
      const uint64_t key = table->slots[i].key.load(std::memory_order_relaxed);
      if (key == kEmpty || key == kTombstone) continue;
      f(from_key(key), table->slots[i].value.load(std::memory_order_relaxed));
    }
  }

  size_t size() const {
    std::lock_guard lock(write_mutex_);
    return live_;
  }

 private:
  static constexpr uint64_t kEmpty = 0;
  static constexpr uint64_t kTombstone = ~uint64_t{0};

  struct Slot {
    std::atomic<uint64_t> key{kEmpty};
    std::atomic<T*> value{nullptr};
  };
  struct Table {
    explicit Table(size_t cap) : capacity(cap), slots(new Slot[cap]) {}
    size_t capacity;
    size_t used = 0;  // slots ever written since this table was built (live + tombstones)
    std::unique_ptr<Slot[]> slots;
  };
  // Counts the lookups in flight, so that a writer knows when a retired table is unreachable.
  class ReaderScope {
   public:
    explicit ReaderScope(std::atomic<uint32_t>& readers) noexcept : readers_(readers) {
      readers_.fetch_add(1, std::memory_order_seq_cst);
    }
    ~ReaderScope() { readers_.fetch_sub(1, std::memory_order_seq_cst); }
    ReaderScope(const ReaderScope&) = delete;
    ReaderScope& operator=(const ReaderScope&) = delete;

   private:
    std::atomic<uint32_t>& readers_;
  };

  static uint64_t to_key(Handle handle) noexcept {
    if constexpr (std::is_pointer_v<Handle>) {
      return static_cast<uint64_t>(reinterpret_cast<uintptr_t>(handle));
    } else {
      return static_cast<uint64_t>(handle);
    }
  }
  static Handle from_key(uint64_t key) noexcept {
    if constexpr (std::is_pointer_v<Handle>) {
      return reinterpret_cast<Handle>(static_cast<uintptr_t>(key));
    } else {
      return static_cast<Handle>(key);
    }
  }
  // Handles are often aligned pointers or small counters: fold the high bits down and spread
  // them with a multiplication by 2^64 / golden ratio (Fibonacci hashing).
  static size_t hash(uint64_t key) noexcept {
    key ^= key >> 32;
    key *= 0x9E3779B97F4A7C15ULL;
    key ^= key >> 29;
    return static_cast<size_t>(key);
  }

  // Under the write lock.
  static Slot* find_slot(Table& table, uint64_t key) noexcept {
    const size_t mask = table.capacity - 1;
    for (size_t i = hash(key) & mask, n = 0; n < table.capacity; i = (i + 1) & mask, ++n) {
      const uint64_t slot_key = table.slots[i].key.load(std::memory_order_relaxed);
      if (slot_key == key) return &table.slots[i];
      if (slot_key == kEmpty) return nullptr;
    }
    return nullptr;
  }
  // The key is not in the table and there is room. The value is stored before the key, so a
  // lookup that sees the key sees its value.
  static void place(Table& table, uint64_t key, T* value) noexcept {
    const size_t mask = table.capacity - 1;
    Slot* reuse = nullptr;
    for (size_t i = hash(key) & mask, n = 0; n < table.capacity; i = (i + 1) & mask, ++n) {
      const uint64_t slot_key = table.slots[i].key.load(std::memory_order_relaxed);
      if (slot_key == kTombstone && reuse == nullptr) reuse = &table.slots[i];
      if (slot_key == kEmpty) {
        if (reuse == nullptr) {
          reuse = &table.slots[i];
          ++table.used;
        }
        break;
      }
    }
    reuse->value.store(value, std::memory_order_relaxed);
    reuse->key.store(key, std::memory_order_release);
  }
  Table* rebuild(size_t live_after) {
    const size_t capacity = std::bit_ceil(live_after * 4 < 16 ? size_t{16} : live_after * 4);
    auto fresh = std::make_unique<Table>(capacity);
    Table* old = table_.load(std::memory_order_relaxed);
    for (size_t i = 0; i < old->capacity; ++i) {
      const uint64_t key = old->slots[i].key.load(std::memory_order_relaxed);
      if (key == kEmpty || key == kTombstone) continue;
      place(*fresh, key, old->slots[i].value.load(std::memory_order_relaxed));
    }
    retired_.reserve(retired_.size() +
                     1);  // the only allocation that may throw is before publishing
    Table* published = fresh.release();
    table_.store(published, std::memory_order_seq_cst);
    retired_.emplace_back(old);
    return published;
  }
  void free_retired() noexcept {
    // A lookup that loaded a retired table counted itself in before; one that counts itself in
    // now loads the new table. So no reader in flight means no reader of a retired table.
    if (!retired_.empty() && readers_.load(std::memory_order_seq_cst) == 0) retired_.clear();
  }

  std::atomic<Table*> table_;
  mutable std::atomic<uint32_t> readers_{0};
  mutable std::mutex write_mutex_;
  size_t live_ = 0;
  std::vector<std::unique_ptr<Table>> retired_;
};

}  // namespace cubexr::driver
