#pragma once
// A struct's JSON from one list of its fields: the writer and the reader walk
// the same table, so a field added to the table is written and read alike
// (plan.cpp's Job, Row, PlannedConfig and PlannedReference). A field whose
// JSON form is not its C++ value (optional, derived) is written and read
// beside its table, where a comment says why.
//   constexpr auto kFields = std::make_tuple(json_field("key", &Job::key), ...);
//   write_fields(job, j, kFields);  read_fields(j, job, kFields);
#include <nlohmann/json.hpp>
#include <tuple>
#include <type_traits>

namespace bs::cmp {

template <class S, class T>
struct JsonField {
  const char* name;
  T S::*member;
};

template <class S, class T>
constexpr JsonField<S, T> json_field(const char* name, T S::*member) {
  return {name, member};
}

template <class S, class... F>
void write_fields(const S& s, nlohmann::json& j, const std::tuple<F...>& fields) {
  std::apply([&](const auto&... f) { ((j[f.name] = s.*(f.member)), ...); }, fields);
}

// Every field is required: a missing one throws nlohmann's out_of_range.
template <class S, class... F>
void read_fields(const nlohmann::json& j, S& s, const std::tuple<F...>& fields) {
  std::apply(
      [&](const auto&... f) {
        ((s.*(f.member) = j.at(f.name).template get<std::decay_t<decltype(s.*(f.member))>>()), ...);
      },
      fields);
}

}  // namespace bs::cmp
