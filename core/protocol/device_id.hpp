// Text forms of device identity and wire enums, shared by discovery, the client and the tools.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "firmware/core/wire.hpp"

namespace cubexr::protocol {

// The 48-bit MAC id as 12 lowercase hex digits: 0xA4CF12F0E1D2 -> "a4cf12f0e1d2".
std::string format_device_id(uint64_t device_id);
// Accepts "a4cf12f0e1d2", "A4:CF:12:F0:E1:D2", "a4-cf-12-f0-e1-d2" and "0xa4cf12f0e1d2".
std::optional<uint64_t> parse_device_id(std::string_view text);
// The one spelling of an id, for file names: "A4:CF:12:F0:E1:D2" and "a4cf12f0e1d2" name the same
// file. Text that is not an id (a HOST:PORT) comes back as it is.
std::string canonical_device_id(std::string_view text);

// Seed Table 3.1 letters: C, H, S, G ('?' for an unknown value).
char category_letter(wire::Category category);
// "C" / "c" / "H" / ... -> the category.
std::optional<wire::Category> parse_category(std::string_view letter);

// Discovery's view of a session: "free", "bound", "streaming" or "halted".
const char* availability_name(wire::SessionState state);
// Exact session state: "unbound", "bound", "streaming-normal", ..., "halted".
const char* session_state_name(wire::SessionState state);

// "1.2.3".
std::string firmware_version(const wire::Hello& hello);
// The Hello's name up to its first NUL (the field is not necessarily NUL-terminated).
std::string device_name(const wire::Hello& hello);

}  // namespace cubexr::protocol
