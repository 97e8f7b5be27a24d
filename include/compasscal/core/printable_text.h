// compasscal: text from input files made safe to quote in messages and in
// our outputs (JSON must be valid UTF-8): a binary file given by mistake
// must not copy raw bytes into summary.json or a terminal.
#pragma once

#include <cstddef>
#include <string>

namespace compasscal {

/// At most max_bytes of text, printable ASCII kept, every other byte as
/// "\xNN"; "..." appended when cut.
std::string printableExcerpt(const std::string& text, std::size_t max_bytes);

/// The text with every byte that does not belong to a valid UTF-8 sequence
/// (overlong forms, surrogates and code points above U+10FFFF included)
/// replaced by U+FFFD.
std::string validUtf8(const std::string& text);

}  // namespace compasscal
