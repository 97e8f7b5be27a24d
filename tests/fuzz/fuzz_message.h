// What every fuzz target asks of a refusal's message: valid UTF-8 without
// control characters (a binary file given by mistake must not put raw
// bytes, or a terminal's escape sequences, into a message, summary.json or
// a terminal; a user's path "Fahrt_\u00fc" may stay as it is).
#pragma once

#include <string>

#include "compasscal/core/printable_text.h"

namespace fuzzmessage {

inline void requirePrintable(const std::string& message) {
  for (unsigned char c : message)
    if (c < 0x20 || c == 0x7f) __builtin_trap();
  if (compasscal::validUtf8(message) != message) __builtin_trap();
}

}  // namespace fuzzmessage
