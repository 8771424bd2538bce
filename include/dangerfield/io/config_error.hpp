// Errors in user-supplied files (robot YAML, URDF, scenarios, JSON input).
#pragma once

#include <cstddef>
#include <string>

#include "dangerfield/error.hpp"

namespace dangerfield::io {

namespace detail {
// The length (2-4) of the valid UTF-8 sequence at s[i] when it encodes a
// printable character; 0 otherwise (a stray byte, an overlong form, a
// surrogate, a C1 control, a line separator or a bidirectional override).
inline std::size_t printable_utf8(const std::string& s, std::size_t i) noexcept {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  std::size_t n = 0;
  char32_t cp = 0;
  if (c >= 0xc2 && c <= 0xdf) {
    n = 2;
    cp = c & 0x1fu;
  } else if (c >= 0xe0 && c <= 0xef) {
    n = 3;
    cp = c & 0x0fu;
  } else if (c >= 0xf0 && c <= 0xf4) {
    n = 4;
    cp = c & 0x07u;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xc0u) != 0x80u) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3fu);
  }
  constexpr char32_t kLeast[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kLeast[n] || (cp >= 0xd800 && cp <= 0xdfff) || cp > 0x10ffff) return 0;
  if (cp < 0xa0 || cp == 0x2028 || cp == 0x2029 || (cp >= 0x202a && cp <= 0x202e) ||
      (cp >= 0x2066 && cp <= 0x2069))
    return 0;
  return n;
}
}  // namespace detail

/// A user's value for a message: quoted, with control bytes and bytes that
/// are not printable UTF-8 as \xNN (a path "nö_路径" stays as it is), cut to
/// its first max_chars characters with its full size after it, so that a
/// message never repeats a whole file or a hostile value. Without the quotes
/// for a library's message that quotes the value itself.
inline std::string excerpt(const std::string& value, std::size_t max_chars = 40,
                           bool quoted = true) {
  static const char* hex = "0123456789abcdef";
  std::string out = quoted ? "'" : "";
  std::size_t shown = 0, i = 0;
  while (i < value.size() && shown < max_chars) {
    const auto c = static_cast<unsigned char>(value[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
      ++i;
    } else if (const std::size_t n = c >= 0x80 ? detail::printable_utf8(value, i) : 0; n > 0) {
      out.append(value, i, n);
      i += n;
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
      ++i;
    }
    ++shown;
  }
  if (quoted) out += "'";
  if (i < value.size()) out += "... (" + std::to_string(value.size()) + " bytes)";
  return out;
}

/// An Error in a user's file, named by the file, the line (0 if unknown),
/// the element or key and what was expected:
/// "robots/x.yaml:12: links[2].from: no frame 'link_9' in ...".
class ConfigError : public Error {
 public:
  ConfigError(std::string file, int line, std::string element, std::string message)
      : Error(std::move(file), line, std::move(element), std::move(message)) {}
  const std::string& element() const noexcept { return key(); }
};

}  // namespace dangerfield::io
