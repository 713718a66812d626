#include "core/protocol/device_id.hpp"

#include <cstdio>
#include <cstring>

namespace cubexr::protocol {

std::string format_device_id(uint64_t device_id) {
  char text[17];
  std::snprintf(text, sizeof(text), "%012llx",
                static_cast<unsigned long long>(device_id & 0xFFFFFFFFFFFFull));
  return text;
}

std::optional<uint64_t> parse_device_id(std::string_view text) {
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    text.remove_prefix(2);
  }
  uint64_t value = 0;
  int digits = 0;
  for (const char c : text) {
    if (c == ':' || c == '-') continue;
    int nibble = -1;
    if (c >= '0' && c <= '9') nibble = c - '0';
    if (c >= 'a' && c <= 'f') nibble = c - 'a' + 10;
    if (c >= 'A' && c <= 'F') nibble = c - 'A' + 10;
    if (nibble < 0 || ++digits > 12) return std::nullopt;
    value = value << 4 | static_cast<uint64_t>(nibble);
  }
  if (digits == 0) return std::nullopt;
  return value;
}

std::string canonical_device_id(std::string_view text) {
  const std::optional<uint64_t> id = parse_device_id(text);
  return id ? format_device_id(*id) : std::string(text);
}

char category_letter(wire::Category category) {
  switch (category) {
    case wire::Category::kInstrumentedObject:
      return 'C';
    case wire::Category::kHandTracker:
      return 'H';
    case wire::Category::kSegwaySimulator:
      return 'S';
    case wire::Category::kGeneral:
      return 'G';
  }
  return '?';
}

std::optional<wire::Category> parse_category(std::string_view letter) {
  if (letter.size() != 1) return std::nullopt;
  switch (letter[0]) {
    case 'C':
    case 'c':
      return wire::Category::kInstrumentedObject;
    case 'H':
    case 'h':
      return wire::Category::kHandTracker;
    case 'S':
    case 's':
      return wire::Category::kSegwaySimulator;
    case 'G':
    case 'g':
      return wire::Category::kGeneral;
    default:
      return std::nullopt;
  }
}

const char* availability_name(wire::SessionState state) {
  switch (state) {
    case wire::SessionState::kUnbound:
      return "free";
    case wire::SessionState::kBound:
      return "bound";
    case wire::SessionState::kStreamingNormal:
    case wire::SessionState::kStreamingExtended:
    case wire::SessionState::kStreamingDebug:
      return "streaming";
    case wire::SessionState::kHalted:
      return "halted";
  }
  return "unknown";
}

const char* session_state_name(wire::SessionState state) {
  switch (state) {
    case wire::SessionState::kUnbound:
      return "unbound";
    case wire::SessionState::kBound:
      return "bound";
    case wire::SessionState::kStreamingNormal:
      return "streaming-normal";
    case wire::SessionState::kStreamingExtended:
      return "streaming-extended";
    case wire::SessionState::kStreamingDebug:
      return "streaming-debug";
    case wire::SessionState::kHalted:
      return "halted";
  }
  return "unknown";
}

std::string firmware_version(const wire::Hello& hello) {
  return std::to_string(hello.fw_major) + "." + std::to_string(hello.fw_minor) + "." +
         std::to_string(hello.fw_patch);
}

std::string device_name(const wire::Hello& hello) {
  return std::string(hello.name, strnlen(hello.name, wire::kNameLen));
}

}  // namespace cubexr::protocol
