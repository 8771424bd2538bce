// Exhaustive std::visit: a visitor's `if constexpr` chain ends in
//   else static_assert(always_false<T>, "...");
// so that a type added to a variant and not handled does not compile.
#pragma once

namespace dangerfield::detail {

template <class>
inline constexpr bool always_false = false;

}  // namespace dangerfield::detail
