#include "vocabulary.h"

namespace bs::cmp {

const char* to_string(JobRole r) { return r == JobRole::Reference ? "reference" : "method"; }

std::optional<JobRole> job_role_from(const std::string& s) {
  if (s == "reference") return JobRole::Reference;
  if (s == "method") return JobRole::Method;
  return std::nullopt;
}

const char* to_string(OutputKind k) { return k == OutputKind::Image ? "image" : "psi"; }

std::optional<OutputKind> output_kind_from(const std::string& s) {
  if (s == "image") return OutputKind::Image;
  if (s == "psi") return OutputKind::Psi;
  return std::nullopt;
}

OutputKind parse_kind(const Fields& f, const char* field, const nlohmann::json& k) {
  const auto kind = k.is_string() ? output_kind_from(k.get<std::string>()) : std::nullopt;
  if (!kind) f.fail(field, "entries must be \"image\" or \"psi\"");
  return *kind;
}

void to_json(nlohmann::json& j, JobRole r) { j = to_string(r); }

void from_json(const nlohmann::json& j, JobRole& r) {
  const auto v = j.is_string() ? job_role_from(j.get<std::string>()) : std::nullopt;
  if (!v) throw nlohmann::json::other_error::create(501, "job role '" + j.dump() + "' is not \"reference\" or \"method\"", &j);
  r = *v;
}

void to_json(nlohmann::json& j, OutputKind k) { j = to_string(k); }

void from_json(const nlohmann::json& j, OutputKind& k) {
  const auto v = j.is_string() ? output_kind_from(j.get<std::string>()) : std::nullopt;
  if (!v) throw nlohmann::json::other_error::create(501, "kind " + j.dump() + " is not \"image\" or \"psi\"", &j);
  k = *v;
}

}  // namespace bs::cmp
