// Owning a sample of a generated C type, and filling its strings and sequences.
//
// Generated types hold char* strings and {_maximum, _length, _buffer, _release} sequences whose
// memory belongs to Cyclone's allocator. Sample<T> zero-initialises a T (null strings serialise as
// ""), and frees what it owns on destruction (dds_sample_free(..., DDS_FREE_CONTENTS)). Reader<T>
// takes into Sample<T>; writers can fill one with set_string()/alloc_sequence() and write *sample.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "common/msgs/types.h"

namespace kestrel::dds {

template <msgs::GeneratedType T>
class Sample {
 public:
  explicit Sample(const dds_topic_descriptor_t* descriptor = msgs::descriptor<T>())
      : desc_(descriptor) {
    std::memset(static_cast<void*>(&value_), 0, sizeof(T));
  }
  ~Sample() { release(); }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  Sample(Sample&& other) noexcept : desc_(other.desc_) {
    std::memcpy(static_cast<void*>(&value_), static_cast<const void*>(&other.value_), sizeof(T));
    std::memset(static_cast<void*>(&other.value_), 0, sizeof(T));
  }
  Sample& operator=(Sample&& other) noexcept {
    if (this != &other) {
      release();
      desc_ = other.desc_;
      std::memcpy(static_cast<void*>(&value_), static_cast<const void*>(&other.value_), sizeof(T));
      std::memset(static_cast<void*>(&other.value_), 0, sizeof(T));
    }
    return *this;
  }

  T& operator*() { return value_; }
  const T& operator*() const { return value_; }
  T* operator->() { return &value_; }
  const T* operator->() const { return &value_; }
  T* get() { return &value_; }
  const T* get() const { return &value_; }
  const dds_topic_descriptor_t* descriptor() const { return desc_; }

 private:
  void release() {
    dds_sample_free(&value_, desc_, DDS_FREE_CONTENTS);
    std::memset(static_cast<void*>(&value_), 0, sizeof(T));
  }

  const dds_topic_descriptor_t* desc_;
  T value_;
};

// A string field as a view ("" for null).
inline std::string_view str(const char* s) {
  return s == nullptr ? std::string_view{} : std::string_view{s};
}

// Replaces a string field of a Cyclone-owned sample (the old string is freed with dds_free).
inline void set_string(char*& field, std::string_view value) {
  char* copy = static_cast<char*>(dds_alloc(value.size() + 1));
  std::memcpy(copy, value.data(), value.size());
  copy[value.size()] = '\0';
  dds_free(field);
  field = copy;
}

// Element type of a generated sequence struct.
template <class Seq>
using SequenceElement = std::remove_pointer_t<decltype(Seq::_buffer)>;

// Gives the sequence `n` zeroed elements owned by Cyclone's allocator and returns them. For
// sequences of numbers any previous buffer is freed; for sequences of structs (which may own
// strings) the sequence must be empty, else std::logic_error (free it through the Sample instead).
template <class Seq>
std::span<SequenceElement<Seq>> alloc_sequence(Seq& seq, std::uint32_t n) {
  using E = SequenceElement<Seq>;
  if constexpr (!std::is_arithmetic_v<E>) {
    if (seq._buffer != nullptr) {
      throw std::logic_error(
          "alloc_sequence: sequence of structs is not empty (would leak its contents)");
    }
  }
  if (seq._buffer != nullptr && seq._release) dds_free(seq._buffer);
  E* buffer = nullptr;
  if (n > 0) {
    buffer = static_cast<E*>(dds_alloc(sizeof(E) * n));
    std::memset(static_cast<void*>(buffer), 0, sizeof(E) * n);
  }
  seq._buffer = buffer;
  seq._length = n;
  seq._maximum = n;
  seq._release = true;
  return {buffer, n};
}

// Copies numbers into a sequence of numbers.
template <class Seq>
void assign_sequence(Seq& seq, std::span<const SequenceElement<Seq>> values) {
  static_assert(std::is_arithmetic_v<SequenceElement<Seq>>, "assign_sequence: numbers only");
  auto out = alloc_sequence(seq, static_cast<std::uint32_t>(values.size()));
  if (!values.empty()) std::memcpy(out.data(), values.data(), values.size_bytes());
}

// The elements of a sequence.
template <class Seq>
std::span<SequenceElement<Seq>> view(Seq& seq) {
  return {seq._buffer, seq._length};
}
template <class Seq>
std::span<const SequenceElement<Seq>> view(const Seq& seq) {
  return {seq._buffer, seq._length};
}

// int64 ns (Kestrel's clock domain) <-> builtin_interfaces/Time (floor to whole seconds).
inline msgs::Time to_ros_time(std::int64_t t_ns) {
  constexpr std::int64_t kNsPerS = 1'000'000'000;
  std::int64_t sec = t_ns / kNsPerS;
  std::int64_t rest = t_ns % kNsPerS;
  if (rest < 0) {
    rest += kNsPerS;
    sec -= 1;
  }
  return msgs::Time{static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(rest)};
}
inline std::int64_t from_ros_time(const msgs::Time& t) {
  return static_cast<std::int64_t>(t.sec) * 1'000'000'000 + static_cast<std::int64_t>(t.nanosec);
}

}  // namespace kestrel::dds
