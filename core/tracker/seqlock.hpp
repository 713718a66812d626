// A single-writer, multi-reader slot for a trivially copyable value: a seqlock whose payload is
// itself a row of std::atomic<uint64_t> words.
//
// Why atomics for the payload: a classic seqlock copies plain memory while the writer may be
// writing it and throws the copy away afterwards when the sequence moved. That copy is a data
// race in the C++ memory model (undefined behaviour, and ThreadSanitizer reports it). Copying
// word by word through atomics makes every access race-free; on x86 and ARM64 the release
// stores and acquire loads below compile to plain moves (ARM64: stlr/ldar), so it costs nothing
// against the plain seqlock.
//
// Ordering (no standalone fences: GCC's ThreadSanitizer does not model atomic_thread_fence and
// warns about it, -Wtsan):
//   writer  seq := s + 1 (relaxed); word[i] := x_i (release); seq := s + 2 (release)
//   reader  s0 := seq (acquire); y_i := word[i] (acquire); s1 := seq (relaxed); ok iff s0 == s1,
//           s0 even
// A word store is a release, so a reader that loads a new word also sees seq >= s + 1 on its
// later load (s1 != s0); a word load is an acquire, so the s1 load cannot move before it. A
// reader that sees s0 == s1 even read only words of the one write that ended with s0.
//
// The writer is wait-free (never waits for readers). Readers retry while a write is in
// progress, at most `max_tries` times, then give up (return false and leave `out` alone, so a
// caller that passes its last good copy keeps it). Nothing allocates.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace cubexr::tracker {

template <typename T>
class SeqlockSlot {
  static_assert(std::is_trivially_copyable_v<T>, "SeqlockSlot copies the value as raw words");

 public:
  static constexpr size_t kWords = (sizeof(T) + sizeof(uint64_t) - 1) / sizeof(uint64_t);
  // A write of a few hundred bytes takes well under a microsecond; 256 tries outlast any write
  // that is not preempted in the middle.
  static constexpr int kDefaultReadTries = 256;

  SeqlockSlot() {
    for (auto& w : words_) w.store(0, std::memory_order_relaxed);
  }
  explicit SeqlockSlot(const T& initial) : SeqlockSlot() { write(initial); }
  SeqlockSlot(const SeqlockSlot&) = delete;
  SeqlockSlot& operator=(const SeqlockSlot&) = delete;

  // One writer thread only.
  void write(const T& value) {
    std::array<uint64_t, kWords> buffer{};
    std::memcpy(buffer.data(), &value, sizeof(T));
    const uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    for (size_t i = 0; i < kWords; ++i) words_[i].store(buffer[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
  }

  // Any thread. True with a consistent copy in `out`; false (out untouched) when nothing was
  // written yet or every try overlapped a write.
  bool try_read(T& out, int max_tries = kDefaultReadTries) const {
    std::array<uint64_t, kWords> buffer{};
    for (int attempt = 0; attempt < max_tries; ++attempt) {
      const uint64_t s0 = seq_.load(std::memory_order_acquire);
      if (s0 == 0) return false;  // never written
      if ((s0 & 1) != 0) continue;  // a write is in progress
      for (size_t i = 0; i < kWords; ++i) buffer[i] = words_[i].load(std::memory_order_acquire);
      const uint64_t s1 = seq_.load(std::memory_order_relaxed);
      if (s0 == s1) {
        std::memcpy(static_cast<void*>(&out), buffer.data(), sizeof(T));
        return true;
      }
    }
    return false;
  }

  // Writes completed so far (a reader can tell whether anything new was published).
  uint64_t writes() const { return seq_.load(std::memory_order_acquire) / 2; }

 private:
  static constexpr size_t kCacheLine = 64;
  alignas(kCacheLine) std::atomic<uint64_t> seq_{0};
  std::array<std::atomic<uint64_t>, kWords> words_;
};

}  // namespace cubexr::tracker
