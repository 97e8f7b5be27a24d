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

/// A file's text quoted in a message: printableExcerpt(text, max_bytes)
/// between single quotes.
std::string quotedText(const std::string& text, std::size_t max_bytes = 40);

/// The text with every byte that does not belong to a valid UTF-8 sequence
/// (overlong forms, surrogates and code points above U+10FFFF included)
/// replaced by U+FFFD.
std::string validUtf8(const std::string& text);

/// Text of our own message with a user's text in it (a path, a YAML key):
/// valid UTF-8 (validUtf8: a path "Fahrt_ü" is kept as it is) with every
/// control character (below 0x20, and 0x7f) as "\xNN", so that no raw
/// byte or terminal escape sequence reaches a terminal or summary.json.
std::string displayText(const std::string& text);

}  // namespace compasscal
