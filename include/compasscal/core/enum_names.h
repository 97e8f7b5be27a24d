// compasscal: names for the values of an option's enum (the config's
// spelling), one table per enum.  An enum E takes part by providing, in its
// own header, `const std::vector<EnumName<E>>& enumNames(E)`; then
// enumName(e), parseEnum("name", &e) and enumChoices<E>() work for it.
#pragma once

#include <string>
#include <vector>

namespace compasscal {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

/// The name of a value ("?" for a value outside the table).
template <class E>
const char* enumName(E value) {
  for (const EnumName<E>& n : enumNames(value))
    if (n.value == value) return n.name;
  return "?";
}

/// The value of a name; false (and *value untouched) for an unknown name.
template <class E>
bool parseEnum(const std::string& name, E* value) {
  for (const EnumName<E>& n : enumNames(E{}))
    if (name == n.name) {
      *value = n.value;
      return true;
    }
  return false;
}

/// The names, for error messages: "none, huber or cauchy".
template <class E>
std::string enumChoices() {
  const auto& names = enumNames(E{});
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i)
    s += std::string(i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i].name;
  return s;
}

/// Is the value one of the table's?
template <class E>
bool enumValid(E value) {
  for (const EnumName<E>& n : enumNames(value))
    if (n.value == value) return true;
  return false;
}

/// The same, saying "<option> must be <choices>" in *error (may be null)
/// where it is not: the IsValid of a settings struct.
template <class E>
bool enumValid(E value, const std::string& option, std::string* error) {
  if (enumValid(value)) return true;
  if (error) *error = option + " must be " + enumChoices<E>();
  return false;
}

}  // namespace compasscal
